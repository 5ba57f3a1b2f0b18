"""The particle state: one container of numpy arrays that the integrator advances in place.

Every SDPD particle (Appendix) carries a position, velocity, spin (angular velocity psi), mass,
moment of inertia and a type:

- `FLUID` (0): integrated with velocity Verlet, interacts through the pair forces of Eq. A1.
- `WALL` (1): frozen. Forces never change its velocity: a wall particle at rest never moves, one
  given a velocity (Couette flow) translates rigidly with it. It interacts with every other
  particle like a fluid particle (its velocity enters the dissipative force) and its density is
  summed like theirs.
- `BODY` (2): integrated like fluid and interacting through the same pair forces; extra (bonded)
  forces of a body such as the microrobot's springs are added by the caller (see `sdpd.integrate`).

Pair groups. `group` (n,) int64 is 0 for every particle unless a caller sets it: two particles
of the same nonzero group exert no pair force on each other (a body whose own particles are held
together by its bonded forces alone, `sdpd.swim_presets.SwimPreset.robot_pairs`); they still
count in each other's density, and every other pair acts as usual (`sdpd.forces.density_half`).

Positions are stored *unwrapped*: a particle that leaves a periodic box keeps moving on, and the
neighbour search and pair forces use the minimum image. Bonded forces and centre-of-mass
trajectories can therefore use `pos` directly. `wrapped_positions` maps them into the box.

`force`, `torque` and `density` hold the values of the last force evaluation. Velocity Verlet uses
the force of the previous step in its first half-kick, so they are part of the state and of every
checkpoint (restarts are bit-for-bit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["FLUID", "WALL", "BODY", "PTYPE_NAMES", "ParticleState"]

FLUID: int = 0
WALL: int = 1
BODY: int = 2
PTYPE_NAMES: dict[int, str] = {FLUID: "fluid", WALL: "wall", BODY: "body"}


def _f64(a: object, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr


ARRAY_FIELDS: tuple[str, ...] = (
    "pos", "vel", "spin", "mass", "inertia", "ptype", "box", "periodic",
    "force", "torque", "density", "group",
)  # fmt: skip
"""The per-particle and per-box arrays of a ParticleState (what `assign` copies)."""


@dataclass
class ParticleState:
    """Arrays of n particles in a (partly) periodic orthogonal box [0, L_x) x [0, L_y) x [0, L_z).

    pos, vel, spin: (n, 3) float64. mass, inertia: (n,) float64. ptype: (n,) int64 with values
    FLUID, WALL, BODY. box: (3,) box lengths; periodic: (3,) bool, per axis. For a non-periodic
    axis the box length is only used for snapshots. step: number of steps done; time: simulated
    time. force, torque (n, 3) and density (n,) hold the last force evaluation (zero until the
    first one). The particle index is its identity (it keys the random pair force), so arrays are
    never reordered.
    """

    pos: NDArray[np.float64]
    vel: NDArray[np.float64]
    spin: NDArray[np.float64]
    mass: NDArray[np.float64]
    inertia: NDArray[np.float64]
    ptype: NDArray[np.int64]
    box: NDArray[np.float64]
    periodic: NDArray[np.bool_]
    step: int = 0
    time: float = 0.0
    force: NDArray[np.float64] = field(default=None)  # type: ignore[assignment]
    torque: NDArray[np.float64] = field(default=None)  # type: ignore[assignment]
    density: NDArray[np.float64] = field(default=None)  # type: ignore[assignment]
    group: NDArray[np.int64] = field(default=None)  # type: ignore[assignment]
    """(n,) pair groups, >= 0 (module docstring); zeros by default."""
    forces_valid: bool = False
    """True when force/torque/density belong to the current positions (set by the integrator)."""

    def __post_init__(self) -> None:
        pos = np.ascontiguousarray(self.pos, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"pos must have shape (n, 3), got {pos.shape}")
        n = pos.shape[0]
        self.pos = pos
        self.vel = _f64(self.vel, (n, 3), "vel")
        self.spin = _f64(self.spin, (n, 3), "spin")
        self.mass = _f64(self.mass, (n,), "mass")
        self.inertia = _f64(self.inertia, (n,), "inertia")
        self.ptype = np.ascontiguousarray(self.ptype, dtype=np.int64)
        if self.ptype.shape != (n,):
            raise ValueError(f"ptype must have shape ({n},), got {self.ptype.shape}")
        bad = ~np.isin(self.ptype, (FLUID, WALL, BODY))
        if bad.any():
            raise ValueError(
                f"ptype must be FLUID=0, WALL=1 or BODY=2, got {self.ptype[bad][0]} "
                f"at particle {int(np.flatnonzero(bad)[0])}"
            )
        moving = self.ptype != WALL
        if np.any(self.mass[moving] <= 0) or np.any(self.inertia[moving] <= 0):
            raise ValueError("mass and inertia of fluid and body particles must be > 0")
        self.box = _f64(self.box, (3,), "box")
        self.periodic = np.ascontiguousarray(self.periodic, dtype=np.bool_)
        if self.periodic.shape != (3,):
            raise ValueError(f"periodic must have shape (3,), got {self.periodic.shape}")
        if np.any(self.box[self.periodic] <= 0):
            raise ValueError(f"periodic box lengths must be > 0, got box={self.box.tolist()}")
        self.force = np.zeros((n, 3)) if self.force is None else _f64(self.force, (n, 3), "force")
        self.torque = (
            np.zeros((n, 3)) if self.torque is None else _f64(self.torque, (n, 3), "torque")
        )
        self.density = np.zeros(n) if self.density is None else _f64(self.density, (n,), "density")
        group = np.zeros(n, dtype=np.int64) if self.group is None else self.group
        self.group = np.ascontiguousarray(group, dtype=np.int64)
        if self.group.shape != (n,) or (self.group < 0).any():
            raise ValueError(
                f"group must have shape ({n},) and values >= 0, got shape {self.group.shape}"
                f"{'' if self.group.shape != (n,) else f' and {int(self.group.min())}'}"
            )

    @classmethod
    def from_positions(
        cls,
        pos: NDArray[np.float64],
        box: NDArray[np.float64] | tuple[float, float, float],
        periodic: tuple[bool, bool, bool] | NDArray[np.bool_] = (True, True, True),
        *,
        ptype: NDArray[np.int64] | None = None,
        mass: float = 1.0,
        inertia: float = 1.0,
    ) -> ParticleState:
        """A state at rest with equal masses and inertias; ptype defaults to all FLUID."""
        pos = np.asarray(pos, dtype=np.float64)
        n = pos.shape[0]
        return cls(
            pos=pos,
            vel=np.zeros((n, 3)),
            spin=np.zeros((n, 3)),
            mass=np.full(n, float(mass)),
            inertia=np.full(n, float(inertia)),
            ptype=np.zeros(n, dtype=np.int64) if ptype is None else ptype,
            box=np.asarray(box, dtype=np.float64),
            periodic=np.asarray(periodic, dtype=np.bool_),
        )

    @property
    def n(self) -> int:
        """Number of particles."""
        return int(self.pos.shape[0])

    def assign(self, other: ParticleState) -> None:
        """Overwrite this state with other's values, in place (same n; the arrays of self keep
        their identity, so references to them see the new values)."""
        if other.n != self.n:
            raise ValueError(f"cannot assign a state of {other.n} particles to one of {self.n}")
        for name in ARRAY_FIELDS:
            np.copyto(getattr(self, name), getattr(other, name))
        self.step, self.time, self.forces_valid = other.step, other.time, other.forces_valid

    def copy(self) -> ParticleState:
        """A deep copy."""
        return ParticleState(
            pos=self.pos.copy(),
            vel=self.vel.copy(),
            spin=self.spin.copy(),
            mass=self.mass.copy(),
            inertia=self.inertia.copy(),
            ptype=self.ptype.copy(),
            box=self.box.copy(),
            periodic=self.periodic.copy(),
            step=self.step,
            time=self.time,
            force=self.force.copy(),
            torque=self.torque.copy(),
            density=self.density.copy(),
            group=self.group.copy(),
            forces_valid=self.forces_valid,
        )

    def wrapped_positions(self) -> NDArray[np.float64]:
        """Positions mapped into [0, L) along periodic axes (others unchanged), (n, 3): strictly
        below L, so periodic trees (scipy's cKDTree(boxsize=...)) take them as they are."""
        out = self.pos.copy()
        for a in range(3):
            if self.periodic[a]:
                out[:, a] -= self.box[a] * np.floor(out[:, a] / self.box[a])
                out[out[:, a] >= self.box[a], a] = 0.0  # a tiny negative rounds up to L
        return out

    def mask(self, ptype: int) -> NDArray[np.bool_]:
        """Boolean mask of the particles of one type."""
        return self.ptype == ptype

    def momentum(self, moving_only: bool = True) -> NDArray[np.float64]:
        """Total linear momentum sum_i m_i v_i, (3,) (walls excluded by default)."""
        sel = self.ptype != WALL if moving_only else slice(None)
        return (self.mass[sel, None] * self.vel[sel]).sum(axis=0)

    def angular_momentum(self, origin: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Orbital plus spin angular momentum sum_i m_i r_i x v_i + I_i psi_i of non-wall
        particles about `origin` (default 0), using unwrapped positions, (3,)."""
        sel = self.ptype != WALL
        r = self.pos[sel] - (0.0 if origin is None else np.asarray(origin))
        orb = np.cross(r, self.mass[sel, None] * self.vel[sel]).sum(axis=0)
        return orb + (self.inertia[sel, None] * self.spin[sel]).sum(axis=0)

    def kinetic_energy(self) -> tuple[float, float]:
        """(translational, spin) kinetic energy of non-wall particles."""
        sel = self.ptype != WALL
        et = 0.5 * float((self.mass[sel] * (self.vel[sel] ** 2).sum(axis=1)).sum())
        er = 0.5 * float((self.inertia[sel] * (self.spin[sel] ** 2).sum(axis=1)).sum())
        return et, er
