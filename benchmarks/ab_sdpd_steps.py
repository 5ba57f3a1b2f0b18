"""A/B of the SDPD solver's speed in one process: this checkout and another revision step the
same box in turns.

    python benchmarks/ab_sdpd_steps.py --base REV --sizes 10000 30000 100000 --threads 1

The revision's `sdpd/` package is exported with `git archive` (as `benchmarks/ab_sdpd.py`
does, into `--trees`/<commit>) and imported under another name, so both solvers live in one
process. Each builds the benchmark box of `bench_sdpd.py` (a periodic box of Table IV fluid,
jitter 0.3, seed 0; identical arrays), relaxes it for `--warmup` steps (which compiles), and
then the two advance `--chunk` steps at a time in turns, `--rounds` times (base first in even
rounds, the checkout first in odd ones), each chunk timed in CPU time of the process and wall
time. On a shared machine this is the fairest comparison: both see the same load within
seconds, and both rebuild their neighbour lists at the same steps (their trajectories agree to
round-off). Prints per size and thread count the particle-steps per second of each (total over
all chunks), the median of the per-round CPU-time speed-ups, the steal time and the load;
writes all chunks to `--out`.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
from ab_sdpd import export
from bench_sdpd import _proc_stat

from sdpd.files import write_json

ROOT = Path(__file__).resolve().parents[1]


def load_package(path: Path, name: str) -> ModuleType:
    """Import the package directory `path` as module `name` (its imports are relative)."""
    spec = importlib.util.spec_from_file_location(
        name, path / "__init__.py", submodule_search_locations=[str(path)]
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def make_sim(pkg: ModuleType, n: int, skin: float, warmup: int) -> Any:
    """bench_sdpd's box with package pkg, relaxed for `warmup` steps."""
    systems = importlib.import_module(pkg.__name__ + ".systems")
    params = importlib.import_module(pkg.__name__ + ".params")
    p = pkg.TABLE_IV
    L = (n / p.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), p, kbt=p.kbt, jitter=0.3, seed=0)
    sim = pkg.Simulation(st, p, seed=1, neighbour=params.NeighbourParams(skin=skin))
    sim.run(warmup, progress=False)
    return sim


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument("--here", default=None, help="a revision to time instead of the checkout")
    ap.add_argument("--sizes", type=int, nargs="+", default=[30_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1])
    ap.add_argument("--chunk", type=int, default=5, help="steps per turn")
    ap.add_argument("--rounds", type=int, default=8, help="turns of each")
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--skin", type=float, default=0.2)
    ap.add_argument("--trees", default="runs/bench_sdpd/trees")
    ap.add_argument("--out", default="runs/bench_sdpd/ab_steps.json")
    a = ap.parse_args()
    if a.chunk < 1 or a.rounds < 1 or a.warmup < 0 or min(a.threads) < 1 or min(a.sizes) < 1:
        ap.error("--chunk, --rounds, --threads, --sizes must be >= 1 and --warmup >= 0")
    store = Path(a.trees)
    store.mkdir(parents=True, exist_ok=True)
    base_pkg = load_package(export(a.base, store) / "sdpd", "sdpd_ab_base")
    here_pkg = (
        importlib.import_module("sdpd")
        if a.here is None
        else load_package(export(a.here, store) / "sdpd", "sdpd_ab_here")
    )
    rows: list[dict[str, Any]] = []
    for n in a.sizes:
        numba.set_num_threads(max(a.threads))
        sims = {"base": make_sim(base_pkg, n, a.skin, a.warmup),
                "here": make_sim(here_pkg, n, a.skin, a.warmup)}  # fmt: skip
        for t in a.threads:
            numba.set_num_threads(t)
            cpu = {"base": [], "here": []}
            s0 = _proc_stat()
            wall = {"base": 0.0, "here": 0.0}
            rb = {k: s.integrator.n_rebuilds for k, s in sims.items()}
            for r in range(a.rounds):
                for code in ("base", "here") if r % 2 == 0 else ("here", "base"):
                    w0, c0 = time.perf_counter(), time.process_time()
                    sims[code].run(a.chunk, progress=False)
                    dc, dw = time.process_time() - c0, time.perf_counter() - w0
                    cpu[code].append(dc)
                    wall[code] += dw
                    rows.append({"n": n, "threads": t, "code": code, "round": r,
                                 "steps": a.chunk, "cpu_s": dc, "wall_s": dw})  # fmt: skip
            s1 = _proc_stat()
            steal = float("nan")
            if s0 is not None and s1 is not None and len(s0) > 7:
                d = [y - x for x, y in zip(s0, s1, strict=False)]
                steal = 100.0 * d[7] / max(sum(d[:8]), 1e-9)
            m = sims["here"].state.n
            ps = a.chunk * a.rounds * m
            ratio = [b / h for b, h in zip(cpu["base"], cpu["here"], strict=True)]
            print(f"{m} particles, {t} thread(s): base {ps / sum(cpu['base']):.3g} / "
                  f"{ps / wall['base']:.3g}, here {ps / sum(cpu['here']):.3g} / "
                  f"{ps / wall['here']:.3g} particle-steps per CPU-s / wall-s; CPU-time "
                  f"speed-up {sum(cpu['base']) / sum(cpu['here']):.2f}x (median per round "
                  f"{statistics.median(ratio):.2f}x, range {min(ratio):.2f}-{max(ratio):.2f}); "
                  f"rebuilds {sims['base'].integrator.n_rebuilds - rb['base']} / "
                  f"{sims['here'].integrator.n_rebuilds - rb['here']}; steal {steal:.1f} %, "
                  f"load {os.getloadavg()[0]:.1f}", flush=True)  # fmt: skip
        del sims
    write_json(a.out, rows, indent=1)


if __name__ == "__main__":
    main()
