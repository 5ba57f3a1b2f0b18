"""A/B of the SDPD solver's speed between this checkout and another git revision, in one run.

    python benchmarks/ab_sdpd.py --base REV --sizes 10000 30000 100000 --threads 1 --pairs 3

Exports the revision's `sdpd/` package with `git archive` into `--trees`/<commit> (no
worktree, nothing checked out; kept, so numba's cache of the copy is reused later) and runs
`benchmarks/bench_sdpd.py` of this checkout, alternately against that copy and this checkout
(or `--here REV`, exported the same way) via PYTHONPATH, in fresh processes: per size and
thread count, `--pairs` pairs in the order base-here, here-base, base-here, ... so that
both see the same machine load. Each run builds the benchmark box, relaxes it for `--warmup`
steps (compiling or loading numba's cache) and times `--steps` steps. Prints every run
(wall-clock and CPU-time particle-steps/s, steal time, load) and per case the medians and the
median of the per-pair speed-ups; writes all runs to `--out`.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path
from typing import Any

from sdpd.files import write_json

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks" / "bench_sdpd.py"


def export(rev: str, trees: Path) -> Path:
    """The revision's sdpd/ package in trees/<commit> (git archive; the repository is not
    touched), exported once: numba's cache there is reused by later runs."""
    commit = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=ROOT,
                            check=True, capture_output=True, text=True).stdout.strip()  # fmt: skip
    dest = trees / commit
    if not (dest / "sdpd" / "__init__.py").exists():
        data = subprocess.run(["git", "archive", commit, "sdpd"], cwd=ROOT, check=True,
                              capture_output=True).stdout  # fmt: skip
        tmp = Path(tempfile.mkdtemp(dir=trees))
        with tarfile.open(fileobj=BytesIO(data)) as tar:
            tar.extractall(tmp, filter="data")
        os.replace(tmp, dest)
    return dest


def run(tree: Path, n: int, threads: int, steps: int, warmup: int, skin: float) -> dict[str, Any]:
    """One fresh-process run of bench_sdpd.py against the sdpd package in tree."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.json"
        env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_NUM_THREADS": str(max(threads, 1))}
        subprocess.run(
            [sys.executable, str(BENCH), "--sizes", str(n), "--threads", str(threads),
             "--steps", str(steps), "--warmup", str(warmup), "--skin", str(skin), "--out",
             str(out)],
            cwd=tree, env=env, check=True, capture_output=True, text=True,
        )  # fmt: skip
        return json.loads(out.read_text())[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument(
        "--here", default=None,
        help="a git revision to time instead of the checkout (exported the same way)",
    )  # fmt: skip
    ap.add_argument("--sizes", type=int, nargs="+", default=[30_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1])
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--skin", type=float, default=0.2)
    ap.add_argument("--out", default="runs/bench_sdpd/ab.json")
    ap.add_argument("--trees", default="runs/bench_sdpd/trees", help="where revisions go")
    a = ap.parse_args()
    if a.pairs < 1 or a.steps < 1 or a.warmup < 0 or min(a.threads) < 1 or min(a.sizes) < 1:
        ap.error("--pairs, --steps, --threads, --sizes must be >= 1 and --warmup >= 0")
    rows: list[dict[str, Any]] = []
    store = Path(a.trees)
    store.mkdir(parents=True, exist_ok=True)
    trees = {
        "base": export(a.base, store),
        "here": ROOT if a.here is None else export(a.here, store),
    }
    print("| particles | threads | code | particle-steps/s (wall) | per CPU-s | steal % "
          "| load |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for n in a.sizes:
        for t in a.threads:
            mine: dict[str, list[dict[str, Any]]] = {"base": [], "here": []}
            for k in range(a.pairs):
                for code in ("base", "here") if k % 2 == 0 else ("here", "base"):
                    r = run(trees[code], n, t, a.steps, a.warmup, a.skin)
                    r.update(code=code, rev=a.base if code == "base" else a.here or "checkout",
                             pair=k)  # fmt: skip
                    rows.append(r)
                    mine[code].append(r)
                    print(f"| {r['n']} | {t} | {code} | {r['particle_steps_per_s']:.3g} | "
                          f"{r['particle_steps_per_cpu_s']:.3g} | {r['steal_pct']:.1f} | "
                          f"{r['load_average_1min']:.1f} |", flush=True)  # fmt: skip
            for key, label in (("particle_steps_per_s", "wall"),
                               ("particle_steps_per_cpu_s", "CPU")):  # fmt: skip
                b = [r[key] for r in mine["base"]]
                h = [r[key] for r in mine["here"]]
                ratio = [y / x for x, y in zip(b, h, strict=True)]
                print(f"{n} particles, {t} thread(s), {label}: base median "
                      f"{statistics.median(b):.3g}, here {statistics.median(h):.3g}; "
                      f"speed-up median {statistics.median(ratio):.2f}x (per pair "
                      f"{', '.join(f'{v:.2f}' for v in ratio)})", flush=True)  # fmt: skip
    write_json(a.out, rows, indent=1)


if __name__ == "__main__":
    main()
