"""Swimming runs of the microrobot in SDPD fluid, in bulk and near a wall (Figs. 2, 3).

A run places the straight robot (head towards -x, Appendix) in a periodic box filled with SDPD
fluid on a cubic lattice at number density ``d0`` (fluid removed inside the head, the flagellum
bundle and around every robot particle), optionally above a frozen wall slab at the bottom of the
box, ramps in the actuation (Eq. 1) and records, a fixed number of times per beat, the robot's
centre of mass, the rotation of its head (Kabsch fit of the head particles) and the flagellum's
centreline. ``sdpd.analysis`` turns these into per-beat speed, curvature and torsion and their
mean and standard error after the start-up transient.

Sizes, resolutions and run lengths are presets (`sdpd.swim_presets`, re-exported here: `PRESETS`,
`SwimPreset`, `steps_per_beat`, `with_`); a run resolves its `sdpd.robot.BeatSchedule` once
(`SwimPreset.schedule(omega)`) and builds and samples from it. The normal-drag calibration is
`sdpd.drag`.
Runs checkpoint into their directory and resume from it, the fluid's melt included
(`melt_checkpoint.npz`), so a long table can be built across several invocations.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import analysis
from .gait_table import GaitRow
from .hold import Hold
from .io import checkpoint_exists
from .params import FluidParams, StabilityLimits
from .robot import BeatSchedule, Robot, build_robot
from .simulation import Simulation
from .state import BODY, FLUID, WALL, ParticleState
from .swim_presets import (
    MELT_STEPS,
    PRESETS,
    SwimPreset,
    recorded_preset,
    resolve,
    steps_per_beat,
    with_,
)
from .swim_result import SwimResult, load_result
from .systems import layer_order, melt
from .walls import ReflectingWalls

__all__ = [
    "MELT_STEPS",
    "SwimPreset",
    "PRESETS",
    "System",
    "build_system",
    "fluid_layer_order",
    "melt_start",
    "steps_per_beat",
    "run_swim",
    "SwimResult",
    "load_result",
    "result_to_row",
    "with_",
]


@dataclass
class System:
    """A built SDPD system: particle state, fluid parameters, the robot and the constraints."""

    state: ParticleState
    fluid: FluidParams
    robot: Robot
    constraints: list[Any]
    wall: bool
    wall_top: float
    """z of the wall surface (0 in bulk runs)."""

    @property
    def hold(self) -> Hold | None:
        """The constraint that holds the robot (preset.held), or None."""
        return next((c for c in self.constraints if isinstance(c, Hold)), None)


def _n_planes(length: NDArray | float, spacing: float) -> NDArray:
    """How many lattice planes `_lattice` lays along an edge of that length (at least one)."""
    return np.maximum(1, np.round(np.asarray(length) / spacing).astype(int))


def _lattice(lo: NDArray, hi: NDArray, spacing: float) -> NDArray[np.float64]:
    n = _n_planes(hi - lo, spacing)
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * (hi[k] - lo[k]) / n[k] for k in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def build_system(
    preset: SwimPreset,
    beat: BeatSchedule,
    wall: bool = False,
    seed: int = 0,
    head: bool = True,
    dt: float | None = None,
    straight: bool = False,
) -> System:
    """Fluid + robot (+ wall) for one run on the beat schedule `beat` (module docstring): the
    robot beats at beat.omega, the fluid steps by beat.dt (or by dt when given).

    head=False: a straight, unactuated flagellum alone (the normal-drag calibration);
    straight=True: the whole robot, its flagellum straight and unactuated (its drag test)."""
    if not isinstance(beat, BeatSchedule):
        raise ValueError(
            f"beat must be a BeatSchedule (preset.schedule(omega)), got {type(beat).__name__}"
        )
    box = np.asarray(preset.box, dtype=np.float64)
    spacing = preset.d0 ** (-1 / 3)
    fluid = preset.fluid(beat.dt if dt is None else dt)
    rp = preset.robot_params(beat.omega)
    if straight or not head:
        rp = rp.with_(amplitude=0.0, b1=0.0, b2=0.0)
    length = 2 * rp.head_radius + rp.n_segments * rp.l_b
    if length + 2.0 > box[0]:
        raise ValueError(
            f"preset {preset.name}: box L_x={box[0]} is too short for the robot ({length:.2f} + 2)"
        )
    wall_top = preset.wall_thickness if wall else 0.0
    z_axis = wall_top + preset.wall_distance if wall else 0.5 * box[2]
    center = np.array([0.5 * box[0] - 0.5 * length + rp.head_radius, 0.5 * box[1], z_axis])
    robot = build_robot(rp, center=center)
    if not head:
        robot = robot.without_head()
    rng = np.random.default_rng(seed)

    lo = np.array([0.0, 0.0, wall_top])
    pts = _lattice(lo, box, spacing)
    pts += 0.01 * spacing * rng.standard_normal(pts.shape)
    keep = np.ones(len(pts), dtype=bool)
    rel = pts - center
    if head:
        keep &= np.linalg.norm(rel, axis=1) > rp.head_radius + 0.5 * spacing
    x0 = rp.head_radius
    x1 = x0 + rp.n_segments * rp.l_b
    inside_x = (rel[:, 0] >= x0 - 0.5 * spacing) & (rel[:, 0] <= x1 + 0.5 * spacing)
    hull = np.abs(rel[:, 1]) + np.abs(rel[:, 2]) <= 0.5 * rp.filament_spacing + 0.5 * spacing
    keep &= ~(inside_x & hull)
    d = np.linalg.norm(pts[keep, None, :] - robot.positions[None, :, :], axis=-1).min(axis=1)
    idx = np.flatnonzero(keep)
    keep[idx[d < 0.8 * spacing]] = False
    fluid_pos = pts[keep]

    parts = [fluid_pos, robot.positions]
    types = [np.full(len(fluid_pos), FLUID), np.full(robot.n_particles, BODY)]
    if wall:
        wall_pos = _lattice(np.zeros(3), np.array([box[0], box[1], wall_top]), spacing)
        parts.append(wall_pos)
        types.append(np.full(len(wall_pos), WALL))
    pos = np.concatenate(parts)
    ptype = np.concatenate(types).astype(np.int64)
    state = ParticleState.from_positions(
        pos, box, (True, True, True), ptype=ptype, mass=fluid.mass, inertia=fluid.inertia
    )
    robot.place(offset=len(fluid_pos))
    if not preset.robot_pairs:  # no SDPD pair forces among the robot's own particles
        state.group[robot.offset : robot.offset + robot.n_particles] = 1
    constraints: list[Any] = []
    if wall:
        constraints.append(ReflectingWalls(axis=2, lo=wall_top, hi=float(box[2])))
    if preset.held:
        if wall:
            raise ValueError(f"preset {preset.name}: held=True is for bulk runs (wall=False)")
        robot_rows = slice(robot.offset, robot.offset + robot.n_particles)
        constraints.append(Hold(robot_rows, np.flatnonzero(ptype == FLUID),
                                robot.positions.mean(axis=0)))  # fmt: skip
    return System(state, fluid, robot, constraints, wall, wall_top)


class _Recorder:
    """Callback that samples the robot; restartable from a saved SwimResult."""

    def __init__(self, system: System, meta: dict[str, Any], head_ref: NDArray) -> None:
        self.sys = system
        self.meta = meta
        self.head_ref = head_ref
        self.rows: dict[str, list[Any]] = {k: [] for k in ("t", "com", "rot", "cl", "h")}
        self.impulse: list[list[float]] = []
        """With a held robot: the hold's running impulse at each sample (SwimResult.thrust)."""

    def __call__(self, sim: Simulation) -> None:
        r = self.sys.robot
        pos = sim.state.pos[r.offset : r.offset + r.n_particles]
        head = pos[r.head]
        R, _ = analysis.kabsch(self.head_ref, head - head.mean(axis=0))
        com = pos.mean(axis=0)
        self.rows["t"].append(sim.state.time)
        self.rows["com"].append(com)
        self.rows["rot"].append(R)
        self.rows["cl"].append(pos[r.sections].mean(axis=1))
        self.rows["h"].append(com[2] - self.sys.wall_top if self.sys.wall else math.nan)
        if self.sys.hold is not None:
            self.impulse.append(self.sys.hold.impulse.tolist())

    def result(self) -> SwimResult:
        meta = dict(self.meta)
        if self.sys.hold is not None:
            meta["hold_impulse"] = list(self.impulse)
        return SwimResult(
            np.asarray(self.rows["t"], dtype=np.float64),
            np.asarray(self.rows["com"], dtype=np.float64).reshape(-1, 3),
            np.asarray(self.rows["rot"], dtype=np.float64).reshape(-1, 3, 3),
            np.asarray(self.rows["cl"], dtype=np.float64).reshape(len(self.rows["t"]), -1, 3),
            np.asarray(self.rows["h"], dtype=np.float64),
            meta,
        )

    def load(self, res: SwimResult, t_max: float) -> None:
        keep = res.t <= t_max + 1e-9
        self.rows = {
            "t": list(res.t[keep]),
            "com": list(res.com[keep]),
            "rot": list(res.rot[keep]),
            "cl": list(res.centerline[keep]),
            "h": list(res.height[keep]),
        }
        if self.sys.hold is not None:  # the hold's running impulse, as at the checkpoint
            self.impulse = list(res.meta["hold_impulse"][: len(self.rows["t"])])
            self.sys.hold.impulse[:] = self.impulse[-1]


