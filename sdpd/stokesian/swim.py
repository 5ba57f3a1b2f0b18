"""The bead-spring microrobot swimming in a Stokes fluid: overdamped dynamics with RPY mobility.

At the robot's Reynolds number (0.02-0.05) inertia is negligible, so every bead moves with the
velocity the forces on all beads give it through the fluid: ``dx/dt = M(x) F(x, t)``, with ``F``
the robot's spring forces (``sdpd.robot``: head lattice, filaments with the actuated rest lengths
of Eq. 1, cross-section, face-diagonal and junction springs, all ``k_l``) and ``M`` the RPY or
RPY-Blake mobility (:mod:`sdpd.stokesian.rpy`). The time loop is forward Euler with the
matrix-free product; the time step is ``dt = T / N`` with ``N`` a multiple of the samples per beat
and ``dt`` at most ``dt_safety`` times the explicit stability limit ``2 / lambda_max(M H)`` of the
initial shape (``H`` the spring Hessian, ``lambda_max`` by power iteration).

The bead robot is the SDPD robot itself: the same particles (head lattice of spacing
``head_spacing``, four filaments of 24 beads), each a sphere of hydrodynamic radius ``radius``.
Preset ``paper`` uses the two calibrations of :mod:`sdpd.stokesian.bodies`: the filament spacing
``D`` at which the beam test gives the paper's kappa_f = 7938.6, and the bead radius at which the
straight flagellum's normal drag is the paper's xi_perp = 502.7 at eta = 100. Near the wall the
plane ``z = 0`` is the no-slip surface, the robot's axis starts ``wall_distance`` above it, and a
short-range repulsion keeps beads at least a radius above it.

Outputs are the samples the SDPD runs record (time, centre of mass, head rotation by Kabsch,
flagellum centreline, height) and the same beat-averaged body-frame gait estimate
(``sdpd.analysis.estimate_gait``).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray
from tqdm import tqdm

from ..analysis import kabsch
from ..robot import Robot, RobotParams, build_robot
from ..swim_presets import PRESETS as SDPD_PRESETS
from ..swim_result import SwimResult
from .ewald import PeriodicTable, check_box, periodic_times_force
from .pair_forces import RobotPairForces, initial_densities
from .rpy import add_axial_slip, check_axial_slip, mobility_times_force

__all__ = [
    "PAPER_SPACING",
    "PAPER_RADIUS",
    "StokesPreset",
    "PRESETS",
    "StokesResult",
    "build_bead_robot",
    "stability_limit",
    "run_stokes_swim",
    "finished_result",
    "run_or_finished",
    "load_stokes_result",
]

PAPER_SPACING = 1.535705117924738
"""Filament spacing D at which the beam test (Eq. A5) gives kappa_f = 7938.6 (head spacing 0.437;
``bodies.calibrate_spacing``) [length]."""
PAPER_RADIUS = 0.3112624188430377
"""Bead radius at which the straight flagellum (D = PAPER_SPACING) has xi_perp = 502.7 at
eta = 100 (``bodies.calibrate_radius``) [length]."""


@dataclass(frozen=True)
class StokesPreset:
    """Bead model and run length of a Stokesian swimming run. SDPD units."""

    name: str
    filament_spacing: float = PAPER_SPACING
    """D, distance between opposite filaments [length]."""
    radius: float = PAPER_RADIUS
    """Hydrodynamic radius of every bead [length]."""
    eta: float = 100.0
    """Shear viscosity (Table IV: 100) [mass / (length time)]."""
    head_spacing: float = 0.437
    """Lattice spacing of the head beads (0.437: the SDPD `cpu` robot's 81 head particles)."""
    tau_r: float = 10.0
    """Ramp time of the actuation (Table IV: 10) [time]."""
    ramp_multiple: float = 3.0
    """At least ramp_multiple tau_r plus one beat is skipped as start-up transient."""
    transient_time: float = 100.0
    """At least this much time is skipped, rounded up to whole beats [time]."""
    measure_beats: int = 20
    """Whole beats measured after the transient."""
    samples_per_beat: int = 32
    """Trajectory samples per beat."""
    dt_safety: float = 0.5
    """Time step as a fraction of the explicit stability limit 2 / lambda_max(M H)."""
    wall_distance: float = 2.4
    """Initial height of the robot's axis above the no-slip plane z = 0 (Table IV) [length]."""
    robot: dict[str, float] = field(default_factory=dict)
    """Overrides of RobotParams fields."""
    box: tuple[float, float, float] | None = None
    """Periodic box (L_x, L_y, L_z) of the Ewald-summed mobility (`sdpd.stokesian.ewald`); None:
    unbounded fluid [length]."""
    table_spacing: float = 0.25
    """Grid spacing of the tabulated image part of the periodic mobility (trilinear) [length]."""
    sdpd_pair_forces: str = ""
    """Name of an SDPD swimming preset (`sdpd.swim_presets`, e.g. 'cpu'): add the SDPD
    conservative pair forces among the robot's particles, with the densities of that preset's
    SDPD system (`sdpd.stokesian.pair_forces`); '' (default): none."""
    diagonals: str = "trapezoid"
    """Rest lengths of the face-diagonal springs: 'trapezoid' (sqrt(s^2 + l_a l_b), following the
    actuated filaments: the SDPD robot's) or 'straight' (sqrt(s^2 + l_b^2) at all times, so the
    diagonals resist the actuation)."""
    held: bool = False
    """True: the robot's centre of mass is held fixed while it beats (an even force on every
    bead, `_Dynamics.velocity`), and the run records the force of the fluid on it, the stall
    thrust (`SwimResult.thrust`, as the SDPD runs' `sdpd.hold`); bulk only."""
    axial_slip: float = 0.0
    """Extra self-mobility of every filament bead along its filament, in units of the bead's
    1 / (6 pi eta a) (`rpy.add_axial_slip`): a fluid that slips along the flagellum, lowering
    its tangential drag and hardly its normal one; 0 (default): plain RPY beads."""
    description: str = ""

    def __post_init__(self) -> None:
        for name in ("filament_spacing", "radius", "eta", "head_spacing", "dt_safety",
                     "table_spacing"):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"StokesPreset.{name}={v!r}: must be finite and > 0")
        if self.dt_safety > 1.0:
            raise ValueError(f"StokesPreset.dt_safety={self.dt_safety!r}: must be <= 1")
        if self.measure_beats < 1 or self.samples_per_beat < 2:
            raise ValueError(
                f"StokesPreset: measure_beats={self.measure_beats!r} >= 1 and "
                f"samples_per_beat={self.samples_per_beat!r} >= 2 expected"
            )
        if not (math.isfinite(self.transient_time) and self.transient_time >= 0):
            raise ValueError(f"StokesPreset.transient_time={self.transient_time!r}: >= 0")
        check_axial_slip(self.axial_slip)
        if self.diagonals not in ("trapezoid", "straight"):
            raise ValueError(
                f"StokesPreset.diagonals={self.diagonals!r}: 'trapezoid' or 'straight'"
            )
        if self.box is not None:
            b = tuple(float(v) for v in self.box)
            if len(b) != 3 or not all(math.isfinite(v) and v > 0 for v in b):
                raise ValueError(f"StokesPreset.box={self.box!r}: three lengths > 0 or None")
            object.__setattr__(self, "box", b)

    def robot_params(self, omega: float) -> RobotParams:
        kw: dict[str, Any] = {
            "filament_spacing": self.filament_spacing,
            "head_spacing": self.head_spacing,
            "tau_r": self.tau_r,
        }
        kw.update(self.robot)
        return RobotParams(omega=omega, **kw)

    def beats(self, omega: float) -> tuple[int, int]:
        """(beats skipped, total beats) at frequency omega."""
        T = 2 * math.pi / omega
        skip = max(
            math.ceil(self.ramp_multiple * self.tau_r / T - 1e-9) + 1,
            math.ceil(self.transient_time / T - 1e-9),
        )
        return skip, skip + self.measure_beats

    def with_(self, **changes: Any) -> StokesPreset:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


