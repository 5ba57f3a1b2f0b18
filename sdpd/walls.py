"""Walls: the no-slip rule of wall particles in the pair forces, and reflecting planes.

Wall particles (ptype WALL) are frozen. Two things make a wall a wall for the fluid:

- a wall boundary, one object the integrator hands to the pair forces: how wall particles enter
  them. `FrozenWalls` (the default, `FROZEN`): with their own prescribed velocity and zero spin.
  `MirrorWalls`: no-slip, with a velocity and spin taken from the flow around each wall particle,
  the mirror rule 2 u_w - <v> (Adami, Hu & Adams, J. Comput. Phys. 231, 7057 (2012)).
  `NoSlipPlanes`: no-slip planar walls, the velocity extrapolated linearly through the wall
  surface. Each has `apply(...)`, which writes the wall particles' rows of the packed pair data
  (`wall_ghost_velocities`); a new boundary condition is a new class here with that method, named
  in the union `WallBoundary` (this file and its test: nothing else changes).
  `no_slip_rule` turns the options of a channel run into one of them.
- `ReflectingWalls`: planes that turn back fluid particles that crossed them (bounce-back or
  specular), a constraint applied after each drift, with the momentum they give the fluid summed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from .cells import PairList
from .kernel import w_quintic
from .pairdata import PD_VX, PD_VY, PD_VZ, PD_WX, PD_WY, PD_WZ, PairConstants
from .state import FLUID, WALL, ParticleState

__all__ = [
    "wall_ghost_velocities",
    "WallBoundary",
    "FrozenWalls",
    "MirrorWalls",
    "FROZEN",
    "NoSlipPlanes",
    "check_ratio_max",
    "check_between_planes",
    "no_slip_rule",
    "ReflectingWalls",
]


@njit(cache=True, parallel=True)
def wall_ghost_velocities(
    xpos: NDArray[np.float64],
    pl: PairList,
    ptype: NDArray[np.int64],
    vel: NDArray[np.float64],
    spin: NDArray[np.float64],
    pc: PairConstants,
    pd: NDArray[np.float64],
    axis: int = -1,
    lo: float = 0.0,
    hi: float = 0.0,
    ratio_max: float = 1.0,
) -> None:
    """No-slip walls: for every wall particle w with moving neighbours within r_c, set its
    velocity in pd (the pair forces only) to 2 u_w - <v> and its spin to <psi>, with <.> the
    kernel-weighted (Shepard) average over its non-wall neighbours (Adami, Hu & Adams,
    J. Comput. Phys. 231, 7057 (2012)); the prescribed u_w = vel[w] itself is not changed.

    axis >= 0: planar walls beyond the fluid's lo <= x_axis < hi (`NoSlipPlanes`). The velocity
    is then extrapolated linearly through the wall surface, u_w - beta (<v> - u_w) with
    beta = min(d / <h>, ratio_max), d the wall particle's depth below its surface and <h> the
    Shepard mean height of its fluid neighbours above it: exact for a linear shear flow where
    beta <= ratio_max (the mirror rule, beta = 1, is exact only for d = <h>). A wall particle
    whose fluid neighbours all sit on its surface (<h> = 0) gets the mirror rule.
    `NoSlipPlanes.apply` refuses planes with wall particles between them
    (`check_between_planes`)."""
    src, start, index = pl.src, pl.start, pl.index
    rc2, inv_h, w0 = pc.rc2, pc.inv_h, pc.w0
    n = start.shape[0] - 1
    for w in prange(n):
        if ptype[w] != WALL:
            continue
        xw = xpos[w, 0]
        yw = xpos[w, 1]
        zw = xpos[w, 2]
        sw = 0.0
        sv0 = 0.0
        sv1 = 0.0
        sv2 = 0.0
        sp0 = 0.0
        sp1 = 0.0
        sp2 = 0.0
        sh = 0.0
        below = axis >= 0 and xpos[w, axis] < lo
        for k in range(start[w], start[w + 1]):
            e = index[k]
            j = src[e]
            if ptype[j] == WALL:
                continue
            dx = xw - xpos[e, 0]
            dy = yw - xpos[e, 1]
            dz = zw - xpos[e, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < rc2:
                wt = w_quintic(math.sqrt(r2), inv_h, w0)
                sw += wt
                sv0 += wt * vel[j, 0]
                sv1 += wt * vel[j, 1]
                sv2 += wt * vel[j, 2]
                sp0 += wt * spin[j, 0]
                sp1 += wt * spin[j, 1]
                sp2 += wt * spin[j, 2]
                if axis >= 0:
                    xj = xpos[e, axis]
                    sh += wt * ((xj - lo) if below else (hi - xj))
        if sw > 0.0:
            if axis >= 0 and sh > 0.0:
                xa = xpos[w, axis]
                beta = min(((lo - xa) if below else (xa - hi)) * sw / sh, ratio_max)
                pd[w, PD_VX] = vel[w, 0] - beta * (sv0 / sw - vel[w, 0])
                pd[w, PD_VY] = vel[w, 1] - beta * (sv1 / sw - vel[w, 1])
                pd[w, PD_VZ] = vel[w, 2] - beta * (sv2 / sw - vel[w, 2])
            else:
                pd[w, PD_VX] = 2.0 * vel[w, 0] - sv0 / sw
                pd[w, PD_VY] = 2.0 * vel[w, 1] - sv1 / sw
                pd[w, PD_VZ] = 2.0 * vel[w, 2] - sv2 / sw
            pd[w, PD_WX] = sp0 / sw
            pd[w, PD_WY] = sp1 / sw
            pd[w, PD_WZ] = sp2 / sw


def _need_ptype(rule: object, ptype: NDArray[np.int64] | None) -> NDArray[np.int64]:
    if ptype is None:
        raise ValueError(f"boundary {rule!r} needs ptype (which particles are walls)")
    return ptype


@dataclass(frozen=True)
class FrozenWalls:
    """Wall particles enter the pair forces with their own (prescribed) velocity and zero spin."""

    def apply(
        self,
        xpos: NDArray[np.float64],
        pl: PairList,
        pos: NDArray[np.float64],
        vel: NDArray[np.float64],
        spin: NDArray[np.float64],
        ptype: NDArray[np.int64] | None,
        pc: PairConstants,
        pd: NDArray[np.float64],
    ) -> None:
        """Nothing to do: the packed rows already hold the walls' own velocity and spin."""


