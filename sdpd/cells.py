"""Neighbour search: cell lists that build a Verlet (neighbour) list with a skin.

`build(pos, box, periodic, cutoff)` bins the particles into cells of side >= cutoff (a counting
sort), scans the 27 surrounding cells of each particle in parallel (`prange`) and returns a
`NeighbourList` in compressed-row form: the neighbours of particle i are
`index[start[i]:start[i+1]]`, *sorted by particle index*, every pair stored in both rows (a full
list). Sorting the rows makes every later sum over neighbours run in increasing j, whatever the cell
layout or the moment of the build, so forces are bit-for-bit reproducible across rebuilds,
restarts and thread counts, and equal a brute-force all-pairs sum done in the same order.

Distances use the minimum image along periodic axes; a periodic axis needs at least 3 cells
(L >= 3 cutoff) so the 27 neighbour cells are distinct. Non-periodic axes span the particles'
bounding box. The force loops use the list with cutoff r_c + skin and skip pairs beyond r_c; the
list is rebuilt when a particle has moved more than skin / 2 (`needs_rebuild`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

__all__ = ["NeighbourList", "build", "brute_force", "needs_rebuild", "min_image_arrays"]


@dataclass
class NeighbourList:
    """Full neighbour list in compressed-row form.

    start: (n + 1,) int64 row offsets; index: (start[n],) int64 neighbour indices, each row
    sorted; cutoff: the list radius; pos_at_build: (n, 3) positions when built (for the skin test).
    """

    start: NDArray[np.int64]
    index: NDArray[np.int64]
    cutoff: float
    pos_at_build: NDArray[np.float64]

    @property
    def n_pairs(self) -> int:
        """Number of unordered pairs in the list (half the stored entries)."""
        return int(self.index.shape[0] // 2)


def min_image_arrays(
    box: NDArray[np.float64], periodic: NDArray[np.bool_]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(L, L/2) per axis for the minimum image; non-periodic axes get L = 0, L/2 = inf."""
    per = np.asarray(periodic, dtype=bool)
    L = np.where(per, np.asarray(box, dtype=np.float64), 0.0)
    half = np.where(per, 0.5 * L, np.inf)
    return np.ascontiguousarray(L), np.ascontiguousarray(half)


@njit(cache=True, inline="always")
def _min_image(d: float, L: float, half: float) -> float:
    # Antisymmetric in d to the last bit: fl(-d + L) = -fl(d - L).
    if d > half:
        return d - L
    if d < -half:
        return d + L
    return d


