"""Cell binning and the candidate scan that build a full neighbour list (`sdpd.cells.build`).

Real and ghost particles are binned into cells of side >= cutoff / 2 (a counting sort, `_bin`),
and each real particle scans the 5 x 5 x 5 cells around its own (`_stencil`, `_scan_row`) in
parallel blocks of rows (`_scan_block`). A row holds its neighbours in the order the scan meets
them: stencil cell by stencil cell, each cell in increasing extended index. The cell layout is a
function of the positions alone, so the list (and the order in which the force loops sum) is
fixed by the positions at the build, whatever the thread count; rows are not sorted (a sort of
every row cost half of a build and bought nothing the force loops need). The same scan writes
the half row (the entries the row owns, `slabs.owns`). A cell grid is capped at
max(65536, 8 n_ext) cells: more means the particles have flown apart (`BlownApart`), and building
it would exhaust the memory.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from .slabs import owns

__all__ = ["scan_pairs", "BlownApart", "MAX_CELLS_PER_PARTICLE"]


class BlownApart(FloatingPointError):
    """The particles span a region of more than 8 list cells per particle (at least 65536):
    they have flown apart, as in a blow-up whose acoustic check was relaxed. Building the cell
    grid would exhaust the memory; this error stops the run instead. Attributes:
    cells_per_particle, extent (3,)."""

    def __init__(self, cells_per_particle: float, extent: NDArray[np.float64]) -> None:
        self.cells_per_particle = float(cells_per_particle)
        self.extent = np.asarray(extent, dtype=np.float64)
        super().__init__(
            f"the particles span {self.extent.tolist()} ({self.cells_per_particle:.3g} list "
            f"cells per particle, more than {MAX_CELLS_PER_PARTICLE}): they have flown apart"
        )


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
    xpos: NDArray[np.float64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    ssrc: NDArray[np.int64],
    cut2: float,
    out: NDArray[np.int64],
    hout: NDArray[np.int64],
) -> tuple[int, int]:
    """The extended particles e within the cutoff of real particle i into out, in the order the
    scan meets them (stencil cell by stencil cell, increasing within a cell), and those of them
    that row i owns in the half list (`slabs.owns`) into hout; returns both counts."""
    xi = xpos[i, 0]
    yi = xpos[i, 1]
    zi = xpos[i, 2]
    cnt = 0
    hcnt = 0
    cap = out.shape[0] - 1  # the last slot takes the writes past a full row
    cells = stencil[lin[i]]
    for m in range(cells.shape[0]):
        c = cells[m]
        if c < 0:
            continue
        for k in range(cell_start[c], cell_start[c + 1]):
            dx = xi - spos[k, 0]
            dy = yi - spos[k, 1]
            dz = zi - spos[k, 2]
            if dx * dx + dy * dy + dz * dz < cut2:
                e = members[k]
                if e != i:
                    # written always, kept by advancing the count only when owned (no branch
                    # on a coin flip)
                    out[min(cnt, cap)] = e
                    hout[min(hcnt, cap)] = e
                    cnt += 1
                    hcnt += owns(i, ssrc[k])
    return cnt, hcnt


@njit(cache=True, parallel=True)
def _scan_block(
    i0: int,
    xpos: NDArray[np.float64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    ssrc: NDArray[np.int64],
    cut2: float,
    buf: NDArray[np.int64],
    hbuf: NDArray[np.int64],
    counts: NDArray[np.int64],
    hcounts: NDArray[np.int64],
) -> None:
    """Scan rows i0 .. i0 + len(counts) - 1 into buf and hbuf (rows, cap + 1), the full and
    half row lengths into counts and hcounts (a length above cap: the row did not fit)."""
    for r in prange(counts.shape[0]):
        counts[r], hcounts[r] = _scan_row(
            i0 + r, xpos, lin, stencil, cell_start, members, spos, ssrc, cut2, buf[r], hbuf[r]
        )


@njit(cache=True, parallel=True)
def _compact(
    buf: NDArray[np.int64], counts: NDArray[np.int64], offsets: NDArray[np.int64],
    out: NDArray[np.int64],
) -> None:  # fmt: skip
    """Rows buf[r, :counts[r]] into out[offsets[r]:], in parallel."""
    for r in prange(counts.shape[0]):
        o = offsets[r]
        for m in range(counts[r]):
            out[o + m] = buf[r, m]


def _compacted(buf: NDArray[np.int64], counts: NDArray[np.int64]) -> NDArray[np.int64]:
    """The rows buf[r, :counts[r]] one after the other."""
    offsets = np.zeros(counts.shape[0], dtype=np.int64)
    np.cumsum(counts[:-1], out=offsets[1:])
    out = np.empty(int(counts.sum()), dtype=np.int64)
    _compact(buf, counts, offsets, out)
    return out


_BLOCK = 4096  # rows scanned per buffer, bounds the scratch memory
_REACH = 2  # cells of side >= cutoff / 2 and a 5 x 5 x 5 stencil: fewer candidates than 3 x 3 x 3


MAX_CELLS_PER_PARTICLE = 8  # a liquid has ~0.2-0.3 cells per particle; a blown-up one far more
_MIN_MAX_CELLS = 1 << 16


def _cell_counts(ext: NDArray[np.float64], side: float, n_ext: int) -> NDArray[np.int64]:
    """Cells per axis, floor(extent / side) and at least 1, for a grid of at most
    max(65536, 8 n_ext) cells; more means the particles have flown apart (`BlownApart`)."""
    n = np.maximum(1.0, np.floor(ext / side))
    cells = float(np.prod(n))
    cap = float(max(_MIN_MAX_CELLS, MAX_CELLS_PER_PARTICLE * n_ext))
    if not cells <= cap:  # also NaN / inf extents
        raise BlownApart(cells / max(n_ext, 1), ext)
    return n.astype(np.int64)


def _row_capacity(occ: int, cutoff: float, cell_len: NDArray[np.float64], n_ext: int) -> int:
    """First guess of the longest row: the largest cell occupancy times the number of cells
    within the cutoff (rows that still overflow are rescanned with their exact length)."""
    return max(16, min(n_ext, int(occ * (4.0 / 3.0 * np.pi * cutoff**3) / np.prod(cell_len)) + 32))


def scan_pairs(
    xpos: NDArray[np.float64], src: NDArray[np.int64], n: int, cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Full and half lists (start (n + 1,), index, hstart (n + 1,), hindex) of the extended
    particles within cutoff of each of the n real particles (the first n rows of xpos
    (n_ext, 3); src: the real particle of each extended one); rows in the scan's order, the half
    row of i the full row's entries that i owns (`slabs.owns`)."""
    side = cutoff / _REACH
    if xpos.shape[0]:
        lo = xpos.min(axis=0)
        ext = xpos.max(axis=0) - lo
    else:
        lo = np.zeros(3)
        ext = np.zeros(3)
    ncell = _cell_counts(ext, side, xpos.shape[0])
    cell_len = np.maximum(ext / ncell, side)
    zero_L = np.zeros(3)
    lin, cell_start, members, spos = _bin(xpos, lo, cell_len, ncell, zero_L)
    ssrc = src[members]  # real particle of each binned one, in cell order
    stencil = _stencil(ncell, zero_L, np.full(3, _REACH, dtype=np.int64))
    cut2 = cutoff * cutoff
    cap = _row_capacity(int(np.diff(cell_start).max()) if n else 0, cutoff, cell_len, xpos.shape[0])
    start = np.zeros(n + 1, dtype=np.int64)
    hstart = np.zeros(n + 1, dtype=np.int64)
    rows: list[NDArray[np.int64]] = []
    hrows: list[NDArray[np.int64]] = []
    for i0 in range(0, n, _BLOCK):
        m = min(_BLOCK, n - i0)
        buf = np.empty((m, cap + 1), dtype=np.int64)
        hbuf = np.empty((m, cap + 1), dtype=np.int64)
        counts = start[i0 + 1 : i0 + m + 1]
        hcounts = hstart[i0 + 1 : i0 + m + 1]
        args = (xpos, lin, stencil, cell_start, members, spos, ssrc, cut2)
        _scan_block(i0, *args, buf, hbuf, counts, hcounts)
        big = int(counts.max()) if m else 0
        if big > cap:  # a row did not fit: rescan the block with room for the longest
            buf = np.empty((m, big + 1), dtype=np.int64)
            hbuf = np.empty((m, big + 1), dtype=np.int64)
            _scan_block(i0, *args, buf, hbuf, counts, hcounts)
        rows.append(_compacted(buf, counts))  # the block's scratch is freed here
        hrows.append(_compacted(hbuf, hcounts))
    np.cumsum(start, out=start)
    np.cumsum(hstart, out=hstart)
    index = np.concatenate(rows) if rows else np.empty(0, dtype=np.int64)
    hindex = np.concatenate(hrows) if hrows else np.empty(0, dtype=np.int64)
    return start, index, hstart, hindex
