"""How long a console script takes to refuse a bad argument, against the imports it cannot avoid.

    python benchmarks/bench_cli_refusal.py            # 7 rounds
    python benchmarks/bench_cli_refusal.py --rounds 15

Each round runs, in turn, a bare ``python -c pass``, ``import numpy``, ``import gymnasium``,
``import numba`` and the console scripts ``microrobot-train --case V`` and
``microrobot-evaluate --case V`` (refused, exit status 2) as fresh processes, and prints the
median and the range of their wall times. Alternating in one run keeps the ratios meaningful on
a loaded machine. The refusal needs the interpreter, numpy and gymnasium (the package registers
its environment on import); it should not need numba, torch or Stable-Baselines3.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time

CASES = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "import numpy": [sys.executable, "-c", "import numpy"],
    "import gymnasium": [sys.executable, "-c", "import gymnasium"],
    "import numba": [sys.executable, "-c", "import numba"],
    "microrobot-train --case V": ["microrobot-train", "--case", "V"],
    "microrobot-evaluate --case V": ["microrobot-evaluate", "--case", "V"],
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7, help="alternated rounds (>= 1)")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error(f"--rounds={args.rounds} is not allowed: give at least 1")
    if shutil.which("microrobot-train") is None:
        parser.error("microrobot-train is not on PATH: pip install -e . first")
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(args.rounds):
        for name, cmd in CASES.items():
            t0 = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True)
            times[name].append(time.perf_counter() - t0)
            if name.startswith("microrobot") and done.returncode != 2:
                print(f"{name}: exit status {done.returncode}, not 2:\n{done.stderr}")
                return 1
    print(f"wall seconds over {args.rounds} alternated rounds (median, min-max):")
    for name, ts in times.items():
        print(f"  {name:30s} {statistics.median(ts):6.3f}  ({min(ts):.3f}-{max(ts):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
