"""Builders of particle systems (lattices, periodic boxes, walled channels, droplets), body
forces, and the set-ups and measurements of the validation flows.

All builders return a `ParticleState` with unit particle mass and inertia from `FluidParams`
and place particles on a simple cubic lattice of spacing close to d0^(-1/3), optionally jittered,
with Maxwell-Boltzmann velocities and spins at a given k_B T (zero total momentum).

Body forces follow the `ExtraForce` protocol of `sdpd.integrate`:
`ConstantBodyForce` (a uniform acceleration, for Poiseuille flow between walls) and
`ReversePoiseuilleForce` (+g in one half of a periodic box, -g in the other; Backer et al.,
J. Chem. Phys. 122, 154503, 2005), whose steady profile

    u(z) = (rho g / (2 eta)) z (L/2 - z),  0 <= z < L/2,  and -u(z - L/2) above,

gives the shear viscosity from a parabola fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .params import FluidParams
from .state import FLUID, WALL, ParticleState

__all__ = [
    "lattice",
    "maxwell_boltzmann",
    "periodic_box",
    "channel",
    "droplet",
    "ConstantBodyForce",
    "ReversePoiseuilleForce",
    "velocity_profile",
    "reverse_poiseuille_profile",
    "fit_reverse_poiseuille",
]


def lattice(
    lo: NDArray[np.float64] | tuple[float, float, float],
    hi: NDArray[np.float64] | tuple[float, float, float],
    d0: float,
    *,
    jitter: float = 0.0,
    rng: np.random.Generator | None = None,
) -> NDArray[np.float64]:
    """round(d0 V) points in [lo, hi) on a simple cubic lattice, (k, 3).

    Each axis gets ceil(length d0^(1/3)) evenly spaced planes (offset by half a spacing, so a
    periodic box is filled seamlessly), and randomly chosen surplus sites are left empty so the
    number density is d0 exactly. jitter: uniform displacement amplitude in units of the spacing.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if np.any(hi <= lo):
        raise ValueError(f"hi must exceed lo on every axis, got lo={lo.tolist()}, hi={hi.tolist()}")
    if not d0 > 0:
        raise ValueError(f"d0 must be > 0, got {d0!r}")
    rng = rng or np.random.default_rng(0)
    a0 = d0 ** (-1.0 / 3.0)
    n = np.maximum(1, np.ceil((hi - lo) / a0 - 1e-9).astype(int))
    sp = (hi - lo) / n
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * sp[k] for k in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    want = int(round(d0 * float(np.prod(hi - lo))))
    if want < g.shape[0]:
        keep = np.sort(rng.choice(g.shape[0], size=want, replace=False))
        g = g[keep]
    if jitter:
        g = g + (rng.random(g.shape) - 0.5) * jitter * sp
    return np.ascontiguousarray(g)


def maxwell_boltzmann(
    state: ParticleState, kbt: float, rng: np.random.Generator, *, spin: bool = True
) -> None:
    """Draw velocities (and spins) of non-wall particles at k_B T, zero total momentum."""
    if kbt < 0:
        raise ValueError(f"kbt must be >= 0, got {kbt!r}")
    sel = state.ptype != WALL
    k = int(sel.sum())
    if kbt == 0 or k == 0:
        return
    v = rng.normal(size=(k, 3)) * np.sqrt(kbt / state.mass[sel])[:, None]
    m = state.mass[sel][:, None]
    v -= (m * v).sum(axis=0) / m.sum()
    state.vel[sel] = v
    if spin:
        state.spin[sel] = rng.normal(size=(k, 3)) * np.sqrt(kbt / state.inertia[sel])[:, None]
    state.forces_valid = False


def periodic_box(
    box: tuple[float, float, float] | NDArray[np.float64],
    params: FluidParams,
    *,
    kbt: float = 0.0,
    jitter: float = 0.0,
    seed: int = 0,
) -> ParticleState:
    """A fully periodic box of fluid at density params.d0 with velocities at k_B T = kbt."""
    rng = np.random.default_rng(seed)
    box = np.asarray(box, dtype=np.float64)
    pos = lattice(np.zeros(3), box, params.d0, jitter=jitter, rng=rng)
    st = ParticleState.from_positions(pos, box, (True, True, True), mass=params.mass,
                                      inertia=params.inertia)  # fmt: skip
    maxwell_boltzmann(st, kbt, rng)
    return st


