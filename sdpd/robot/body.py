"""The elastic flagellated microrobot of Mo et al. (2023), Sec. II and Fig. 1, as beads and springs.

A quasi-rigid spherical head (radius ``R_h``) of particles on a cubic lattice, tied to all lattice
neighbours (edges, face and body diagonals) by stiff harmonic springs, carries a flagellum of length
``L`` built from four filaments (Fig. 1b). Cross-section ``i`` (``i = 0 .. N``, ``N = round(L /
l_b)``, section 0 on the head surface) holds one bead per filament, at ``x_h + R_h + i l_b`` along
the body axis and at distance ``D / 2`` from it: filaments 1 and 3 at ``+-y`` (the xy plane), 2 and
4 at ``+-z`` (the xz plane) when the body lies along ``+x`` with the head towards ``-x`` (Appendix).

Spring families, all harmonic ``U = k_l / 2 (r - l0)^2``:

- *actuating* springs along filaments 1 and 3 and *static* springs along 2 and 4, whose rest lengths
  follow Eq. 1 (``l_1 = l_b + A sin(k l_b i - omega t) + b1``, ``l_2 = l_b + b2``, ``l_3 = l_b - A
  sin(...) - b1``, ``l_4 = l_b - b2``) with ``A, b1, b2`` ramped in as ``C (1 - exp(-t / tau_r))``
  (Appendix);
- *orthogonal* springs inside each cross-section (the four edges 1-2, 2-3, 3-4, 4-1 of length ``D /
  sqrt 2`` and the two cross diagonals 1-3, 2-4 of length ``D``);
- *diagonal* springs across each face of each segment, ``(a, i) - (b, i+1)`` and ``(b, i) - (a,
  i+1)`` for adjacent filaments ``a, b``. The paper does not give their rest length; we use the
  diagonal of the isosceles trapezoid spanned by the two current filament rest lengths, ``sqrt(s^2 +
  l_a l_b)`` with ``s = D / sqrt 2``, so that the actuated shape is a stress-free state and the
  actuating springs are not fought by the diagonals (our choice, documented in docs/sdpd_robot.md);
- *junction* springs from every bead of section 0 to the head particles within ``junction_cutoff``,
  which clamp the flagellum to the head.

The spring kernels (`sdpd.robot.springs`) add into a preallocated force array of the whole
particle system; the robot's particles occupy the slice ``offset : offset + n_particles`` of it.
``Robot.compute(pos, t, forces)`` is the bonded-force hook the SDPD integrator calls each step.
Robot particles interact with the fluid (and with one another) through the SDPD pair forces,
which the solver computes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .params import RobotParams
from .springs import diagonal_rest_lengths, filament_rest_lengths, harmonic_springs

__all__ = ["Robot", "build_robot"]


def _head_lattice(radius: float, spacing: float) -> NDArray[np.float64]:
    """Cubic-lattice points with |r| <= radius (about d0 * 4/3 pi R_h^3 particles)."""
    n = int(np.ceil(radius / spacing)) + 1
    g = np.arange(-n, n + 1) * spacing
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    keep = np.linalg.norm(pts, axis=1) <= radius + 1e-9
    return pts[keep]


def _pairs_within(pts: NDArray, cutoff: float) -> NDArray[np.int64]:
    d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(d <= cutoff + 1e-9, k=1))
    return np.stack([i, j], axis=1).astype(np.int64)


@dataclass
class Robot:
    """A built microrobot: initial positions, particle index sets and the spring families.

    Indices are local (0 .. n_particles - 1); ``offset`` maps them into the solver's arrays.
    ``compute(pos, t, forces)`` adds all spring forces at time t into forces (n_total, 3).
    """

    params: RobotParams
    positions: NDArray[np.float64]
    """Initial positions (n_particles, 3), head centre at ``center``, body along +x."""
    head: NDArray[np.int64]
    """Local indices of the head particles."""
    sections: NDArray[np.int64]
    """(N + 1, 4) local indices of the flagellum beads: sections[i, f - 1] is filament f."""
    static_pairs: NDArray[np.int64]
    static_rest: NDArray[np.float64]
    filament_pairs: NDArray[np.int64]
    """(4, N, 2) the springs along each filament; rest lengths from Eq. 1."""
    diagonal_pairs: NDArray[np.int64]
    """(8, N, 2) the face diagonals; rest lengths from diagonal_rest_lengths."""
    center: NDArray[np.float64]
    offset: int = 0
    box: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Periodic box lengths for minimum-image spring vectors (0 = not periodic)."""

    def __post_init__(self) -> None:
        n = self.params.n_segments
        self._fil_rest = np.empty((4, n))
        self._diag_rest = np.empty((8, n))
        self._set_global()

    def _set_global(self) -> None:
        o = self.offset
        self._g_static = np.ascontiguousarray(self.static_pairs + o)
        self._g_fil = np.ascontiguousarray(self.filament_pairs.reshape(-1, 2) + o)
        self._g_diag = np.ascontiguousarray(self.diagonal_pairs.reshape(-1, 2) + o)

    def place(self, offset: int, box: NDArray | None = None) -> Robot:
        """Set where the robot's particles start in the global arrays (and the periodic box)."""
        if offset < 0:
            raise ValueError(f"offset={offset!r}: must be >= 0")
        self.offset = int(offset)
        if box is not None:
            self.box = np.asarray(box, dtype=np.float64).copy()
        self._set_global()
        return self

    @property
    def n_particles(self) -> int:
        return self.positions.shape[0]

    @property
    def flagellum(self) -> NDArray[np.int64]:
        """Local indices of all flagellum beads (section-major)."""
        return self.sections.reshape(-1)

    @property
    def n_springs(self) -> int:
        return len(self.static_pairs) + self._g_fil.shape[0] + self._g_diag.shape[0]

    def rest_lengths(self, t: float) -> tuple[NDArray, NDArray]:
        """(filament rest lengths (4, N), face-diagonal rest lengths (8, N)) at time t."""
        p = self.params
        filament_rest_lengths(
            t, p.l_b, p.amplitude, p.wave_number, p.b1, p.b2, p.omega, p.tau_r, self._fil_rest
        )
        diagonal_rest_lengths(self._fil_rest, p.edge, self._diag_rest)
        return self._fil_rest, self._diag_rest

    def compute(self, pos: NDArray, t: float, forces_out: NDArray) -> float:
        """Add every spring force at time t into forces_out (n_total, 3); return the energy."""
        fil, diag = self.rest_lengths(t)
        k = self.params.k_l
        e = harmonic_springs(pos, self._g_static, self.static_rest, k, self.box, forces_out)
        e += harmonic_springs(pos, self._g_fil, fil.reshape(-1), k, self.box, forces_out)
        e += harmonic_springs(pos, self._g_diag, diag.reshape(-1), k, self.box, forces_out)
        return e

    def without_head(self) -> Robot:
        """The flagellum alone (head particles and junction springs removed), for the drag test."""
        nh = len(self.head)
        keep = (self.static_pairs >= nh).all(axis=1)
        return Robot(
            params=self.params,
            positions=self.positions[nh:].copy(),
            head=np.zeros(0, dtype=np.int64),
            sections=self.sections - nh,
            static_pairs=self.static_pairs[keep] - nh,
            static_rest=self.static_rest[keep].copy(),
            filament_pairs=self.filament_pairs - nh,
            diagonal_pairs=self.diagonal_pairs - nh,
            center=self.center.copy(),
            offset=self.offset,
            box=self.box.copy(),
        )

    def centerline(self, pos: NDArray) -> NDArray[np.float64]:
        """Mean of the four beads of each section, (N + 1, 3), from global positions."""
        return pos[self.sections + self.offset].mean(axis=1)


