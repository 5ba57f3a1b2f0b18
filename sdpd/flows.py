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

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import stress
from .params import FluidParams
from .state import FLUID, WALL, ParticleState
from .walls import NoSlipPlanes, ReflectingWalls, check_ratio_max, no_slip_rule

__all__ = [
    "lattice",
    "lattice_spacing",
    "maxwell_boltzmann",
    "melt",
    "layer_order",
    "no_slip_rule",
    "periodic_box",
    "channel",
    "droplet",
    "ConstantBodyForce",
    "ReversePoiseuilleForce",
    "velocity_profile",
    "reverse_poiseuille_profile",
    "fit_reverse_poiseuille",
    "block_profile",
    "profile_blocks",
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
    sp = np.array([lattice_spacing(float(x), d0) for x in hi - lo])
    n = np.rint((hi - lo) / sp).astype(int)
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * sp[k] for k in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    want = int(round(d0 * float(np.prod(hi - lo))))
    if want < g.shape[0]:
        keep = np.sort(rng.choice(g.shape[0], size=want, replace=False))
        g = g[keep]
    if jitter:
        g = g + (rng.random(g.shape) - 0.5) * jitter * sp
    return np.ascontiguousarray(g)


def lattice_spacing(length: float, d0: float) -> float:
    """Spacing of the planes `lattice` puts along an edge of that length: length / ceil(length
    d0^(1/3)) (at least one plane)."""
    return length / max(1, math.ceil(length * d0 ** (1.0 / 3.0) - 1e-9))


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


def melt(
    state: ParticleState,
    params: FluidParams,
    *,
    n_steps: int,
    kbt: float = 1.0,
    seed: int = 0,
    constraints_factory: Any = None,
    no_slip_walls: bool | NoSlipPlanes = False,
    progress: bool = False,
) -> ParticleState:
    """Melt a lattice start: n_steps at temperature kbt with no external force, in place.

    The builders place particles on a jittered simple cubic lattice. The athermal Table IV
    fluid (k_B T = 1e-6) never forgets it: sheared, its lattice planes slide over each other
    and stay in place (`layer_order` about 0.64 after 3,500 steps of wall Poiseuille flow at
    d0 = 60, as at the start), so a flow measured from such a start is that of a sliding
    crystal. At k_B T = 1 the planes are gone within about 2,000 steps (order 0.01 at d0 = 60,
    the noise level of 5,000 particles). Afterwards the velocities and spins are redrawn at
    params.kbt, and step and time are reset to 0 (the caller's run starts from here).
    constraints_factory: a callable returning the constraints of the melt run (for example
    fresh `ReflectingWalls`, so that the melt's reflections are not counted in the run's).
    """
    _check_melt(n_steps, kbt, ("n_steps", "kbt"))
    if n_steps == 0:
        return state
    cons = list(constraints_factory()) if constraints_factory is not None else []
    sim = _sim(state, params.replace(kbt=float(kbt)), seed + 7919, constraints=cons,
               no_slip_walls=no_slip_walls)  # fmt: skip
    sim.run(n_steps, progress=progress, desc="melt")
    st = sim.state
    st.vel[st.ptype != WALL] = 0.0
    st.spin[st.ptype != WALL] = 0.0
    maxwell_boltzmann(st, params.kbt, np.random.default_rng(seed + 104729))
    st.step = 0
    st.time = 0.0
    st.forces_valid = False
    return st


def layer_order(
    state: ParticleState, *, axis: int = 2, spacing: float, lo: float, hi: float
) -> float:
    """|<exp(2 pi i x_axis / spacing)>| over the fluid particles with lo <= x_axis < hi.

    1 for particles on lattice planes of that spacing normal to axis, about 1/sqrt(n) for a
    liquid of n particles: how much of the starting lattice (`lattice`) a fluid still holds."""
    x = state.pos[:, axis]
    sel = (state.ptype == FLUID) & (x >= lo) & (x < hi)
    if not sel.any():
        raise ValueError(f"no fluid particles with {lo!r} <= x_{axis} < {hi!r}")
    return float(abs(np.exp(2j * np.pi * x[sel] / spacing).mean()))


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


def block_profile(
    u: NDArray[np.float64], c: NDArray[np.float64], nblocks: int = 10
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Count-weighted time average of binned profiles and its blocked standard error.

    u, c: (n_samples, nbins) per-sample bin means and counts, in time order. The samples are cut
    into nblocks contiguous blocks (correlated samples stay in one block); the error is the
    spread of the block means over sqrt(nblocks). Returns (mean, sem), (nbins,) each.
    """
    u = np.asarray(u, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    if u.ndim != 2 or u.shape != c.shape:
        raise ValueError(f"u, c must be equal (n_samples, nbins) arrays, got {u.shape}, {c.shape}")
    if not 2 <= nblocks <= u.shape[0]:
        raise ValueError(f"nblocks must be in [2, n_samples={u.shape[0]}], got {nblocks!r}")
    blocks = profile_blocks(u, c, nblocks)
    return _count_mean(u, c), np.std(blocks, axis=0, ddof=1) / np.sqrt(nblocks)


def _count_mean(u: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    return (u * c).sum(axis=0) / np.maximum(c.sum(axis=0), 1)


def profile_blocks(
    u: NDArray[np.float64], c: NDArray[np.float64], nblocks: int
) -> list[NDArray[np.float64]]:
    """The count-weighted mean profile of each of nblocks contiguous blocks of samples."""
    pieces = zip(np.array_split(u, nblocks), np.array_split(c, nblocks), strict=True)
    return [_count_mean(ub, cb) for ub, cb in pieces]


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


# ---- validation flows -----------------------------------------------------------------------
# Each runs one small system and returns a JSON-serialisable dict of measured numbers and
# profiles; experiments/sdpd_validate.py and the slow tests call them.


def _check_averaging(n_steps: int, n_avg: int, sample_every: int) -> None:
    if not 2 * sample_every <= n_avg <= n_steps:
        raise ValueError(
            f"n_avg must be in [2 sample_every, n_steps] = [{2 * sample_every}, {n_steps}] "
            f"(two profile samples at least), got {n_avg!r}"
        )


def _finite(x: object) -> bool:
    """x is a finite int or float (bools and strings are not)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_melt(
    melt_steps: object, melt_kbt: object, names: tuple[str, str] = ("melt_steps", "melt_kbt")
) -> None:
    if not isinstance(melt_steps, int) or isinstance(melt_steps, bool) or melt_steps < 0:
        raise ValueError(f"{names[0]} must be an int >= 0, got {melt_steps!r}")
    if not (_finite(melt_kbt) and melt_kbt > 0):  # type: ignore[operator]
        raise ValueError(f"{names[1]} must be a finite number > 0, got {melt_kbt!r}")


def _sim(state: ParticleState, params: FluidParams, seed: int, **kw: object):  # type: ignore[no-untyped-def]
    from .simulation import Simulation

    return Simulation(state, params, seed=seed, **kw)  # type: ignore[arg-type]


def run_reverse_poiseuille(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 12.0),
    g: float = 0.35,
    n_steps: int = 4000,
    n_avg: int = 1500,
    sample_every: int = 10,
    nbins: int = 24,
    seed: int = 0,
    progress: bool = False,
    melt_steps: int = 0,
    melt_kbt: float = 1.0,
) -> dict[str, object]:
    """Periodic reverse Poiseuille flow (flows module docstring): shear viscosity from a fit of
    the time-averaged profile of the last n_avg steps. Returns eta, its ratio to params.eta,
    the profile and the analytic curve. melt_steps > 0: the starting lattice is first melted
    at melt_kbt (`melt`); layer_order in the result: how much of it is left at the end."""
    _check_averaging(n_steps, n_avg, sample_every)
    _check_melt(melt_steps, melt_kbt)
    st = periodic_box(box, params, kbt=params.kbt, jitter=0.5, seed=seed)
    if melt_steps:
        st = melt(st, params, n_steps=melt_steps, kbt=melt_kbt, seed=seed, progress=progress)
    Lz = float(box[2])
    sim = _sim(st, params, seed, extra_forces=[ReversePoiseuilleForce(st.mass, g, Lz)])
    us: list[NDArray[np.float64]] = []
    cs: list[NDArray[np.int64]] = []

    def sample(s) -> None:  # type: ignore[no-untyped-def]
        if s.state.step > n_steps - n_avg:
            z, u, c = velocity_profile(s.state, lo=0.0, hi=Lz, nbins=nbins)
            us.append(u)
            cs.append(c)

    sim.run(n_steps, callbacks=[(sample_every, sample)], progress=progress, desc="rev. Poiseuille")
    z = 0.5 * (np.linspace(0, Lz, nbins + 1)[1:] + np.linspace(0, Lz, nbins + 1)[:-1])
    nb = min(10, len(us))
    u, u_err = block_profile(np.array(us), np.array(cs), nb)
    eta = fit_reverse_poiseuille(z, u, g, Lz, params.rho0)
    # blocked error of eta: the fit of each block's profile
    blocks = [fit_reverse_poiseuille(z, ub, g, Lz, params.rho0)
              for ub in profile_blocks(np.array(us), np.array(cs), nb)]  # fmt: skip
    return {
        "eta_measured": eta,
        "eta_err": float(np.std(blocks, ddof=1) / np.sqrt(nb)),
        "eta_input": params.eta,
        "ratio": eta / params.eta,
        # the largest shear rate of the profile, at z = 0 and L/2: rho g L / (4 eta)
        "max_shear_rate": params.rho0 * g * Lz / (4.0 * eta),
        "n_particles": st.n,
        "box": list(box),
        "g": g,
        "n_steps": n_steps,
        "melt_steps": melt_steps,
        "melt_kbt": melt_kbt if melt_steps else None,
        "layer_order": layer_order(
            sim.state, spacing=lattice_spacing(Lz, params.d0), lo=0.0, hi=Lz
        ),  # fmt: skip
        "z": z.tolist(),
        "u": u.tolist(),
        "u_err": u_err.tolist(),
        "kbt": params.kbt,
        "u_theory": reverse_poiseuille_profile(z, g, Lz, params.rho0, params.eta).tolist(),
        "max_acoustic": sim.max_acoustic,
    }


def run_channel(
    params: FluidParams,
    *,
    length: tuple[float, float] = (4.0, 4.0),
    gap: float = 8.0,
    wall_speed: float = 0.0,
    g: float = 0.0,
    n_steps: int = 6000,
    n_avg: int = 2000,
    sample_every: int = 10,
    nbins: int = 16,
    seed: int = 0,
    progress: bool = False,
    no_slip: bool = True,
    wall_rule: str = "mirror",
    wall_ratio_max: float = 4.0,
    wall_thickness: float | None = None,
    reflection: str = "bounce-back",
    jitter: float = 0.5,
    melt_steps: int = 0,
    melt_kbt: float = 1.0,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
) -> dict[str, object]:
    """Flow between two frozen walls at z = 0 and z = gap (reflecting for the fluid).

    wall_speed > 0: Couette flow, walls moving at -wall_speed (lower) and +wall_speed (upper)
    along x; the viscosity is the shear stress over the measured shear rate (slope of the
    profile in the middle half of the gap). The stress is the tangential force per area that
    each wall exerts on the fluid: minus the pair force of the fluid on its particles, plus the
    momentum its bounce-back reflections give the fluid per unit time (averaged over walls).
    The pair force is averaged over every step of the window (the random pair forces make a
    single step's value noisy, several times the mean at k_B T = 1); eta_err is the blocked
    error of that stress over the shear rate.
    no_slip: wall velocities in the pair forces from the flow (`sdpd.integrate.VelocityVerlet`),
    by wall_rule "mirror" (2 u_w - <v>, Adami et al.) or "extrapolated" (linear through the
    wall planes, `forces.NoSlipPlanes`, whose extrapolation factor is capped at wall_ratio_max).
    wall_thickness: of each wall slab (default r_c, `channel`). reflection: how the planes z = 0
    and z = gap turn back fluid particles that cross them (`integrate.ReflectingWalls` mode):
    "bounce-back" reverses the whole velocity relative to the wall, and so adds a friction of
    its own at the wall; "specular" reverses only the normal component. jitter: of the starting
    lattice (`lattice`). melt_steps > 0: that lattice is first melted at melt_kbt (`melt`), the
    walls and reflections in place; layer_order in the result: how much of the lattice the
    middle half of the gap still holds at the end (docs/sdpd_solver.md).
    g > 0: Poiseuille flow driven by the acceleration g along x; the profile is compared with
    rho g z (H - z) / (2 eta); centre_history, the mean velocity of the middle quarter every
    5 samples over the whole run, shows whether the flow is steady. Profiles carry blocked
    standard errors (u_err, `block_profile`). Returns the measurements and the profiles.
    checkpoint, checkpoint_every: every checkpoint_every steps the particles and the running
    averages are written atomically to the checkpoint file (one .npz); if that file exists, the
    run resumes from it (refused unless it was written by a call with the same arguments) and
    ends with the result the uninterrupted run gives.
    """
    _check_averaging(n_steps, n_avg, sample_every)
    if not isinstance(checkpoint_every, int) or checkpoint_every < 0:
        raise ValueError(f"checkpoint_every must be an int >= 0, got {checkpoint_every!r}")
    if checkpoint_every and checkpoint is None:
        raise ValueError("checkpoint (a file path) is required when checkpoint_every > 0")
    check_ratio_max("wall_ratio_max", wall_ratio_max)
    rule = no_slip_rule(no_slip, wall_rule, 0.0, float(gap), wall_ratio_max)
    if reflection not in ReflectingWalls.MODES:
        raise ValueError(f"reflection must be one of {ReflectingWalls.MODES}, got {reflection!r}")
    if wall_thickness is not None and not (_finite(wall_thickness) and wall_thickness >= params.rc):
        raise ValueError(
            f"wall_thickness must be None or a finite number >= rc={params.rc}, "
            f"got {wall_thickness!r}"
        )
    _check_melt(melt_steps, melt_kbt)
    if not (_finite(jitter) and 0.0 <= jitter <= 1.0):
        raise ValueError(f"jitter must be a number in [0, 1] (lattice spacings), got {jitter!r}")
    st, (z0, z1) = channel(length, gap, params, wall_thickness=wall_thickness,
                           wall_velocity=(-wall_speed, wall_speed), kbt=params.kbt,
                           jitter=jitter, seed=seed)  # fmt: skip
    walls = ReflectingWalls(2, z0, z1, (-wall_speed, 0.0, 0.0), (wall_speed, 0.0, 0.0),
                            mode=reflection)  # fmt: skip
    extra = [ConstantBodyForce(st.mass, st.ptype, (g, 0.0, 0.0))] if g else []
    call = {"length": list(length), "gap": gap, "wall_speed": wall_speed, "g": g,
            "n_steps": n_steps, "n_avg": n_avg, "sample_every": sample_every, "nbins": nbins,
            "seed": seed, "no_slip": no_slip, "wall_rule": wall_rule,
            "wall_ratio_max": wall_ratio_max, "wall_thickness": wall_thickness,
            "reflection": reflection, "jitter": jitter, "melt_steps": melt_steps,
            "melt_kbt": melt_kbt, "params": asdict(params)}  # fmt: skip
    kw = {"extra_forces": extra, "constraints": [walls],
          "no_slip_walls": rule}  # fmt: skip
    acc: dict[str, Any] = {}  # running averages of a resumed run
    if checkpoint is not None and Path(checkpoint).exists():
        from .simulation import Simulation

        sim = Simulation.from_checkpoint(checkpoint, **kw)  # type: ignore[arg-type]
        acc = dict(sim.metadata.get("run_channel", {}))
        if acc.get("call") != json.loads(json.dumps(call)):
            raise ValueError(
                f"checkpoint {str(checkpoint)!r} was written by run_channel with other arguments "
                f"({acc.get('call')!r}); remove it or use another path"
            )
        walls.impulse_lo[:] = acc["impulse_lo"]
        walls.impulse_hi[:] = acc["impulse_hi"]
        sim.max_acoustic = float(acc["max_acoustic"])
    else:
        if melt_steps:

            def melt_walls() -> list[ReflectingWalls]:
                return [ReflectingWalls(2, z0, z1, (-wall_speed, 0.0, 0.0),
                                        (wall_speed, 0.0, 0.0), mode=reflection)]  # fmt: skip

            st = melt(st, params, n_steps=melt_steps, kbt=melt_kbt, seed=seed,
                      constraints_factory=melt_walls, no_slip_walls=kw["no_slip_walls"],
                      progress=progress)  # fmt: skip
        sim = _sim(st, params, seed, **kw)
    upper = (st.ptype == WALL) & (st.pos[:, 2] > 0.5 * (z0 + z1))
    lower = (st.ptype == WALL) & (st.pos[:, 2] < 0.5 * (z0 + z1))
    us: list[NDArray[np.float64]] = [np.array(u) for u in acc.get("us", [])]
    cs: list[NDArray[np.int64]] = [np.array(c) for c in acc.get("cs", [])]
    # x-forces on the (upper, lower) wall particles: every step's value is summed into fsum and
    # each sample_every steps their mean goes into fw (the random pair forces are white noise
    # of several times the mean per step, so instantaneous samples would be far noisier)
    fw = [tuple(f) for f in acc.get("fw", [])]
    fsum = list(acc.get("fsum", [0.0, 0.0, 0]))
    imp0 = {k: v if k == "t" else np.array(v) for k, v in acc.get("imp0", {}).items()}
    parts: list[dict[str, float]] = list(acc.get("parts", []))  # middle-half stress by part
    centre = [tuple(c) for c in acc.get("centre", [])]  # Poiseuille: (t, u_x of the middle quarter)
    fluid = st.ptype == FLUID

    def wall_forces(s) -> None:  # type: ignore[no-untyped-def]
        if s.state.step > n_steps - n_avg:
            fsum[0] += float(s.state.force[upper, 0].sum())
            fsum[1] += float(s.state.force[lower, 0].sum())
            fsum[2] += 1

    def sample(s) -> None:  # type: ignore[no-untyped-def]
        if g and s.state.step % (5 * sample_every) == 0:
            mid = fluid & (np.abs(s.state.pos[:, 2] - 0.5 * (z0 + z1)) < 0.125 * gap)
            centre.append((float(s.state.time), float(s.state.vel[mid, 0].mean())))
        if s.state.step == n_steps - n_avg:
            imp0.update(t=s.state.time, lo=walls.impulse_lo.copy(), hi=walls.impulse_hi.copy())
        if s.state.step > n_steps - n_avg:
            z, u, c = velocity_profile(s.state, lo=z0, hi=z1, nbins=nbins)
            us.append(u)
            cs.append(c)
            fw.append((fsum[0] / fsum[2], fsum[1] / fsum[2]))
            fsum[:] = [0.0, 0.0, 0]
            if wall_speed and (s.state.step % (5 * sample_every) == 0 or s.state.step == n_steps):
                sig = stress.shear_stress(s.state, params, axis=2, lo=z0 + 0.25 * gap,
                                          hi=z1 - 0.25 * gap)  # fmt: skip
                parts.append({k: float(v[2, 0]) for k, v in sig.items()})

    def save(s) -> None:  # type: ignore[no-untyped-def]
        s.metadata = {**s.metadata, "run_channel": {
            "call": call, "us": [u.tolist() for u in us], "cs": [c.tolist() for c in cs],
            "fw": fw, "fsum": fsum, "parts": parts, "centre": centre,
            "imp0": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in imp0.items()},
            "impulse_lo": walls.impulse_lo.tolist(), "impulse_hi": walls.impulse_hi.tolist(),
            "max_acoustic": s.max_acoustic,
        }}  # fmt: skip
        s.save_checkpoint(checkpoint)

    cbs = [(1, wall_forces), (sample_every, sample)]
    cbs += [(checkpoint_every, save)] if checkpoint_every else []
    sim.run(n_steps - sim.state.step, callbacks=cbs, progress=progress, desc="channel")
    if checkpoint is not None:
        save(sim)  # the finished run: calling again returns the same result without stepping
    edges = np.linspace(z0, z1, nbins + 1)
    z = 0.5 * (edges[1:] + edges[:-1])
    u, u_err = block_profile(np.array(us), np.array(cs), min(10, len(us)))
    area = float(length[0] * length[1])
    out: dict[str, object] = {
        "n_particles": st.n,
        "n_fluid": int((st.ptype == FLUID).sum()),
        "length": list(length),
        "gap": gap,
        "n_steps": n_steps,
        "n_avg": n_avg,
        "z": z.tolist(),
        "u": u.tolist(),
        "u_err": u_err.tolist(),
        "kbt": params.kbt,
        "wall_rule": wall_rule if no_slip else "none",
        "wall_ratio_max": wall_ratio_max if no_slip and wall_rule == "extrapolated" else None,
        "wall_thickness": float(params.rc if wall_thickness is None else wall_thickness),
        "reflection": reflection,
        "jitter": jitter,
        "melt_steps": melt_steps,
        "melt_kbt": melt_kbt if melt_steps else None,
        "layer_order": layer_order(
            sim.state,
            spacing=lattice_spacing(gap, params.d0),
            lo=z0 + 0.25 * gap,
            hi=z1 - 0.25 * gap,
        ),  # fmt: skip
        "max_acoustic": sim.max_acoustic,
    }
    # x-forces on the fluid's walls over the averaging window (lower, upper): the pair force of
    # the fluid on the wall particles, and the momentum the reflections give the fluid per time
    f_up, f_lo = np.mean(np.array(fw), axis=0)
    nb = min(10, len(fw))
    f_err = np.std([np.mean(b, axis=0) for b in np.array_split(np.array(fw), nb)], axis=0,
                   ddof=1) / np.sqrt(nb)  # fmt: skip
    elapsed = sim.state.time - float(imp0["t"])  # type: ignore[arg-type]
    b_up = float(walls.impulse_hi[0] - imp0["hi"][0]) / elapsed  # type: ignore[index]
    b_lo = float(walls.impulse_lo[0] - imp0["lo"][0]) / elapsed  # type: ignore[index]
    out.update(wall_pair_force=[float(f_lo), float(f_up)], wall_reflection_force=[b_lo, b_up])
    if wall_speed:
        mid = (z > z0 + 0.25 * gap) & (z < z1 - 0.25 * gap)
        slope = float(np.polyfit(z[mid], u[mid], 1)[0])
        # the upper wall pushes the fluid forward with sigma A, the lower one back
        wall_stress = 0.5 * ((-f_up + b_up) - (-f_lo + b_lo)) / area
        eta = wall_stress / slope
        # blocked error of the wall stress (the reflections' share is exact: an impulse sum)
        stress_err = 0.5 * float(np.hypot(*f_err)) / area
        # the same viscosity from the stress inside the fluid, and the share of each force
        eta_parts = {k: float(np.mean([p[k] for p in parts])) / slope for k in parts[0]}
        out.update(
            wall_speed=wall_speed, shear_rate=slope, nominal_shear_rate=2 * wall_speed / gap,
            stress=wall_stress, stress_err=stress_err, eta_measured=eta,
            eta_err=stress_err / abs(slope), eta_input=params.eta, ratio=eta / params.eta,
            eta_parts=eta_parts, eta_parts_samples=len(parts), no_slip=no_slip,
            u_theory=(wall_speed * (2 * (z - z0) / gap - 1)).tolist(),
        )  # fmt: skip
    if g:
        th = params.rho0 * g * (z - z0) * (z1 - z) / (2 * params.eta)
        umax = float(params.rho0 * g * gap**2 / (8 * params.eta))
        # fitted no-slip positions: u = a (z - s0)(s1 - z)
        c2, c1, c0 = np.polyfit(z, u, 2)
        disc = np.sqrt(max(c1 * c1 - 4 * c2 * c0, 0.0))
        roots = sorted([(-c1 + disc) / (2 * c2), (-c1 - disc) / (2 * c2)])
        out.update(
            g=g, u_theory=th.tolist(), u_max_theory=umax, u_max_measured=float(u.max()),
            max_rel_dev=float(np.max(np.abs(u - th)) / umax),
            max_rel_err=float(np.max(u_err) / umax),
            centre_history=centre,
            rms_rel_dev=float(np.sqrt(np.mean((u - th) ** 2)) / umax),
            eta_from_curvature=float(-params.rho0 * g / (2 * c2)),
            fitted_no_slip=[float(roots[0]), float(roots[1])],
        )  # fmt: skip
    return out


