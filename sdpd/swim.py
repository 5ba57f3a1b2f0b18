"""Swimming runs of the microrobot in SDPD fluid, in bulk and near a wall (Figs. 2, 3).

A run places the straight robot (head towards -x, Appendix) in a periodic box filled with SDPD
fluid on a cubic lattice at number density ``d0`` (fluid removed inside the head, the flagellum
bundle and around every robot particle), optionally above a frozen wall slab at the bottom of the
box, ramps in the actuation (Eq. 1) and records, a fixed number of times per beat, the robot's
centre of mass, the rotation of its head (Kabsch fit of the head particles) and the flagellum's
centreline. ``sdpd.analysis`` turns these into per-beat speed, curvature and torsion and their
mean and standard error after the start-up transient.

Resolution. The robot's particles are SDPD particles at the fluid's density: the head lattice has
spacing ``d0^(-1/3)`` and every particle (fluid, robot, wall) has mass ``30 / d0``, so the mass
density stays ``rho = m d0 = 30`` (SPEC section 8) and the sound speed ``sqrt(P0 nu / rho)`` stays
38.6; the particle moment of inertia scales as ``m (30 / d0)^(2/3)`` (Table IV's I = 1 at
d0 = 30). The paper's preset is d0 = 30; the reduced presets use d0 = 12, whose spacing 0.437 equals
the flagellum's bond length l_b.

Time step. Each beat is a whole number of steps, a multiple of the samples per beat:
``dt = T / N`` with ``N`` the multiple nearest ``T / dt_pref`` (dt_pref = 0.002, Table IV).

Presets (:data:`PRESETS`): ``paper`` (Table IV: 25 x 25 x 20, d0 = 30, 800,000 steps), ``cpu`` (the
documented reduced size whose four-frequency bulk table takes about two hours on two cores),
``tiny`` (what fits in ~40 min on one shared core; the shipped table) and ``smoke`` (seconds).
Runs checkpoint into their directory and resume from it, so a long table can be built across
several invocations.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import analysis
from .files import atomic_write_bytes
from .gait_table import GaitRow
from .io import checkpoint_exists
from .params import TABLE_IV, FluidParams, StabilityLimits
from .robot import Robot, RobotParams, build_robot
from .simulation import Simulation
from .state import BODY, FLUID, WALL, ParticleState
from .walls import ReflectingWalls

__all__ = [
    "SwimPreset",
    "PRESETS",
    "System",
    "build_system",
    "steps_per_beat",
    "run_swim",
    "SwimResult",
    "load_result",
    "result_to_row",
    "normal_drag",
]

RHO = 30.0
"""Mass density m d0 of Table IV (SPEC 8.1) kept at every resolution."""


@dataclass(frozen=True)
class SwimPreset:
    """Size, resolution and length of a swimming run. SDPD units."""

    name: str
    box: tuple[float, float, float]
    """Box lengths L_x, L_y, L_z (periodic) [length]."""
    d0: float = 30.0
    """Number density of fluid, robot and wall particles (Table IV: 30) [1 / length^3]."""
    tau_r: float = 10.0
    """Ramp time of the actuation (Table IV: 10) [time]."""
    ramp_multiple: float = 3.0
    """The start-up transient lasts ramp_multiple tau_r plus transient_beats, rounded up to
    whole beats (C(3 tau_r) = 0.95)."""
    transient_beats: int = 1
    """Whole beats skipped after the ramp before measuring."""
    transient_time: float = 0.0
    """At least this much time is skipped, rounded up to whole beats (the beat-averaged flagellum
    shape relaxes in time, not in beats: docs/sdpd_robot.md) [time]."""
    measure_beats: int = 3
    """Beats measured after the transient (the paper preset replaces this by max_steps)."""
    max_steps: int | None = None
    """If set, the run length in steps at dt_pref (Table IV: 800,000) instead of measure_beats."""
    samples_per_beat: int = 32
    """Trajectory samples per beat (the beat is a multiple of this many steps)."""
    dt_pref: float = 0.002
    """Preferred time step (Table IV) [time]."""
    wall_distance: float = 2.4
    """Initial distance of the robot's axis from the wall surface (Table IV) [length]."""
    wall_thickness: float = 1.0
    """Thickness of the frozen wall slab at the bottom of the box (>= r_c) [length]."""
    robot: dict[str, float] = field(default_factory=dict)
    """Overrides of RobotParams fields (e.g. a short flagellum for the smoke preset)."""
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.box) != 3 or min(self.box) <= 0:
            raise ValueError(f"SwimPreset.box={self.box!r}: three lengths > 0")
        if not (math.isfinite(self.transient_time) and self.transient_time >= 0):
            raise ValueError(
                f"SwimPreset {self.name}: transient_time={self.transient_time!r} must be >= 0"
            )
        if self.d0 <= 0 or self.samples_per_beat < 2 or self.measure_beats < 1:
            raise ValueError(
                f"SwimPreset {self.name}: d0={self.d0!r} > 0, samples_per_beat="
                f"{self.samples_per_beat!r} >= 2 and measure_beats={self.measure_beats!r} >= 1"
            )

    def fluid(self, dt: float) -> FluidParams:
        """Table IV fluid at this resolution and time step (mass 30 / d0, rho = 30)."""
        return TABLE_IV.at_density(self.d0).replace(dt=dt)

    def robot_params(self, omega: float) -> RobotParams:
        m = RHO / self.d0
        kw: dict[str, Any] = {"head_spacing": self.d0 ** (-1 / 3), "mass": m}
        kw.update(self.robot)
        return RobotParams(omega=omega, tau_r=self.tau_r, **kw)

    def beats(self, omega: float) -> tuple[int, int]:
        """(beats skipped as start-up transient, total beats) at frequency omega."""
        T = 2 * math.pi / omega
        skip = max(
            math.ceil(self.ramp_multiple * self.tau_r / T - 1e-9) + self.transient_beats,
            math.ceil(self.transient_time / T - 1e-9),
        )
        if self.max_steps is not None:
            total = int(self.max_steps * self.dt_pref // T)
            if total <= skip:
                raise ValueError(f"preset {self.name}: max_steps too short for the transient")
            return skip, total
        return skip, skip + self.measure_beats

    def n_particles(self) -> int:
        """About how many particles (fluid lattice of the whole box)."""
        return int(round(self.d0 * float(np.prod(self.box))))

    def cost(self, omegas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2)) -> dict[str, float]:
        """Particles, steps and particle-steps of a table over omegas."""
        steps = 0
        for w in omegas:
            _, total = self.beats(w)
            steps += total * steps_per_beat(w, self.samples_per_beat, self.dt_pref)
        n = self.n_particles()
        return {"particles": n, "steps": steps, "particle_steps": float(n) * steps}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


