"""Virial stress of an SDPD fluid, split into the parts of Eq. A1 and the kinetic part.

For the particles in a slab lo <= x_g < hi along a gradient axis g, of volume V,

    sigma_ab = -(1/V) [ sum_{pairs} r_ij,a F_ij,b  +  sum_i m_i dv_i,a dv_i,b ],

with r_ij = r_i - r_j, F_ij the force on i from j, pairs counted once and assigned to the slab
by their midpoint, and dv_i the velocity relative to the local mean flow (a straight-line fit of
the flow velocity across the slab). `shear_stress` returns it for each force of Eq. A1
separately: conservative (pressure), dissipative (translational), rotational, plus the kinetic
part; the random force has zero mean and is left out. With a flow u_f(x_g), sigma[g, f] is the
flux of f-momentum across planes normal to g, i.e. eta * du_f/dx_g for a Newtonian fluid.

Why it is here: the shear viscosity measured in Poiseuille and Couette flow is the sum of all
parts, while Eq. A2 sets only the dissipative and rotational parts to eta (for a relaxed,
isotropic neighbourhood). The split shows how much of the measured viscosity the pressure forces
of the sheared particle structure carry at a given resolution (docs/sdpd_solver.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

from . import cells, forces
from .cells import PairList
from .kernel import f_quintic_inv
from .pairdata import PairConstants, own_row, pair_constants
from .params import FluidParams
from .state import FLUID, ParticleState
from .walls import FROZEN, WallBoundary

__all__ = ["PARTS", "pair_virial", "plane_stress", "plane_virial", "shear_stress"]

PARTS = ("conservative", "dissipative", "rotational", "kinetic")


@njit(cache=True, inline="always")
def _terms(
    pd: NDArray[np.float64], i: int, j: int, dx: float, dy: float, dz: float, pc: PairConstants
) -> tuple[float, ...]:
    """`forces.pair_terms` of the pair (i, j) at separation r_ij = (dx, dy, dz) != 0."""
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    inv_r = 1.0 / r
    fk = f_quintic_inv(r, inv_r, pc.inv_h, pc.w0)
    return forces.pair_terms(dx, dy, dz, inv_r, fk, own_row(pd, i), own_row(pd, j), pc.cgamma)


@njit(cache=True)
def pair_virial(
    xpos: NDArray[np.float64],
    pl: PairList,
    pd: NDArray[np.float64],
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    use: NDArray[np.bool_],
    pc: PairConstants,
    axis: int,
    lo: float,
    hi: float,
    period: float,
    out: NDArray[np.float64],
) -> int:
    """sum over pairs of r_ij,a F_ij,b, (3 parts, 3, 3) into out, for the forces of Eq. A1.

    The inputs come from the solver's density pass (`forces.prepare`): pd (n, PD_WIDTH) the
    packed velocity, spin, 1/d and P/d^2; the half-list neighbours within r_c of i are
    cindex[hstart[i] : hstart[i] + hcount[i]] (extended indices), so each pair is taken once.
    A pair counts if both particles are flagged in use (n,) and the midpoint's coordinate
    `axis`, wrapped into [0, period) when period > 0 (a periodic axis), lies in [lo, hi).
    Parts: 0 conservative (P_i/d_i^2 + P_j/d_j^2) F_ij r_ij, 1 dissipative
    -gamma_ij [v_ij + (e.v) e], 2 rotational -gamma_ij (r_ij/2) x (psi_i + psi_j), with
    gamma_ij = cgamma F_ij / (d_i d_j) (Eq. A2); r_ij F_ij is the same seen from j.
    Returns the number of pairs summed.
    """
    src, hstart = pl.src, pl.hstart
    n = hstart.shape[0] - 1
    out[:] = 0.0
    count = 0
    for i in range(n):
        if not use[i]:
            continue
        for k in range(hstart[i], hstart[i] + hcount[i]):
            e = cindex[k]
            j = src[e]
            if not use[j]:
                continue
            mid = 0.5 * (xpos[i, axis] + xpos[e, axis])
            if period > 0.0:
                mid -= period * math.floor(mid / period)
            if mid < lo or mid >= hi:
                continue
            dx = xpos[i, 0] - xpos[e, 0]
            dy = xpos[i, 1] - xpos[e, 1]
            dz = xpos[i, 2] - xpos[e, 2]
            if dx == 0.0 and dy == 0.0 and dz == 0.0:
                continue
            t = _terms(pd, i, j, dx, dy, dz, pc)
            d = (dx, dy, dz)
            for p in range(3):  # conservative, dissipative, rotational
                for a in range(3):
                    for b in range(3):
                        out[p, a, b] += d[a] * t[3 * p + b]
            count += 1
    return count


def shear_stress(
    state: ParticleState,
    params: FluidParams,
    *,
    axis: int,
    lo: float,
    hi: float,
    flow_axis: int = 0,
    types: Sequence[int] = (FLUID,),
) -> dict[str, NDArray[np.float64]]:
    """Stress tensors sigma (3, 3) of the slab lo <= x_axis < hi, by part (module docstring).

    Densities, pressures and the pair list come from the solver's density pass
    (`forces.prepare`) at the state's positions. The slab spans the whole box in the other two
    directions; its coordinate is wrapped into [0, L) along a periodic axis. Only particles of
    the given types enter (pairs with both particles of those types; wall particles are left out
    by default, so keep the slab at least r_c away from walls). The kinetic part removes a
    straight-line fit of the flow_axis velocity across the slab. Returns {part: sigma} for
    PARTS and "total" (their sum).
    """
    if axis not in (0, 1, 2) or flow_axis not in (0, 1, 2) or axis == flow_axis:
        raise ValueError(f"axis={axis!r}, flow_axis={flow_axis!r}: two different axes in 0, 1, 2")
    if not hi > lo:
        raise ValueError(f"slab [lo, hi) = [{lo!r}, {hi!r}) is empty: need hi > lo")
    width = float(state.box[axis]) if state.periodic[axis] else math.inf
    if hi - lo > width:
        raise ValueError(f"slab width hi - lo = {hi - lo:g} exceeds the box length {width:g}")
    use = np.isin(state.ptype, np.asarray(types, dtype=np.int64))
    nlist = cells.build(state.pos, state.box, state.periodic, params.rc)
    buf = forces.prepare(state.pos, state.vel, state.spin, nlist, params, group=state.group)
    virial = np.zeros((3, 3, 3))
    pair_virial(
        buf.xpos, nlist.arrays, buf.pd, buf.ccount, buf.cindex, use, pair_constants(params),
        axis, lo, hi, float(state.box[axis]) if state.periodic[axis] else 0.0, virial,
    )  # fmt: skip
    area = float(np.prod([state.box[a] for a in range(3) if a != axis]))
    volume = area * (hi - lo)
    xr = buf.xpos[: state.n, axis]
    inside = use & (xr >= lo) & (xr < hi)
    kinetic = np.zeros((3, 3))
    if np.count_nonzero(inside) >= 2:
        dv = state.vel[inside].copy()
        coef = np.polyfit(xr[inside], dv[:, flow_axis], 1)
        dv[:, flow_axis] -= np.polyval(coef, xr[inside])
        dv -= dv.mean(axis=0) * (np.arange(3) != flow_axis)
        kinetic = np.einsum("i,ia,ib->ab", state.mass[inside], dv, dv)
    out = {part: -virial[k] / volume for k, part in enumerate(PARTS[:3])}
    out["kinetic"] = -kinetic / volume
    out["total"] = sum(out[p] for p in PARTS)
    return out


@njit(cache=True)
def plane_virial(
    xpos: NDArray[np.float64],
    pl: PairList,
    pd: NDArray[np.float64],
    hcount: NDArray[np.int64],
    cindex: NDArray[np.int64],
    pc: PairConstants,
    axis: int,
    planes: NDArray[np.float64],
    period: float,
    out: NDArray[np.float64],
) -> None:
    """Sum of the pair forces F_ij across each plane x_axis = c (method of planes), by part.

    out (len(planes), 3 parts, 3): for every pair of the half list (hcount, cindex, as
    `forces.density_half` writes them) with one particle above the plane and one at or below
    it, the force on the upper particle from the lower one, split as in `pair_virial`. With
    period > 0 the plane's periodic images c + k period are crossed too.
    """
    src, hstart = pl.src, pl.hstart
    n = hstart.shape[0] - 1
    out[:] = 0.0
    for i in range(n):
        for k in range(hstart[i], hstart[i] + hcount[i]):
            e = cindex[k]
            j = src[e]
            zi = xpos[i, axis]
            ze = xpos[e, axis]
            lo_z = min(zi, ze)
            hi_z = max(zi, ze)
            dx = xpos[i, 0] - xpos[e, 0]
            dy = xpos[i, 1] - xpos[e, 1]
            dz = xpos[i, 2] - xpos[e, 2]
            if dx == 0.0 and dy == 0.0 and dz == 0.0:
                continue
            done = False
            t = (0.0,) * 13
            for q in range(planes.shape[0]):
                c = planes[q]
                if period > 0.0:  # the image of the plane nearest above the pair's lower end
                    c += period * math.ceil((lo_z - c) / period)
                    if c == lo_z:
                        c += period
                if not (lo_z < c <= hi_z):
                    continue
                if not done:
                    t = _terms(pd, i, j, dx, dy, dz, pc)
                    done = True
                sign = 1.0 if zi > ze else -1.0  # t is the force on i from j
                for p in range(3):
                    for b in range(3):
                        out[q, p, b] += sign * t[3 * p + b]


def plane_stress(
    state: ParticleState,
    params: FluidParams,
    *,
    axis: int,
    planes: Sequence[float],
    flow_axis: int = 0,
    boundary: WallBoundary = FROZEN,
) -> dict[str, NDArray[np.float64]]:
    """Shear stress sigma[axis, flow_axis] across planes normal to `axis`, by force part.

    Method of planes (Todd, Evans & Daivis, Phys. Rev. E 52, 1627 (1995)): the flow_axis
    component of the force that the particles at or below each plane exert on those above it,
    over the plane's area, with the sign of a Newtonian eta du/dx_axis:
    sigma(c) = -(1/A) sum_{i above c, j below} F_ij. Unlike `shear_stress` it needs no slab and
    no assignment of pairs to midpoints, so it resolves the stress right at a wall, and it
    counts every pair, walls included: boundary as in `forces.compute` gives the wall
    particles the velocities the integrator gives them (pass the run's boundary). Configurational
    part only: the kinetic flux needs crossings over time (zero in an athermal flow at rest
    normal to the planes). Returns {part: (len(planes),)} for the three force parts of
    `PARTS` and "total".
    """
    if axis not in (0, 1, 2) or flow_axis not in (0, 1, 2) or axis == flow_axis:
        raise ValueError(f"axis={axis!r}, flow_axis={flow_axis!r}: two different axes in 0, 1, 2")
    c = np.asarray(planes, dtype=np.float64).ravel()
    if c.size == 0 or not np.all(np.isfinite(c)):
        raise ValueError(f"planes must be a non-empty sequence of finite numbers, got {planes!r}")
    nlist = cells.build(state.pos, state.box, state.periodic, params.rc)
    buf = forces.prepare(state.pos, state.vel, state.spin, nlist, params, ptype=state.ptype,
                         boundary=boundary, group=state.group)  # fmt: skip
    out = np.zeros((c.size, 3, 3))
    period = float(state.box[axis]) if state.periodic[axis] else 0.0
    plane_virial(buf.xpos, nlist.arrays, buf.pd, buf.ccount, buf.cindex, pair_constants(params),
                 axis, c, period, out)  # fmt: skip
    area = float(np.prod([state.box[a] for a in range(3) if a != axis]))
    res = {part: -out[:, k, flow_axis] / area for k, part in enumerate(PARTS[:3])}
    res["total"] = res["conservative"] + res["dissipative"] + res["rotational"]
    return res