def run_swim(
    preset: SwimPreset | str,
    omega: float,
    wall: bool = False,
    out_dir: str | os.PathLike[str] | None = None,
    seed: int = 0,
    checkpoint_beats: float = 0.5,
    progress: bool = True,
    max_beats: int | None = None,
    snapshot_every: int = 0,
) -> SwimResult:
    """Run (or resume) one swimming simulation; returns its samples.

    out_dir: where checkpoint.npz and result.npz go (resumed from if present, same config);
    checkpoint_beats: checkpoint interval in beats; max_beats: stop after this many beats in this
    invocation (to build a long run across several invocations); snapshot_every: steps between
    extended-XYZ frames of robot and fluid in out_dir/traj.xyz (types named for OVITO and ASE,
    `io.write_xyz(named=True)`; a resumed run cuts it back to its checkpoint), 0: none.
    """
    if not isinstance(snapshot_every, int) or snapshot_every < 0:
        raise ValueError(f"snapshot_every must be an int >= 0 steps, got {snapshot_every!r}")
    if snapshot_every and out_dir is None:
        raise ValueError("snapshot_every > 0 needs out_dir (the trajectory goes there)")
    preset = resolve(preset)
    beat = preset.schedule(omega)
    n_beat = beat.steps_per_beat
    sample_every = beat.sample_every
    system = build_system(preset, beat, wall=wall, seed=seed)
    meta = _run_meta(preset, beat, wall, seed, system)
    r = system.robot
    head0 = system.state.pos[r.offset + r.head]
    rec = _Recorder(system, meta, head0 - head0.mean(axis=0))
    out = Path(out_dir) if out_dir is not None else None
    ckpt_every = max(
        sample_every, int(round(checkpoint_beats * n_beat / sample_every)) * sample_every
    )
    sim = _open_simulation(system, meta, rec, out, ckpt_every, seed, snapshot_every)
    target = beat.total_steps
    remaining = target - sim.state.step
    if max_beats is not None:
        remaining = min(remaining, max_beats * n_beat)

    def save(s: Simulation) -> None:
        if out is not None:
            rec.result().save(out / "result.npz")

    callbacks = [(sample_every, rec)]
    if out is not None:
        callbacks.append((ckpt_every, save))
    if remaining > 0:
        sim.run(
            int(remaining), callbacks, progress=progress,
            desc=f"{preset.name} omega={beat.omega} {'wall' if wall else 'bulk'}",
        )  # fmt: skip
    res = rec.result()
    res.meta["complete"] = bool(sim.state.step >= target)
    res.meta["max_acoustic"] = sim.max_acoustic
    if out is not None:
        res.save(out / "result.npz")
    return res


