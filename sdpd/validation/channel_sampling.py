"""The sampling of a channel run (`sdpd.validation.channel`): `ChannelSampler`, the callbacks
that average the velocity profile, the wall pair forces, the wall impulses and the stress inside
the fluid over the last n_avg steps. Its running sums are part of every checkpoint the solver
writes (`Simulation.checkpoint_hooks`), so a resumed run ends with the uninterrupted run's
result.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import stress
from ..profiles import velocity_profile
from ..simulation import Simulation
from .channel_setup import METADATA_KEY, ChannelSetup

__all__ = ["ChannelSampler"]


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
        }}  # fmt: skip
