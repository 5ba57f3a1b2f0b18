"""A whole paper-protocol training as a user runs it, against a plain ``gym.make`` loop, alternated.

Each measurement is a fresh process (interpreter start, imports, numba cache loads included):

- `train`: ``DoubleDQN(**paper_protocol("R1")).learn_episodes(1600)`` on case IV, N_T = 4, R1
  (1.52 M decisions, 1,600 gradient steps), the compiled rollout;
- `env`: ``gym.make`` and ``env.step`` over the same 1,600 episodes with alternating actions
  (no agent at all).

The two alternate, ``--rounds`` times, so that both see the same load; the ratio of their
decision rates is taken per round and its median reported, with each process's wall and CPU time
and the load average before and after. On a shared machine the CPU time is the better estimate of
a quiet core's wall time (it still grows with load: the caches and the core's other hyperthread
are shared).

    python -m benchmarks.bench_paper_run                          # 3 rounds
    python -m benchmarks.bench_paper_run --baseline /tmp/base     # also an older checkout

Results go to stdout and runs/bench_training/paper_run.json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

ENV_KW = dict(case="IV", n_memory=4, reward="R1")
EPISODES = 1600


TRAIN = f"""
import gymnasium as gym, torch as th
import microrobot_env
from microrobot_env.agents import DoubleDQN, paper_protocol
th.set_num_threads(1)
env = gym.make("MicroRobotChemotaxis-v0", **{ENV_KW!r})
model = DoubleDQN(env=env, seed=0, **paper_protocol("R1"))
model.learn_episodes({EPISODES})
print(getattr(model, "rollout_path", "?"), model.num_timesteps)
"""

ENV = f"""
import gymnasium as gym
import microrobot_env
env = gym.make("MicroRobotChemotaxis-v0", **{ENV_KW!r})
n = 0
for ep in range({EPISODES}):
    env.reset(seed=ep)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(n % 2)
        n += 1
        done = term or trunc
print("env", n)
"""


def measure(code: str, tree: Path) -> dict[str, float | str]:
    """One fresh ``python -c code`` in the checkout ``tree``: decisions, wall and CPU seconds, the
    load average around it."""
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONPATH=str(tree))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env, cwd=tree
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    path, decisions = out.stdout.split()[-2:]
    return {
        "rollout_path": path,
        "decisions": int(decisions),
        "wall_s": wall,
        "cpu_s": cpu,
        "decisions_per_s": int(decisions) / wall,
        "load_before": load0,
        "load_after": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="alternated rounds of processes")
    parser.add_argument(
        "--baseline",
        type=Path,
        help="also time the training of this checkout (e.g. `git worktree add /tmp/base <commit>`)",
    )
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    kinds = {"train": (TRAIN, here), "env": (ENV, here)}
    if args.baseline:
        kinds["baseline"] = (TRAIN, args.baseline.resolve())
    rounds = []
    for r in range(args.rounds):
        row: dict = {kind: measure(code, tree) for kind, (code, tree) in kinds.items()}
        row["rate_ratio"] = row["train"]["decisions_per_s"] / row["env"]["decisions_per_s"]
        text = " | ".join(
            f"{kind} {row[kind]['wall_s']:.1f} s wall {row[kind]['cpu_s']:.1f} s CPU"
            for kind in kinds
        )
        if args.baseline:
            row["speedup_cpu"] = row["baseline"]["cpu_s"] / row["train"]["cpu_s"]
            text += f" | baseline / train CPU {row['speedup_cpu']:.2f}"
        rounds.append(row)
        print(
            f"round {r}: {text} | rate ratio train / env {row['rate_ratio']:.2f} | load "
            f"{row['train']['load_before']:.1f}-{row['env']['load_after']:.1f}",
            flush=True,
        )

    def med(kind: str, key: str) -> float:
        return statistics.median(p[kind][key] for p in rounds)

    summary = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": "python -m benchmarks.bench_paper_run " + shlex.join(sys.argv[1:]),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "env_kwargs": ENV_KW,
        "episodes": EPISODES,
        "median_rate_ratio": statistics.median(p["rate_ratio"] for p in rounds),
        **{f"median_{k}_{key}": med(k, key) for k in kinds for key in ("wall_s", "cpu_s")},
        "rounds": rounds,
    }
    if args.baseline:
        summary["median_speedup_cpu"] = statistics.median(p["speedup_cpu"] for p in rounds)
    print(
        f"median: train {summary['median_train_wall_s']:.1f} s wall "
        f"({summary['median_train_cpu_s']:.1f} s CPU), rate ratio train / env loop "
        f"{summary['median_rate_ratio']:.2f}"
    )
    out = Path("runs/bench_training")
    out.mkdir(parents=True, exist_ok=True)
    (out / "paper_run.json").write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    main()