def _run_meta(
    preset: SwimPreset, beat: BeatSchedule, wall: bool, seed: int, system: System
) -> dict[str, Any]:
    """What a run records about itself (SwimResult.meta)."""
    return {
        "omega": beat.omega,
        "wall": wall,
        "preset": preset.to_dict(),
        "seed": seed,
        "dt": beat.dt,
        "steps_per_beat": beat.steps_per_beat,
        "skip_beats": beat.skip_beats,
        "total_beats": beat.total_beats,
        "n_particles": system.state.n,
        "n_robot": system.robot.n_particles,
        "robot": asdict(system.robot.params),
        "fluid": system.fluid.to_dict(),
    }


def _open_simulation(
    system: System, meta: dict[str, Any], rec: _Recorder, out: Path | None, ckpt_every: int,
    seed: int, snapshot_every: int = 0,
) -> Simulation:  # fmt: skip
    """The run's Simulation: resumed from out/checkpoint.npz (and the samples from
    out/result.npz) when both exist and share the configuration, else a fresh one."""
    r = system.robot
    sim_kw = dict(
        extra_forces=[r],
        constraints=system.constraints,
        limits=StabilityLimits(),
        out_dir=out,
        checkpoint_every=ckpt_every if out is not None else 0,
        metadata={"swim": _config_key(meta)},
        snapshot_every=snapshot_every,
        named_species=True,
    )
    sim = None
    resumable = out is not None and checkpoint_exists(out / "checkpoint.npz")
    if resumable and (out / "result.npz").exists():  # type: ignore[operator]
        sim = Simulation.from_checkpoint(
            out / "checkpoint.npz", extra_forces=[r], constraints=system.constraints,
            out_dir=out, checkpoint_every=ckpt_every, snapshot_every=snapshot_every,
            named_species=True,
        )  # fmt: skip
        if not _same_config(sim.metadata.get("swim", "{}"), meta):
            raise ValueError(
                f"{out}: the checkpoint belongs to another configuration; use a new out_dir"
            )
        stored = load_result(out / "result.npz")
        rec.load(stored, sim.state.time)
        if "layer_order" in stored.meta:  # measured at the melt, before this invocation
            meta["layer_order"] = stored.meta["layer_order"]
    if sim is None:
        n_melt = int(meta["preset"].get("melt_steps", 0))
        if n_melt:
            before = fluid_layer_order(system)
            ckpt = None if out is None else out / MELT_CHECKPOINT
            melt_start(system, n_melt, seed, checkpoint=ckpt, metadata={"swim": _config_key(meta)})
            meta["layer_order"] = {"start": before, "melted": fluid_layer_order(system)}
        sim = Simulation(system.state, system.fluid, seed=seed, **sim_kw)  # type: ignore[arg-type]
        rec(sim)
    return sim