@njit(cache=True)
def _bin(
    pos: NDArray[np.float64],
    lo: NDArray[np.float64],
    cell_len: NDArray[np.float64],
    ncell: NDArray[np.int64],
    periodic_L: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Counting sort into cells: linear cell of each particle (n,), cell_start (ncells + 1,),
    members (n,) (particle indices cell by cell, increasing within a cell) and their positions
    in that order (n, 3), so the candidate scan reads contiguous memory."""
    n = pos.shape[0]
    ntot = ncell[0] * ncell[1] * ncell[2]
    counts = np.zeros(ntot + 1, dtype=np.int64)
    lin = np.empty(n, dtype=np.int64)
    for i in range(n):
        c3 = 0
        for a in range(3):
            x = pos[i, a]
            if periodic_L[a] > 0.0:
                x = x - periodic_L[a] * np.floor(x / periodic_L[a])
            else:
                x = x - lo[a]
            c = int(x / cell_len[a])
            if c < 0:
                c = 0
            if c >= ncell[a]:
                c = ncell[a] - 1
            c3 = c3 * ncell[a] + c
        lin[i] = c3
        counts[c3 + 1] += 1
    for c in range(ntot):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    spos = np.empty((n, 3))
    for i in range(n):  # stable: members of a cell in increasing particle index
        k = fill[lin[i]]
        members[k] = i
        spos[k, 0] = pos[i, 0]
        spos[k, 1] = pos[i, 1]
        spos[k, 2] = pos[i, 2]
        fill[lin[i]] += 1
    return lin, counts, members, spos


@njit(cache=True)
def _stencil(
    ncell: NDArray[np.int64], periodic_L: NDArray[np.float64], reach: NDArray[np.int64]
) -> NDArray[np.int64]:
    """For every cell, the linear indices of the cells within `reach[a]` cells along each axis
    a (-1: outside a non-periodic axis), (ncells, prod(2 reach + 1)). A periodic axis has either
    one cell (reach 0) or at least 2 reach + 1 cells, so no cell appears twice."""
    ntot = ncell[0] * ncell[1] * ncell[2]
    w = (2 * reach[0] + 1) * (2 * reach[1] + 1) * (2 * reach[2] + 1)
    out = np.full((ntot, w), -1, dtype=np.int64)
    for cx in range(ncell[0]):
        for cy in range(ncell[1]):
            for cz in range(ncell[2]):
                c = (cx * ncell[1] + cy) * ncell[2] + cz
                m = 0
                for ox in range(-reach[0], reach[0] + 1):
                    for oy in range(-reach[1], reach[1] + 1):
                        for oz in range(-reach[2], reach[2] + 1):
                            nx = cx + ox
                            ny = cy + oy
                            nz = cz + oz
                            ok = True
                            if periodic_L[0] > 0.0:
                                nx = nx % ncell[0]
                            elif nx < 0 or nx >= ncell[0]:
                                ok = False
                            if periodic_L[1] > 0.0:
                                ny = ny % ncell[1]
                            elif ny < 0 or ny >= ncell[1]:
                                ok = False
                            if periodic_L[2] > 0.0:
                                nz = nz % ncell[2]
                            elif nz < 0 or nz >= ncell[2]:
                                ok = False
                            if ok:
                                out[c, m] = (nx * ncell[1] + ny) * ncell[2] + nz
                            m += 1
    return out


@njit(cache=True, inline="always")
def _scan_row(
    i: int,
    pos: NDArray[np.float64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    L: NDArray[np.float64],
    half: NDArray[np.float64],
    cut2: float,
    out: NDArray[np.int64],
) -> int:
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    cnt = 0
    cap = out.shape[0]
    cells = stencil[lin[i]]
    for m in range(cells.shape[0]):
        c = cells[m]
        if c < 0:
            continue
        for k in range(cell_start[c], cell_start[c + 1]):
            dx = _min_image(xi - spos[k, 0], L[0], half[0])
            dy = _min_image(yi - spos[k, 1], L[1], half[1])
            dz = _min_image(zi - spos[k, 2], L[2], half[2])
            if dx * dx + dy * dy + dz * dz < cut2:
                j = members[k]
                if j != i:
                    if cnt < cap:
                        out[cnt] = j
                    cnt += 1
    return cnt


@njit(cache=True, parallel=True)
def _scan_block(
    i0: int,
    pos: NDArray[np.float64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    L: NDArray[np.float64],
    half: NDArray[np.float64],
    cut2: float,
    buf: NDArray[np.int64],
    counts: NDArray[np.int64],
) -> None:
    """Scan rows i0 .. i0 + len(counts) - 1 into buf (rows, cap), row lengths into counts (a
    length above cap means the row did not fit), and sort each row that fitted."""
    cap = buf.shape[1]
    for r in prange(counts.shape[0]):
        c = _scan_row(i0 + r, pos, lin, stencil, cell_start, members, spos, L, half, cut2, buf[r])
        counts[r] = c
        if c <= cap:
            buf[r, :c].sort()


@njit(cache=True)
def _compact(buf: NDArray[np.int64], counts: NDArray[np.int64], out: NDArray[np.int64]) -> None:
    k = 0
    for r in range(counts.shape[0]):
        for m in range(counts[r]):
            out[k] = buf[r, m]
            k += 1


_BLOCK = 16384  # rows scanned per buffer, bounds the scratch memory


_REACH = 2  # cells of side >= cutoff / 2 and a 5 x 5 x 5 stencil: fewer candidates than 3 x 3 x 3


def _grid(
    pos: NDArray[np.float64], box: NDArray[np.float64], periodic: NDArray[np.bool_], cutoff: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    lo = np.zeros(3)
    cell_len = np.empty(3)
    ncell = np.empty(3, dtype=np.int64)
    side = cutoff / _REACH
    for a in range(3):
        if periodic[a]:
            if box[a] < 2.0 * cutoff:
                raise ValueError(
                    f"periodic box length box[{a}]={box[a]:g} must be >= 2 x list cutoff "
                    f"({cutoff:g}) for the minimum image; enlarge the box or reduce the skin"
                )
            nc = int(np.floor(box[a] / side))
            if nc < 2 * _REACH + 1:  # fewer cells than the stencil: one cell, scan them all
                nc = 1
            ncell[a] = nc
            cell_len[a] = box[a] / nc
        else:
            lo[a] = pos[:, a].min() if pos.shape[0] else 0.0
            ext = (pos[:, a].max() - lo[a]) if pos.shape[0] else 0.0
            nc = max(1, int(np.floor(ext / side)))
            ncell[a] = nc
            cell_len[a] = max(ext / nc, side)
    return lo, cell_len, ncell


def build(
    pos: NDArray[np.float64],
    box: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    cutoff: float,
) -> NeighbourList:
    """Full, row-sorted neighbour list of all pairs closer than `cutoff` (minimum image).

    pos: (n, 3), may be unwrapped; box: (3,); periodic: (3,) bool.
    """
    if not cutoff > 0:
        raise ValueError(f"cutoff must be > 0, got {cutoff!r}")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    if not np.all(np.isfinite(pos)):
        bad = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
        raise FloatingPointError(f"non-finite position of particle {bad}: {pos[bad].tolist()}")
    box = np.asarray(box, dtype=np.float64)
    periodic = np.asarray(periodic, dtype=bool)
    L, half = min_image_arrays(box, periodic)
    lo, cell_len, ncell = _grid(pos, box, periodic, cutoff)
    lin, cell_start, members, spos = _bin(pos, lo, cell_len, ncell, L)
    reach = np.where(ncell == 1, 0, _REACH).astype(np.int64)
    stencil = _stencil(ncell, L, reach)
    n = pos.shape[0]
    cut2 = cutoff * cutoff
    # Row capacity from the largest cell occupancy times the stencil volume that can lie
    # within the cutoff; rows that still overflow are rescanned with their exact length.
    occ = int(np.diff(cell_start).max()) if n else 0
    cap = max(16, min(n, int(occ * (4.0 / 3.0 * np.pi * cutoff**3) / np.prod(cell_len)) + 32))
    rows: list[NDArray[np.int64]] = []
    start = np.zeros(n + 1, dtype=np.int64)
    for i0 in range(0, n, _BLOCK):
        m = min(_BLOCK, n - i0)
        buf = np.empty((m, cap), dtype=np.int64)
        counts = np.empty(m, dtype=np.int64)
        _scan_block(i0, pos, lin, stencil, cell_start, members, spos, L, half, cut2, buf, counts)
        big = int(counts.max()) if m else 0
        if big > cap:
            buf = np.empty((m, big), dtype=np.int64)
            _scan_block(i0, pos, lin, stencil, cell_start, members, spos, L, half, cut2, buf, counts)
        out = np.empty(int(counts.sum()), dtype=np.int64)
        _compact(buf, counts, out)
        rows.append(out)
        start[i0 + 1 : i0 + m + 1] = counts
    np.cumsum(start, out=start)
    index = np.concatenate(rows) if rows else np.empty(0, dtype=np.int64)
    return NeighbourList(start=start, index=index, cutoff=float(cutoff), pos_at_build=pos.copy())


@njit(cache=True)
def _brute(pos, L, half, cut2):  # type: ignore[no-untyped-def]
    n = pos.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            if j != i:
                dx = _min_image(pos[i, 0] - pos[j, 0], L[0], half[0])
                dy = _min_image(pos[i, 1] - pos[j, 1], L[1], half[1])
                dz = _min_image(pos[i, 2] - pos[j, 2], L[2], half[2])
                if dx * dx + dy * dy + dz * dz < cut2:
                    counts[i + 1] += 1
    for i in range(n):
        counts[i + 1] += counts[i]
    index = np.empty(counts[n], dtype=np.int64)
    for i in range(n):
        k = counts[i]
        for j in range(n):
            if j != i:
                dx = _min_image(pos[i, 0] - pos[j, 0], L[0], half[0])
                dy = _min_image(pos[i, 1] - pos[j, 1], L[1], half[1])
                dz = _min_image(pos[i, 2] - pos[j, 2], L[2], half[2])
                if dx * dx + dy * dy + dz * dz < cut2:
                    index[k] = j
                    k += 1
    return counts, index


def brute_force(
    pos: NDArray[np.float64], box: NDArray[np.float64], periodic: NDArray[np.bool_], cutoff: float
) -> NeighbourList:
    """All-pairs O(n^2) reference for `build` (same output format). For tests only."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    L, half = min_image_arrays(np.asarray(box, float), np.asarray(periodic, bool))
    start, index = _brute(pos, L, half, cutoff * cutoff)
    return NeighbourList(start=start, index=index, cutoff=float(cutoff), pos_at_build=pos.copy())


@njit(cache=True)
def _max_disp2(pos: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    m = 0.0
    for i in range(pos.shape[0]):
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        dz = pos[i, 2] - ref[i, 2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 > m:
            m = d2
    return m


def needs_rebuild(nlist: NeighbourList | None, pos: NDArray[np.float64], skin: float) -> bool:
    """True if no list exists, the particle count changed, or a particle moved > skin / 2."""
    if nlist is None or nlist.pos_at_build.shape != pos.shape:
        return True
    return bool(_max_disp2(pos, nlist.pos_at_build) > 0.25 * skin * skin)
