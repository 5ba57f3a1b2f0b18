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
  `checkpoint_every` steps and at the end, both in `out_dir` (or the checkpoint to
  `checkpoint_file`); `checkpoint_hooks` store the caller's running sums in `metadata` first,
  and the trajectory is fsynced before each checkpoint. The checkpoint replaced is kept as
  `<name>.prev.npz` (`io.save_checkpoint`).

A blow-up always ends in a `StabilityError`: also when the neighbour search meets a non-finite
position first, or particles that flew apart before any value turned non-finite (possible only
with the acoustic limit relaxed). `Simulation.from_checkpoint(path, ...)` restarts bit-for-bit
(from the previous checkpoint if the newest is unreadable, and with the trajectory cut back to
the checkpoint's step): extra forces and constraints are code, not data, so the caller passes
them again.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import files, io
from .binning import MAX_CELLS_PER_PARTICLE, BlownApart
from .cells import NonFinitePosition
from .checks import CODE_ACOUSTIC, QUANTITIES, StabilityError, check_state
from .integrate import Constraint, ExtraForce, VelocityVerlet
from .params import TABLE_IV, FluidParams, NeighbourParams, StabilityLimits
from .state import BODY, FLUID, WALL, ParticleState
from .walls import FROZEN, WallBoundary

__all__ = ["Simulation", "StabilityError", "Callback"]

Callback = tuple[int, Callable[["Simulation"], None]]
"""(every, fn): fn(sim) is called after each step whose number is a multiple of every."""


class Simulation:
    """An SDPD run: state + integrator + run loop (module docstring).

    state: the particles (advanced in place); params: the fluid (Table IV by default);
    seed: random pair forces; extra_forces / constraints: see `sdpd.integrate`;
    neighbour: Verlet skin; limits: stability limits; out_dir: where snapshots
    (`traj.xyz`) and checkpoints (`checkpoint.npz`) go (None: nowhere); snapshot_every,
    checkpoint_every: intervals in steps (0: never); snapshot_types: particle types written;
    named_species: snapshots name the types Fluid / Wall / Body for OVITO and ASE (`io.write_xyz`);
    checkpoint_file: where checkpoints go instead of out_dir/checkpoint.npz;
    metadata: JSON-serialisable dict stored in checkpoints; boundary: how wall particles enter
    the pair forces, see `sdpd.integrate.VelocityVerlet` (pass it again to `from_checkpoint`).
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
        boundary: WallBoundary = FROZEN,
        checkpoint_file: str | os.PathLike[str] | None = None,
        named_species: bool = False,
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
            neighbour=neighbour, boundary=boundary,
        )  # fmt: skip
        self.limits = limits or StabilityLimits()
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.snapshot_every = int(snapshot_every)
        self.checkpoint_every = int(checkpoint_every)
        self.snapshot_types = tuple(snapshot_types)
        self.named_species = bool(named_species)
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
        code, i, val = check_state(
            s.pos, s.vel, s.spin, s.force, s.torque, s.density, s.mass, s.ptype,
            p.p0 * p.nu / p.d0, p.d0, p.nu, p.dt / p.h, self.limits.acoustic,
        )  # fmt: skip
        if code >= 0:
            acoustic = code == CODE_ACOUSTIC
            q = "acoustic number (c_i + |v_i|) dt / h" if acoustic else QUANTITIES[code]
            if not acoustic:
                q = f"non-finite or invalid {q}"
            lim = self.limits.acoustic if acoustic else None
            raise StabilityError(
                s.step, int(i), q, float(val), lim, self.last_checkpoint, int(s.ptype[i])
            )
        self.max_acoustic = max(self.max_acoustic, float(val))
        return float(val)

    # ---- stepping -------------------------------------------------------------------------
    def step(self) -> None:
        """One velocity-Verlet step followed by the checks. A blow-up always ends in a
        StabilityError naming the last good checkpoint: also when the neighbour search meets
        a non-finite position first, or particles that flew apart (`cells.BlownApart`)."""
        try:
            self.integrator.step(self.state)
        except BlownApart as e:
            raise StabilityError(
                self.state.step, -1, "runaway positions: list cells per particle",
                e.cells_per_particle, float(MAX_CELLS_PER_PARTICLE), self.last_checkpoint,
            ) from e  # fmt: skip
        except NonFinitePosition as e:
            raise StabilityError(
                self.state.step, e.particle, "non-finite or invalid position",
                float(e.value[~np.isfinite(e.value)][0]), None, self.last_checkpoint,
                int(self.state.ptype[e.particle]),
            ) from e  # fmt: skip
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
        io.write_xyz(p, self.state, types=self.snapshot_types, named=self.named_species)

    def save_checkpoint(self, path: str | os.PathLike[str] | None = None) -> str:
        """Write a checkpoint atomically (default out_dir/checkpoint.npz); returns its path."""
        p = path if path is not None else self.checkpoint_path
        if p is None:
            raise ValueError("no path given and out_dir is None")
        for hook in self.checkpoint_hooks:
            hook(self)
        xyz = self.snapshot_path
        if xyz is not None and xyz.exists():
            files.fsync_file(xyz)  # the frames up to this checkpoint are on disk before it
        nl = self.integrator.nlist
        io.save_checkpoint(
            p, self.state, self.params, seed=self.seed, skin=self.integrator.neighbour.skin,
            metadata=self.metadata, list_pos=None if nl is None else nl.pos_at_build,
            max_acoustic=self.max_acoustic,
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
        """Restart from a checkpoint (seed, skin, params and the largest acoustic number so far
        from the file). kwargs go to __init__.

        If the newest checkpoint cannot be read, the previous one is used, with a warning
        naming the rejected file and why (`io.load_latest_checkpoint`). With out_dir, the
        trajectory there is cut back to the checkpoint's step (`io.truncate_xyz`): the frames
        after it are written again by the resumed run."""
        state, params, meta, path = io.load_latest_checkpoint(path)
        kwargs.setdefault("neighbour", NeighbourParams(skin=meta["skin"]))
        kwargs.setdefault("metadata", meta.get("metadata", {}))
        sim = cls(
            state, params, seed=meta["seed"], extra_forces=extra_forces,
            constraints=constraints, **kwargs,
        )  # fmt: skip
        if meta.get("list_pos") is not None:
            sim.integrator.restore_neighbours(state, meta["list_pos"])
        sim.max_acoustic = float(meta.get("max_acoustic", 0.0))  # 0 in checkpoints before it
        sim.last_checkpoint = str(path)
        sim.last_checkpoint_step = state.step
        xyz = sim.snapshot_path
        if xyz is not None and xyz.exists():
            io.truncate_xyz(xyz, state.step)
        return sim