PRESETS: dict[str, StokesPreset] = {
    "paper": StokesPreset(
        "paper",
        description="the paper's geometry and calibrations: D and bead radius calibrated to "
        "kappa_f = 7938.6 and xi_perp = 502.7 (eta = 100), tau_r = 10, t < 100 skipped, 20 beats",
    ),
    "sdpd_cpu": StokesPreset(
        "sdpd_cpu",
        filament_spacing=1.2,
        tau_r=2.0,
        transient_time=40.0,
        measure_beats=5,
        description="the SDPD `cpu` robot (D = 1.2, tau_r = 2, t < 40 skipped, 5 beats) in an "
        "unbounded Stokes fluid of viscosity eta, for the cross-check",
    ),
    "smoke": StokesPreset(
        "smoke",
        tau_r=0.2,
        transient_time=0.0,
        ramp_multiple=1.0,
        measure_beats=2,
        samples_per_beat=8,
        robot={"flagellum_length": 3.0, "head_radius": 0.8},
        description="seconds: a short robot, for tests only",
    ),
}


class _StraightDiagonals(Robot):
    """The robot with face-diagonal rest lengths fixed at their straight value sqrt(s^2 + l_b^2)."""

    def rest_lengths(self, t: float) -> tuple[NDArray, NDArray]:
        fil, diag = super().rest_lengths(t)
        diag[:] = math.sqrt(self.params.edge**2 + self.params.l_b**2)
        return fil, diag


