"""Analyses of a sampled channel run (`sdpd.validation.channel`), as typed results.

- `ChannelProfile`: the count-weighted mean velocity profile across the gap and its blocked
  standard error (`profiles.block_profile`).
- `WallForces`: the x-forces on the walls over the averaging window, (lower, upper): the pair
  force of the fluid on the wall particles, and the momentum the reflections give the fluid per
  unit time.
- `CouetteFit` (wall_speed > 0): the shear rate of the middle half of the gap, the wall stress
  (each wall's tangential force on the fluid per area: minus the pair force, plus the
  reflections' momentum per time, averaged over both walls), eta = stress / shear rate with
  the blocked error of the stress, and the same viscosity from the stress inside the fluid,
  split by force (`stress.shear_stress`).
- `PoiseuilleFit` (g > 0): the profile against rho g z (H - z) / (2 eta), the viscosity from
  the fitted parabola's curvature, the fitted no-slip positions and the centre velocity
  history (is the flow steady?).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..profiles import block_profile
from ..systems import lattice_spacing, layer_order
from .channel_sampling import ChannelSampler
from .channel_setup import ChannelFlow, ChannelSetup

__all__ = [
    "ChannelProfile",
    "WallForces",
    "CouetteFit",
    "PoiseuilleFit",
    "ChannelResult",
    "analyse_channel",
    "profile_of",
    "wall_forces_of",
    "couette_fit",
    "poiseuille_fit",
]


@dataclass(frozen=True)
class ChannelProfile:
    """Bin centres z, mean flow velocity u and its blocked standard error u_err, (nbins,)."""

    z: NDArray[np.float64]
    u: NDArray[np.float64]
    u_err: NDArray[np.float64]


@dataclass(frozen=True)
class WallForces:
    """x-forces on the (lower, upper) walls, mean over the averaging window [force]."""

    pair: tuple[float, float]
    """Pair force of the fluid on the wall particles."""
    reflection: tuple[float, float]
    """Momentum per unit time that the reflections give the fluid."""
    pair_err: NDArray[np.float64]
    """Blocked standard error of the pair forces, (upper, lower)."""


@dataclass(frozen=True)
class CouetteFit:
    """Viscosity of Couette flow from the wall stress over the shear rate."""

    wall_speed: float
    shear_rate: float
    nominal_shear_rate: float
    stress: float
    stress_err: float
    eta: float
    eta_err: float
    eta_parts: dict[str, float]
    """eta from the stress inside the fluid, by force part (`stress.PARTS`, "total")."""
    eta_parts_samples: int
    u_theory: NDArray[np.float64]


@dataclass(frozen=True)
class PoiseuilleFit:
    """The Poiseuille profile against theory and the parabola fitted to it."""

    g: float
    u_theory: NDArray[np.float64]
    u_max_theory: float
    u_max_measured: float
    max_rel_dev: float
    max_rel_err: float
    centre_history: list[tuple[float, ...]]
    rms_rel_dev: float
    eta_from_curvature: float
    fitted_no_slip: tuple[float, float]


@dataclass(frozen=True)
class ChannelResult:
    """Everything a channel run measured; `to_dict` is its JSON record."""

    flow: ChannelFlow
    kbt: float
    eta_input: float
    wall_thickness: float
    n_particles: int
    n_fluid: int
    profile: ChannelProfile
    walls: WallForces
    layer_order: float
    max_acoustic: float
    couette: CouetteFit | None
    poiseuille: PoiseuilleFit | None

    def to_dict(self) -> dict[str, Any]:
        """The run's record: arguments, profiles and measurements (the keys of earlier
        versions, in the same order)."""
        f, p = self.flow, self.profile
        out: dict[str, Any] = {
            "n_particles": self.n_particles, "n_fluid": self.n_fluid, "length": list(f.length),
            "gap": f.gap, "n_steps": f.n_steps, "n_avg": f.n_avg, "z": p.z.tolist(),
            "u": p.u.tolist(), "u_err": p.u_err.tolist(), "kbt": self.kbt,
            "wall_rule": f.wall_rule if f.no_slip else "none",
            "wall_ratio_max": f.wall_ratio_max
            if f.no_slip and f.wall_rule == "extrapolated" else None,
            "wall_thickness": self.wall_thickness, "reflection": f.reflection,
            "jitter": f.jitter, "melt_steps": f.melt_steps,
            "melt_kbt": f.melt_kbt if f.melt_steps else None, "layer_order": self.layer_order,
            "max_acoustic": self.max_acoustic,
            "wall_pair_force": list(self.walls.pair),
            "wall_reflection_force": list(self.walls.reflection),
        }  # fmt: skip
        if (c := self.couette) is not None:
            out.update(
                wall_speed=c.wall_speed, shear_rate=c.shear_rate,
                nominal_shear_rate=c.nominal_shear_rate, stress=c.stress,
                stress_err=c.stress_err, eta_measured=c.eta, eta_err=c.eta_err,
                eta_input=self.eta_input, ratio=c.eta / self.eta_input, eta_parts=c.eta_parts,
                eta_parts_samples=c.eta_parts_samples, no_slip=f.no_slip,
                u_theory=c.u_theory.tolist(),
            )  # fmt: skip
        if (q := self.poiseuille) is not None:
            out.update(
                g=q.g, u_theory=q.u_theory.tolist(), u_max_theory=q.u_max_theory,
                u_max_measured=q.u_max_measured, max_rel_dev=q.max_rel_dev,
                max_rel_err=q.max_rel_err, centre_history=q.centre_history,
                rms_rel_dev=q.rms_rel_dev, eta_from_curvature=q.eta_from_curvature,
                fitted_no_slip=list(q.fitted_no_slip),
            )  # fmt: skip
        return out


def profile_of(setup: ChannelSetup, sampler: ChannelSampler) -> ChannelProfile:
    """The time-averaged profile of the window (blocked errors over up to 10 blocks)."""
    edges = np.linspace(setup.z0, setup.z1, setup.flow.nbins + 1)
    z = 0.5 * (edges[1:] + edges[:-1])
    u, u_err = block_profile(np.array(sampler.us), np.array(sampler.cs), min(10, len(sampler.us)))
    return ChannelProfile(z, u, u_err)


def wall_forces_of(setup: ChannelSetup, sampler: ChannelSampler) -> WallForces:
    """Mean wall pair forces (blocked errors) and the reflections' momentum per time."""
    fw = sampler.fw
    f_up, f_lo = np.mean(np.array(fw), axis=0)
    nb = min(10, len(fw))
    f_err = np.std([np.mean(b, axis=0) for b in np.array_split(np.array(fw), nb)], axis=0,
                   ddof=1) / np.sqrt(nb)  # fmt: skip
    imp0, walls = sampler.imp0, setup.walls
    elapsed = setup.sim.state.time - float(imp0["t"])
    b_up = float(walls.impulse_hi[0] - imp0["hi"][0]) / elapsed
    b_lo = float(walls.impulse_lo[0] - imp0["lo"][0]) / elapsed
    return WallForces((float(f_lo), float(f_up)), (b_lo, b_up), f_err)