@dataclass(frozen=True)
class MirrorWalls:
    """No-slip walls: each wall particle enters the pair forces with the mirrored velocity
    2 u_w - <v> and the spin <psi> of the flow around it (`wall_ghost_velocities`)."""

    def apply(
        self,
        xpos: NDArray[np.float64],
        pl: PairList,
        pos: NDArray[np.float64],
        vel: NDArray[np.float64],
        spin: NDArray[np.float64],
        ptype: NDArray[np.int64] | None,
        pc: PairConstants,
        pd: NDArray[np.float64],
    ) -> None:
        """Write the wall particles' velocity and spin columns of pd."""
        wall_ghost_velocities(xpos, pl, _need_ptype(self, ptype), vel, spin, pc, pd)


FROZEN = FrozenWalls()
"""The default boundary: walls with their prescribed velocity."""


def check_between_planes(
    planes: NoSlipPlanes, pos: NDArray[np.float64], ptype: NDArray[np.int64]
) -> None:
    """Refuse wall particles between the planes (they must lie below lo or at/above hi)."""
    x = pos[ptype == WALL, planes.axis]
    inside = (x >= planes.lo) & (x < planes.hi)
    if inside.any():
        raise ValueError(
            f"NoSlipPlanes(axis={planes.axis}, lo={planes.lo}, hi={planes.hi}): "
            f"{int(inside.sum())} wall particles lie between the planes (e.g. at "
            f"{float(x[inside][0])!r}); walls must lie below lo or at/above hi"
        )


@dataclass(frozen=True)
class NoSlipPlanes:
    """Planar no-slip walls for `wall_ghost_velocities`' linear extrapolation.

    The fluid occupies lo <= x_axis < hi; wall particles lie below lo or above hi. ratio_max
    caps the extrapolation factor d / <h> of the deepest wall particles, whose few fluid
    neighbours sit at the edge of their kernel (default 4: exact for wall particles down to
    about 0.35 r_c below the surface with the quintic kernel, h = r_c / 3).
    """

    axis: int
    lo: float
    hi: float
    ratio_max: float = 4.0

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f"NoSlipPlanes.axis must be 0, 1 or 2, got {self.axis!r}")
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo):
            raise ValueError(f"NoSlipPlanes needs finite lo < hi, got {self.lo!r}, {self.hi!r}")
        check_ratio_max("NoSlipPlanes.ratio_max", self.ratio_max)

    def apply(
        self,
        xpos: NDArray[np.float64],
        pl: PairList,
        pos: NDArray[np.float64],
        vel: NDArray[np.float64],
        spin: NDArray[np.float64],
        ptype: NDArray[np.int64] | None,
        pc: PairConstants,
        pd: NDArray[np.float64],
    ) -> None:
        """Write the wall particles' velocity and spin columns of pd, extrapolated through the
        planes; refuses wall particles between them."""
        ptype = _need_ptype(self, ptype)
        check_between_planes(self, pos, ptype)
        wall_ghost_velocities(
            xpos, pl, ptype, vel, spin, pc, pd, self.axis, self.lo, self.hi, self.ratio_max
        )


