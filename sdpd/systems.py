"""Particle systems: lattices, periodic boxes, walled channels, droplets, and the melt.

All builders return a `ParticleState` with particle mass and inertia from `FluidParams`, place
particles on a simple cubic lattice of spacing close to d0^(-1/3), optionally jittered, and
draw Maxwell-Boltzmann velocities and spins at a given k_B T (zero total momentum). `melt`
runs a lattice start hot so that it forgets its lattice planes; `layer_order` measures how much
of them is left.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .io import checkpoint_exists
from .params import FluidParams
from .simulation import Simulation
from .state import FLUID, WALL, ParticleState
from .walls import FROZEN, WallBoundary

__all__ = [
    "lattice",
    "lattice_spacing",
    "maxwell_boltzmann",
    "melt",
    "layer_order",
    "periodic_box",
    "channel",
    "droplet",
    "is_finite_number",
    "check_melt",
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
    boundary: WallBoundary = FROZEN,
    extra_forces: tuple[Any, ...] = (),
    progress: bool = False,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 500,
    metadata: dict[str, Any] | None = None,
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
    extra_forces: forces that act during the melt too (a robot's bonds, so that it holds its
    shape while the fluid around it melts).
    checkpoint: a file the melt checkpoints to every checkpoint_every steps and at its end
    (None: none). If it exists, the melt resumes from it, bit for bit, and a finished melt is
    not run again; metadata (JSON-serialisable) and the melt's n_steps, kbt and seed must be
    those stored, else ValueError naming the file.
    """
    check_melt(n_steps, kbt, ("n_steps", "kbt"))
    if n_steps == 0:
        return state
    if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) \
            or checkpoint_every < 1:  # fmt: skip
        raise ValueError(f"checkpoint_every must be an int >= 1, got {checkpoint_every!r}")
    key = {"melt": {"n_steps": n_steps, "kbt": float(kbt), "seed": seed, "n": state.n},
           **(metadata or {})}  # fmt: skip
    cons = list(constraints_factory()) if constraints_factory is not None else []
    sim_kw: dict[str, Any] = dict(constraints=cons, boundary=boundary,
                                  extra_forces=list(extra_forces))  # fmt: skip
    if checkpoint is not None:
        sim_kw.update(checkpoint_file=checkpoint, checkpoint_every=checkpoint_every)
    if checkpoint is not None and checkpoint_exists(checkpoint):
        sim = Simulation.from_checkpoint(checkpoint, **sim_kw)
        if sim.metadata != json.loads(json.dumps(key)) or sim.state.step > n_steps:
            raise ValueError(
                f"{os.fspath(checkpoint)}: the melt checkpoint belongs to another "
                "configuration; remove it or use a new folder"
            )
    else:
        sim = Simulation(state, params.replace(kbt=float(kbt)), seed=seed + 7919,
                         metadata=key, **sim_kw)  # fmt: skip
    sim.run(n_steps - sim.state.step, progress=progress, desc="melt")
    if sim.state is not state:  # resumed: the caller's state is the one melted, in place
        state.assign(sim.state)
    st = state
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


def is_finite_number(x: object) -> bool:
    """x is a finite int or float (bools and strings are not)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_melt(
    melt_steps: object, melt_kbt: object, names: tuple[str, str] = ("melt_steps", "melt_kbt")
) -> None:
    if not isinstance(melt_steps, int) or isinstance(melt_steps, bool) or melt_steps < 0:
        raise ValueError(f"{names[0]} must be an int >= 0, got {melt_steps!r}")
    if not (is_finite_number(melt_kbt) and melt_kbt > 0):  # type: ignore[operator]
        raise ValueError(f"{names[1]} must be a finite number > 0, got {melt_kbt!r}")