PRESETS: dict[str, SwimPreset] = {
    "paper": SwimPreset(
        "paper",
        box=(25.0, 25.0, 20.0),
        d0=30.0,
        tau_r=10.0,
        max_steps=800_000,
        transient_beats=5,
        description="Table IV: 25 x 25 x 20 at d0 = 30 (~375,000 particles), 800,000 steps of "
        "0.002: ~3e11 particle-steps per frequency; weeks on 2 cores, for a cluster or GPU",
    ),
    "cpu": SwimPreset(
        "cpu",
        box=(17.0, 12.0, 10.0),
        d0=12.0,
        tau_r=2.0,
        transient_beats=1,
        transient_time=40.0,
        measure_beats=5,
        description="17 x 12 x 10 at d0 = 12 (~24,500 particles), tau_r = 2, the first 40 time "
        "units skipped (the beat-averaged flagellum shape relaxes with an e-folding time of "
        "~8-10 at every omega), 5 beats measured: 3.9e9 particle-steps for the four-frequency "
        "bulk table, about 90 min (estimated) as two one-thread processes on 2 cores "
        "(docs/sdpd_robot.md)",
    ),
    "tiny": SwimPreset(
        "tiny",
        box=(14.5, 8.0, 6.5),
        d0=12.0,
        tau_r=1.0,
        transient_beats=0,
        measure_beats=1,
        description="14.5 x 8 x 6.5 at d0 = 12 (~9,000 particles), tau_r = 1, 1 beat skipped "
        "(ramp), 1 beat measured (extend with measure_beats): ~1 h for four frequencies on one "
        "shared core; the robot "
        "is strongly confined by its periodic images and barely past its start-up transient",
    ),
    "smoke": SwimPreset(
        "smoke",
        box=(7.0, 5.0, 5.0),
        d0=12.0,
        tau_r=0.2,
        transient_beats=0,
        measure_beats=1,
        samples_per_beat=8,
        robot={"flagellum_length": 3.0, "head_radius": 0.8},
        description="seconds: a short robot in a small box, for tests only",
    ),
}


