"""Flow between two frozen walls: Couette flow (viscosity from the wall stress) and Poiseuille
flow (the parabolic profile), in three steps with typed results.

1. Set-up (`setup_channel`): a `ChannelFlow` (the validated arguments) and the fluid parameters
   give a walled channel (`systems.channel`), its reflecting planes, its body force, the melt of
   the starting lattice and the `Simulation`; or, when the checkpoint file exists, the same
   from the checkpoint, refused unless it was written with the same arguments.
2. Sampling (`ChannelSampler`): callbacks of the run that average the velocity profile, the
   wall pair forces, the wall impulses and the stress inside the fluid over the last n_avg
   steps. Its running sums are part of every checkpoint the solver writes
   (`Simulation.checkpoint_hooks`), so a resumed run ends with the uninterrupted run's result.
3. Analyses (`analyse_channel`): the averaged profile (`ChannelProfile`), the wall forces
   (`WallForces`), and the Couette (`CouetteFit`) and Poiseuille (`PoiseuilleFit`) measurements,
   collected in a `ChannelResult` whose `to_dict` is the JSON record of the run.

`run_channel` does all three and returns that record.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import stress
from ..body_forces import ConstantBodyForce
from ..io import checkpoint_exists
from ..params import FluidParams
from ..profiles import check_averaging, velocity_profile
from ..simulation import Simulation
from ..state import FLUID, WALL
from ..systems import channel, check_melt, is_finite_number, melt
from ..walls import NoSlipPlanes, ReflectingWalls, check_ratio_max, no_slip_rule
from .channel_analysis import (
    ChannelProfile,
    ChannelResult,
    CouetteFit,
    PoiseuilleFit,
    WallForces,
    analyse_channel,
)

__all__ = [
    "ChannelFlow",
    "ChannelSetup",
    "ChannelSampler",
    "ChannelProfile",
    "WallForces",
    "CouetteFit",
    "PoiseuilleFit",
    "ChannelResult",
    "setup_channel",
    "analyse_channel",
    "channel_flow",
    "run_channel",
]

METADATA_KEY = "run_channel"
"""Key of the channel run's record (arguments and running sums) in the checkpoint metadata."""


