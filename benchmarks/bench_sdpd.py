"""Speed of the SDPD fluid solver: particle-steps and pair interactions per second.

A periodic box of fluid at number density 30, cutoff 1 (Table IV: noise and spin on, kbt=1e-6),
for 1 and 2 numba threads and several sizes. Each case relaxes a jittered lattice for `--warmup`
steps (which also compiles), then times `--steps` full velocity-Verlet steps (neighbour-list
rebuilds, both force passes, checks; no output). Pair interactions count unordered pairs within
r_c (LAMMPS convention: ~62.8 per particle at d0 = 30). Wall-clock and CPU-time rates are both
reported, with the load average and the hypervisor's steal time: on a shared machine the
CPU-time rate of one thread is the better estimate of an idle core.

    python benchmarks/bench_sdpd.py                       # 30k particles, 1 and 2 threads
    python benchmarks/bench_sdpd.py --sizes 10000 30000 100000 --threads 1
    python benchmarks/bench_sdpd.py --paired      # + two one-thread processes at once: the
                                                  #   machine's two-core ceiling for this load
    python benchmarks/bench_sdpd.py --threads 1 2 --repeats 5 --steps 30   # interleaved, medians
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time
from typing import Any

import numba
import numpy as np

from sdpd import TABLE_IV, Simulation, systems
from sdpd.files import write_json


def make_sim(n_target: int, skin: float, warmup: int) -> Simulation:
    """The benchmark box at Table IV, relaxed for `warmup` steps (which also compiles)."""
    from sdpd.params import NeighbourParams

    L = (n_target / TABLE_IV.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    sim = Simulation(st, TABLE_IV, seed=1, neighbour=NeighbourParams(skin=skin))
    sim.run(warmup, progress=False)
    return sim


def _proc_stat() -> list[float] | None:
    """The machine's cpu jiffies (user nice system idle iowait irq softirq steal ...) from
    /proc/stat; None where there is none (not Linux)."""
    try:
        with open("/proc/stat") as f:
            return [float(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None


def case(sim: Simulation, threads: int, steps: int, barrier: Any = None) -> dict[str, float]:
    """Time `steps` steps of sim with `threads` numba threads. steal_pct: the share of the
    machine's CPU time the hypervisor gave to other guests meanwhile (a two-thread run waits at
    every barrier for a descheduled thread, so its speed-up means little when this is high)."""
    numba.set_num_threads(threads)
    if barrier is not None:  # start the timed part together with the other process
        barrier.wait()
    rb0 = sim.integrator.n_rebuilds
    s0 = _proc_stat()
    w0, c0 = time.perf_counter(), time.process_time()
    sim.run(steps, progress=False)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    s1 = _proc_stat()
    steal = float("nan")
    if s0 is not None and s1 is not None and len(s0) > 7:
        d = [b - a for a, b in zip(s0, s1, strict=False)]
        steal = 100.0 * d[7] / max(sum(d[:8]), 1e-9)
    n = sim.state.n
    pairs = float(sim.integrator._buffers.ccount[:n].sum())  # half list  # type: ignore[union-attr]
    return {
        "n": n,
        "threads": threads,
        "steps": steps,
        "wall_s": wall,
        "cpu_s": cpu,
        "particle_steps_per_s": n * steps / wall,
        "particle_steps_per_cpu_s": n * steps / cpu,
        "pairs_per_particle": pairs / n,
        "pair_interactions_per_s": pairs * steps / wall,
        "rebuilds": sim.integrator.n_rebuilds - rb0,
        "steal_pct": steal,
        "load_average_1min": os.getloadavg()[0],
    }


def _paired(args: tuple[int, int, int, float, Any]) -> dict[str, float]:
    n, steps, warmup, skin, barrier = args
    numba.set_num_threads(1)
    return case(make_sim(n, skin, warmup), 1, steps, barrier)


def paired(n: int, steps: int, warmup: int, skin: float) -> list[dict[str, float]]:
    """The one-thread case in two processes at once: the two cores' throughput on this workload
    when nothing is shared but the machine (memory, caches, clock). A two-thread run cannot beat
    the sum of the two, so the sum over the one-thread rate is the speed-up ceiling."""
    ctx = mp.get_context("spawn")
    with ctx.Manager() as man:
        barrier = man.Barrier(2)
        with ctx.Pool(2) as pool:
            return pool.map(_paired, [(n, steps, warmup, skin, barrier)] * 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[30_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=30)
    ap.add_argument("--skin", type=float, default=0.2)
    ap.add_argument("--out", default="runs/bench_sdpd/bench.json")
    ap.add_argument(
        "--paired", action="store_true",
        help="also time the one-thread case in two processes at once (two-core ceiling)",
    )  # fmt: skip
    ap.add_argument(
        "--repeats", type=int, default=1,
        help="time the thread counts this many times, interleaved on one box; the summary "
        "gives medians and the median of the per-repeat speed-ups",
    )  # fmt: skip
    a = ap.parse_args()
    if a.repeats < 1 or a.steps < 1 or a.warmup < 0 or min(a.threads) < 1:
        ap.error(f"--repeats {a.repeats}, --steps {a.steps} >= 1, --warmup {a.warmup} >= 0, "
                 f"--threads {a.threads} >= 1")  # fmt: skip
    rows = []
    print(
        "| particles | threads | particle-steps/s (wall) | per CPU-s | pairs/particle "
        "| pair interactions/s | rebuilds | steal % | load avg |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for n in a.sizes:
        numba.set_num_threads(max(a.threads))
        sim = make_sim(n, a.skin, a.warmup)
        mine = []
        for _ in range(a.repeats):
            for t in a.threads:
                r = case(sim, t, a.steps)
                rows.append(r)
                mine.append(r)
                print(f"| {r['n']} | {t} | {r['particle_steps_per_s']:.3g} | "
                      f"{r['particle_steps_per_cpu_s']:.3g} | {r['pairs_per_particle']:.1f} | "
                      f"{r['pair_interactions_per_s']:.3g} | {r['rebuilds']} | "
                      f"{r['steal_pct']:.1f} | {r['load_average_1min']:.1f} |",
                      flush=True)  # fmt: skip
        if a.repeats > 1 and len(set(a.threads)) > 1:
            rate = {t: [r["particle_steps_per_s"] for r in mine if r["threads"] == t]
                    for t in a.threads}  # fmt: skip
            lo = min(a.threads)
            for t in sorted(set(a.threads)):
                sp = [x / y for x, y in zip(rate[t], rate[lo], strict=True)]
                print(f"{n} particles, {t} thread(s): median {np.median(rate[t]):.3g} "
                      f"particle-steps/s, median speed-up over {lo} thread(s) "
                      f"{np.median(sp):.2f}x (per repeat: "
                      f"{', '.join(f'{v:.2f}' for v in sp)})", flush=True)  # fmt: skip
        if a.paired:
            two = paired(n, a.steps, a.warmup, a.skin)
            for r in two:
                r["threads"] = "1 of 2 processes"  # type: ignore[assignment]
                rows.append(r)
            solo = next((r["particle_steps_per_s"] for r in rows if r["n"] == two[0]["n"]
                         and r["threads"] == 1), float("nan"))  # fmt: skip
            total = sum(r["particle_steps_per_s"] for r in two)
            print(f"| {two[0]['n']} | 2 processes x 1 | {total:.3g} (sum) | | | | | "
                  f"{two[0]['load_average_1min']:.1f} |  two-core ceiling {total / solo:.2f}x",
                  flush=True)  # fmt: skip
    write_json(a.out, rows, indent=1)


if __name__ == "__main__":
    main()