def run_sound_wave(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (12.0, 3.0, 3.0),
    amplitude: float = 0.05,
    n_steps: int = 1000,
    relax_steps: int = 300,
    seed: int = 0,
    progress: bool = False,
) -> dict[str, object]:
    """Sound speed from a standing wave in a periodic box.

    After relax_steps of relaxation (the jittered lattice settles), v_x += A sin(k x) with
    k = 2 pi / L_x; the mode amplitude a(t) = (2/N) sum_i v_x,i sin(k x_i) is fitted with
    A e^(-gamma t) cos(omega t + phi); c = sqrt(omega^2 + gamma^2) / k. Compared with
    sqrt(P0 nu / (m d0)) and with the same formula at the measured mean summation density.
    """
    from scipy.optimize import curve_fit

    st = periodic_box(box, params, kbt=params.kbt, jitter=0.5, seed=seed)
    sim = _sim(st, params, seed)
    sim.run(relax_steps, progress=progress, desc="sound: relax")
    st.vel[:] = 0.0
    st.spin[:] = 0.0
    k = 2 * np.pi / box[0]
    st.vel[:, 0] = amplitude * np.sin(k * st.pos[:, 0])
    st.forces_valid = False
    t0 = st.time
    ts: list[float] = []
    amps: list[float] = []
    dens: list[float] = []

    def rec(s) -> None:  # type: ignore[no-untyped-def]
        ts.append(s.state.time - t0)
        amps.append(
            float(2.0 / s.state.n * np.dot(s.state.vel[:, 0], np.sin(k * s.state.pos[:, 0])))
        )
        dens.append(float(s.state.density.mean()))

    sim.run(n_steps, callbacks=[(1, rec)], progress=progress, desc="sound")
    t = np.array(ts)
    a = np.array(amps)
    w_guess = params.sound_speed * k

    def model(t, A, gam, w, ph):  # type: ignore[no-untyped-def]
        return A * np.exp(-gam * t) * np.cos(w * t + ph)

    popt, pcov = curve_fit(model, t, a, p0=(amplitude, 1.0, w_guess, 0.0), maxfev=20000)
    A, gam, w, ph = popt
    c = float(np.sqrt(w * w + gam * gam) / k)
    dmean = float(np.mean(dens))
    c_dmean = float(
        np.sqrt(
            params.p0
            * params.nu
            * (dmean / params.d0) ** (params.nu - 1)
            / (params.mass * params.d0)
        )
    )
    return {
        "c_measured": c,
        "c_theory": params.sound_speed,
        "ratio": c / params.sound_speed,
        "c_theory_at_mean_density": c_dmean,
        "ratio_at_mean_density": c / c_dmean,
        "mean_density": dmean,
        "damping_rate": float(gam),
        "omega": float(abs(w)),
        "n_particles": st.n,
        "box": list(box),
        "t": t[::5].tolist(),
        "a": a[::5].tolist(),
        "fit": model(t[::5], *popt).tolist(),
        "max_acoustic": sim.max_acoustic,
    }