@dataclass(frozen=True)
class ChannelFlow:
    """What a channel run does (SDPD units). `check(params)` validates it against the fluid."""

    length: tuple[float, float] = (4.0, 4.0)
    """(L_x, L_y), the periodic lengths of the channel."""
    gap: float = 8.0
    """H, the fluid's thickness between the wall surfaces z = 0 and z = H."""
    wall_speed: float = 0.0
    """Couette flow: the walls move along x at -wall_speed (lower) and +wall_speed (upper)."""
    g: float = 0.0
    """Poiseuille flow: the acceleration along x driving the fluid."""
    n_steps: int = 6000
    """Steps of the run (after the melt)."""
    n_avg: int = 2000
    """The last n_avg steps are averaged."""
    sample_every: int = 10
    """Steps between profile samples."""
    nbins: int = 16
    """Bins of the velocity profile across the gap."""
    seed: int = 0
    """Seed of the lattice jitter and the random pair forces."""
    no_slip: bool = True
    """Wall velocities in the pair forces from the flow (`walls.no_slip_rule`)."""
    wall_rule: str = "mirror"
    """"mirror" (2 u_w - <v>) or "extrapolated" (linear through the wall planes)."""
    wall_ratio_max: float = 4.0
    """Cap of the extrapolation factor ("extrapolated" only)."""
    wall_thickness: float | None = None
    """Thickness of each wall slab (None: r_c)."""
    reflection: str = "bounce-back"
    """How the wall planes turn back fluid particles (`walls.ReflectingWalls` mode)."""
    jitter: float = 0.5
    """Jitter of the starting lattice, in lattice spacings."""
    melt_steps: int = 0
    """Steps at melt_kbt that melt the starting lattice first (`systems.melt`)."""
    melt_kbt: float = 1.0
    """k_B T of the melt."""

    def check(self, params: FluidParams) -> bool | NoSlipPlanes:
        """Refuse bad values (ValueError naming the field); returns the no-slip rule."""
        check_averaging(self.n_steps, self.n_avg, self.sample_every)
        check_ratio_max("wall_ratio_max", self.wall_ratio_max)
        rule = no_slip_rule(self.no_slip, self.wall_rule, 0.0, float(self.gap), self.wall_ratio_max)
        if self.reflection not in ReflectingWalls.MODES:
            raise ValueError(
                f"reflection must be one of {ReflectingWalls.MODES}, got {self.reflection!r}"
            )
        t = self.wall_thickness
        if t is not None and not (is_finite_number(t) and t >= params.rc):
            raise ValueError(
                f"wall_thickness must be None or a finite number >= rc={params.rc}, got {t!r}"
            )
        check_melt(self.melt_steps, self.melt_kbt)
        if not (is_finite_number(self.jitter) and 0.0 <= self.jitter <= 1.0):
            raise ValueError(
                f"jitter must be a number in [0, 1] (lattice spacings), got {self.jitter!r}"
            )
        return rule

    def record(self, params: FluidParams) -> dict[str, Any]:
        """The arguments as stored in a checkpoint (a resumed run must match them)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "length"}
        return {"length": list(self.length), **out, "params": asdict(params)}

    def walls(self, z0: float, z1: float) -> ReflectingWalls:
        """Fresh reflecting planes at the wall surfaces, moving with the walls."""
        v = self.wall_speed
        return ReflectingWalls(2, z0, z1, (-v, 0.0, 0.0), (v, 0.0, 0.0), mode=self.reflection)


@dataclass
class ChannelSetup:
    """A built (or resumed) channel run: the simulation, its walls and the particle sets."""

    flow: ChannelFlow
    params: FluidParams
    sim: Simulation
    walls: ReflectingWalls
    z0: float
    z1: float
    n_particles: int
    fluid: NDArray[np.bool_]
    upper: NDArray[np.bool_]
    """Wall particles of the upper wall."""
    lower: NDArray[np.bool_]
    """Wall particles of the lower wall."""
    resumed: dict[str, Any]
    """The running sums of a resumed run ({} for a fresh one)."""


def setup_channel(
    params: FluidParams,
    flow: ChannelFlow,
    *,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
    progress: bool = False,
) -> ChannelSetup:
    """Build the channel run of `flow`, or resume it from `checkpoint` if that file exists."""
    rule = flow.check(params)
    st, (z0, z1) = channel(flow.length, flow.gap, params, wall_thickness=flow.wall_thickness,
                           wall_velocity=(-flow.wall_speed, flow.wall_speed), kbt=params.kbt,
                           jitter=flow.jitter, seed=flow.seed)  # fmt: skip
    walls = flow.walls(z0, z1)
    extra = [ConstantBodyForce(st.mass, st.ptype, (flow.g, 0.0, 0.0))] if flow.g else []
    kw: dict[str, Any] = {
        "extra_forces": extra, "constraints": [walls], "no_slip_walls": rule,
        "checkpoint_file": checkpoint, "checkpoint_every": checkpoint_every,
    }  # fmt: skip
    resumed: dict[str, Any] = {}
    if checkpoint is not None and checkpoint_exists(checkpoint):
        sim = Simulation.from_checkpoint(checkpoint, **kw)
        resumed = dict(sim.metadata.get(METADATA_KEY, {}))
        if resumed.get("call") != json.loads(json.dumps(flow.record(params))):
            raise ValueError(
                f"checkpoint {str(checkpoint)!r} was written by run_channel with other arguments "
                f"({resumed.get('call')!r}); remove it or use another path"
            )
        walls.impulse_lo[:] = resumed["impulse_lo"]
        walls.impulse_hi[:] = resumed["impulse_hi"]
        sim.max_acoustic = float(resumed["max_acoustic"])
    else:
        if flow.melt_steps:
            st = melt(st, params, n_steps=flow.melt_steps, kbt=flow.melt_kbt, seed=flow.seed,
                      constraints_factory=lambda: [flow.walls(z0, z1)], no_slip_walls=rule,
                      progress=progress)  # fmt: skip
        sim = Simulation(st, params, seed=flow.seed, **kw)
    mid = 0.5 * (z0 + z1)
    return ChannelSetup(
        flow=flow, params=params, sim=sim, walls=walls, z0=z0, z1=z1, n_particles=st.n,
        fluid=st.ptype == FLUID, upper=(st.ptype == WALL) & (st.pos[:, 2] > mid),
        lower=(st.ptype == WALL) & (st.pos[:, 2] < mid), resumed=resumed,
    )  # fmt: skip


class ChannelSampler:
    """The averaging callbacks of a channel run and their running sums (restartable).

    Over the last n_avg steps: every step the x-forces on the (upper, lower) wall particles are
    summed, and every sample_every steps their mean goes into `fw` (the random pair forces are
    white noise of several times the mean per step, so instantaneous samples would be far
    noisier), the binned profile into `us`, `cs`, and (Couette, every 5 samples and at the end)
    the stress of the middle half of the gap by force part into `parts`. Poiseuille: the mean
    velocity of the middle quarter every 5 samples over the whole run into `centre`. `imp0`:
    the wall impulses and time at the start of the window.
    """

    def __init__(self, setup: ChannelSetup) -> None:
        self.setup = setup
        acc = setup.resumed
        self.us: list[NDArray[np.float64]] = [np.array(u) for u in acc.get("us", [])]
        self.cs: list[NDArray[np.int64]] = [np.array(c) for c in acc.get("cs", [])]
        self.fw: list[tuple[float, ...]] = [tuple(f) for f in acc.get("fw", [])]
        self.fsum: list[Any] = list(acc.get("fsum", [0.0, 0.0, 0]))
        self.imp0: dict[str, Any] = {
            k: v if k == "t" else np.array(v) for k, v in acc.get("imp0", {}).items()
        }
        self.parts: list[dict[str, float]] = list(acc.get("parts", []))
        self.centre: list[tuple[float, ...]] = [tuple(c) for c in acc.get("centre", [])]

    def callbacks(self) -> list[tuple[int, Any]]:
        """The (every, fn) callbacks of `Simulation.run`."""
        return [(1, self.wall_forces), (self.setup.flow.sample_every, self.sample)]

    def wall_forces(self, s: Simulation) -> None:
        f = self.setup.flow
        if s.state.step > f.n_steps - f.n_avg:
            self.fsum[0] += float(s.state.force[self.setup.upper, 0].sum())
            self.fsum[1] += float(s.state.force[self.setup.lower, 0].sum())
            self.fsum[2] += 1

    def sample(self, s: Simulation) -> None:
        su, f, st = self.setup, self.setup.flow, s.state
        if f.g and st.step % (5 * f.sample_every) == 0:
            mid = su.fluid & (np.abs(st.pos[:, 2] - 0.5 * (su.z0 + su.z1)) < 0.125 * f.gap)
            self.centre.append((float(st.time), float(st.vel[mid, 0].mean())))
        if st.step == f.n_steps - f.n_avg:
            self.imp0.update(t=st.time, lo=su.walls.impulse_lo.copy(),
                             hi=su.walls.impulse_hi.copy())  # fmt: skip
        if st.step > f.n_steps - f.n_avg:
            _, u, c = velocity_profile(st, lo=su.z0, hi=su.z1, nbins=f.nbins)
            self.us.append(u)
            self.cs.append(c)
            self.fw.append((self.fsum[0] / self.fsum[2], self.fsum[1] / self.fsum[2]))
            self.fsum[:] = [0.0, 0.0, 0]
            if f.wall_speed and (st.step % (5 * f.sample_every) == 0 or st.step == f.n_steps):
                sig = stress.shear_stress(st, su.params, axis=2, lo=su.z0 + 0.25 * f.gap,
                                          hi=su.z1 - 0.25 * f.gap)  # fmt: skip
                self.parts.append({k: float(v[2, 0]) for k, v in sig.items()})

    def record(self, s: Simulation) -> None:
        """Store the arguments and running sums in the simulation's metadata (a checkpoint
        hook: called right before each checkpoint is written)."""
        su = self.setup
        s.metadata = {**s.metadata, METADATA_KEY: {
            "call": su.flow.record(su.params), "us": [u.tolist() for u in self.us],
            "cs": [c.tolist() for c in self.cs], "fw": self.fw, "fsum": self.fsum,
            "parts": self.parts, "centre": self.centre,
            "imp0": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                     for k, v in self.imp0.items()},
            "impulse_lo": su.walls.impulse_lo.tolist(), "impulse_hi": su.walls.impulse_hi.tolist(),
            "max_acoustic": s.max_acoustic,
        }}  # fmt: skip


def channel_flow(
    params: FluidParams,
    flow: ChannelFlow,
    *,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
    progress: bool = False,
) -> ChannelResult:
    """Set up (or resume), run and analyse one channel flow; returns the typed result.

    checkpoint, checkpoint_every: every checkpoint_every steps the solver writes the particles
    and the sampler's running sums to the checkpoint file (and keeps the previous one); if the
    file exists the run resumes from it (refused unless written with the same arguments) and
    ends with the result the uninterrupted run gives. A finished run is saved there too, so a
    second call returns the same result without stepping.
    """
    if not isinstance(checkpoint_every, int) or checkpoint_every < 0:
        raise ValueError(f"checkpoint_every must be an int >= 0, got {checkpoint_every!r}")
    if checkpoint_every and checkpoint is None:
        raise ValueError("checkpoint (a file path) is required when checkpoint_every > 0")
    setup = setup_channel(params, flow, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                          progress=progress)  # fmt: skip
    sampler = ChannelSampler(setup)
    sim = setup.sim
    sim.checkpoint_hooks.append(sampler.record)
    sim.run(flow.n_steps - sim.state.step, callbacks=sampler.callbacks(), progress=progress,
            desc="channel")  # fmt: skip
    if checkpoint is not None and not checkpoint_every:
        sim.save_checkpoint()  # the finished run, for a second call
    return analyse_channel(setup, sampler)


def run_channel(
    params: FluidParams,
    flow: ChannelFlow | None = None,
    *,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
    progress: bool = False,
    **fields_: Any,
) -> dict[str, object]:
    """`channel_flow` as a JSON-ready dict (`ChannelResult.to_dict`).

    The flow is `flow`, or a `ChannelFlow` of the keyword arguments (`run_channel(params,
    gap=6.0, wall_speed=0.5)`): wall_speed > 0 gives Couette flow, g > 0 Poiseuille flow
    (`ChannelFlow` documents every field).
    """
    if flow is None:
        names = {f.name for f in fields(ChannelFlow)}
        unknown = sorted(set(fields_) - names)
        if unknown:
            raise ValueError(f"unknown run_channel arguments {unknown}; ChannelFlow has {names}")
        flow = ChannelFlow(**fields_)
    elif fields_:
        raise ValueError(f"pass either flow or its fields, not both (got {sorted(fields_)})")
    return channel_flow(params, flow, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                        progress=progress).to_dict()  # fmt: skip