def couette_fit(
    setup: ChannelSetup, sampler: ChannelSampler, prof: ChannelProfile, walls: WallForces
) -> CouetteFit:
    """Shear rate, wall stress and viscosity of a Couette run (module docstring)."""
    f, z, u = setup.flow, prof.z, prof.u
    z0, z1, gap = setup.z0, setup.z1, f.gap
    area = float(f.length[0] * f.length[1])
    (f_lo, f_up), (b_lo, b_up) = walls.pair, walls.reflection
    f_up, f_lo = np.float64(f_up), np.float64(f_lo)  # numpy scalars, as the sums were formed
    mid = (z > z0 + 0.25 * gap) & (z < z1 - 0.25 * gap)
    slope = float(np.polyfit(z[mid], u[mid], 1)[0])
    # the upper wall pushes the fluid forward with sigma A, the lower one back
    wall_stress = 0.5 * ((-f_up + b_up) - (-f_lo + b_lo)) / area
    eta = wall_stress / slope
    # blocked error of the wall stress (the reflections' share is exact: an impulse sum)
    stress_err = 0.5 * float(np.hypot(*walls.pair_err)) / area
    # the same viscosity from the stress inside the fluid, and the share of each force
    parts = sampler.parts
    eta_parts = {k: float(np.mean([p[k] for p in parts])) / slope for k in parts[0]}
    return CouetteFit(
        wall_speed=f.wall_speed, shear_rate=slope, nominal_shear_rate=2 * f.wall_speed / gap,
        stress=wall_stress, stress_err=stress_err, eta=eta, eta_err=stress_err / abs(slope),
        eta_parts=eta_parts, eta_parts_samples=len(parts),
        u_theory=f.wall_speed * (2 * (z - z0) / gap - 1),
    )  # fmt: skip


def poiseuille_fit(
    setup: ChannelSetup, sampler: ChannelSampler, prof: ChannelProfile
) -> PoiseuilleFit:
    """The Poiseuille profile against theory and the fitted parabola (module docstring)."""
    p, g, gap = setup.params, setup.flow.g, setup.flow.gap
    z, u, u_err, z0, z1 = prof.z, prof.u, prof.u_err, setup.z0, setup.z1
    th = p.rho0 * g * (z - z0) * (z1 - z) / (2 * p.eta)
    umax = float(p.rho0 * g * gap**2 / (8 * p.eta))
    # fitted no-slip positions: u = a (z - s0)(s1 - z)
    c2, c1, c0 = np.polyfit(z, u, 2)
    disc = np.sqrt(max(c1 * c1 - 4 * c2 * c0, 0.0))
    roots = sorted([(-c1 + disc) / (2 * c2), (-c1 - disc) / (2 * c2)])
    return PoiseuilleFit(
        g=g, u_theory=th, u_max_theory=umax, u_max_measured=float(u.max()),
        max_rel_dev=float(np.max(np.abs(u - th)) / umax), max_rel_err=float(np.max(u_err) / umax),
        centre_history=sampler.centre, rms_rel_dev=float(np.sqrt(np.mean((u - th) ** 2)) / umax),
        eta_from_curvature=float(-p.rho0 * g / (2 * c2)),
        fitted_no_slip=(float(roots[0]), float(roots[1])),
    )  # fmt: skip


def analyse_channel(setup: ChannelSetup, sampler: ChannelSampler) -> ChannelResult:
    """All analyses of a finished, sampled channel run."""
    f, p, st = setup.flow, setup.params, setup.sim.state
    prof = profile_of(setup, sampler)
    walls = wall_forces_of(setup, sampler)
    order = layer_order(st, spacing=lattice_spacing(f.gap, p.d0), lo=setup.z0 + 0.25 * f.gap,
                        hi=setup.z1 - 0.25 * f.gap)  # fmt: skip
    return ChannelResult(
        flow=f, kbt=p.kbt, eta_input=p.eta,
        wall_thickness=float(p.rc if f.wall_thickness is None else f.wall_thickness),
        n_particles=setup.n_particles, n_fluid=int(setup.fluid.sum()), profile=prof,
        walls=walls, layer_order=order, max_acoustic=setup.sim.max_acoustic,
        couette=couette_fit(setup, sampler, prof, walls) if f.wall_speed else None,
        poiseuille=poiseuille_fit(setup, sampler, prof) if f.g else None,
    )  # fmt: skip
