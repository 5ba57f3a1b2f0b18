"""Speed of paper-protocol training: decisions per second and wall time per run.

Compares, on case IV, N_T = 4, R1 (about 948 decisions per episode):
- `sb3`: stock `stable_baselines3.DQN` with the same network, buffer, batch and one gradient step
  per episode (its collect_rollouts: VecEnv, `predict` with a torch forward pass per decision);
- `sb3-loop`: `DoubleDQN(fast_rollout=False)`: our double-Q train() inside SB3's loop;
- `fast`: `DoubleDQN` on its compiled path (the default): all but each episode's last decision in
  one numba call (`agents.dqn.episode_kernel.run_decisions`);
- `fast-wrapped`: its step path, every decision through SB3's Monitor and gym.make's wrappers,
  with the info dict (what a run with a per-step callback or another wrapper takes; the same
  training bit for bit);
- `env`: the environment alone with constant actions (the floor).

    python -m benchmarks.bench_training                # 40 episodes each, extrapolated to 1600
    python -m benchmarks.bench_training --full         # also one full 1600-episode fast run

Run with NUMBA_NUM_THREADS=1 on an otherwise idle machine; results go to stdout and
runs/bench_training/results.json.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import gymnasium as gym
import torch as th
from torch import nn

import microrobot_env  # noqa: F401
from microrobot_env.agents import PAPER_EPISODES, DoubleDQN, paper_protocol

ENV_KW = dict(case="IV", n_memory=4, reward="R1")


def bench_env(episodes: int) -> tuple[int, float]:
    env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
    env.reset(seed=0)
    env.step(0)  # load the jitted kernels before timing
    n, t0 = 0, time.perf_counter()
    for ep in range(episodes):
        env.reset(seed=ep)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(n % 2)
            n += 1
            done = term or trunc
    return n, time.perf_counter() - t0


def bench_sb3(episodes: int) -> tuple[int, float]:
    from stable_baselines3 import DQN

    env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
    model = DQN(
        "MlpPolicy",
        env,
        learning_rate=0.01,
        buffer_size=10_000,
        batch_size=128,
        gamma=0.9,
        train_freq=(1, "episode"),
        gradient_steps=1,
        learning_starts=0,
        target_update_interval=25 * 948,
        exploration_fraction=0.5,
        seed=0,
        policy_kwargs=dict(net_arch=[32] * 4, activation_fn=nn.Tanh),
    )
    steps = episodes * 948
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    return model.num_timesteps, time.perf_counter() - t0


def bench_double(episodes: int, fast: bool, compiled: bool = True) -> tuple[int, float]:
    from unittest import mock

    from microrobot_env.agents.dqn import rollout

    env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
    model = DoubleDQN(env=env, seed=0, **paper_protocol("R1", fast_rollout=fast))
    stack = rollout._compiled_stack if compiled else (lambda env: None)
    with mock.patch.object(rollout, "_compiled_stack", stack):
        model.learn_episodes(1)  # compile numba, warm caches
        n0, t0 = model.num_timesteps, time.perf_counter()
        model.learn_episodes(1 + episodes)
    return model.num_timesteps - n0, time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40, help="episodes per measurement")
    parser.add_argument("--full", action="store_true", help="also time one 1600-episode run")
    parser.add_argument("--skip-sb3", action="store_true", help="skip the slow SB3 baselines")
    args = parser.parse_args()
    th.set_num_threads(1)
    results = {
        "machine": platform.processor() or platform.machine(),
        "episodes": args.episodes,
        "env_kwargs": ENV_KW,
    }
    cases = [
        ("env", lambda: bench_env(args.episodes)),
        ("fast", lambda: bench_double(args.episodes, True)),
        ("fast-wrapped", lambda: bench_double(args.episodes, True, compiled=False)),
    ]
    if not args.skip_sb3:
        cases += [
            ("sb3-loop", lambda: bench_double(args.episodes, False)),
            ("sb3", lambda: bench_sb3(args.episodes)),
        ]
    per_run = 1_516_800  # 1600 episodes x 948 decisions (case IV, N_T = 4)
    for name, fn in cases:
        n, wall = fn()
        rate = n / wall
        results[name] = {
            "decisions": n,
            "wall_s": wall,
            "decisions_per_s": rate,
            "extrapolated_1600_episodes_s": per_run / rate,
        }
        print(f"{name:12s} {rate:10.0f} decisions/s   -> 1600 episodes in {per_run / rate:7.1f} s")
    if args.full:
        env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
        model = DoubleDQN(env=env, seed=0, **paper_protocol("R1"))
        t0 = time.perf_counter()
        model.learn_episodes(PAPER_EPISODES)
        wall = time.perf_counter() - t0
        results["full_run"] = {
            "decisions": model.num_timesteps,
            "wall_s": wall,
            "decisions_per_s": model.num_timesteps / wall,
        }
        print(
            f"full run: {model.num_timesteps} decisions in {wall:.1f} s "
            f"({model.num_timesteps / wall:.0f} decisions/s)"
        )
    out = Path("runs/bench_training")
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=2, default=float) + "\n")


if __name__ == "__main__":
    main()