MELT_CHECKPOINT = "melt_checkpoint.npz"
"""The file in a run's out_dir that its melt checkpoints to (`melt_start`)."""

_RUN_LENGTH_FIELDS = (
    "name",
    "ramp_multiple",
    "transient_beats",
    "transient_time",
    "measure_beats",
    "max_steps",
    "description",
)


def fluid_layer_order(system: System) -> float:
    """How much of its starting lattice the system's fluid still holds: `layer_order` along z
    at the spacing of the planes `build_system` laid (1 for the lattice, about 1/sqrt(n) for
    a liquid of n particles)."""
    st, lo = system.state, system.wall_top
    hi = float(st.box[2])
    n_planes = int(_n_planes(hi - lo, system.fluid.d0 ** (-1 / 3)))
    return layer_order(st, axis=2, spacing=(hi - lo) / n_planes, lo=lo, hi=hi)


def melt_start(
    system: System, n_steps: int, seed: int = 0, *, checkpoint: Path | None = None,
    metadata: dict[str, Any] | None = None,
) -> None:  # fmt: skip
    """Melt the fluid of a fresh system in place: n_steps at k_B T = 1 (`sdpd.systems.melt`)
    with the robot's particles frozen where they were built (typed as wall for the melt, so
    that neither the hot fluid nor the unbalanced start moves them), then the fluid's
    velocities redrawn at the run's k_B T and the clock at 0. No-op for n_steps = 0.
    checkpoint, metadata: the melt checkpoints to that file and resumes from it
    (`sdpd.systems.melt`); a run's melt goes to out_dir/melt_checkpoint.npz."""
    if n_steps == 0:
        return
    st, r = system.state, system.robot
    robot = slice(r.offset, r.offset + r.n_particles)
    kinds = st.ptype[robot].copy()
    st.ptype[robot] = WALL
    box_z = float(st.box[2])

    def walls() -> list[Any]:  # the run's reflecting planes, fresh (their counts start at 0)
        return [ReflectingWalls(axis=2, lo=system.wall_top, hi=box_z)] if system.wall else []

    melt(st, system.fluid, n_steps=n_steps, kbt=1.0, seed=seed, constraints_factory=walls,
         checkpoint=checkpoint, metadata=metadata)  # fmt: skip
    st.ptype[robot] = kinds
    st.vel[robot] = 0.0
    st.spin[robot] = 0.0
    st.forces_valid = False


