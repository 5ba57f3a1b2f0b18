"""The half neighbour list and the slab colouring that let the force loops scatter into both
particles of a pair race-free (`sdpd.cells.NeighbourList`).

Half list: each pair once, in the row of i if j > i and i + j is even or j < i and i + j is odd
(`owns`; `sdpd.binning` builds it in the same scan as the full list), so every particle owns
about half of its neighbours wherever it sits. Slabs: layers along x of width >= cutoff / 2,
fixed at the build, coloured s mod 5; slabs of one colour touch disjoint particles and run in
parallel, the colours one after the other.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["owns", "slabs"]

_SLAB_REACH = 2  # slabs of width >= cutoff / 2: a pair spans at most 2 slab boundaries


@njit(cache=True, inline="always")
def owns(i: int, j: int) -> bool:
    """Whether the pair (i, j) lives in row i of the half list (exactly one of owns(i, j),
    owns(j, i) holds for i != j)."""
    return ((i + j) % 2 == 0) == (j >= i)


def slabs(
    x: NDArray[np.float64], L: float | None, cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Slabs along x of width >= cutoff / 2 and their 5-colouring (see NeighbourList)."""
    n = x.shape[0]
    side = cutoff / _SLAB_REACH
    nc = 2 * _SLAB_REACH + 1  # a slab touches the _SLAB_REACH slabs on each side
    # An even number of slabs per colour balances two threads; the choice depends only on the
    # geometry, never on the thread count, so results stay thread-count independent.
    if L is not None:  # periodic: slab s touches s-2 .. s+2 mod S, so S is a multiple of nc
        q = int(np.floor(L / side) // nc)
        S = nc * (2 * (q // 2) if q >= 2 else q)
        lo, width = 0.0, (L / S if S >= nc else L)
        S = max(S, 1)
    else:
        lo = float(x.min()) if n else 0.0
        ext = (float(x.max()) - lo) if n else 0.0
        S = max(1, int(np.floor(ext / side)))
        if S >= 2 * nc:
            S = 2 * nc * (S // (2 * nc))
        width = max(ext / S, side)
    sl = (
        np.clip(np.floor((x - lo) / width).astype(np.int64), 0, S - 1)
        if S > 1
        else np.zeros(n, np.int64)
    )
    order = np.argsort(sl, kind="stable")
    slab_start = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(np.bincount(sl, minlength=S), out=slab_start[1:])
    ids = np.arange(S)
    colour_slabs = np.concatenate([ids[ids % nc == c] for c in range(nc)]).astype(np.int64)
    colour_start = np.zeros(nc + 1, dtype=np.int64)
    colour_start[1:] = np.cumsum([np.count_nonzero(ids % nc == c) for c in range(nc)])
    return slab_start, order.astype(np.int64), colour_start, colour_slabs