def steps_per_beat(omega: float, samples_per_beat: int = 32, dt_pref: float = 0.002) -> int:
    """N: a multiple of samples_per_beat nearest to T / dt_pref (T = 2 pi / omega)."""
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega={omega!r}: the beating frequency must be finite and > 0")
    T = 2 * math.pi / omega
    return samples_per_beat * max(1, round(T / (dt_pref * samples_per_beat)))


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


def _lattice(lo: NDArray, hi: NDArray, spacing: float) -> NDArray[np.float64]:
    n = np.maximum(1, np.round((hi - lo) / spacing).astype(int))
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * (hi[k] - lo[k]) / n[k] for k in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def build_system(
    preset: SwimPreset,
    omega: float,
    wall: bool = False,
    seed: int = 0,
    dt: float | None = None,
    head: bool = True,
) -> System:
    """Fluid + robot (+ wall) for one run at frequency omega (module docstring).

    head=False: a straight, unactuated flagellum alone (the normal-drag calibration)."""
    box = np.asarray(preset.box, dtype=np.float64)
    spacing = preset.d0 ** (-1 / 3)
    dt = (
        dt
        if dt is not None
        else 2 * math.pi / omega / steps_per_beat(omega, preset.samples_per_beat, preset.dt_pref)
    )
    fluid = preset.fluid(dt)
    rp = preset.robot_params(omega)
    if not head:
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
    constraints: list[Any] = []
    if wall:
        constraints.append(ReflectingWalls(axis=2, lo=wall_top, hi=float(box[2])))
    return System(state, fluid, robot, constraints, wall, wall_top)


@dataclass
class SwimResult:
    """Samples of a run and its meta data (omega, preset, wall, dt, steps_per_beat, ...)."""

    t: NDArray[np.float64]
    com: NDArray[np.float64]
    """(n, 3) centre of mass of the robot."""
    rot: NDArray[np.float64]
    """(n, 3, 3) rotation of the head relative to the start (columns: body axes in lab)."""
    centerline: NDArray[np.float64]
    """(n, N + 1, 3) flagellum centreline."""
    height: NDArray[np.float64]
    """(n,) centre-of-mass height above the wall surface (nan in bulk)."""
    meta: dict[str, Any]

    @property
    def period(self) -> float:
        return 2 * math.pi / self.meta["omega"]

    @property
    def t_start(self) -> float:
        return self.meta["skip_beats"] * self.period

    def series(self) -> dict[str, NDArray[np.float64]]:
        """Per-beat v, kappa, tau from t = 0 (sdpd.analysis.beat_series)."""
        return analysis.beat_series(self.t, self.com, self.rot, self.period, 0.0)

    def gait(self) -> analysis.GaitEstimate:
        """Helix of the beat-averaged body-frame twist after the transient, jackknife errors
        (sdpd.analysis.estimate_gait)."""
        return analysis.estimate_gait(self.t, self.com, self.rot, self.period, self.t_start)

    def mean_shapes(self) -> NDArray[np.float64]:
        """Beat-averaged flagellum centreline in the body frame, (n_beats, N + 1, 3) from t = 0
        (sdpd.analysis.beat_mean_shape)."""
        return analysis.beat_mean_shape(self.t, self.centerline, self.rot, self.period)

    def trajectory_fit(self) -> dict[str, float] | None:
        """Helix fitted to the stroboscopic centre of mass after the transient (>= 3 beats)."""
        try:
            return analysis.trajectory_helix(self.t, self.com, self.period, self.t_start)
        except ValueError:
            return None

    def save(self, path: str | os.PathLike[str]) -> None:
        import io as _io

        buf = _io.BytesIO()
        np.savez(
            buf, t=self.t, com=self.com, rot=self.rot, centerline=self.centerline,
            height=self.height,
            meta=np.frombuffer(json.dumps(self.meta).encode(), dtype=np.uint8),
        )  # fmt: skip
        atomic_write_bytes(path, buf.getvalue())


def load_result(path: str | os.PathLike[str]) -> SwimResult:
    with np.load(path) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        return SwimResult(z["t"], z["com"], z["rot"], z["centerline"], z["height"], meta)


