"""Speed of the Stokesian bead robot: the RPY product, one time step, a beat, a whole gait table.

The robot of preset `paper` (177 beads). Times the matrix-free product U = M F (free space and
RPY-Blake), a whole forward-Euler step (springs + product), and with `--table` the four-frequency
bulk table of the preset (every run from t = 0 to its last measured beat, in a temporary folder):
wall-clock seconds, steps, beats and the cost per beat. CPU time is reported next to wall-clock
time; on a shared machine CPU time is the better estimate of an idle core.

    NUMBA_NUM_THREADS=1 python benchmarks/bench_stokesian.py             # product and step
    NUMBA_NUM_THREADS=1 python benchmarks/bench_stokesian.py --table     # + the bulk table
    NUMBA_NUM_THREADS=1 python benchmarks/bench_stokesian.py --table --wall
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from sdpd.stokesian import swim
from sdpd.stokesian.rpy import mobility_times_force


def _timed(fn, repeats: int) -> tuple[float, float]:
    """(median wall seconds, median CPU seconds) of fn() over repeats calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def bench_kernels(repeats: int) -> dict[str, float]:
    pre = swim.PRESETS["paper"]
    out: dict[str, float] = {}
    for wall in (False, True):
        robot = swim.build_bead_robot(pre, 1.0, wall)
        x = robot.positions.copy()
        f = np.random.default_rng(0).standard_normal(x.shape)
        u = np.zeros_like(x)
        mobility_times_force(x, f, pre.radius, pre.eta, wall, u)  # compile
        key = "wall" if wall else "bulk"
        w, c = _timed(
            lambda x=x, f=f, u=u, wall=wall: mobility_times_force(
                x, f, pre.radius, pre.eta, wall, u
            ),
            repeats,
        )
        out[f"product_{key}_ms"] = 1e3 * w
        out[f"product_{key}_cpu_ms"] = 1e3 * c
        dyn = swim._Dynamics(robot, pre, wall)
        w, c = _timed(lambda dyn=dyn, x=x: dyn.velocity(x, 3.0), repeats)
        out[f"step_{key}_ms"] = 1e3 * w
        out[f"step_{key}_cpu_ms"] = 1e3 * c
        out["n_beads"] = robot.n_particles
    return out


def bench_table(wall: bool, omegas: tuple[float, ...]) -> dict[str, object]:
    pre = swim.PRESETS["paper"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for w in omegas:
            w0, c0 = time.perf_counter(), time.process_time()
            res = swim.run_stokes_swim(pre, w, wall=wall, out_dir=os.path.join(tmp, f"{w:g}"),
                                       progress=False)  # fmt: skip
            sec, cpu = time.perf_counter() - w0, time.process_time() - c0
            beats = res.meta["total_beats"]
            steps = beats * res.meta["steps_per_beat"]
            rows.append({"omega": w, "seconds": sec, "cpu_seconds": cpu, "beats": beats,
                         "steps": steps, "seconds_per_beat": sec / beats,
                         "us_per_step": 1e6 * sec / steps})  # fmt: skip
            print(json.dumps(rows[-1]), flush=True)
    total = sum(r["seconds"] for r in rows)
    return {"wall": wall, "runs": rows, "seconds_total": total,
            "cpu_seconds_total": sum(r["cpu_seconds"] for r in rows)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--repeats", type=int, default=200, help="timed calls per kernel")
    ap.add_argument("--table", action="store_true", help="also time a whole gait table")
    ap.add_argument("--wall", action="store_true", help="the table near the wall")
    ap.add_argument("--omegas", type=float, nargs="+", default=[0.6, 0.8, 1.0, 1.2])
    a = ap.parse_args()
    if a.repeats < 1:
        raise ValueError(f"--repeats={a.repeats}: must be >= 1")
    res: dict[str, object] = {"kernels": bench_kernels(a.repeats), "load": os.getloadavg()}
    print(json.dumps(res["kernels"], indent=1), flush=True)
    if a.table:
        res["table"] = bench_table(a.wall, tuple(a.omegas))
        print(f"table: {res['table']['seconds_total']:.1f} s wall-clock")
    print(json.dumps({"load": res["load"]}))


if __name__ == "__main__":
    main()