def run_equipartition(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 4.0),
    n_steps: int = 3000,
    n_avg: int = 2000,
    seed: int = 0,
    progress: bool = False,
) -> dict[str, object]:
    """Translational and spin temperatures m<v^2>/3 and I<psi^2>/3 at params.kbt, averaged over
    the last n_avg steps of a periodic box started at that temperature."""
    st = periodic_box(box, params, kbt=params.kbt, jitter=0.3, seed=seed)
    sim = _sim(st, params, seed)
    tt: list[float] = []
    tr: list[float] = []

    def rec(s) -> None:  # type: ignore[no-untyped-def]
        if s.state.step > n_steps - n_avg:
            et, er = s.state.kinetic_energy()
            n = s.state.n
            tt.append(2 * et / (3 * n - 3))  # total momentum is conserved: 3 fewer dofs
            tr.append(2 * er / (3 * n))

    sim.run(n_steps, callbacks=[(5, rec)], progress=progress, desc="equipartition")
    tt_a, tr_a = np.array(tt), np.array(tr)

    def sem(x: NDArray[np.float64]) -> float:  # blocked standard error (10 blocks)
        b = np.array([blk.mean() for blk in np.array_split(x, 10)])
        return float(b.std(ddof=1) / np.sqrt(len(b)))

    return {
        "kbt": params.kbt,
        "T_translational": float(tt_a.mean()),
        "T_translational_sem": sem(tt_a),
        "T_spin": float(tr_a.mean()),
        "T_spin_sem": sem(tr_a),
        "ratio_translational": float(tt_a.mean() / params.kbt),
        "ratio_spin": float(tr_a.mean() / params.kbt),
        "n_particles": st.n,
        "box": list(box),
        "n_steps": n_steps,
        "max_acoustic": sim.max_acoustic,
    }


