"""The microrobot in a Stokes fluid: beads with Rotne-Prager-Yamakawa hydrodynamic interactions.

At Reynolds number 0.02-0.05 the SDPD fluid around the robot is a Stokes fluid, so instead of
hundreds of thousands of fluid particles the same bead-spring robot (``sdpd.robot``) can move by
``dx/dt = M(x) F(x, t)`` with a mobility matrix ``M`` of its few hundred beads:

- :mod:`~sdpd.stokesian.rpy`: the RPY mobility (overlapping beads included) in free space and
  above a no-slip plane (RPY-Blake), dense (:func:`mobility`) and matrix-free
  (:func:`mobility_times_force`), numba kernels;
- :mod:`~sdpd.stokesian.ewald`: the same mobility in a periodic box (Ewald sum after Beenakker),
  dense (:func:`mobility` with ``box=``) and matrix-free from a table of the image part
  (:class:`PeriodicTable`, :func:`periodic_times_force`);
- :mod:`~sdpd.stokesian.bodies`: rigid bead bodies (resistance matrices), slender-body and
  resistive-force reference answers, the calibrations of filament spacing and bead radius;
- :mod:`~sdpd.stokesian.swim`: swimming runs (presets, forward-Euler time loop, samples, resume)
  whose samples go through the same gait estimator as the SDPD runs (``sdpd.analysis``).
"""

from .bodies import (
    calibrate_radius,
    calibrate_spacing,
    flagellum_drag,
    rigid_resistance,
)
from .ewald import PeriodicTable, mobility, periodic_mobility, periodic_times_force
from .rpy import blake_tensor, mobility_times_force, oseen_tensor, self_mobility_wall
from .swim import (
    PAPER_RADIUS,
    PAPER_SPACING,
    PRESETS,
    StokesPreset,
    StokesResult,
    load_stokes_result,
    run_stokes_swim,
)

__all__ = [
    "PAPER_RADIUS",
    "PAPER_SPACING",
    "PRESETS",
    "PeriodicTable",
    "StokesPreset",
    "StokesResult",
    "blake_tensor",
    "calibrate_radius",
    "calibrate_spacing",
    "flagellum_drag",
    "load_stokes_result",
    "mobility",
    "mobility_times_force",
    "oseen_tensor",
    "periodic_mobility",
    "periodic_times_force",
    "rigid_resistance",
    "run_stokes_swim",
    "self_mobility_wall",
]