def build_bead_robot(preset: StokesPreset, omega: float, wall: bool = False) -> Robot:
    """The straight robot, head towards -x, axis at z = wall_distance (wall) or 0 (bulk)."""
    robot = build_robot(
        preset.robot_params(omega), center=(0.0, 0.0, preset.wall_distance if wall else 0.0)
    )
    if preset.diagonals == "straight":
        robot = _StraightDiagonals(**{f.name: getattr(robot, f.name) for f in fields(robot)})
    return robot


@njit(cache=True)
def wall_repulsion(pos: NDArray, radius: float, k: float, forces: NDArray) -> int:
    """Add k (2a - z) along +z to every bead below z = 2a (a = radius): a short-range contact
    force that keeps the beads off the no-slip plane, where RPY-Blake needs z > a. Returns the
    number of beads it acts on."""
    n_on = 0
    for i in range(pos.shape[0]):
        gap = 2.0 * radius - pos[i, 2]
        if gap > 0.0:
            forces[i, 2] += k * gap
            n_on += 1
    return n_on


_BOX_MARGIN = 2.0
"""A periodic box must exceed the robot's extent by this along every axis [length]."""


def periodic_table(robot: Robot, preset: StokesPreset, wall: bool) -> PeriodicTable | None:
    """The image table of preset.box for this robot (None in an unbounded fluid); a box too
    small for the robot is a ValueError naming the box."""
    if preset.box is None:
        return None
    if wall:
        raise ValueError(f"box={preset.box!r} with wall=True: a periodic box above a wall is not "
                         "implemented; use one of them")  # fmt: skip
    x = robot.positions
    check_box(preset.box, x, preset.radius)
    span = np.ptp(x, axis=0)
    if np.any(span + _BOX_MARGIN > np.asarray(preset.box)):  # the SDPD runs' rule (sdpd.swim)
        raise ValueError(
            f"box={preset.box!r} is too small for the robot: it spans {np.round(span, 3)} and "
            f"needs {_BOX_MARGIN:g} more along every axis (as in the SDPD runs)"
        )
    diameter = float(np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1)).max())
    return PeriodicTable(preset.box, preset.radius, spacing=preset.table_spacing, order=1,
                         reach=diameter + _BOX_MARGIN)  # fmt: skip


def robot_pair_forces(robot: Robot, preset: StokesPreset, omega: float) -> RobotPairForces | None:
    """The SDPD robot pair forces of preset.sdpd_pair_forces (None if off)."""
    if not preset.sdpd_pair_forces:
        return None
    if preset.sdpd_pair_forces not in SDPD_PRESETS:
        raise ValueError(f"StokesPreset.sdpd_pair_forces={preset.sdpd_pair_forces!r}: choose "
                         f"one of {sorted(SDPD_PRESETS)} or ''")  # fmt: skip
    sp = SDPD_PRESETS[preset.sdpd_pair_forces]
    d_fluid, _, fluid = initial_densities(sp, omega)
    if d_fluid.shape[0] != robot.n_particles:
        raise ValueError(
            f"sdpd_pair_forces={preset.sdpd_pair_forces!r}: its SDPD robot has "
            f"{d_fluid.shape[0]} particles, this bead robot {robot.n_particles}"
        )
    return RobotPairForces(robot.positions, d_fluid, fluid)


