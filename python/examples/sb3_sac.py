"""Stable-Baselines3 SAC on getup's environment, beside getup's own trainer (issue 25).

Trains SB3's SAC with the paper's Table II settings on `getup.make_vec(robot, 8)` for a wall-clock
budget, runs a deterministic test rollout from the robot's test posture after every 5,000 samples
(one getup "episode"), and at the end evaluates the policy from 60 seeded random falls. The same
evaluation runs on a getup policy with `--evaluate-getup PATH`, so both learners are judged by one
protocol. Writes `curve.csv` and `summary.json` into `--out`.

    pip install ./python stable-baselines3 torch
    python python/examples/sb3_sac.py --minutes 15 --out runs/sb3-a1
    getup train --robot a1 --init ksi --no-recipe --minutes 15 --out runs/getup-a1
    python python/examples/sb3_sac.py --evaluate-getup runs/getup-a1/policy --out runs/getup-a1

Differences that remain (SB3 has no such options): getup's smoothing loss (Table II, 1e-3), its
reward scale (0.1) and its policy average. Observations are standardised by SB3's VecNormalize
(getup standardises them too).
"""

import argparse
import csv
import json
import os
import time

import numpy as np

import getup

SAMPLES_PER_EPISODE = 5000  # Table II: data samples per episode
EVAL_SEED_BASE = 1_000_000  # far from the seeds training draws
EVAL_SETTLE = {"rsi_settle_seconds": 2.0}  # each fall lies still before the policy acts


def sb3_vec_env(robot: str, n: int, init: str, seed: int):
    """getup's vectorised env behind SB3's VecEnv interface (SB3 predates Gymnasium's)."""
    from stable_baselines3.common.vec_env import VecEnv

    class GetupSB3(VecEnv):
        def __init__(self):
            self.envs = getup.make_vec(robot, n, init=init)
            super().__init__(n, self.envs.single_observation_space, self.envs.single_action_space)
            self._seed = seed
            self._actions = None
            self._returns = np.zeros(n)
            self.ended = []  # (return, success) of each training episode since the last read

        def reset(self):
            obs, _ = self.envs.reset(seed=self._seed)
            return obs

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            obs, rew, term, trunc, info = self.envs.step(self._actions)
            done = term | trunc
            infos = [{"success": bool(info["success"][i])} for i in range(n)]
            self._returns += rew
            for i in np.flatnonzero(done):
                self.ended.append((self._returns[i], bool(info["success"][i])))
                self._returns[i] = 0.0
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            return obs, rew.astype(np.float32), done, infos

        def close(self):
            pass

        def get_attr(self, name, indices=None):
            return [getattr(self, name, None)] * n

        def set_attr(self, name, value, indices=None):
            setattr(self, name, value)

        def env_method(self, name, *args, indices=None, **kwargs):
            return [None] * n

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * n

        def seed(self, seed=None):
            self._seed = seed

    return GetupSB3()


def rollout(act, env, seed: int):
    """One deterministic episode; (return, success at its end)."""
    obs, _ = env.reset(seed=seed)
    total, info = 0.0, {"success": False}
    while True:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += reward
        if terminated or truncated:
            return total, bool(info["success"])


