"""Neighbour search: cell lists that build a Verlet (neighbour) list with a skin.

Periodic axes are handled with ghost copies, so no loop over neighbours ever needs the minimum
image: `build(pos, box, periodic, cutoff)` wraps the (unwrapped) positions into the box, adds a
ghost image of every particle closer than `cutoff` to a periodic face (edges and corners
included), bins real and ghost particles into cells of side >= cutoff / 2 (a counting sort) and
scans the 5 x 5 x 5 surrounding cells of each real particle in parallel (`prange`).

The result is a `NeighbourList` in compressed-row form over the *extended* particle set (real
particles 0..n-1 first, then ghosts): the neighbours of real particle i are the extended indices
`index[start[i]:start[i+1]]`; `ext_src[e]` is the real particle an extended index copies and
`ext_off[e]` the shift that places it, so its current position is `pos[ext_src[e]] + ext_off[e]`
(`extended_positions`). Every pair is stored in both rows (a full list), each row sorted by the
real index of the neighbour. The half list `half_index[half_start[i]:half_start[i+1]]` keeps each
pair once, in the row of i if j > i and i + j is even or j < i and i + j is odd: every particle
owns about half of its neighbours wherever it sits (the rule "the smaller id owns the pair" gave
the particles of the first slabs along x, lattice-ordered, also the pairs across the periodic
face, and the first slab 2.8x the work of the last).

The force loops run over the half list and scatter into both particles. To do that race-free
in parallel, real particles are grouped into slabs along x of width >= cutoff / 2 (fixed at the
build, so a pair spans at most two slab boundaries) and the slabs are coloured s mod 5:
slabs of one colour touch disjoint particles and run in parallel, the colours one after the
other. The order in which contributions are summed then depends only on the build, never on
the number of threads; checkpoints store the build positions, so restarts are bit-for-bit.

A periodic axis needs L >= 2 cutoff (one image per pair). The force loops use the list with cutoff
r_c + skin and skip pairs beyond r_c; the list is rebuilt when a particle has moved more than
skin / 2 (`needs_rebuild`), which keeps the ghost offsets valid because positions are never
re-wrapped between builds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

__all__ = [
    "NeighbourList",
    "NonFinitePosition",
    "BlownApart",
    "build",
    "needs_rebuild",
    "min_image_arrays",
    "extended_positions",
]


class NonFinitePosition(FloatingPointError):
    """A particle position is NaN or infinite (a blown-up run): the list cannot be built.
    Attributes: particle (its index) and value (its position)."""

    def __init__(self, particle: int, value: NDArray[np.float64]) -> None:
        self.particle = int(particle)
        self.value = np.asarray(value, dtype=np.float64)
        super().__init__(f"non-finite position of particle {particle}: {self.value.tolist()}")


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


@dataclass
class NeighbourList:
    """Full neighbour list in compressed-row form over real + ghost particles.

    start: (n + 1,) int64 row offsets; index: (start[n],) int64 extended neighbour indices, each
    row sorted by real index; cutoff: the list radius; pos_at_build: (n, 3) positions when built
    (for the skin test); ext_src: (n_ext,) real particle of each extended index (ext_src[i] = i
    for i < n); ext_off: (n_ext, 3) shift of each extended particle.
    """

    start: NDArray[np.int64]
    index: NDArray[np.int64]
    cutoff: float
    pos_at_build: NDArray[np.float64]
    ext_src: NDArray[np.int64]
    ext_off: NDArray[np.float64]
    half_start: NDArray[np.int64] | None = None
    """(n + 1,) row offsets of the half list."""
    half_index: NDArray[np.int64] | None = None
    """(start[n] / 2,) extended indices of the half list: each pair once, in the row of i when
    j > i and i + j is even or j < i and i + j is odd (j = ext_src of the entry), rows
    increasing in real index like the full list."""
    slab_start: NDArray[np.int64] | None = None
    """(S + 1,) offsets of the slabs in slab_members."""
    slab_members: NDArray[np.int64] | None = None
    """(n,) real particles slab by slab (increasing within a slab). Slabs are layers along x of
    width >= cutoff / 2, fixed at the build: a pair's particles lie at most 2 slabs apart."""
    colour_start: NDArray[np.int64] | None = None
    """(6,) offsets into colour_slabs of the five slab colours (slab s has colour s mod 5)."""
    colour_slabs: NDArray[np.int64] | None = None
    """(S,) slab ids by colour. Slabs of one colour touch disjoint particles, so the half-list
    loops scatter into i and j race-free when slabs of one colour run in parallel and colours
    run one after another; the summation order depends only on the build, not on threads."""

    @property
    def n(self) -> int:
        """Number of real particles."""
        return int(self.start.shape[0] - 1)

    @property
    def n_ghosts(self) -> int:
        """Number of ghost particles."""
        return int(self.ext_src.shape[0] - self.n)

    @property
    def n_pairs(self) -> int:
        """Number of unordered pairs in the list (half the stored entries)."""
        return int(self.index.shape[0] // 2)

    @property
    def real_index(self) -> NDArray[np.int64]:
        """The neighbour entries as real particle indices, (start[n],)."""
        return self.ext_src[self.index]

    def row(self, i: int) -> NDArray[np.int64]:
        """Real indices of the neighbours of particle i, increasing."""
        return self.ext_src[self.index[self.start[i] : self.start[i + 1]]]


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


@njit(cache=True, parallel=True)
def _extend(
    pos: NDArray[np.float64],
    src: NDArray[np.int64],
    off: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    for e in prange(src.shape[0]):
        s = src[e]
        out[e, 0] = pos[s, 0] + off[e, 0]
        out[e, 1] = pos[s, 1] + off[e, 1]
        out[e, 2] = pos[s, 2] + off[e, 2]


def extended_positions(
    nlist: NeighbourList, pos: NDArray[np.float64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Current positions of real and ghost particles, pos[ext_src] + ext_off, (n_ext, 3)."""
    if out is None or out.shape != nlist.ext_off.shape:
        out = np.empty_like(nlist.ext_off)
    _extend(pos, nlist.ext_src, nlist.ext_off, out)
    return out


def _ghosts(
    pos: NDArray[np.float64], box: NDArray[np.float64], periodic: NDArray[np.bool_], cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(ext_src, ext_off): real particles wrapped into the box, then ghost images of those within
    cutoff of a periodic face, axis by axis so edge and corner images appear too."""
    n = pos.shape[0]
    off = np.zeros((n, 3))
    for a in range(3):
        if periodic[a]:
            if box[a] < 2.0 * cutoff:
                raise ValueError(
                    f"periodic box length box[{a}]={box[a]:g} must be >= 2 x list cutoff "
                    f"({cutoff:g}); enlarge the box or reduce the skin"
                )
            off[:, a] = -box[a] * np.floor(pos[:, a] / box[a])
    src = np.arange(n, dtype=np.int64)
    for a in range(3):
        if not periodic[a]:
            continue
        x = pos[src, a] + off[:, a]
        lo = np.flatnonzero(x < cutoff)
        hi = np.flatnonzero(x >= box[a] - cutoff)
        add_off = np.concatenate([off[lo], off[hi]])
        add_off[: len(lo), a] += box[a]
        add_off[len(lo) :, a] -= box[a]
        src = np.concatenate([src, src[lo], src[hi]])
        off = np.concatenate([off, add_off])
    return src, np.ascontiguousarray(off)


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
    src: NDArray[np.int64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    cut2: float,
    out: NDArray[np.int64],
) -> int:
    """Keys src[e] * n_ext + e of the extended particles e within the cutoff of real particle i."""
    xi = xpos[i, 0]
    yi = xpos[i, 1]
    zi = xpos[i, 2]
    next_ = xpos.shape[0]
    cnt = 0
    cap = out.shape[0]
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
                    if cnt < cap:
                        out[cnt] = src[e] * next_ + e
                    cnt += 1
    return cnt


@njit(cache=True, parallel=True)
def _scan_block(
    i0: int,
    xpos: NDArray[np.float64],
    src: NDArray[np.int64],
    lin: NDArray[np.int64],
    stencil: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    members: NDArray[np.int64],
    spos: NDArray[np.float64],
    cut2: float,
    buf: NDArray[np.int64],
    counts: NDArray[np.int64],
) -> None:
    """Scan rows i0 .. i0 + len(counts) - 1 into buf (rows, cap), row lengths into counts (a
    length above cap means the row did not fit); sort each row that fitted and decode the keys
    to extended indices."""
    cap = buf.shape[1]
    next_ = xpos.shape[0]
    for r in prange(counts.shape[0]):
        c = _scan_row(i0 + r, xpos, src, lin, stencil, cell_start, members, spos, cut2, buf[r])
        counts[r] = c
        if c <= cap:
            row = buf[r, :c]
            row.sort()
            for m in range(c):
                row[m] = row[m] % next_


@njit(cache=True)
def _compact(buf: NDArray[np.int64], counts: NDArray[np.int64], out: NDArray[np.int64]) -> None:
    k = 0
    for r in range(counts.shape[0]):
        for m in range(counts[r]):
            out[k] = buf[r, m]
            k += 1


_BLOCK = 16384  # rows scanned per buffer, bounds the scratch memory
_SLAB_REACH = 2  # slabs of width >= cutoff / 2: a pair spans at most 2 slab boundaries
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


def build(
    pos: NDArray[np.float64],
    box: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    cutoff: float,
) -> NeighbourList:
    """Full neighbour list of all pairs closer than `cutoff` (minimum image via ghosts).

    pos: (n, 3), may be unwrapped; box: (3,); periodic: (3,) bool.
    """
    if not cutoff > 0:
        raise ValueError(f"cutoff must be > 0, got {cutoff!r}")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    if not np.all(np.isfinite(pos)):
        bad = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
        raise NonFinitePosition(bad, pos[bad])
    box = np.asarray(box, dtype=np.float64)
    periodic = np.asarray(periodic, dtype=bool)
    n = pos.shape[0]
    src, off = _ghosts(pos, box, periodic, cutoff)
    xpos = extended_positions(
        NeighbourList(np.zeros(n + 1, np.int64), np.empty(0, np.int64), cutoff, pos, src, off), pos
    )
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
    stencil = _stencil(ncell, zero_L, np.full(3, _REACH, dtype=np.int64))
    cut2 = cutoff * cutoff
    # Row capacity from the largest cell occupancy times the number of cells within the cutoff;
    # rows that still overflow are rescanned with their exact length.
    occ = int(np.diff(cell_start).max()) if n else 0
    cap = max(
        16, min(xpos.shape[0], int(occ * (4.0 / 3.0 * np.pi * cutoff**3) / np.prod(cell_len)) + 32)
    )
    rows: list[NDArray[np.int64]] = []
    start = np.zeros(n + 1, dtype=np.int64)
    for i0 in range(0, n, _BLOCK):
        m = min(_BLOCK, n - i0)
        buf = np.empty((m, cap), dtype=np.int64)
        counts = np.empty(m, dtype=np.int64)
        _scan_block(i0, xpos, src, lin, stencil, cell_start, members, spos, cut2, buf, counts)
        big = int(counts.max()) if m else 0
        if big > cap:
            buf = np.empty((m, big), dtype=np.int64)
            _scan_block(i0, xpos, src, lin, stencil, cell_start, members, spos, cut2, buf, counts)
        out = np.empty(int(counts.sum()), dtype=np.int64)
        _compact(buf, counts, out)
        rows.append(out)
        start[i0 + 1 : i0 + m + 1] = counts
    np.cumsum(start, out=start)
    index = np.concatenate(rows) if rows else np.empty(0, dtype=np.int64)
    half_start, half_index = _half_rows(start, index, src)
    slab_start, slab_members, colour_start, colour_slabs = _slabs(
        xpos[:n, 0], float(box[0]) if periodic[0] else None, cutoff
    )
    return NeighbourList(
        start=start, index=index, cutoff=float(cutoff), pos_at_build=pos.copy(), ext_src=src,
        ext_off=off, half_start=half_start, half_index=half_index, slab_start=slab_start,
        slab_members=slab_members, colour_start=colour_start, colour_slabs=colour_slabs,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _owns(i: int, j: int) -> bool:
    """Whether the pair (i, j) lives in row i of the half list (exactly one of _owns(i, j),
    _owns(j, i) holds for i != j)."""
    if (i + j) % 2 == 0:
        return j >= i
    return j < i


@njit(cache=True, parallel=True)
def _half_rows(
    start: NDArray[np.int64], index: NDArray[np.int64], src: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The half list (NeighbourList.half_start, .half_index) of a full list."""
    n = start.shape[0] - 1
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in prange(n):
        c = 0
        for k in range(start[i], start[i + 1]):
            if _owns(i, src[index[k]]):
                c += 1
        counts[i + 1] = c
    hstart = np.cumsum(counts)
    hindex = np.empty(hstart[n], dtype=np.int64)
    for i in prange(n):
        m = hstart[i]
        for k in range(start[i], start[i + 1]):
            if _owns(i, src[index[k]]):
                hindex[m] = index[k]
                m += 1
    return hstart, hindex


def _slabs(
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


@njit(cache=True, parallel=True)
def _max_disp2(pos: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    """Largest squared displacement |pos_i - ref_i|^2 (fixed chunks in parallel; a max is exact
    in any order)."""
    n = pos.shape[0]
    chunks = 64
    size = (n + chunks - 1) // chunks
    part = np.zeros(chunks)
    for b in prange(chunks):
        m = 0.0
        for i in range(b * size, min(n, (b + 1) * size)):
            dx = pos[i, 0] - ref[i, 0]
            dy = pos[i, 1] - ref[i, 1]
            dz = pos[i, 2] - ref[i, 2]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 > m:
                m = d2
        part[b] = m
    return part.max()


def needs_rebuild(nlist: NeighbourList | None, pos: NDArray[np.float64], skin: float) -> bool:
    """True if no list exists, the particle count changed, or a particle moved > skin / 2."""
    if nlist is None or nlist.pos_at_build.shape != pos.shape:
        return True
    return bool(_max_disp2(pos, nlist.pos_at_build) > 0.25 * skin * skin)
