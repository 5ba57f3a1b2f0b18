"""Size, resolution and length of the microrobot's swimming runs (`sdpd.swim`), as presets.

Resolution. The robot's particles are SDPD particles at the fluid's density: the head lattice has
spacing ``d0^(-1/3)`` and every particle (fluid, robot, wall) has mass ``30 / d0``, so the mass
density stays ``rho = m d0 = 30`` and the sound speed ``sqrt(P0 nu / rho)`` stays 38.6; the
particle moment of inertia scales as ``m (30 / d0)^(2/3)`` (Table IV's I = 1 at d0 = 30).

Time step. Each beat is a whole number of steps, a multiple of the samples per beat:
``dt = T / N`` with ``N`` the multiple nearest ``T / dt_pref`` (dt_pref = 0.002, Table IV).
`SwimPreset.schedule(omega)` resolves it once into a `sdpd.robot.BeatSchedule` (with the beats
of the transient and of the run) that the run reads.

Presets (:data:`PRESETS`): ``paper`` (Table IV: 25 x 25 x 20, d0 = 30, 800,000 steps) and
``cpu`` (the reduced size of the shipped tables), both starting from a melted fluid
(:data:`MELT_STEPS`); ``tiny`` (a quick look) and ``smoke`` (seconds, for tests), from the lattice.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from .params import TABLE_IV, FluidParams
from .robot import BeatSchedule, RobotParams, steps_per_beat

__all__ = ["MELT_STEPS", "RHO", "SwimPreset", "PRESETS", "resolve", "steps_per_beat", "with_"]

RHO = 30.0
"""Mass density m d0 of Table IV (30, misprinted there as 12) kept at every resolution."""

MELT_STEPS = 5000
"""Melt steps of the production presets: the athermal fluid built on a lattice stays a sliding
crystal, whose sheared lattice sets the SDPD gait's box dependence and excess drag
(docs/stokesian.md, "The melted fluid"); 5,000 steps at k_B T = 1 leave a layer order of
about 0.02 at d0 = 12 (the denser fluid melts faster: 2,000 steps give 0.01 at d0 = 60,
`sdpd.systems.melt`); each run records its own."""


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
    robot_pairs: bool = True
    """True (Table IV's model): the SDPD pair forces act between any two particles, the robot's
    own included. False: two particles of the robot exert no pair force on each other (pair
    group 1, `ParticleState.group`); the robot is held together by its springs alone, and the
    fluid-robot and fluid-fluid pairs and every density stay as they are (docs/stokesian.md,
    "Cross-check")."""
    melt_steps: int = 0
    """Steps at k_B T = 1 that melt the fluid's starting lattice before the run (the robot held
    fixed; `sdpd.systems.melt`; the run records the fluid's layer order before and after in
    its meta): 0 starts from the lattice, which the athermal fluid keeps as a sliding crystal
    (docs/sdpd_solver.md); 2,000 melt it at d0 = 12 (layer order from 1.0 to about 0.16),
    5,000 to about 0.02. The production presets (`paper`, `cpu`) melt 5,000 steps."""
    held: bool = False
    """True: the robot's centre of mass is held where it was built while it beats (bulk only;
    `sdpd.hold.Hold`), and the run records the momentum the hold takes from it: the beating
    robot's stall thrust (`SwimResult.thrust`). False (the swimming runs): free."""
    rho: float = RHO
    """Mass density of fluid, robot and wall (Table IV: 30): every particle has mass rho / d0.
    A lighter fluid (the cross-check's inertia runs, docs/stokesian.md) raises the sound speed
    sqrt(P0 nu / rho) and lowers the fluid's inertia, rho omega L^2 / eta, at the same viscosity."""
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.box) != 3 or min(self.box) <= 0:
            raise ValueError(f"SwimPreset.box={self.box!r}: three lengths > 0")
        if not (math.isfinite(self.transient_time) and self.transient_time >= 0):
            raise ValueError(
                f"SwimPreset {self.name}: transient_time={self.transient_time!r} must be >= 0"
            )
        if (
            not isinstance(self.melt_steps, int)
            or isinstance(self.melt_steps, bool)
            or (self.melt_steps < 0)
        ):
            raise ValueError(
                f"SwimPreset {self.name}: melt_steps={self.melt_steps!r} must be an int >= 0"
            )
        if not isinstance(self.robot_pairs, bool):
            raise ValueError(
                f"SwimPreset {self.name}: robot_pairs={self.robot_pairs!r} must be True or False"
            )
        if not isinstance(self.held, bool):
            raise ValueError(f"SwimPreset {self.name}: held={self.held!r} must be True or False")
        if not (math.isfinite(self.rho) and self.rho > 0):
            raise ValueError(f"SwimPreset {self.name}: rho={self.rho!r} must be finite and > 0")
        if self.d0 <= 0 or self.samples_per_beat < 2 or self.measure_beats < 1:
            raise ValueError(
                f"SwimPreset {self.name}: d0={self.d0!r} > 0, samples_per_beat="
                f"{self.samples_per_beat!r} >= 2 and measure_beats={self.measure_beats!r} >= 1"
            )

    def fluid(self, dt: float) -> FluidParams:
        """Table IV fluid at this resolution and time step (mass rho / d0; Table IV: rho = 30)."""
        f = TABLE_IV.at_density(self.d0).replace(dt=dt)
        if self.rho != RHO:  # a lighter or heavier fluid: mass and moment of inertia scale
            f = f.replace(mass=f.mass * self.rho / RHO, inertia=f.inertia * self.rho / RHO)
        return f

    def robot_params(self, omega: float) -> RobotParams:
        m = self.rho / self.d0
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

    def schedule(self, omega: float) -> BeatSchedule:
        """The beat schedule of a run at frequency omega (time step, sampling, run length)."""
        n = steps_per_beat(omega, self.samples_per_beat, self.dt_pref)
        skip, total = self.beats(omega)
        return BeatSchedule(omega, n, self.samples_per_beat, skip, total)

    def n_particles(self) -> int:
        """About how many particles (fluid lattice of the whole box)."""
        return int(round(self.d0 * float(np.prod(self.box))))

    def cost(self, omegas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2)) -> dict[str, float]:
        """Particles, steps and particle-steps of a table over omegas."""
        steps = sum(self.schedule(w).total_steps for w in omegas)
        n = self.n_particles()
        return {"particles": n, "steps": steps, "particle_steps": float(n) * steps}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def recorded_preset(record: Mapping[str, Any]) -> dict[str, Any]:
    """A preset as a run or a gait table recorded it (`SwimPreset.to_dict`), with every field
    that a record from before the field existed lacks set to its default: those runs ran it
    (robot pairs on, rho = 30, no melt, not held, ...)."""
    defaults = {}
    for f in fields(SwimPreset):
        if f.default_factory is not MISSING:
            defaults[f.name] = f.default_factory()
        elif f.default is not MISSING:
            defaults[f.name] = f.default
    return {**defaults, **record}


