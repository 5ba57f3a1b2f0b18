"""Velocity-Verlet integration of SDPD (paper Eq. A3), with room for extra (bonded) forces.

One step of `VelocityVerlet.step(state)` reads as its half-steps:

    kick   v += dt/2 F / m,  psi += dt/2 T / I      (forces of the previous step)
    drift  r += dt v                                 (all particles; walls at their set velocity)
    (constraints, e.g. reflecting walls)
    forces F, T = SDPD pair forces at the new positions (and the half-step velocities)
           + every extra force: f.compute(pos, t, F) adds into F
    kick   v += dt/2 F / m,  psi += dt/2 T / I

Pair forces that depend on velocity see the half-step velocity (DPD velocity Verlet with
lambda = 1/2). Wall particles (ptype WALL) are frozen: forces never change their velocity, so a
wall at rest never moves and a wall given a velocity (Couette flow) translates rigidly with it;
their velocity enters the dissipative forces and their forces are computed (for wall stresses).

Extra forces. Anything with a method `compute(pos, t, forces_out) -> None` can be passed in
`extra_forces`: pos is the (n, 3) array of unwrapped positions after the drift, t the time of the
new positions, and forces_out the (n, 3) total force array, already holding the pair forces, to
which the object *adds* its forces (e.g. the microrobot's springs, a body force). They are called
at every force evaluation, so they are integrated together with the fluid. Forces added to wall
particles are ignored by the integrator.

Constraints are objects with `apply(state) -> None`, called right after the drift
(`sdpd.walls.ReflectingWalls` is one).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, get_args, runtime_checkable

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from . import cells, forces
from .params import FluidParams, NeighbourParams
from .state import WALL, ParticleState
from .walls import FROZEN, WallBoundary

__all__ = ["ExtraForce", "Constraint", "VelocityVerlet"]


@runtime_checkable
class ExtraForce(Protocol):
    """A force added to the pair forces at every evaluation (bonded springs, body forces)."""

    def compute(self, pos: NDArray[np.float64], t: float, forces_out: NDArray[np.float64]) -> None:
        """Add forces at unwrapped positions pos (n, 3), time t, into forces_out (n, 3)."""
        ...


@runtime_checkable
class Constraint(Protocol):
    """A correction applied to the state right after each drift."""

    def apply(self, state: ParticleState) -> None:
        """Modify state.pos / state.vel in place."""
        ...


@njit(cache=True, parallel=True)
def _kick(
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    inv_m: NDArray[np.float64],
    inv_i: NDArray[np.float64],
    half_dt: float,
) -> None:
    """v += half_dt F / m, psi += half_dt T / I (inv_m = inv_i = 0 for frozen particles)."""
    for i in prange(vel.shape[0]):
        a = half_dt * inv_m[i]
        b = half_dt * inv_i[i]
        for c in range(3):
            vel[i, c] += a * force[i, c]
            spin[i, c] += b * torque[i, c]


@njit(cache=True, parallel=True)
def _drift(
    pos: NDArray[np.float64], vel: NDArray[np.float64], mobile: NDArray[np.bool_], dt: float
) -> None:
    """r += dt v for mobile particles and for walls that have a velocity (a wall at rest keeps
    its position to the last bit)."""
    for i in prange(pos.shape[0]):
        if mobile[i] or vel[i, 0] != 0.0 or vel[i, 1] != 0.0 or vel[i, 2] != 0.0:
            for c in range(3):
                pos[i, c] += dt * vel[i, c]


class VelocityVerlet:
    """The SDPD integrator: neighbour list, pair forces, extra forces and the Verlet step.

    params: the fluid; seed: seeds the random pair forces (with the step number);
    extra_forces: objects with compute(pos, t, forces_out) (module docstring);
    constraints: objects with apply(state), called after each drift;
    neighbour: Verlet-list skin; boundary: how wall particles enter the pair forces, one
    `sdpd.walls` object: `FROZEN` (default; their own prescribed velocity and zero spin),
    `MirrorWalls()` (no-slip: the mirrored velocity 2 u_wall - <v> and the spin <psi> of the
    flow around them, Adami et al. 2012) or `NoSlipPlanes` (planar walls: velocities
    extrapolated linearly through the wall surface). The integrator keeps the neighbour list
    between steps and rebuilds it when a particle moved more than skin / 2.
    """

    def __init__(
        self,
        params: FluidParams,
        *,
        seed: int = 0,
        extra_forces: Sequence[ExtraForce] = (),
        constraints: Sequence[Constraint] = (),
        neighbour: NeighbourParams | None = None,
        boundary: WallBoundary = FROZEN,
    ) -> None:
        if not isinstance(params, FluidParams):
            raise ValueError(f"params must be a FluidParams, got {type(params).__name__}")
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an int >= 0, got {seed!r}")
        for f in extra_forces:
            if not callable(getattr(f, "compute", None)):
                raise ValueError(f"extra force {f!r} has no compute(pos, t, forces_out) method")
        for c in constraints:
            if not callable(getattr(c, "apply", None)):
                raise ValueError(f"constraint {c!r} has no apply(state) method")
        if not isinstance(boundary, WallBoundary):
            kinds = ", ".join(c.__name__ for c in get_args(WallBoundary))
            raise ValueError(f"boundary must be a sdpd.walls boundary ({kinds}), got {boundary!r}")
        self.params = params
        self.seed = int(seed)
        self.extra_forces = list(extra_forces)
        self.constraints = list(constraints)
        self.neighbour = neighbour or NeighbourParams()
        self.boundary = boundary
        self.nlist: cells.NeighbourList | None = None
        self.n_rebuilds = 0
        self._buffers: forces.ForceBuffers | None = None
        self._cache_key: tuple[int, int] | None = None
        self._inv_m = np.empty(0)
        self._inv_i = np.empty(0)
        self._mobile = np.empty(0, dtype=np.bool_)

    def _prepare(self, state: ParticleState) -> None:
        key = (id(state.ptype), state.n)
        if key != self._cache_key:
            mobile = state.ptype != WALL
            self._mobile = mobile
            self._inv_m = np.where(mobile, 1.0 / np.where(mobile, state.mass, 1.0), 0.0)
            self._inv_i = np.where(mobile, 1.0 / np.where(mobile, state.inertia, 1.0), 0.0)
            self._cache_key = key
            self.nlist = None

    def neighbours(self, state: ParticleState) -> cells.NeighbourList:
        """The current Verlet list (rebuilt if needed) for state.pos."""
        self._prepare(state)
        if cells.needs_rebuild(self.nlist, state.pos, self.neighbour.skin):
            self.nlist = cells.build(
                state.pos, state.box, state.periodic, self.params.rc + self.neighbour.skin
            )
            self.n_rebuilds += 1
        assert self.nlist is not None
        return self.nlist

    def restore_neighbours(self, state: ParticleState, list_pos: NDArray[np.float64]) -> None:
        """Rebuild the neighbour list from the positions it was built from in an earlier run
        (stored in checkpoints), so that a restart repeats the run bit for bit."""
        self._prepare(state)
        self.nlist = cells.build(
            list_pos, state.box, state.periodic, self.params.rc + self.neighbour.skin
        )

    def compute_forces(self, state: ParticleState) -> None:
        """Pair forces, torques and densities at the current state, plus extra forces, into
        state.force / state.torque / state.density. The random force uses key (seed, state.step)."""
        nl = self.neighbours(state)
        m = nl.half_index.shape[0]
        if self._buffers is None or not self._buffers.fits(state.n, m):
            self._buffers = forces.ForceBuffers(state.n, int(1.2 * m) + 16)
        forces.compute(
            state.pos, state.vel, state.spin, state.box, state.periodic, nl, self.params,
            seed=self.seed, step=state.step, force=state.force, torque=state.torque,
            density=state.density, buffers=self._buffers, ptype=state.ptype,
            boundary=self.boundary, group=state.group,
        )  # fmt: skip
        for f in self.extra_forces:
            f.compute(state.pos, state.time, state.force)
        state.forces_valid = True

    def step(self, state: ParticleState) -> None:
        """Advance state by one time step dt in place (Eq. A3, velocity Verlet)."""
        self._prepare(state)
        if not state.forces_valid:
            self.compute_forces(state)
        half = 0.5 * self.params.dt
        _kick(state.vel, state.spin, state.force, state.torque, self._inv_m, self._inv_i, half)
        _drift(state.pos, state.vel, self._mobile, self.params.dt)
        state.step += 1
        state.time = state.step * self.params.dt
        for c in self.constraints:
            c.apply(state)
        self.compute_forces(state)
        _kick(state.vel, state.spin, state.force, state.torque, self._inv_m, self._inv_i, half)
