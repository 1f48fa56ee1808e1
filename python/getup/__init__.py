"""getup for Python: Gymnasium environments of legged-robot fall recovery, simulated in Rust
(MuJoCo), and getup's trained policies.

    import getup
    env = getup.make("a1")                 # a gymnasium.Env
    envs = getup.make_vec("a1", 8)         # a gymnasium.vector.VectorEnv, stepped in Rust threads
    policy = getup.Policy("results/a1/policy")
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from . import _getup

__all__ = ["GetupEnv", "GetupVecEnv", "Policy", "make", "make_vec"]
__version__ = _getup.__version__


def _task_json(task: Optional[dict]) -> Optional[str]:
    if task is None:
        return None
    if not isinstance(task, dict):
        raise TypeError(f"task must be a dict of [task] settings, not {type(task).__name__}")
    return json.dumps(task)


def _seed_from(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**63 - 1))


class GetupEnv(gym.Env):
    """One fall-recovery episode after another: the robot starts fallen (or in a key posture,
    `init`), the action in [-1, 1] per joint sets PD targets at 25 Hz, the reward is the
    paper's (Tables IV-V), an episode is 10 s (truncated, never terminated unless the
    simulation blew up). `info` has `success` (IV.E's test), `unstable` and `reward_terms`."""

    metadata = {"render_modes": []}

    def __init__(self, robot: str = "a1", init: str = "ksi", task: Optional[dict] = None):
        self._env = _getup.Env(robot, init, _task_json(task))
        self.robot = self._env.robot
        self.observation_space = gym.spaces.Box(
            -np.inf, np.inf, shape=(self._env.obs_dim,), dtype=np.float32
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self._env.act_dim,), dtype=np.float32)
        self.spec_episode_steps = self._env.episode_steps

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs = self._env.reset(_seed_from(self.np_random))
        return np.asarray(obs, dtype=np.float32), {}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)
        obs, reward, terminated, truncated, info = self._env.step(a.tolist())
        return np.asarray(obs, dtype=np.float32), float(reward), terminated, truncated, info


class GetupVecEnv(VectorEnv):
    """`n` environments stepped together in Rust threads. Each resets itself in the step its
    episode ends (Gymnasium's same-step autoreset): that step's observation is the new
    episode's, and `info["final_obs"]` holds the last one of the old."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, robot: str = "a1", n: int = 8, init: str = "ksi", task: Optional[dict] = None):
        self._envs = _getup.VecEnv(robot, n, init, _task_json(task))
        self.num_envs = n
        obs_dim, act_dim = self._envs.obs_dim, self._envs.act_dim
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (act_dim,), np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n, obs_dim), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n, act_dim), np.float32)
        self._rng = np.random.default_rng()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        obs = self._envs.reset(_seed_from(self._rng))
        return np.asarray(obs, dtype=np.float32).reshape(self.num_envs, -1), {}

    def step(self, actions):
        a = np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0).reshape(-1)
        obs, rew, term, trunc, success, finals = self._envs.step(a.tolist())
        n = self.num_envs
        info: dict[str, Any] = {"success": np.asarray(success, dtype=bool)}
        ended = np.array([f is not None for f in finals])
        if ended.any():
            final = np.zeros((n, self.single_observation_space.shape[0]), dtype=np.float32)
            for i, f in enumerate(finals):
                if f is not None:
                    final[i] = f
            info["final_obs"] = final
            info["_final_obs"] = ended
        return (
            np.asarray(obs, dtype=np.float32).reshape(n, -1),
            np.asarray(rew, dtype=np.float64),
            np.asarray(term, dtype=bool),
            np.asarray(trunc, dtype=bool),
            info,
        )


class Policy:
    """A getup policy folder (or a training run's folder: its best/, else its policy/):
    `act(obs)` is the deterministic action, `make_env()` the environment it was trained in."""

    def __init__(self, path: str):
        self._policy = _getup.Policy(str(path))
        self.robot = self._policy.robot
        # The robot it runs on: the copy inside the policy folder, as `getup eval` loads it.
        source = self._policy.robot_source
        # A folder, made absolute (a later chdir leaves it found); else a bundled robot's name.
        self.robot_source = os.path.abspath(source) if os.path.isdir(source) else source
        self.task = json.loads(self._policy.task_json)
        if self._policy.robot_note is not None:
            warnings.warn(self._policy.robot_note, stacklevel=2)

    def act(self, obs) -> np.ndarray:
        return np.asarray(self._policy.act(np.asarray(obs, dtype=np.float32).tolist()), dtype=np.float32)

    def make_env(self, init: str = "rsi") -> GetupEnv:
        """The environment `getup eval --init <init>` judges the policy in: its own robot, the
        task it trained on without training's replay, randomisation or success hold, 10 s
        episodes (so success rates here and on the command line compare)."""
        return GetupEnv(self.robot_source, init, json.loads(self._policy.eval_task_json(init)))


def make(robot: str = "a1", init: str = "ksi", task: Optional[dict] = None) -> GetupEnv:
    """A Gymnasium environment: `robot` a bundled name or a robot folder, `init` one of ksi,
    ksi-a, ksi-b, rsi, ksi+rsi, posture:<name>, `task` any [task] settings as a dict."""
    return GetupEnv(robot, init, task)


def make_vec(robot: str = "a1", n: int = 8, init: str = "ksi", task: Optional[dict] = None) -> GetupVecEnv:
    """`n` environments stepped in Rust threads (see `GetupVecEnv`)."""
    return GetupVecEnv(robot, n, init, task)