class _Dynamics:
    """dx/dt = M(x) F(x, t) for one robot: spring forces (+ wall contact), then U = M F."""

    def __init__(
        self,
        robot: Robot,
        preset: StokesPreset,
        wall: bool,
        table: PeriodicTable | None = None,
        pair: RobotPairForces | None = None,
    ) -> None:
        self.robot = robot
        self.pair = pair
        self.a = preset.radius
        self.eta = preset.eta
        self.wall = wall
        self.table = table
        self.k = robot.params.k_l
        self.f = np.zeros_like(robot.positions)
        self.u = np.zeros_like(robot.positions)
        self.contacts = 0
        self.held = preset.held
        self.thrust = np.zeros(3)
        """With held: the fluid's force on the robot at the last velocity (lab frame)."""
        self._even = np.zeros((3,) + robot.positions.shape)  # M (1 x e_k) with held
        self.slip_mu = preset.axial_slip / (6.0 * math.pi * preset.eta * preset.radius)
        self.sections = np.ascontiguousarray(robot.sections, dtype=np.int64)

    def product(self, x: NDArray, f: NDArray, out: NDArray) -> None:
        if self.table is None:
            mobility_times_force(x, f, self.a, self.eta, self.wall, out)
        else:
            periodic_times_force(x, f, self.eta, self.table, out)
        if self.slip_mu > 0.0:
            add_axial_slip(x, self.sections, self.slip_mu, f, out)

    def forces(self, x: NDArray, t: float, out: NDArray) -> None:
        """Spring forces (+ the SDPD robot pair forces if on) into out (zeroed first)."""
        out[:] = 0.0
        self.robot.compute(x, t, out)
        if self.pair is not None:
            self.pair.compute(x, out)

    def velocity(self, x: NDArray, t: float) -> NDArray:
        self.forces(x, t, self.f)
        if self.wall:
            self.contacts += wall_repulsion(x, self.a, self.k, self.f)
        self.product(x, self.f, self.u)
        if self.held:
            self._hold(x)
        return self.u

    def _hold(self, x: NDArray) -> None:
        """Add the even force g per bead that keeps the mean velocity zero: with w_k = M (1 x
        e_k), sum_i (u_i + sum_k g_k w_k,i) = 0 is a 3 x 3 system. The beads' springs sum to
        zero, so the fluid's force on the robot is -N g."""
        ones = np.zeros_like(x)
        for k in range(3):
            ones[:] = 0.0
            ones[:, k] = 1.0
            self.product(x, ones, self._even[k])
        c = self._even.sum(axis=1).T  # c[:, k] = sum_i w_k,i
        g = np.linalg.solve(c, -self.u.sum(axis=0))
        self.u += np.einsum("k,kij->ij", g, self._even)
        self.thrust = -x.shape[0] * g


def stability_limit(
    robot: Robot,
    preset: StokesPreset,
    wall: bool,
    n_iter: int = 60,
    table: PeriodicTable | None = None,
    pair: RobotPairForces | None = None,
) -> float:
    """2 / lambda_max(M H) at the initial straight shape (power iteration, H v by a central
    difference of the spring forces): the largest stable forward-Euler step."""
    dyn = _Dynamics(robot, preset, wall, table, pair)
    x0 = robot.positions
    rng = np.random.default_rng(0)
    v = rng.standard_normal(x0.shape)
    lam = 0.0
    eps = 1e-6
    f = np.zeros_like(x0)
    for _ in range(n_iter):
        v /= np.linalg.norm(v)
        hv = np.zeros_like(x0)
        for sgn in (1.0, -1.0):
            dyn.forces(x0 + sgn * eps * v, 0.0, f)
            hv -= sgn * f / (2 * eps)  # H v = -dF/dx v
        w = np.zeros_like(x0)
        dyn.product(x0, hv, w)
        lam = float(np.sum(w * v))
        v = w
    return 2.0 / lam


class StokesResult(SwimResult):
    """Samples of a Stokesian run: the fields, gait estimators and file format of
    :class:`sdpd.swim_result.SwimResult` (``save(path, state)`` also keeps the positions to
    resume from)."""


def load_stokes_result(path: str | os.PathLike[str]) -> tuple[StokesResult, NDArray | None]:
    """(result, positions to resume from or None) of a file written by StokesResult.save."""
    with np.load(path) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        res = StokesResult(z["t"], z["com"], z["rot"], z["centerline"], z["height"], meta)
        return res, (z["state"].copy() if "state" in z.files else None)


