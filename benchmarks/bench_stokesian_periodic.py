"""Speed of the periodic Stokesian mobility against the free one, measured alternately.

The SDPD `cpu` robot (Stokesian preset ``sdpd_cpu``, 177 beads) in the SDPD `cpu` box 17 x 12 x
10: the matrix-free product U = M F, free (`rpy.mobility_times_force`) and periodic
(`ewald.periodic_times_force`, trilinear table of spacing 0.25), and a short swimming run (one
beat at omega = 1.2, springs + product per step) each way, alternating free and periodic
``--repeats`` times; prints medians of CPU seconds and the ratio periodic / free (a whole gait
table is the same steps, so the run ratio is the table's), and the time to build the table.

    NUMBA_NUM_THREADS=1 python benchmarks/bench_stokesian_periodic.py
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sdpd.stokesian import PeriodicTable, periodic_times_force, swim
from sdpd.stokesian.rpy import mobility_times_force

BOX = (17.0, 12.0, 10.0)


def _cpu(fn) -> float:
    c0 = time.process_time()
    fn()
    return time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--products", type=int, default=200)
    args = ap.parse_args()
    pre = swim.PRESETS["sdpd_cpu"].with_(measure_beats=1, transient_time=0.0, ramp_multiple=0.0)
    x = swim.build_bead_robot(pre, 1.2).positions
    f = np.random.default_rng(0).standard_normal(x.shape)
    out = np.zeros_like(x)
    t0 = time.process_time()
    table = PeriodicTable(BOX, pre.radius, spacing=0.25, order=1)
    build = time.process_time() - t0
    periodic_times_force(x, f, pre.eta, table, out)
    mobility_times_force(x, f, pre.radius, pre.eta, False, out)
    robot = swim.build_bead_robot(pre, 1.2)
    dyn = {"free": swim._Dynamics(robot, pre, False),
           "periodic": swim._Dynamics(robot, pre, False, table)}  # fmt: skip
    step = {k: [] for k in dyn}
    prod = {k: [] for k in dyn}
    for _ in range(args.repeats):
        for k, d in dyn.items():
            prod[k].append(_cpu(lambda d=d: [d.product(x, f, out) for _ in range(args.products)]))
            step[k].append(_cpu(lambda d=d: [d.velocity(x, 1.0) for _ in range(args.products)]))
    # steps of a four-frequency table, 20 measured beats (preset sdpd_cpu in the SDPD box)
    steps = 0
    for w in (0.6, 0.8, 1.0, 1.2):
        p20 = pre.with_(transient_time=40.0, ramp_multiple=3.0, measure_beats=20)
        robot = swim.build_bead_robot(p20, w)
        n_beat = swim._steps_per_beat(w, 0.5 * swim.stability_limit(robot, p20, False), 32)
        steps += p20.beats(w)[1] * n_beat
    ms = {k: {q: 1e3 * float(np.median(v[k])) / args.products for q, v in
              (("product", prod), ("step", step))} for k in dyn}  # fmt: skip
    table_s = {k: steps * ms[k]["step"] / 1e3 for k in dyn}
    table_s["periodic"] += 4 * build
    print(json.dumps({"cpu_ms": ms, "step_ratio": ms["periodic"]["step"] / ms["free"]["step"],
                      "table_build_s": build, "table_steps": steps,
                      "table_cpu_s_estimate": table_s,
                      "table_ratio": table_s["periodic"] / table_s["free"]}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