PRESETS: dict[str, SwimPreset] = {
    "paper": SwimPreset(
        "paper",
        box=(25.0, 25.0, 20.0),
        d0=30.0,
        tau_r=10.0,
        max_steps=800_000,
        transient_beats=5,
        melt_steps=MELT_STEPS,
        description="Table IV: 25 x 25 x 20 at d0 = 30 (~375,000 particles), the fluid melted "
        "first, 800,000 steps of 0.002: ~3e11 particle-steps per frequency; weeks on 2 cores, "
        "for a cluster or GPU",
    ),
    "cpu": SwimPreset(
        "cpu",
        box=(17.0, 12.0, 10.0),
        d0=12.0,
        tau_r=2.0,
        transient_beats=1,
        transient_time=40.0,
        measure_beats=5,
        melt_steps=MELT_STEPS,
        description="17 x 12 x 10 at d0 = 12 (~24,500 particles), the fluid melted first "
        "(5,000 steps at k_B T = 1), tau_r = 2, the first 40 time "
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


def resolve(preset: SwimPreset | str) -> SwimPreset:
    """The preset itself, or the one of PRESETS that a name names (a ValueError listing them)."""
    if isinstance(preset, SwimPreset):
        return preset
    if preset not in PRESETS:
        raise ValueError(f"preset={preset!r}: choose one of {sorted(PRESETS)}")
    return PRESETS[preset]


def with_(preset: SwimPreset, **changes: Any) -> SwimPreset:
    """A copy of a preset with some fields changed."""
    return replace(preset, **changes)
