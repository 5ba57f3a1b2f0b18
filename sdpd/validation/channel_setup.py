"""The set-up of a flow between two frozen walls (`sdpd.validation.channel`): what a run does
(`ChannelFlow`, validated against the fluid), and the built or resumed run (`ChannelSetup`,
`setup_channel`): a walled channel (`systems.channel`), its reflecting planes, its body force,
the melt of the starting lattice and the `Simulation`; or, when the checkpoint file exists, the
same from the checkpoint, refused unless it was written with the same arguments.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..body_forces import ConstantBodyForce
from ..io import checkpoint_exists
from ..params import FluidParams
from ..profiles import check_averaging
from ..simulation import Simulation
from ..state import FLUID, WALL
from ..systems import channel, check_melt, is_finite_number, melt
from ..walls import ReflectingWalls, WallBoundary, check_ratio_max, no_slip_rule

__all__ = ["METADATA_KEY", "ChannelFlow", "ChannelSetup", "setup_channel"]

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

    def check(self, params: FluidParams) -> WallBoundary:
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
        "extra_forces": extra, "constraints": [walls], "boundary": rule,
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
    else:
        if flow.melt_steps:
            st = melt(st, params, n_steps=flow.melt_steps, kbt=flow.melt_kbt, seed=flow.seed,
                      constraints_factory=lambda: [flow.walls(z0, z1)], boundary=rule,
                      progress=progress)  # fmt: skip
        sim = Simulation(st, params, seed=flow.seed, **kw)
    mid = 0.5 * (z0 + z1)
    return ChannelSetup(
        flow=flow, params=params, sim=sim, walls=walls, z0=z0, z1=z1, n_particles=st.n,
        fluid=st.ptype == FLUID, upper=(st.ptype == WALL) & (st.pos[:, 2] > mid),
        lower=(st.ptype == WALL) & (st.pos[:, 2] < mid), resumed=resumed,
    )  # fmt: skip
