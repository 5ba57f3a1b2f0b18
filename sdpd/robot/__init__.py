"""The elastic flagellated microrobot of Mo et al. (2023) as beads and springs.

- `params`: `RobotParams`, its geometry, stiffness and actuation (Table IV, Eq. 1).
- `springs`: the spring and actuation kernels (harmonic springs, Eq. 1 rest lengths, the ramp).
- `body`: the built robot, `Robot` (its particles, spring families and the bonded-force hook
  `Robot.compute` the integrator calls) and `build_robot`.
- `mechanics`: fluid-free mechanics (overdamped dynamics, the spring Hessian, static equilibria)
  for tests and the beam calibration.
- `beat`: the `BeatSchedule` of a run (time step, steps and samples per beat, transient and
  run length), resolved once from omega.

Every name below imports from `sdpd.robot`.
"""

from .beat import BeatSchedule, steps_per_beat
from .body import Robot, build_robot
from .mechanics import all_springs, dry_dynamics, spring_hessian, static_equilibrium
from .params import RobotParams
from .springs import diagonal_rest_lengths, filament_rest_lengths, harmonic_springs, ramp

__all__ = [
    "BeatSchedule",
    "RobotParams",
    "Robot",
    "build_robot",
    "harmonic_springs",
    "filament_rest_lengths",
    "diagonal_rest_lengths",
    "ramp",
    "dry_dynamics",
    "all_springs",
    "spring_hessian",
    "static_equilibrium",
    "steps_per_beat",
]
