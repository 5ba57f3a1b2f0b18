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
(`extended_positions`). Every pair is stored in both rows (a full list), each row in the order
the cell scan meets its neighbours (`sdpd.binning`: a function of the positions at the build).
The half list `half_index[half_start[i]:half_start[i+1]]` keeps each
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
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from .binning import scan_pairs
from .slabs import slabs

__all__ = [
    "NeighbourList",
    "PairList",
    "NonFinitePosition",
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


class PairList(NamedTuple):
    """The arrays of a `NeighbourList` as the pair kernels read them: one kernel argument."""

    src: NDArray[np.int64]
    """(n_ext,) real particle of each extended index."""
    start: NDArray[np.int64]
    index: NDArray[np.int64]
    """The full list: row offsets (n + 1,) and extended indices."""
    hstart: NDArray[np.int64]
    hindex: NDArray[np.int64]
    """The half list: row offsets (n + 1,) and extended indices."""
    slab_start: NDArray[np.int64]
    slab_members: NDArray[np.int64]
    colour_start: NDArray[np.int64]
    colour_slabs: NDArray[np.int64]
    """The slabs and their colours (race-free scatter, `NeighbourList`)."""
    group: NDArray[np.int64]
    """(n,) pair group of each real particle, or empty (no groups): two particles of the same
    nonzero group do not interact through the pair forces (`forces.density_half` leaves the pair
    out of its compact list; their densities still count each other). `with_groups` sets it."""

    def with_groups(self, group: NDArray[np.int64] | None) -> PairList:
        """This list with the pair groups `group` (n,) int64 (`ParticleState.group`); None or
        all zeros: no groups (the empty array, so the density pass tests nothing)."""
        if group is None or not group.any():
            return self
        return self._replace(group=group)


_NO_GROUPS = np.zeros(0, dtype=np.int64)
"""`PairList.group` of a list without pair groups."""


@dataclass
class NeighbourList:
    """Full neighbour list in compressed-row form over real + ghost particles.

    start: (n + 1,) int64 row offsets; index: (start[n],) int64 extended neighbour indices, each
    row in the cell scan's order; cutoff: the list radius; pos_at_build: (n, 3) positions when built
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
    j > i and i + j is even or j < i and i + j is odd (j = ext_src of the entry), in the order
    of the full row."""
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
    def arrays(self) -> PairList:
        """The arrays the pair kernels read (built lists only)."""
        if self.half_start is None:
            raise ValueError("this NeighbourList has no half list (use cells.build)")
        return PairList(
            self.ext_src, self.start, self.index, self.half_start, self.half_index,  # type: ignore[arg-type]
            self.slab_start, self.slab_members, self.colour_start, self.colour_slabs,  # type: ignore[arg-type]
            _NO_GROUPS,
        )  # fmt: skip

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
        """Real indices of the neighbours of particle i, in the row's (scan) order."""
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
    start, index, half_start, half_index = scan_pairs(xpos, src, n, cutoff)
    slab_start, slab_members, colour_start, colour_slabs = slabs(
        xpos[:n, 0], float(box[0]) if periodic[0] else None, cutoff
    )
    return NeighbourList(
        start=start, index=index, cutoff=float(cutoff), pos_at_build=pos.copy(), ext_src=src,
        ext_off=off, half_start=half_start, half_index=half_index, slab_start=slab_start,
        slab_members=slab_members, colour_start=colour_start, colour_slabs=colour_slabs,
    )  # fmt: skip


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
