"""A/B of the bare ``env.step`` against the ``env.py`` of another git revision.

    NUMBA_NUM_THREADS=1 python -m benchmarks.ab_env_step --base 6ee22ab

Loads ``microrobot_env/env.py`` of ``--base`` (``git show``) as a second module next to the
current one, and times both classes alternately (``--repeats`` pairs of 20,000 steps, case IV,
N_T = 4, no render mode) in CPU time of this process, so that both see the same machine load.
Used to check that recording the path only when rendering costs nothing without a render mode.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from microrobot_env.env import MicroRobotChemotaxisEnv


def load_env_class(rev: str) -> type:
    """``MicroRobotChemotaxisEnv`` of ``microrobot_env/env.py`` at git revision ``rev``."""
    root = Path(__file__).resolve().parents[1]
    src = subprocess.run(
        ["git", "show", f"{rev}:microrobot_env/env.py"],
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "env_base.py"
        path.write_text(src)
        spec = importlib.util.spec_from_file_location("env_base", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return module.MicroRobotChemotaxisEnv


def rate(cls: type, n: int) -> float:
    env = cls(case="IV", n_memory=4)
    env.reset(seed=1)
    t0 = time.process_time()
    for k in range(n):
        _, _, _, truncated, _ = env.step(k & 1)
        if truncated:
            env.reset()
    return n / (time.process_time() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="git revision of the other env.py")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=20_000)
    args = ap.parse_args()
    classes = {f"env.py at {args.base}": load_env_class(args.base), "this env.py": None}
    classes["this env.py"] = MicroRobotChemotaxisEnv
    rates: dict[str, list[float]] = {name: [] for name in classes}
    for cls in classes.values():
        rate(cls, 2000)  # warm-up
    for _ in range(args.repeats):
        for name, cls in classes.items():
            rates[name].append(rate(cls, args.steps))
    for name, r in rates.items():
        runs = ", ".join(f"{x:,.0f}" for x in r)
        print(f"{name}: median {statistics.median(r):,.0f} decisions/s (runs: {runs})")


if __name__ == "__main__":
    main()
