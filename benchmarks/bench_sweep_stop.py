"""Seconds from a signal to the exit of a sweep, and what the sweep leaves (docs/reliability.md).

    python benchmarks/bench_sweep_stop.py --workers 2 --signal SIGINT
    python benchmarks/bench_sweep_stop.py --workers 1 --signal SIGTERM

Starts ``microrobot-sweep`` on four trainings (t_life = 2, 3,000 episodes) in a temporary folder,
sends the signal once every worker has trained a few episodes, and prints the seconds to the exit,
the exit status, the sweep's last line and the checkpoints left. Run it from the repository root.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--signal", default="SIGINT", choices=["SIGINT", "SIGTERM"])
    args = ap.parse_args()
    grid = {
        "name": "stop",
        "base": {"t_life": 2.0, "episodes": 3000, "checkpoint_every": 0},
        "grid": {"seed": [0, 1, 2, 3]},
        "run_name": "stop_seed{seed}",
    }
    with tempfile.TemporaryDirectory() as tmp:
        runs = Path(tmp) / "runs"
        env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(REPO))
        proc = subprocess.Popen(
            [sys.executable, "-m", "microrobot_experiments.sweeps.sweep",
             "--grid", json.dumps(grid),
             "--runs-dir", str(runs), "--workers", str(args.workers), "--no-progress"],
            env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip

        def training() -> int:
            return sum(
                len(f.read_text().splitlines()) > 5 for f in runs.glob("stop_seed*/episodes.csv")
            )

        t0 = time.monotonic()
        while training() < min(args.workers, 4) and proc.poll() is None:
            if time.monotonic() - t0 > 240:
                raise SystemExit("the trainings did not start within 240 s")
            time.sleep(0.05)
        sent = time.monotonic()
        os.kill(proc.pid, getattr(signal, args.signal))
        _, err = proc.communicate(timeout=120)
        wall = time.monotonic() - sent
        print(f"{args.signal}, workers={args.workers}: exit {proc.returncode} after {wall:.2f} s")
        print(err.strip().splitlines()[-1])
        for run in sorted(runs.glob("stop_seed*")):
            ck = sorted(p.name for p in (run / "checkpoints").glob("*.zip"))
            print(f"{run.name}: {ck}")


if __name__ == "__main__":
    main()