def run_stability_scan(
    params: FluidParams,
    dts: tuple[float, ...] = (0.002, 0.0025, 0.003, 0.004),
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 4.0),
    n_steps: int = 2000,
    seed: int = 0,
) -> list[dict[str, object]]:
    """For each time step, run a jittered periodic box with no acoustic limit and report whether
    it stayed finite, the largest acoustic number and the largest density ratio d/d0."""
    from .params import StabilityLimits
    from .simulation import StabilityError

    out = []
    for dt in dts:
        p = params.replace(dt=dt)
        st = periodic_box(box, p, kbt=p.kbt, jitter=0.5, seed=seed)
        sim = _sim(st, p, seed, limits=StabilityLimits(acoustic=1e9, viscous=1e9))
        ok, msg, dmax = True, "", 0.0
        try:
            for _ in range(n_steps // 100):
                sim.run(100, progress=False)
                dmax = max(dmax, float(st.density.max() / p.d0))
        except StabilityError as e:
            ok, msg = False, str(e)
        out.append({
            "dt": dt, "acoustic_number_at_rest": p.acoustic_number, "stable": ok,
            "max_acoustic": sim.max_acoustic, "max_density_ratio": dmax, "steps": n_steps,
            "error": msg,
        })  # fmt: skip
    return out
