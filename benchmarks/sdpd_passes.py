"""Where an SDPD step spends its time: density pass, force pass and the rest, per thread count.

    NUMBA_NUM_THREADS=2 python benchmarks/sdpd_passes.py [n_particles] [steps]

A periodic box at Table IV (d0 = 30, noise and spin on), warmed up, then `steps` steps at 1, 2,
1 and 2 threads (alternating, to see the machine's noise), timing `forces.density_half`,
`forces.forces_half` and `forces.pack` around the calls; "other" is the rest of the step (kicks,
drift, checks, list maintenance). Prints milliseconds per step.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

import numba

import sdpd.forces as F
from sdpd import TABLE_IV, Simulation, systems
from sdpd.params import NeighbourParams

PASSES = ("density_half", "forces_half", "pack")


def timed(name: str, acc: dict[str, float]) -> Callable[..., Any]:
    f = getattr(F, name)

    def g(*a: Any, **k: Any) -> Any:
        t = time.perf_counter()
        r = f(*a, **k)
        acc[name] += time.perf_counter() - t
        return r

    return g


def main(n_target: int = 30_000, steps: int = 40) -> None:
    L = (n_target / TABLE_IV.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    sim = Simulation(st, TABLE_IV, seed=1, neighbour=NeighbourParams(skin=0.2))
    sim.run(20, progress=False)
    orig = {name: getattr(F, name) for name in PASSES}
    for threads in (1, 2, 1, 2):
        numba.set_num_threads(threads)
        acc = dict.fromkeys(PASSES, 0.0)
        for name in PASSES:
            setattr(F, name, timed(name, acc))
        t0 = time.perf_counter()
        try:
            sim.run(steps, progress=False)
        finally:
            for name in PASSES:
                setattr(F, name, orig[name])
        total = (time.perf_counter() - t0) / steps * 1e3
        parts = {k: round(v / steps * 1e3, 1) for k, v in acc.items()}
        other = total - sum(parts.values())
        print(f"{st.n} particles, {threads} thread(s): {total:.1f} ms/step {parts} "
              f"other {other:.1f} ({numba.threading_layer()})", flush=True)  # fmt: skip


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