class _Recorder:
    """Callback that samples the robot; restartable from a saved SwimResult."""

    def __init__(self, system: System, meta: dict[str, Any], head_ref: NDArray) -> None:
        self.sys = system
        self.meta = meta
        self.head_ref = head_ref
        self.rows: dict[str, list[Any]] = {k: [] for k in ("t", "com", "rot", "cl", "h")}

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

    def result(self) -> SwimResult:
        return SwimResult(
            np.asarray(self.rows["t"], dtype=np.float64),
            np.asarray(self.rows["com"], dtype=np.float64).reshape(-1, 3),
            np.asarray(self.rows["rot"], dtype=np.float64).reshape(-1, 3, 3),
            np.asarray(self.rows["cl"], dtype=np.float64).reshape(len(self.rows["t"]), -1, 3),
            np.asarray(self.rows["h"], dtype=np.float64),
            dict(self.meta),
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


def run_swim(
    preset: SwimPreset | str,
    omega: float,
    wall: bool = False,
    out_dir: str | os.PathLike[str] | None = None,
    seed: int = 0,
    checkpoint_beats: float = 0.5,
    progress: bool = True,
    max_beats: int | None = None,
) -> SwimResult:
    """Run (or resume) one swimming simulation; returns its samples.

    out_dir: where checkpoint.npz and result.npz go (resumed from if present, same config);
    checkpoint_beats: checkpoint interval in beats; max_beats: stop after this many beats in this
    invocation (to build a long run across several invocations).
    """
    if isinstance(preset, str):
        if preset not in PRESETS:
            raise ValueError(f"preset={preset!r}: choose one of {sorted(PRESETS)}")
        preset = PRESETS[preset]
    n_beat = steps_per_beat(omega, preset.samples_per_beat, preset.dt_pref)
    T = 2 * math.pi / omega
    dt = T / n_beat
    skip, total = preset.beats(omega)
    sample_every = n_beat // preset.samples_per_beat
    system = build_system(preset, omega, wall=wall, seed=seed, dt=dt)
    meta = {
        "omega": omega,
        "wall": wall,
        "preset": preset.to_dict(),
        "seed": seed,
        "dt": dt,
        "steps_per_beat": n_beat,
        "skip_beats": skip,
        "total_beats": total,
        "n_particles": system.state.n,
        "n_robot": system.robot.n_particles,
        "robot": asdict(system.robot.params),
        "fluid": system.fluid.to_dict(),
    }
    r = system.robot
    head0 = system.state.pos[r.offset + r.head]
    head_ref = head0 - head0.mean(axis=0)
    rec = _Recorder(system, meta, head_ref)
    out = Path(out_dir) if out_dir is not None else None
    ckpt_every = max(
        sample_every, int(round(checkpoint_beats * n_beat / sample_every)) * sample_every
    )
    sim_kw = dict(
        extra_forces=[r],
        constraints=system.constraints,
        limits=StabilityLimits(),
        out_dir=out,
        checkpoint_every=ckpt_every if out is not None else 0,
        metadata={"swim": _config_key(meta)},
    )
    sim = None
    resumable = out is not None and checkpoint_exists(out / "checkpoint.npz")
    if resumable and (out / "result.npz").exists():  # type: ignore[operator]
        sim = Simulation.from_checkpoint(
            out / "checkpoint.npz", extra_forces=[r], constraints=system.constraints,
            out_dir=out, checkpoint_every=ckpt_every,
        )  # fmt: skip
        if not _same_config(sim.metadata.get("swim", "{}"), meta):
            raise ValueError(
                f"{out}: the checkpoint belongs to another configuration; use a new out_dir"
            )
        rec.load(load_result(out / "result.npz"), sim.state.time)
    if sim is None:
        sim = Simulation(system.state, system.fluid, seed=seed, **sim_kw)  # type: ignore[arg-type]
        rec(sim)
    target = total * n_beat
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
            desc=f"{preset.name} omega={omega} {'wall' if wall else 'bulk'}",
        )  # fmt: skip
    res = rec.result()
    res.meta["complete"] = bool(sim.state.step >= target)
    res.meta["max_acoustic"] = sim.max_acoustic
    if out is not None:
        res.save(out / "result.npz")
    return res


_RUN_LENGTH_FIELDS = (
    "name",
    "ramp_multiple",
    "transient_beats",
    "transient_time",
    "measure_beats",
    "max_steps",
    "description",
)


