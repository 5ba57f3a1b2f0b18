"""Speed of the environment: gym.make steps, bare kernel substeps, batched evaluation, reset.

    python benchmarks/bench_env.py   # case IV, N_T = 4, midpoint (DeltaT = 0.0841, 42 substeps)

Every number is the median of ``--repeats`` timed runs after a JIT warm-up; run it with one
thread (``NUMBA_NUM_THREADS=1``) for the one-core figures the README quotes.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numba
import numpy as np

import microrobot_env  # noqa: F401  (registers the env)
from microrobot_env import kinematics as kin
from microrobot_env.evaluation import evaluate
from microrobot_env.policies import Shortsighted
from microrobot_env.settings import make_config


def median_rate(fn, work: float, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return work / statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="IV")
    ap.add_argument("--n-memory", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--tests", type=int, default=1000, help="swimmers in the batched evaluation")
    args = ap.parse_args()
    kw = dict(case=args.case, n_memory=args.n_memory)
    cfg = make_config(**kw)

    env = gym.make("MicroRobotChemotaxis-v0", **kw)
    env.reset(seed=0)
    for _ in range(100):  # JIT warm-up
        env.step(0)
    n_steps = 20_000

    def steps():
        env.reset(seed=1)
        for k in range(n_steps):
            _, _, _, trunc, _ = env.step(k & 1)
            if trunc:
                env.reset()

    dec_rate = median_rate(steps, n_steps, args.repeats)

    frame = np.zeros((4, 3))
    frame[1, 0] = frame[2, 1] = frame[3, 2] = 1.0
    n_sub = 2_000_000
    g = cfg.gaits[0]
    none2, none3 = np.zeros((0, 2)), np.zeros((0, 3))
    kin.euler_substeps(frame, g.v, g.kappa, g.tau, cfg.dt, 10, none2, 0.0, 0.0, none3, 1)
    sub_rate = median_rate(
        lambda: kin.euler_substeps(
            frame, g.v, g.kappa, g.tau, cfg.dt, n_sub, none2, 0.0, 0.0, none3, 1
        ),
        n_sub,
        args.repeats,
    )

    pol = Shortsighted(cfg)
    evaluate(pol, kw, n_tests=4, seed=0)  # warm-up
    n_agent = cfg.n_decisions - cfg.n_warmup
    batch_rate = median_rate(
        lambda: evaluate(pol, kw, n_tests=args.tests, seed=0), args.tests * n_agent, args.repeats
    )
    reset_rate = median_rate(lambda: [env.reset(seed=s) for s in range(2000)], 2000, args.repeats)

    print(
        f"case {args.case}, N_T={args.n_memory}, DeltaT={cfg.decision_interval:.4f}, "
        f"{cfg.n_substeps} substeps/decision, numba threads={numba.get_num_threads()}"
    )
    print("| measurement | rate |")
    print("| --- | --- |")
    print(f"| decisions/s through gym.make | {dec_rate:,.0f} |")
    print(f"| bare-kernel substeps/s | {sub_rate:,.0f} |")
    print(
        f"| batched evaluation decisions/s ({args.tests} swimmers, shortsighted) "
        f"| {batch_rate:,.0f} |"
    )
    print(
        f"| {args.tests} tests of a reference policy | {args.tests * n_agent / batch_rate:.2f} s |"
    )
    print(f"| reset (with warm-up) | {1e6 / reset_rate:.1f} us |")


if __name__ == "__main__":
    main()
