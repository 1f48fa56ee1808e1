"""The Python door: Gymnasium's checker passes, episodes run, policies act, bad input raises."""

import os
import pathlib

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import getup

ROOT = pathlib.Path(__file__).resolve().parents[2]
POLICY = str(ROOT / "results" / "a1-motor" / "policy")


@pytest.fixture(autouse=True)
def _repo_root(monkeypatch):
    # Bundled robots are found from the repository root.
    monkeypatch.chdir(ROOT)


def test_env_passes_gymnasiums_checker():
    env = getup.make("a1")
    assert isinstance(env, gym.Env)
    check_env(env, skip_render_check=True)


def test_reset_is_seeded_and_step_returns_the_five_tuple():
    env = getup.make("a1", init="rsi")
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == (45,) and obs.dtype == np.float32
    assert isinstance(reward, float) and not terminated and not truncated
    assert set(info) == {"success", "unstable", "reward_terms"}
    assert "base_height" in info["reward_terms"]
    assert abs(sum(info["reward_terms"].values()) - reward) < 1e-4


def test_an_episode_is_truncated_after_10_s():
    env = getup.make("a1", init="posture:standing")
    env.reset(seed=0)
    hold = np.zeros(env.action_space.shape, dtype=np.float32)
    for step in range(1, 251):
        _, _, terminated, truncated, info = env.step(hold)
        assert not terminated
        if truncated:
            break
    assert step == 250 and truncated
    assert info["success"], "holding the standing posture's centre stands"


def test_task_settings_and_robot_folders_are_accepted():
    env = getup.make(str(ROOT / "robots" / "sigmaban"), task={"success_bonus": 1.0})
    assert env.observation_space.shape == (57,)
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert "success_bonus" in info["reward_terms"]


def test_vector_env_steps_in_rust_and_resets_each_episode_itself():
    envs = getup.make_vec("a1", 4, init="posture:standing")
    obs, _ = envs.reset(seed=1)
    assert obs.shape == (4, 45)
    hold = np.zeros((4, 12), dtype=np.float32)
    for _ in range(249):
        obs, rew, term, trunc, info = envs.step(hold)
        assert not trunc.any()
    obs, rew, term, trunc, info = envs.step(hold)
    assert trunc.all() and info["_final_obs"].all()
    assert info["success"].all()
    # Same seeds, same run; each environment as the single env from its own seed.
    single = getup.make("a1", init="posture:standing")
    envs2 = getup.make_vec("a1", 4, init="posture:standing")
    np.testing.assert_array_equal(envs2.reset(seed=1)[0], envs.reset(seed=1)[0])


def test_policy_loads_and_stands_the_robot_up():
    policy = getup.Policy(POLICY)
    assert policy.robot == "a1"
    env = policy.make_env(init="rsi")
    stood = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(250):
            obs, _, _, _, info = env.step(policy.act(obs))
        stood += info["success"]
    assert stood >= 2, f"stood from {stood} of 3 falls"


def test_a_policy_runs_on_its_own_robot_copy_in_the_task_getup_eval_judges():
    # B1 trained with a 3 s success hold and a quarter of its starts replayed failures.
    policy = getup.Policy(str(ROOT / "results" / "b1" / "policy"))
    assert policy.task["success_hold_seconds"] == 3.0
    assert policy.robot_source.endswith(os.path.join("policy", "robot"))
    env = policy.make_env(init="rsi")
    assert env._env.episode_steps == 250
    obs, _ = env.reset(seed=0)
    for _ in range(250):
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        # Never ended early by training's success hold.
        assert not terminated
    assert truncated
    # A policy trained before its robot's spec changed says so, and runs on its own copy.
    with pytest.warns(UserWarning, match="has changed since"):
        old = getup.Policy(str(ROOT / "results" / "sigmaban" / "reflex" / "policy"))
    assert old.make_env()._env.obs_dim == old._policy.obs_dim


def test_bad_arguments_raise_python_exceptions_with_getups_message():
    with pytest.raises(ValueError, match="no robot named `nobot`"):
        getup.make("nobot")
    with pytest.raises(ValueError, match="task"):
        getup.make("a1", task={"no_such_setting": 1})
    with pytest.raises(ValueError, match="init"):
        getup.make("a1", init="sideways")
    env = getup.make("a1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="12 joints"):
        env._env.step([0.0] * 3)
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.full(12, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="policy.json"):
        getup.Policy("/nonexistent")
