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

    python -m benchmarks.bench_paper_run              # 3 rounds
    python -m benchmarks.bench_paper_run --rounds 5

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


def child_train() -> int:
    import gymnasium as gym
    import torch as th

    import microrobot_env  # noqa: F401
    from microrobot_env.agents import DoubleDQN, paper_protocol

    th.set_num_threads(1)
    env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
    model = DoubleDQN(env=env, seed=0, **paper_protocol("R1"))
    model.learn_episodes(EPISODES)
    assert model.rollout_path == "compiled"
    return model.num_timesteps


def child_env() -> int:
    import gymnasium as gym

    import microrobot_env  # noqa: F401

    env = gym.make("MicroRobotChemotaxis-v0", **ENV_KW)
    n = 0
    for ep in range(EPISODES):
        env.reset(seed=ep)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(n % 2)
            n += 1
            done = term or trunc
    return n


CHILDREN = {"train": child_train, "env": child_env}


def measure(kind: str) -> dict[str, float]:
    """One fresh process of ``kind``: decisions, wall and CPU seconds, load average around it."""
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks.bench_paper_run", "--child", kind],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    decisions = int(out.stdout.split()[-1])
    return {
        "decisions": decisions,
        "wall_s": wall,
        "cpu_s": cpu,
        "decisions_per_s": decisions / wall,
        "load_before": load0,
        "load_after": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="alternated pairs of processes")
    parser.add_argument("--child", choices=sorted(CHILDREN), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(CHILDREN[args.child]())
        return
    rounds = []
    for r in range(args.rounds):
        pair = {kind: measure(kind) for kind in ("train", "env")}
        pair["rate_ratio"] = pair["train"]["decisions_per_s"] / pair["env"]["decisions_per_s"]
        rounds.append(pair)
        t, e = pair["train"], pair["env"]
        print(
            f"round {r}: train {t['wall_s']:.1f} s wall {t['cpu_s']:.1f} s CPU | env loop "
            f"{e['wall_s']:.1f} s wall {e['cpu_s']:.1f} s CPU | rate ratio "
            f"{pair['rate_ratio']:.2f} | load {t['load_before']:.1f}-{e['load_after']:.1f}",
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
        "median_train_wall_s": med("train", "wall_s"),
        "median_train_cpu_s": med("train", "cpu_s"),
        "median_env_wall_s": med("env", "wall_s"),
        "median_env_cpu_s": med("env", "cpu_s"),
        "rounds": rounds,
    }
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
