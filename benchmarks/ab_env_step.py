"""A/B of ``env.step`` between this checkout and another git revision, in one run.

    NUMBA_NUM_THREADS=1 python -m benchmarks.ab_env_step --base 6ee22ab --pairs 3

Checks the revision out into a temporary git worktree and times, alternately in fresh processes
(``--pairs`` pairs), 20,000 steps of ``gym.make("MicroRobotChemotaxis-v0", case="IV",
n_memory=4)`` (``--bare``: of the unwrapped env) after a JIT warm-up, the best of five in CPU time
of the process, so that both revisions see the same machine load. Prints both medians and their
ratio.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SNIPPET = """
import sys, time
import gymnasium as gym
import microrobot_env  # noqa: F401
env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
if {bare}:
    env = env.unwrapped
env.reset(seed=0)
for _ in range(2000):
    if env.step(0)[3]:
        env.reset()
best = 1e9
for _ in range(5):
    env.reset(seed=1)
    t0 = time.process_time()
    for n in range({steps}):
        if env.step(n & 1)[3]:
            env.reset()
    best = min(best, time.process_time() - t0)
print({steps} / best)
"""


def rate(tree: Path, bare: bool, steps: int) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_NUM_THREADS": "1"}
    code = SNIPPET.format(bare=bare, steps=steps)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, env=env, check=True, capture_output=True, text=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--bare", action="store_true", help="time the unwrapped env")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(tree), a.base],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            base, here = [], []
            for _ in range(a.pairs):
                base.append(rate(tree, a.bare, a.steps))
                here.append(rate(ROOT, a.bare, a.steps))
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(tree)],
                cwd=ROOT,
                check=False,
                capture_output=True,
            )
    mb, mh = statistics.median(base), statistics.median(here)
    print(f"{a.base}: {mb:,.0f} steps/s   this checkout: {mh:,.0f} steps/s   ratio {mh / mb:.3f}")
    print("runs:", [round(x) for x in base], [round(x) for x in here])


if __name__ == "__main__":
    main()