def channel(
    length: tuple[float, float],
    gap: float,
    params: FluidParams,
    *,
    wall_thickness: float | None = None,
    wall_velocity: tuple[float, float] = (0.0, 0.0),
    kbt: float = 0.0,
    jitter: float = 0.0,
    seed: int = 0,
) -> tuple[ParticleState, tuple[float, float]]:
    """Fluid between two frozen walls normal to z, periodic in x and y.

    length: (L_x, L_y); gap: fluid thickness H. The walls are lattice slabs of thickness
    wall_thickness (default r_c, the kernel's reach) below z = 0 and above z = H (the fluid
    occupies [0, H)); they are frozen and carry x-velocities wall_velocity = (lower, upper)
    (Couette flow). Wall and fluid are lattices at density d0 (`lattice`). Returns
    (state, (0, H)) with the positions of the fluid-wall interfaces.
    """
    if not gap > 0:
        raise ValueError(f"gap must be > 0, got {gap!r}")
    t = params.rc if wall_thickness is None else wall_thickness
    if t < params.rc:
        raise ValueError(f"wall_thickness must be >= rc={params.rc}, got {t!r}")
    rng = np.random.default_rng(seed)
    lx, ly = length
    fluid = lattice((0, 0, 0), (lx, ly, gap), params.d0, jitter=jitter, rng=rng)
    lo_w = lattice((0, 0, -t), (lx, ly, 0.0), params.d0, rng=rng)
    hi_w = lattice((0, 0, gap), (lx, ly, gap + t), params.d0, rng=rng)
    pos = np.concatenate([fluid, lo_w, hi_w])
    ptype = np.concatenate(
        [np.full(len(fluid), FLUID), np.full(len(lo_w) + len(hi_w), WALL)]
    ).astype(np.int64)
    box = (lx, ly, gap + 2 * t)
    st = ParticleState.from_positions(pos, box, (True, True, False), ptype=ptype,
                                      mass=params.mass, inertia=params.inertia)  # fmt: skip
    maxwell_boltzmann(st, kbt, rng)
    nf = len(fluid)
    st.vel[nf : nf + len(lo_w), 0] = wall_velocity[0]
    st.vel[nf + len(lo_w) :, 0] = wall_velocity[1]
    return st, (0.0, float(gap))


def droplet(
    radius: float,
    params: FluidParams,
    *,
    kbt: float = 0.0,
    jitter: float = 0.0,
    seed: int = 0,
) -> ParticleState:
    """A free sphere of fluid (no periodic axis) centred at the origin."""
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius!r}")
    rng = np.random.default_rng(seed)
    pos = lattice((-radius,) * 3, (radius,) * 3, params.d0, jitter=jitter, rng=rng)
    pos = pos[(pos**2).sum(axis=1) <= radius**2]
    st = ParticleState.from_positions(pos, (2 * radius,) * 3, (False, False, False),
                                      mass=params.mass, inertia=params.inertia)  # fmt: skip
    maxwell_boltzmann(st, kbt, rng)
    return st


@dataclass
class ConstantBodyForce:
    """Adds m_i * accel to the force of every particle of the given types (ExtraForce)."""

    mass: NDArray[np.float64]
    ptype: NDArray[np.int64]
    accel: tuple[float, float, float]
    types: tuple[int, ...] = (FLUID,)

    def __post_init__(self) -> None:
        sel = np.isin(self.ptype, self.types)
        self._f = np.where(sel[:, None], self.mass[:, None] * np.asarray(self.accel)[None, :], 0.0)

    def compute(self, pos: NDArray[np.float64], t: float, forces_out: NDArray[np.float64]) -> None:
        forces_out += self._f


@dataclass
class ReversePoiseuilleForce:
    """+g e_x on particles with (z mod L_z) < L_z / 2, -g e_x above (ExtraForce).

    g: acceleration; L: box length along `grad_axis`; flow along `flow_axis`."""

    mass: NDArray[np.float64]
    g: float
    L: float
    flow_axis: int = 0
    grad_axis: int = 2

    def compute(self, pos: NDArray[np.float64], t: float, forces_out: NDArray[np.float64]) -> None:
        z = np.mod(pos[:, self.grad_axis], self.L)
        forces_out[:, self.flow_axis] += np.where(z < 0.5 * self.L, self.g, -self.g) * self.mass


def velocity_profile(
    state: ParticleState,
    *,
    flow_axis: int = 0,
    grad_axis: int = 2,
    lo: float,
    hi: float,
    nbins: int,
    types: tuple[int, ...] = (FLUID,),
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Bin centres (nbins,), mean flow velocity per bin and particle counts, binning the
    (periodically wrapped) grad_axis coordinate over [lo, hi)."""
    sel = np.isin(state.ptype, types)
    z = state.wrapped_positions()[sel, grad_axis]
    u = state.vel[sel, flow_axis]
    edges = np.linspace(lo, hi, nbins + 1)
    idx = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, nbins - 1)
    inside = (z >= lo) & (z < hi)
    cnt = np.bincount(idx[inside], minlength=nbins)
    s = np.bincount(idx[inside], weights=u[inside], minlength=nbins)
    return 0.5 * (edges[1:] + edges[:-1]), s / np.maximum(cnt, 1), cnt


def reverse_poiseuille_profile(
    z: NDArray[np.float64], g: float, L: float, rho: float, eta: float
) -> NDArray[np.float64]:
    """Analytic steady profile of `ReversePoiseuilleForce` (module docstring)."""
    zz = np.mod(z, L)
    up = rho * g / (2 * eta) * zz * (0.5 * L - zz)
    dn = -rho * g / (2 * eta) * (zz - 0.5 * L) * (L - zz)
    return np.where(zz < 0.5 * L, up, dn)


def fit_reverse_poiseuille(
    z: NDArray[np.float64], u: NDArray[np.float64], g: float, L: float, rho: float
) -> float:
    """Least-squares eta from a measured reverse-Poiseuille profile (u is linear in 1/eta)."""
    shape = reverse_poiseuille_profile(z, g, L, rho, 1.0)
    inv_eta = float(np.dot(shape, u) / np.dot(shape, shape))
    return 1.0 / inv_eta