def finished_result(folder: str | os.PathLike[str]) -> StokesResult | None:
    """The finished run in folder (its result.npz complete), or None: not there or not done."""
    path = Path(folder) / "result.npz"
    if not path.exists():
        return None
    res, _ = load_stokes_result(path)
    return res if res.meta.get("complete") else None


def run_or_finished(
    preset: StokesPreset, omega: float, folder: str | os.PathLike[str], assemble_only: bool
) -> StokesResult | None:
    """A job's run in folder: with assemble_only the finished one there (None: not there or not
    done; nothing is run), else `run_stokes_swim` into it (resumed, or returned as it is when
    finished)."""
    if assemble_only:
        return finished_result(folder)
    return run_stokes_swim(preset, omega, out_dir=folder, progress=False)


def _config(preset: StokesPreset, omega: float, wall: bool, dt: float) -> dict[str, Any]:
    skip = {"name", "measure_beats", "transient_time", "ramp_multiple", "description"}
    if preset.box is None:  # the key of the runs made before periodic boxes existed
        skip |= {"box", "table_spacing"}
    if preset.diagonals == "trapezoid":
        skip |= {"diagonals"}
    if not preset.sdpd_pair_forces:
        skip |= {"sdpd_pair_forces"}
    if not preset.held:
        skip |= {"held"}
    return {"omega": omega, "wall": wall, "dt": dt,
            "preset": {k: v for k, v in preset.to_dict().items() if k not in skip}}  # fmt: skip


class _Recorder:
    """The samples of a run: time, centre of mass, head rotation (Kabsch), centreline, height."""

    def __init__(self, robot: Robot, wall: bool) -> None:
        self.robot = robot
        self.wall = wall
        head = robot.positions[robot.head]
        self.head_ref = head - head.mean(axis=0)
        self.rows: dict[str, list[Any]] = {k: [] for k in ("t", "com", "rot", "cl", "h")}
        self.impulse: list[list[float]] | None = None
        """With a held robot: the running impulse of the fluid's force at each sample."""

    def __call__(self, x: NDArray, t: float) -> None:
        head = x[self.robot.head]
        R, _ = kabsch(self.head_ref, head - head.mean(axis=0))
        com = x.mean(axis=0)
        for key, value in (("t", t), ("com", com), ("rot", R),
                           ("cl", x[self.robot.sections].mean(axis=1)),
                           ("h", com[2] if self.wall else math.nan)):  # fmt: skip
            self.rows[key].append(value)

    def add_impulse(self, impulse: NDArray) -> None:
        """The held robot's running impulse at the sample just taken."""
        if self.impulse is None:
            self.impulse = []
        self.impulse.append([float(v) for v in impulse])

    def load(self, old: StokesResult) -> None:
        self.rows = {"t": list(old.t), "com": list(old.com), "rot": list(old.rot),
                     "cl": list(old.centerline), "h": list(old.height)}  # fmt: skip
        if "hold_impulse" in old.meta:
            self.impulse = list(old.meta["hold_impulse"])

    def result(self, meta: dict[str, Any]) -> StokesResult:
        r = self.rows
        if self.impulse is not None:
            meta = {**meta, "hold_impulse": list(self.impulse)}
        return StokesResult(
            np.asarray(r["t"]), np.asarray(r["com"]).reshape(-1, 3),
            np.asarray(r["rot"]).reshape(-1, 3, 3),
            np.asarray(r["cl"]).reshape(len(r["t"]), -1, 3), np.asarray(r["h"]), meta,
        )  # fmt: skip


def _steps_per_beat(omega: float, dt_max: float, samples_per_beat: int) -> int:
    """N: the smallest multiple of samples_per_beat with T / N <= dt_max."""
    T = 2 * math.pi / omega
    return samples_per_beat * max(1, math.ceil(T / (dt_max * samples_per_beat) - 1e-9))


def _check_run_args(omega: float, dt: float | None, checkpoint_beats: int, max_beats) -> None:
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega={omega!r}: the beating frequency must be finite and > 0")
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt={dt!r}: must be finite and > 0 (or None: from the stability limit)")
    if checkpoint_beats < 1:
        raise ValueError(f"checkpoint_beats={checkpoint_beats!r}: must be >= 1")
    if max_beats is not None and max_beats < 1:
        raise ValueError(f"max_beats={max_beats!r}: must be >= 1 or None")


