"""The run loop: progress, callbacks, snapshots, checkpoints and stability checks.

`Simulation` owns a `ParticleState` and a `VelocityVerlet` integrator. `run(n_steps, callbacks)`
advances it, and after every step

- checks that positions, velocities, spins, forces, torques and densities are finite, and that
  the local acoustic number (c_i + |v_i|) dt / h stays below `StabilityLimits.acoustic`, with the
  local sound speed c_i = sqrt(P_0 nu (d_i/d_0)^(nu-1) / (m_i d_0)). A failure raises
  `StabilityError` naming the step, the particle and the quantity; the last checkpoint written
  (which passed the checks) is left untouched. The viscous number (eta/rho_0) dt/h^2 is checked
  once, before the first step.
- calls each callback `(every, fn)` whose `every` divides the step number: `fn(sim)`;
- appends an extended-XYZ frame every `snapshot_every` steps and writes `checkpoint.npz` every
  `checkpoint_every` steps and at the end, both in `out_dir`.

`Simulation.from_checkpoint(path, ...)` restarts bit-for-bit: extra forces and constraints are
code, not data, so the caller passes them again.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit, prange

from . import io
from .integrate import Constraint, ExtraForce, VelocityVerlet
from .params import TABLE_IV, FluidParams, NeighbourParams, StabilityLimits
from .state import BODY, FLUID, PTYPE_NAMES, WALL, ParticleState
from .walls import NoSlipPlanes

__all__ = ["Simulation", "StabilityError", "Callback"]

Callback = tuple[int, Callable[["Simulation"], None]]
"""(every, fn): fn(sim) is called after each step whose number is a multiple of every."""

_QUANTITIES = ("position", "velocity", "spin", "force", "torque", "density")


class StabilityError(RuntimeError):
    """A value turned non-finite or a stability limit was broken.

    Attributes: step, particle (-1 if not particle-specific), quantity, value, limit,
    checkpoint (path of the last good checkpoint or None).
    """

    def __init__(
        self,
        step: int,
        particle: int,
        quantity: str,
        value: float,
        limit: float | None = None,
        checkpoint: str | None = None,
        ptype: int | None = None,
    ) -> None:
        self.step = step
        self.particle = particle
        self.quantity = quantity
        self.value = value
        self.limit = limit
        self.checkpoint = checkpoint
        who = f"particle {particle}" + (f" ({PTYPE_NAMES[ptype]})" if ptype is not None else "")
        if particle < 0:
            who = "the run"
        lim = f" > limit {limit:g}" if limit is not None else ""
        ck = f"; last good checkpoint: {checkpoint}" if checkpoint else "; no checkpoint written"
        super().__init__(f"step {step}: {who}: {quantity} = {value!r}{lim}{ck}")


_CHUNKS = 64  # fixed work split of the checks: the result never depends on the thread count


@njit(cache=True, parallel=True)
def _check(pos, vel, spin, force, torque, dens, mass, ptype, c2coef, d0, nu, dt_over_h, lim):  # type: ignore[no-untyped-def]
    """First non-finite value (code 0-5 = position .. density) or the largest acoustic number
    above lim (code 6). Returns (code, particle, value); code -1 if all is well.

    Fixed chunks of particles in parallel, then the chunks in order: the same answer as one
    loop over the particles (the first bad particle, the first of equal largest numbers)."""
    n = pos.shape[0]
    size = (n + _CHUNKS - 1) // _CHUNKS
    bad_code = np.full(_CHUNKS, -1, dtype=np.int64)
    bad_i = np.zeros(_CHUNKS, dtype=np.int64)
    bad_v = np.zeros(_CHUNKS)
    worst_i = np.full(_CHUNKS, -1, dtype=np.int64)
    worst_v = np.zeros(_CHUNKS)
    for b in prange(_CHUNKS):
        wv = 0.0
        for i in range(b * size, min(n, (b + 1) * size)):
            code = -1
            val = 0.0
            for c in range(3):
                if not math.isfinite(pos[i, c]):
                    code, val = 0, pos[i, c]
                elif not math.isfinite(vel[i, c]):
                    code, val = 1, vel[i, c]
                elif not math.isfinite(spin[i, c]):
                    code, val = 2, spin[i, c]
                elif not math.isfinite(force[i, c]):
                    code, val = 3, force[i, c]
                elif not math.isfinite(torque[i, c]):
                    code, val = 4, torque[i, c]
                if code >= 0:
                    break
            if code < 0 and not (math.isfinite(dens[i]) and dens[i] > 0.0):
                code, val = 5, dens[i]
            if code >= 0:
                bad_code[b] = code
                bad_i[b] = i
                bad_v[b] = val
                break
            if ptype[i] == 1:
                continue
            cs = math.sqrt(c2coef * (dens[i] / d0) ** (nu - 1.0) / mass[i])
            v = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
            a = (cs + v) * dt_over_h
            if a > wv:
                wv = a
                worst_i[b] = i
        worst_v[b] = wv
    for b in range(_CHUNKS):
        if bad_code[b] >= 0:
            return bad_code[b], bad_i[b], bad_v[b]
    worst = -1
    wv = 0.0
    for b in range(_CHUNKS):
        if worst_v[b] > wv:
            wv = worst_v[b]
            worst = worst_i[b]
    if wv > lim:
        return 6, worst, wv
    return -1, worst, wv


class Simulation:
    """An SDPD run: state + integrator + run loop (module docstring).

    state: the particles (advanced in place); params: the fluid (Table IV by default);
    seed: random pair forces; extra_forces / constraints: see `sdpd.integrate`;
    neighbour: Verlet skin; limits: stability limits; out_dir: where snapshots
    (`traj.xyz`) and checkpoints (`checkpoint.npz`) go (None: nowhere); snapshot_every,
    checkpoint_every: intervals in steps (0: never); snapshot_types: particle types written;
    metadata: JSON-serialisable dict stored in checkpoints; no_slip_walls: see
    `sdpd.integrate.VelocityVerlet` (pass it again to `from_checkpoint`).
    """

    def __init__(
        self,
        state: ParticleState,
        params: FluidParams = TABLE_IV,
        *,
        seed: int = 0,
        extra_forces: Sequence[ExtraForce] = (),
        constraints: Sequence[Constraint] = (),
        neighbour: NeighbourParams | None = None,
        limits: StabilityLimits | None = None,
        out_dir: str | os.PathLike[str] | None = None,
        snapshot_every: int = 0,
        checkpoint_every: int = 0,
        snapshot_types: tuple[int, ...] = (FLUID, WALL, BODY),
        metadata: dict[str, Any] | None = None,
        no_slip_walls: bool | NoSlipPlanes = False,
        checkpoint_file: str | os.PathLike[str] | None = None,
    ) -> None:
        if not isinstance(state, ParticleState):
            raise ValueError(f"state must be a ParticleState, got {type(state).__name__}")
        for name, v in (("snapshot_every", snapshot_every), ("checkpoint_every", checkpoint_every)):
            if not isinstance(v, (int, np.integer)) or v < 0:
                raise ValueError(f"{name} must be an int >= 0, got {v!r}")
        if (snapshot_every or (checkpoint_every and checkpoint_file is None)) and out_dir is None:
            raise ValueError(
                "out_dir is required when snapshot_every or checkpoint_every > 0 "
                "(or checkpoint_file, for checkpoints only)"
            )
        self.state = state
        self.params = params
        self.integrator = VelocityVerlet(
            params, seed=seed, extra_forces=extra_forces, constraints=constraints,
            neighbour=neighbour, no_slip_walls=no_slip_walls,
        )  # fmt: skip
        self.limits = limits or StabilityLimits()
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.snapshot_every = int(snapshot_every)
        self.checkpoint_every = int(checkpoint_every)
        self.snapshot_types = tuple(snapshot_types)
        self.metadata = dict(metadata or {})
        self.checkpoint_file = Path(checkpoint_file) if checkpoint_file is not None else None
        self.checkpoint_hooks: list[Callable[[Simulation], None]] = []
        """Called with the simulation right before each checkpoint is written (to store the
        caller's running sums in `metadata`)."""
        self.last_checkpoint: str | None = None
        self.last_checkpoint_step = -1
        self.max_acoustic = 0.0
        """Largest acoustic number (c_i + |v_i|) dt / h met so far."""

    # ---- properties -----------------------------------------------------------------------
    @property
    def seed(self) -> int:
        return self.integrator.seed

    @property
    def checkpoint_path(self) -> Path | None:
        """checkpoint_file, else out_dir/checkpoint.npz (None: no checkpoints)."""
        if self.checkpoint_file is not None:
            return self.checkpoint_file
        return None if self.out_dir is None else self.out_dir / "checkpoint.npz"

    @property
    def snapshot_path(self) -> Path | None:
        return None if self.out_dir is None else self.out_dir / "traj.xyz"

    # ---- checks ---------------------------------------------------------------------------
    def check_viscous(self) -> None:
        """Raise StabilityError if (eta/rho_0) dt / h^2 exceeds limits.viscous."""
        v = self.params.viscous_number
        if v > self.limits.viscous:
            raise StabilityError(
                self.state.step, -1, "viscous number (eta/rho0) dt/h^2", v,
                self.limits.viscous, self.last_checkpoint,
            )  # fmt: skip

    def check(self) -> float:
        """Check the current state (module docstring); returns the max acoustic number."""
        s, p = self.state, self.params
        code, i, val = _check(
            s.pos, s.vel, s.spin, s.force, s.torque, s.density, s.mass, s.ptype,
            p.p0 * p.nu / p.d0, p.d0, p.nu, p.dt / p.h, self.limits.acoustic,
        )  # fmt: skip
        if code >= 0:
            q = _QUANTITIES[code] if code < 6 else "acoustic number (c_i + |v_i|) dt / h"
            if code < 6:
                q = f"non-finite or invalid {q}"
            lim = self.limits.acoustic if code == 6 else None
            raise StabilityError(
                s.step, int(i), q, float(val), lim, self.last_checkpoint, int(s.ptype[i])
            )
        self.max_acoustic = max(self.max_acoustic, float(val))
        return float(val)

    # ---- stepping -------------------------------------------------------------------------
    def step(self) -> None:
        """One velocity-Verlet step followed by the checks."""
        self.integrator.step(self.state)
        self.check()

    def run(
        self,
        n_steps: int,
        callbacks: Sequence[Callback] = (),
        *,
        progress: bool = True,
        desc: str = "sdpd",
    ) -> ParticleState:
        """Advance n_steps steps (see module docstring); returns the state."""
        if not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise ValueError(f"n_steps must be an int >= 0, got {n_steps!r}")
        cbs = []
        for cb in callbacks:
            every, fn = cb
            if not isinstance(every, (int, np.integer)) or every < 1 or not callable(fn):
                raise ValueError(f"callbacks must be (every >= 1, callable) pairs, got {cb!r}")
            cbs.append((int(every), fn))
        self.check_viscous()
        if not self.state.forces_valid:
            self.integrator.compute_forces(self.state)
            self.check()
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=int(n_steps), desc=desc, unit="step", mininterval=2.0)
        t0 = time.perf_counter()
        try:
            for k in range(int(n_steps)):
                self.step()
                st = self.state.step
                for every, fn in cbs:
                    if st % every == 0:
                        fn(self)
                if self.snapshot_every and st % self.snapshot_every == 0:
                    self.write_snapshot()
                if self.checkpoint_every and st % self.checkpoint_every == 0:
                    self.save_checkpoint()
                if bar is not None:
                    bar.update(1)
                    if k % 50 == 0:
                        rate = self.state.n * (k + 1) / max(time.perf_counter() - t0, 1e-9)
                        bar.set_postfix(
                            t=f"{self.state.time:.3f}", pstep_s=f"{rate:.3g}",
                            acoustic=f"{self.max_acoustic:.3f}",
                        )  # fmt: skip
        finally:
            if bar is not None:
                bar.close()
        saved = self.last_checkpoint_step == self.state.step
        if self.checkpoint_every and self.checkpoint_path is not None and not saved:
            self.save_checkpoint()
        return self.state

    # ---- output ---------------------------------------------------------------------------
    def write_snapshot(self, path: str | os.PathLike[str] | None = None) -> None:
        """Append an extended-XYZ frame (default out_dir/traj.xyz)."""
        p = path if path is not None else self.snapshot_path
        if p is None:
            raise ValueError("no path given and out_dir is None")
        io.write_xyz(p, self.state, types=self.snapshot_types)

    def save_checkpoint(self, path: str | os.PathLike[str] | None = None) -> str:
        """Write a checkpoint atomically (default out_dir/checkpoint.npz); returns its path."""
        p = path if path is not None else self.checkpoint_path
        if p is None:
            raise ValueError("no path given and out_dir is None")
        for hook in self.checkpoint_hooks:
            hook(self)
        nl = self.integrator.nlist
        io.save_checkpoint(
            p, self.state, self.params, seed=self.seed, skin=self.integrator.neighbour.skin,
            metadata=self.metadata, list_pos=None if nl is None else nl.pos_at_build,
        )  # fmt: skip
        self.last_checkpoint = str(p)
        self.last_checkpoint_step = self.state.step
        return str(p)

    @classmethod
    def from_checkpoint(
        cls,
        path: str | os.PathLike[str],
        *,
        extra_forces: Sequence[ExtraForce] = (),
        constraints: Sequence[Constraint] = (),
        **kwargs: Any,
    ) -> Simulation:
        """Restart from a checkpoint (seed, skin, params from the file). kwargs go to __init__."""
        state, params, meta = io.load_checkpoint(path)
        kwargs.setdefault("neighbour", NeighbourParams(skin=meta["skin"]))
        kwargs.setdefault("metadata", meta.get("metadata", {}))
        sim = cls(
            state, params, seed=meta["seed"], extra_forces=extra_forces,
            constraints=constraints, **kwargs,
        )  # fmt: skip
        if meta.get("list_pos") is not None:
            sim.integrator.restore_neighbours(state, meta["list_pos"])
        sim.last_checkpoint = str(path)
        sim.last_checkpoint_step = state.step
        return sim
