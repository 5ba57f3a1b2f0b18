"""Flow between two frozen walls: Couette flow (viscosity from the wall stress) and Poiseuille
flow (the parabolic profile), in three steps with typed results.

1. Set-up (`channel_setup`): a `ChannelFlow` (the validated arguments) and the fluid parameters
   give a walled channel, its reflecting planes, its body force, the melt of the starting
   lattice and the `Simulation` (`setup_channel`), or the same resumed from a checkpoint.
2. Sampling (`channel_sampling`): the callbacks of the run (`ChannelSampler`) that average the
   velocity profile, the wall pair forces, the wall impulses and the stress inside the fluid
   over the last n_avg steps; their running sums are part of every checkpoint.
3. Analyses (`channel_analysis`): the averaged profile (`ChannelProfile`), the wall forces
   (`WallForces`), and the Couette (`CouetteFit`) and Poiseuille (`PoiseuilleFit`) measurements,
   collected in a `ChannelResult` whose `to_dict` is the JSON record of the run.

`channel_flow` and `run_channel` (here) do all three; every name above imports from here.
"""

from __future__ import annotations

import os
from dataclasses import fields
from typing import Any

from ..params import FluidParams
from .channel_analysis import (
    ChannelProfile,
    ChannelResult,
    CouetteFit,
    PoiseuilleFit,
    WallForces,
    analyse_channel,
)
from .channel_sampling import ChannelSampler
from .channel_setup import ChannelFlow, ChannelSetup, setup_channel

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