def run_stokes_swim(
    preset: StokesPreset | str,
    omega: float,
    wall: bool = False,
    out_dir: str | os.PathLike[str] | None = None,
    dt: float | None = None,
    progress: bool = True,
    checkpoint_beats: int = 5,
    max_beats: int | None = None,
) -> StokesResult:
    """Run (or resume from out_dir/result.npz) one swimming run at frequency omega.

    dt: override the time step (rounded so a beat is a whole number of samples of whole steps).
    The result file is rewritten atomically every checkpoint_beats beats, with the positions;
    max_beats: simulate at most this many beats in this invocation (resume later).
    """
    if isinstance(preset, str):
        if preset not in PRESETS:
            raise ValueError(f"preset={preset!r}: choose one of {sorted(PRESETS)}")
        preset = PRESETS[preset]
    _check_run_args(omega, dt, checkpoint_beats, max_beats)
    clock = time.perf_counter()
    robot = build_bead_robot(preset, omega, wall)
    table = periodic_table(robot, preset, wall)
    pair = robot_pair_forces(robot, preset, omega)
    dt_max = dt if dt is not None else preset.dt_safety * stability_limit(
        robot, preset, wall, table=table, pair=pair)  # fmt: skip
    n_beat = _steps_per_beat(omega, dt_max, preset.samples_per_beat)
    dt = 2 * math.pi / omega / n_beat
    every = n_beat // preset.samples_per_beat
    skip, total = preset.beats(omega)
    meta = {**_config(preset, omega, wall, dt), "preset_params": preset.to_dict(),
            "steps_per_beat": n_beat, "skip_beats": skip, "total_beats": total,
            "n_beads": robot.n_particles, "robot": asdict(robot.params)}  # fmt: skip
    if preset.held and wall:
        raise ValueError("StokesPreset.held=True is for bulk runs (wall=False)")
    rec = _Recorder(robot, wall)
    impulse = np.zeros(3)
    x, step, before = robot.positions.copy(), 0, {"run_seconds": 0.0, "wall_contacts": 0}
    path = Path(out_dir) / "result.npz" if out_dir is not None else None
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    if path is not None and path.exists():
        old, state = load_stokes_result(path)
        if json.dumps(_config(preset, omega, wall, dt), sort_keys=True) != json.dumps(
            {k: old.meta[k] for k in ("omega", "wall", "dt", "preset")}, sort_keys=True
        ):
            raise ValueError(f"{path}: written by another configuration; use a new out_dir")
        rec.load(old)
        x, step = state.copy(), int(round(old.t[-1] / dt))
        before = {k: old.meta.get(k, v) for k, v in before.items()}
        if rec.impulse is not None:
            impulse = np.asarray(rec.impulse[-1], dtype=np.float64)
    else:
        rec(x, 0.0)
        if preset.held:
            rec.add_impulse(impulse)
    end = total * n_beat if max_beats is None else min(total * n_beat, step + max_beats * n_beat)
    if step >= end:  # nothing to do: the stored result as it is
        return old
    dyn = _Dynamics(robot, preset, wall, table, pair)

    def result() -> StokesResult:
        done = {"complete": bool(step >= total * n_beat),
                "wall_contacts": int(before["wall_contacts"]) + dyn.contacts,
                "run_seconds": before["run_seconds"] + time.perf_counter() - clock}  # fmt: skip
        return rec.result({**meta, **done})

    where = "wall" if wall else "bulk"
    bar = tqdm(total=total * n_beat, initial=step, disable=not progress, mininterval=1.0,
               desc=f"stokes {preset.name} omega={omega:g} {where}")  # fmt: skip
    while step < end:
        for _ in range(every):
            x += dt * dyn.velocity(x, step * dt)  # forward Euler
            impulse += dt * dyn.thrust  # (zero unless held)
            step += 1
        if wall and x[:, 2].min() <= preset.radius:
            raise RuntimeError(f"a bead reached z={x[:, 2].min():.4g} <= radius at t={step * dt}")
        if table is not None and not table.covers(x):
            raise RuntimeError(f"at t={step * dt:.4g} the robot spans {np.ptp(x, axis=0)}: more "
                               f"than box={preset.box} less a bead diameter allows")  # fmt: skip
        rec(x, step * dt)
        if preset.held:
            rec.add_impulse(impulse)
        bar.update(every)
        if path is not None and step % (checkpoint_beats * n_beat) == 0:
            result().save(path, state=x)
    bar.close()
    res = result()
    if path is not None:
        res.save(path, state=x)
    return res