def _config_key(meta: dict[str, Any]) -> str:
    """What a checkpoint must share to be resumed: everything but the run length (so a finished
    run can be extended by more beats)."""
    preset = {k: v for k, v in meta["preset"].items() if k not in _RUN_LENGTH_FIELDS}
    key = {k: meta[k] for k in ("omega", "wall", "seed", "dt", "robot")}
    return json.dumps({**key, "preset": preset}, sort_keys=True)


def _same_config(stored: str, meta: dict[str, Any]) -> bool:
    old = json.loads(stored)
    if isinstance(old.get("preset"), dict):
        old["preset"] = {k: v for k, v in old["preset"].items() if k not in _RUN_LENGTH_FIELDS}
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


def with_(preset: SwimPreset, **changes: Any) -> SwimPreset:
    """A copy of a preset with some fields changed."""
    return replace(preset, **changes)


class _PullForce:
    """Total force F spread evenly over the robot's particles, and -F spread over the fluid, so
    the periodic system's momentum stays zero (the drag test's load and its counter-force)."""

    def __init__(self, robot_idx: NDArray, fluid_idx: NDArray, total: NDArray) -> None:
        self.robot_idx = robot_idx
        self.fluid_idx = fluid_idx
        self.f_robot = np.asarray(total, dtype=np.float64) / len(robot_idx)
        self.f_fluid = -np.asarray(total, dtype=np.float64) / len(fluid_idx)

    def compute(self, pos: NDArray, t: float, forces_out: NDArray) -> None:
        forces_out[self.robot_idx] += self.f_robot
        forces_out[self.fluid_idx] += self.f_fluid


def normal_drag(
    preset: SwimPreset | str,
    force_total: float = 1840.0,
    t_run: float = 4.0,
    seed: int = 0,
    progress: bool = True,
    sample_every: int = 25,
) -> dict[str, Any]:
    """Pull a straight flagellum (no head) normal to its axis (along y) with total force F_r.

    Returns the velocity of the flagellum relative to the fluid over time, its steady value
    (mean over the second half of the run, with the standard error of 4 blocks) and
    xi_perp = F_r / (L v) (Appendix; paper: F_r = 1840, v = 0.366, xi_perp = 502.7).
    """
    if isinstance(preset, str):
        preset = PRESETS[preset]
    if not (math.isfinite(force_total) and force_total > 0 and t_run > 0):
        raise ValueError(f"normal_drag: force_total={force_total!r}, t_run={t_run!r} must be > 0")
    system = build_system(preset, 1.0, seed=seed, dt=preset.dt_pref, head=False)
    st, r = system.state, system.robot
    ridx = np.arange(r.offset, r.offset + r.n_particles)
    fidx = np.flatnonzero(st.ptype == FLUID)
    pull = _PullForce(ridx, fidx, np.array([0.0, force_total, 0.0]))
    sim = Simulation(st, system.fluid, seed=seed, extra_forces=[r, pull])
    rows: list[tuple[float, float, float]] = []

    def sample(s: Simulation) -> None:
        v_r = s.state.vel[ridx].mean(axis=0)
        v_f = s.state.vel[fidx].mean(axis=0)
        rows.append((s.state.time, float(v_r[1] - v_f[1]), float(v_r[0] - v_f[0])))

    n_steps = int(round(t_run / system.fluid.dt))
    sim.run(n_steps, [(sample_every, sample)], progress=progress, desc="normal drag")
    arr = np.asarray(rows)
    late = arr[len(arr) // 2 :, 1]
    blocks = np.array([b.mean() for b in np.array_split(late, 4)])
    v = float(late.mean())
    v_err = float(blocks.std(ddof=1) / 2.0)
    L = r.params.n_segments * r.params.l_b
    return {
        "F_r": force_total,
        "v": v,
        "v_err": v_err,
        "xi_perp": force_total / (L * v),
        "xi_perp_err": force_total / (L * v * v) * v_err,
        "L": L,
        "t": arr[:, 0].tolist(),
        "v_t": arr[:, 1].tolist(),
        "v_axial_t": arr[:, 2].tolist(),
        "n_particles": st.n,
        "box": list(preset.box),
        "d0": preset.d0,
        "max_acoustic": sim.max_acoustic,
    }