WallBoundary = FrozenWalls | MirrorWalls | NoSlipPlanes
"""How wall particles enter the pair forces: one of the classes above (each has `apply`)."""


def check_ratio_max(name: str, value: object) -> None:
    """Refuse an extrapolation cap that is not a finite number >= 1 (bools and strings too)."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and value >= 1.0):  # type: ignore[arg-type,operator]
        raise ValueError(f"{name} must be a finite number >= 1, got {value!r}")


def no_slip_rule(
    no_slip: bool, wall_rule: str, lo: float, hi: float, ratio_max: float = 4.0
) -> WallBoundary:
    """The wall boundary of a `channel` run between walls at z = lo and z = hi: `FROZEN`
    (no_slip False), `MirrorWalls` ("mirror") or `NoSlipPlanes` ("extrapolated")."""
    if wall_rule not in ("mirror", "extrapolated"):
        raise ValueError(f"wall_rule must be 'mirror' or 'extrapolated', got {wall_rule!r}")
    if not no_slip:
        return FROZEN
    return NoSlipPlanes(2, lo, hi, ratio_max) if wall_rule == "extrapolated" else MirrorWalls()


class ReflectingWalls:
    """Bounce-back planes at coordinate `lo` and `hi` along `axis` for fluid particles.

    A fluid particle that crossed a plane is mirrored back and its velocity relative to the wall
    reversed (v -> 2 u_wall - v, `mode="bounce-back"`), which keeps it out of the frozen wall;
    `mode="specular"` reverses only the normal component and leaves the tangential velocity
    alone, so the reflections exert no friction and the no-slip condition is left to the pair
    forces of the wall particles. vel_lo, vel_hi: the wall velocities (3,) (Couette flow). The
    momentum the reflections give the fluid is summed in `impulse_lo` / `impulse_hi` (3,)
    (momentum units), so wall stresses can include it.
    """

    MODES = ("bounce-back", "specular")

    def __init__(
        self,
        axis: int,
        lo: float,
        hi: float,
        vel_lo: tuple[float, float, float] = (0.0, 0.0, 0.0),
        vel_hi: tuple[float, float, float] = (0.0, 0.0, 0.0),
        mode: str = "bounce-back",
    ) -> None:
        if axis not in (0, 1, 2):
            raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
        if not hi > lo:
            raise ValueError(f"hi must be > lo, got lo={lo!r}, hi={hi!r}")
        if mode not in self.MODES:
            raise ValueError(f"mode must be one of {self.MODES}, got {mode!r}")
        self.axis, self.lo, self.hi = int(axis), float(lo), float(hi)
        self.mode = mode
        self.vel_lo = np.asarray(vel_lo, dtype=np.float64)
        self.vel_hi = np.asarray(vel_hi, dtype=np.float64)
        self.impulse_lo = np.zeros(3)
        self.impulse_hi = np.zeros(3)

    def apply(self, state: ParticleState) -> None:
        _reflect(
            state.pos, state.vel, state.mass, state.ptype, self.axis, self.lo, self.hi,
            self.vel_lo, self.vel_hi, self.impulse_lo, self.impulse_hi, self.mode == "specular",
        )  # fmt: skip


@njit(cache=True)
def _reflect(pos, vel, mass, ptype, axis, lo, hi, ulo, uhi, imp_lo, imp_hi, specular):  # type: ignore[no-untyped-def]
    """Mirror fluid particles beyond lo / hi back along axis; v -> 2 u_wall - v (all components,
    or the normal one only when specular); the momentum change goes into imp_lo / imp_hi (3,)."""
    for i in range(pos.shape[0]):
        if ptype[i] != FLUID:
            continue
        x = pos[i, axis]
        if x < lo:
            pos[i, axis] = 2.0 * lo - x
            for c in range(3):
                if specular and c != axis:
                    continue
                v = 2.0 * ulo[c] - vel[i, c]
                imp_lo[c] += mass[i] * (v - vel[i, c])
                vel[i, c] = v
        elif x > hi:
            pos[i, axis] = 2.0 * hi - x
            for c in range(3):
                if specular and c != axis:
                    continue
                v = 2.0 * uhi[c] - vel[i, c]
                imp_hi[c] += mass[i] * (v - vel[i, c])
                vel[i, c] = v
