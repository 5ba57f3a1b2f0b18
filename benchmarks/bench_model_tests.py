"""Testing a model on 1,000 paired starts: one compiled call per 64 starts against the loop that
asks the policy for a batch of actions at every decision, alternated, same gains checked.

The claims table tests 90 runs on 1,000 starts each and Figs. 14-15 test four models at 18 noise
levels on 40 + 400 starts; this is that unit. The model is a short paper-protocol training (the
cost of a test does not depend on how well the model is trained, only on its network).

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_model_tests
    python -m benchmarks.bench_model_tests --rounds 5 --case II --n-memory 2 --epsilon 0.1

Results go to stdout and runs/bench_training/model_tests.json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

import microrobot_env  # noqa: F401
from microrobot_env.agents import DoubleDQN, paper_protocol
from microrobot_env.evaluation import evaluate
from microrobot_experiments.core.seeds import TEST_SEED


class PerDecision:
    """The policy with ``predict`` only: evaluate() asks it for actions at every decision."""

    def __init__(self, policy) -> None:
        self.predict = policy.predict


def timed(policy, kw: dict, n: int, epsilon: float) -> tuple[np.ndarray, float, float]:
    t, c = time.perf_counter(), time.process_time()
    res = evaluate(policy, kw, n_tests=n, seed=TEST_SEED, epsilon=epsilon)
    return res.gains, time.perf_counter() - t, time.process_time() - c


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--n-tests", type=int, default=1000)
    parser.add_argument("--case", default="IV")
    parser.add_argument("--n-memory", type=int, default=4)
    parser.add_argument("--epsilon", type=float, default=0.0, help="decision noise")
    args = parser.parse_args()
    th.set_num_threads(1)
    kw = dict(case=args.case, n_memory=args.n_memory)
    model = DoubleDQN(env=gym.make("MicroRobotChemotaxis-v0", **kw), seed=0, **paper_protocol())
    model.learn_episodes(20)
    greedy = model.greedy_policy()
    for policy in (greedy, PerDecision(greedy)):  # compile, load the caches
        timed(policy, kw, 300, args.epsilon)
    rounds = []
    for r in range(args.rounds):
        load = os.getloadavg()[0]
        fast, fw, fc = timed(greedy, kw, args.n_tests, args.epsilon)
        slow, sw, sc = timed(PerDecision(greedy), kw, args.n_tests, args.epsilon)
        assert np.array_equal(fast, slow), "the compiled tests differ from the per-decision loop"
        rounds.append(
            dict(compiled_wall_s=fw, compiled_cpu_s=fc, loop_wall_s=sw, loop_cpu_s=sc, load=load)
        )
        print(
            f"round {r}: compiled {fw:.2f} s wall {fc:.2f} s CPU | per-decision loop {sw:.2f} s "
            f"wall {sc:.2f} s CPU | CPU ratio {sc / fc:.2f} | load {load:.1f} | same gains",
            flush=True,
        )
    summary = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": "python -m benchmarks.bench_model_tests " + shlex.join(sys.argv[1:]),
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "default"),
        "env_kwargs": kw,
        "n_tests": args.n_tests,
        "epsilon": args.epsilon,
        "median_cpu_ratio": statistics.median(
            r["loop_cpu_s"] / r["compiled_cpu_s"] for r in rounds
        ),
        "median_wall_ratio": statistics.median(
            r["loop_wall_s"] / r["compiled_wall_s"] for r in rounds
        ),
        "rounds": rounds,
    }
    print(
        f"median loop / compiled: CPU {summary['median_cpu_ratio']:.2f}, "
        f"wall {summary['median_wall_ratio']:.2f}"
    )
    out = Path("runs/bench_training")
    out.mkdir(parents=True, exist_ok=True)
    (out / "model_tests.json").write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    main()