def build_robot(
    params: RobotParams | None = None,
    center: NDArray | tuple[float, float, float] = (0.0, 0.0, 0.0),
    offset: int = 0,
    box: NDArray | None = None,
) -> Robot:
    """Build the straight robot with head centre ``center``, head towards -x, flagellum along +x.

    Filaments 1 and 3 lie in the xy plane (y = +-D/2), 2 and 4 in the xz plane (z = +-D/2)
    (Appendix). Positions are not wrapped into any box.
    """
    p = params if params is not None else RobotParams()
    c = np.asarray(center, dtype=np.float64).reshape(3)
    head = _head_lattice(p.head_radius, p.head_spacing)
    nh = len(head)
    n_sec = p.n_sections
    half = 0.5 * p.filament_spacing
    offsets = np.array([[half, 0.0], [0.0, half], [-half, 0.0], [0.0, -half]])
    beads = np.zeros((n_sec, 4, 3))
    beads[:, :, 0] = p.head_radius + p.l_b * np.arange(n_sec)[:, None]
    beads[:, :, 1:] = offsets[None, :, :]
    sections = nh + np.arange(n_sec * 4, dtype=np.int64).reshape(n_sec, 4)
    positions = np.concatenate([head, beads.reshape(-1, 3)]) + c

    # Static springs: head lattice, junction, cross-sections (edges and cross diagonals).
    hp = _pairs_within(head, p.head_bond_cutoff * p.head_spacing)
    junction = []
    for f in range(4):
        d = np.linalg.norm(head - beads[0, f], axis=1)
        for h in np.nonzero(d <= p.junction_cutoff)[0]:
            junction.append((h, sections[0, f]))
    if len(junction) < 4:
        raise ValueError(
            f"RobotParams.junction_cutoff={p.junction_cutoff!r}: ties fewer than 4 head particles "
            "to the flagellum; increase it"
        )
    cross = []
    for i in range(n_sec):
        for f in range(4):
            cross.append((sections[i, f], sections[i, (f + 1) % 4]))
        cross.append((sections[i, 0], sections[i, 2]))
        cross.append((sections[i, 1], sections[i, 3]))
    static_pairs = np.concatenate(
        [hp, np.array(junction, dtype=np.int64), np.array(cross, dtype=np.int64)]
    )
    static_rest = np.linalg.norm(
        positions[static_pairs[:, 0]] - positions[static_pairs[:, 1]], axis=1
    )

    n = p.n_segments
    filament_pairs = np.zeros((4, n, 2), dtype=np.int64)
    diagonal_pairs = np.zeros((8, n, 2), dtype=np.int64)
    for f in range(4):
        g = (f + 1) % 4
        for s in range(n):
            filament_pairs[f, s] = (sections[s, f], sections[s + 1, f])
            diagonal_pairs[2 * f, s] = (sections[s, f], sections[s + 1, g])
            diagonal_pairs[2 * f + 1, s] = (sections[s, g], sections[s + 1, f])
    robot = Robot(
        params=p,
        positions=positions,
        head=np.arange(nh, dtype=np.int64),
        sections=sections,
        static_pairs=static_pairs,
        static_rest=static_rest,
        filament_pairs=filament_pairs,
        diagonal_pairs=diagonal_pairs,
        center=c,
    )
    return robot.place(offset, box)
