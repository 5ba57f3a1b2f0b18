"""How evenly the half-list force loops' work splits over slabs and threads (no timing).

    python benchmarks/sdpd_balance.py [n_particles] [threads]

Builds the benchmark box of `bench_sdpd.py` (d0 = 30, list cutoff r_c + skin = 1.2), counts the
half-list pairs of every slab and prints them relative to the mean, and the ideal efficiency of
the colour phases on `threads` threads: the pair count of a phase divided by threads x the pair
count of its busiest thread (slabs of a colour split over the threads in contiguous blocks, as
numba's `prange` does), summed over the five colours. Deterministic, so it resolves what the
shared machine's timings cannot.
"""

from __future__ import annotations

import sys

import numpy as np

from sdpd import TABLE_IV, cells, systems


def main(n_target: int = 30_000, threads: int = 2) -> None:
    L = (n_target / TABLE_IV.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    nl = cells.build(st.pos, st.box, st.periodic, TABLE_IV.rc + 0.2)
    rows = np.diff(nl.half_start)
    S = len(nl.slab_start) - 1
    work = np.array([rows[nl.slab_members[nl.slab_start[s] : nl.slab_start[s + 1]]].sum()
                     for s in range(S)], dtype=float)  # fmt: skip
    print(f"{st.n} particles, {S} slabs, half-list pairs per slab / mean:",
          " ".join(f"{w:.3f}" for w in work / work.mean()))  # fmt: skip
    busiest = ideal = 0.0
    for c in range(len(nl.colour_start) - 1):
        w = work[nl.colour_slabs[nl.colour_start[c] : nl.colour_start[c + 1]]]
        busiest += max(b.sum() for b in np.array_split(w, threads))
        ideal += w.sum() / threads
    print(f"ideal efficiency of the colour phases on {threads} threads: {ideal / busiest:.3f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