def evaluate(act, robot: str, runs: int):
    env = getup.make(robot, init="rsi", task=EVAL_SETTLE)
    results = [rollout(act, env, EVAL_SEED_BASE + i)[1] for i in range(runs)]
    return int(sum(results))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robot", default="a1")
    p.add_argument("--init", default="ksi")
    p.add_argument("--minutes", type=float, default=15.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--eval-runs", type=int, default=60)
    p.add_argument("--test-posture", default="supine")
    p.add_argument("--out", required=True)
    p.add_argument("--evaluate-getup", metavar="POLICY", help="only evaluate this getup policy")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)

    if args.evaluate_getup:
        policy = getup.Policy(args.evaluate_getup)
        stood = evaluate(policy.act, policy.robot, args.eval_runs)
        summary = {"learner": "getup", "policy": args.evaluate_getup, "stood": stood, "runs": args.eval_runs}
        print(json.dumps(summary))
        with open(os.path.join(args.out, "python-eval.json"), "w") as f:
            json.dump(summary, f, indent=1)
        return

    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(os.cpu_count() or 1)
    raw = sb3_vec_env(args.robot, args.envs, args.init, args.seed)
    venv = VecNormalize(raw, norm_reward=False)
    # getup's test rollout starts from the robot's `test_posture` (supine unless its robot.toml says).
    test_env = getup.make(args.robot, init=f"posture:{args.test_posture}")

    def deterministic(model):
        return lambda obs: model.predict(venv.normalize_obs(obs), deterministic=True)[0]

    class Curve(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rows, self.start, self.next_row, self.first_stand = [], None, SAMPLES_PER_EPISODE, None

        def _on_training_start(self):
            self.start = time.perf_counter()

        def _on_step(self):
            if self.num_timesteps >= self.next_row:
                self.next_row += SAMPLES_PER_EPISODE
                wall = time.perf_counter() - self.start
                ret, ok = rollout(deterministic(self.model), test_env, 0)
                if ok and self.first_stand is None:
                    self.first_stand = wall
                ended, raw.ended = raw.ended, []
                log = self.model.logger.name_to_value
                # getup's curve.csv columns, so that `getup plot` draws both learners.
                row = {
                    "episode": len(self.rows) + 1,
                    "transitions": self.num_timesteps,
                    "updates": self.model._n_updates,
                    "wall_seconds": round(wall, 2),
                    "train_return": np.mean([r for r, _ in ended]) if ended else float("nan"),
                    "train_success": np.mean([s for _, s in ended]) if ended else float("nan"),
                    "test_return": round(ret, 3),
                    "test_success": "true" if ok else "false",
                    "alpha": float(torch.exp(self.model.log_ent_coef.detach())),
                    "critic_loss": log.get("train/critic_loss", float("nan")),
                    "entropy": float("nan"),
                }
                self.rows.append(row)
                print(
                    f"{wall / 60:.1f} min, episode {row['episode']}: samples {row['transitions']} "
                    f"updates {row['updates']} test {ret:.1f}{' STANDS' if ok else ''}",
                    flush=True,
                )
            return time.perf_counter() - self.start < args.minutes * 60

    # Table II: gamma 0.995, target update 0.999 (tau 0.001), lr 3e-4, weight decay 1e-6,
    # batch 128; getup's replay (1e6), warm-up (10,000 samples), 256 x 256 networks and its
    # 0.25 updates per sample (8 envs x 1 step, 2 gradient steps).
    model = SAC(
        "MlpPolicy",
        venv,
        learning_rate=3e-4,
        buffer_size=1_000_000,
        learning_starts=10_000,
        batch_size=128,
        tau=0.001,
        gamma=0.995,
        train_freq=1,
        gradient_steps=max(1, round(0.25 * args.envs)),
        ent_coef="auto",
        policy_kwargs={"net_arch": [256, 256], "optimizer_kwargs": {"weight_decay": 1e-6}},
        seed=args.seed,
        verbose=0,
        device="cpu",
    )
    curve = Curve()
    model.learn(total_timesteps=10**9, callback=curve)
    wall = time.perf_counter() - curve.start
    venv.training = False
    stood = evaluate(deterministic(model), args.robot, args.eval_runs)
    summary = {
        "learner": "stable-baselines3 SAC",
        "sb3": __import__("stable_baselines3").__version__,
        "torch": torch.__version__,
        "minutes": wall / 60,
        "samples": int(model.num_timesteps),
        "updates": int(model._n_updates),
        "samples_per_second": model.num_timesteps / wall,
        "updates_per_second": model._n_updates / wall,
        "first_stand_minutes": None if curve.first_stand is None else curve.first_stand / 60,
        "stood": stood,
        "runs": args.eval_runs,
    }
    print(json.dumps(summary))
    with open(os.path.join(args.out, "curve.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(curve.rows[0].keys()) if curve.rows else ["episode"], lineterminator="\n")
        w.writeheader()
        w.writerows(curve.rows)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    model.save(os.path.join(args.out, "sb3_sac"))
    venv.save(os.path.join(args.out, "vecnormalize.pkl"))


if __name__ == "__main__":
    main()
