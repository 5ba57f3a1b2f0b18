"""SDPD: smoothed dissipative particle dynamics with angular-momentum conservation.

The particle solver of Mo et al., Phys. Rev. E 108, 044408 (2023), Appendix (Eqs. A1-A4,
Table IV), and the microrobot it moves. One module per concept (docs/sdpd_solver.md, "Layout"):

- settings and state: `params`, `state`; the smoothing kernel `kernel`;
- neighbour search: `binning`, `slabs`, `cells` (`NeighbourList`, its kernel view `PairList`);
- pair forces: `noise`, `pairdata` (packed rows, `PairConstants`), `walls` (the wall boundary
  handed to the pair forces, reflecting planes), `forces` (density pass and pair forces);
- time stepping: `integrate`, `checks`, `simulation`; output: `files`, `io`;
- set-ups and measurements: `systems`, `body_forces`, `profiles`, `stress`, `validation`;
- the robot: the package `robot` (parameters, springs, body, fluid-free mechanics, beat
  schedule); its runs in SDPD fluid: `swim_presets`, `swim`, `swim_result`, `drag`; and
  `analysis`, `calibrate`, `gait_table`, `cost` (run-size estimates);
- `stokesian`: the Stokesian bead model of the same robot.
"""

from .params import PRESETS, TABLE_IV, FluidParams, NeighbourParams, StabilityLimits
from .simulation import Simulation, StabilityError
from .state import BODY, FLUID, WALL, ParticleState

__all__ = [
    "BODY",
    "FLUID",
    "WALL",
    "PRESETS",
    "TABLE_IV",
    "FluidParams",
    "NeighbourParams",
    "ParticleState",
    "Simulation",
    "StabilityError",
    "StabilityLimits",
]