def _config_key(meta: dict[str, Any]) -> str:
    """What a checkpoint must share to be resumed: everything but the run length (so a finished
    run can be extended by more beats)."""
    preset = {k: v for k, v in meta["preset"].items() if k not in _RUN_LENGTH_FIELDS}
    key = {k: meta[k] for k in ("omega", "wall", "seed", "dt", "robot")}
    return json.dumps({**key, "preset": preset}, sort_keys=True)


def _same_config(stored: str, meta: dict[str, Any]) -> bool:
    old = json.loads(stored)
    if isinstance(old.get("preset"), dict):
        full = recorded_preset(old["preset"])  # runs from before a field existed ran its default
        old["preset"] = {k: v for k, v in full.items() if k not in _RUN_LENGTH_FIELDS}
    return json.dumps(old, sort_keys=True) == _config_key(meta)


def result_to_row(res: SwimResult) -> GaitRow:
    """The gait-table row of a finished run (body-frame estimate, trajectory fit in extra)."""
    g = res.gait()
    extra: dict[str, Any] = {"complete": res.meta.get("complete", False)}
    if g.n_beats == 1:
        # One measured beat has no standard error; report the change from the beat before it
        # (the part of the start-up transient still present) as the uncertainty instead.
        s = res.series()
        if len(s["v"]) >= 2:
            g = replace(
                g,
                v_err=abs(s["v"][-1] - s["v"][-2]),
                kappa_err=abs(s["kappa"][-1] - s["kappa"][-2]),
                tau_err=abs(s["tau"][-1] - s["tau"][-2]),
            )
            extra["err_kind"] = "change from the previous beat (one beat measured)"
    else:
        extra["err_kind"] = "jackknife standard error over beats"
    shapes = res.mean_shapes()
    if len(shapes) >= 2:
        # how far the beat-averaged flagellum tip still moved over the last beat (body frame)
        extra["shape_tip_change_last_beat"] = float(np.linalg.norm(shapes[-1, -1] - shapes[-2, -1]))
    heading = res.heading()  # +1 tail first, -1 head first (sdpd.analysis.heading)
    if math.isfinite(heading):
        extra["heading"] = heading
    fit = res.trajectory_fit()
    if fit is not None:
        extra["trajectory_fit"] = {k: float(v) for k, v in fit.items()}
    if res.meta["wall"]:
        h = res.height[res.t >= res.t_start]
        extra["height_mean"] = float(np.mean(h))
        extra["height_final"] = float(res.height[-1])
    return GaitRow(
        omega=res.meta["omega"], v=g.v, kappa=g.kappa, tau=g.tau, v_err=g.v_err,
        kappa_err=g.kappa_err, tau_err=g.tau_err, n_beats=g.n_beats, t_start=res.t_start,
        t_end=float(res.t[-1]), extra=extra,
    )  # fmt: skip
