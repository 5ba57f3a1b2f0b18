"""Training speed of the benchmark's SB3 methods (microrobot_experiments.benchmark): decisions
per second on case IV, N_T = 4, R1, and the projected time of one full-budget run (1600 episodes,
1,516,800 decisions) and of the full table.

    python -m benchmarks.bench_benchmark_methods                # 16 episodes each (1 % budget)
    python -m benchmarks.bench_benchmark_methods --episodes 40 --methods ppo dqn

Each method trains exactly as a benchmark run does (same hyperparameter file, same vector env,
SB3 logger off), one torch thread. Run with NUMBA_NUM_THREADS=1; results to stdout and
runs/bench_benchmark_methods/results.json.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import time
from pathlib import Path

import torch

from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv
from microrobot_experiments import benchmark as bm


def time_method(method: str, episodes: int) -> dict:
    module, cls_name, _ = bm.METHODS[method]
    cls = getattr(importlib.import_module(module), cls_name)
    kwargs, n_envs = bm.algo_kwargs(method, "R1")
    policy = kwargs.pop("policy")
    venv = MicroRobotChemotaxisSB3VecEnv(n_envs, case="IV", n_memory=4, reward="R1")
    model = cls(policy, venv, seed=0, device="cpu", verbose=0, **kwargs)
    n = bm.budget("IV", 4, episodes)
    t0 = time.perf_counter()
    model.learn(total_timesteps=n)
    wall = time.perf_counter() - t0
    full = bm.budget("IV", 4, 1600)
    return {
        "method": method,
        "decisions": int(model.num_timesteps),
        "wall_s": round(wall, 3),
        "decisions_per_s": round(model.num_timesteps / wall, 1),
        "projected_full_run_s": round(full * wall / model.num_timesteps, 1),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=16)
    p.add_argument("--methods", nargs="+", default=list(bm.METHODS))
    a = p.parse_args()
    torch.set_num_threads(1)
    time_method("dqn", 1)  # compile the kernels, import torch's paths, before timing
    rows = [time_method(m, a.episodes) for m in a.methods]
    print(f"{'method':>13} {'decisions':>9} {'wall_s':>7} {'dec/s':>8} {'full run (s)':>12}")
    for r in rows:
        print(
            f"{r['method']:>13} {r['decisions']:9d} {r['wall_s']:7.1f} {r['decisions_per_s']:8.0f} "
            f"{r['projected_full_run_s']:12.0f}"
        )
    per_seed = sum(r["projected_full_run_s"] for r in rows)
    print(f"all {len(rows)} methods, one seed, case IV N_T=4: {per_seed / 60:.1f} min")
    out = Path("runs/bench_benchmark_methods")
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(
        json.dumps({"episodes": a.episodes, "machine": platform.platform(), "rows": rows}, indent=2)
    )


if __name__ == "__main__":
    main()
