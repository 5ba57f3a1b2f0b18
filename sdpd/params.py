"""Parameters of the SDPD fluid as typed, frozen values.

`FluidParams` holds what the paper's Table IV gives for the fluid (Appendix, Eqs. A1-A4), with
two misprints corrected: the mass density is `rho = m d0 = 30` (Table IV's 12
contradicts `m = 1`, `d0 = 30`) and the background pressure is `P_b = P0 - 200 = 6200`.
Quantities that follow from others (smoothing length, sound speed, kinematic viscosity, the
dissipative prefactor of Eq. A2) are properties, never stored defaults, so they cannot go stale.

`NeighbourParams` and `StabilityLimits` are numerical choices of this implementation, not physics.
All values are in SDPD reduced units (length: cutoff r_c = 1; mass: particle mass m = 1; energy:
k_B T of the run).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

__all__ = [
    "FluidParams",
    "NeighbourParams",
    "StabilityLimits",
    "TABLE_IV",
    "PRESETS",
]


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class FluidParams:
    """Fluid parameters of SDPD (paper Table IV, misprints corrected: module docstring).

    Defaults are Table IV. Every field is a plain float so a preset serialises to JSON
    (`to_dict` / `from_dict`).
    """

    rc: float = 1.0
    """Cutoff radius r_c of the kernel (length unit). The smoothing length is h = r_c / 3."""
    d0: float = 30.0
    """Reference number density d_0 (particles per r_c^3), Eq. of state."""
    mass: float = 1.0
    """Mass m of one fluid particle."""
    inertia: float = 1.0
    """Moment of inertia I of one fluid particle (for its spin), Table IV."""
    eta: float = 100.0
    """Dynamic (shear) viscosity eta, Eq. A2 (mass / (length time))."""
    p0: float = 6400.0
    """P_0 of the equation of state P = P_0 (d / d_0)^nu - P_b (pressure units)."""
    pb: float = 6200.0
    """Background pressure P_b; P_0 - P_b = 200 is Table IV's hydrostatic pressure."""
    nu: float = 7.0
    """Exponent nu of the equation of state."""
    kbt: float = 1e-6
    """Thermal energy k_B T of the random force, Eq. A2 (energy). 0 switches the noise off."""
    dt: float = 0.002
    """Time step Delta t of velocity Verlet, Eq. A3 (time)."""

    def __post_init__(self) -> None:
        for name in ("rc", "d0", "mass", "inertia", "eta", "p0", "nu", "dt"):
            _positive(name, getattr(self, name))
        if not (math.isfinite(self.pb)):
            raise ValueError(f"pb must be finite, got {self.pb!r}")
        if not (math.isfinite(self.kbt) and self.kbt >= 0):
            raise ValueError(f"kbt must be a finite number >= 0, got {self.kbt!r}")

    # ---- derived quantities -------------------------------------------------------------
    @property
    def h(self) -> float:
        """Smoothing length h = r_c / 3 of the quintic kernel, Eq. A4."""
        return self.rc / 3.0

    @property
    def rho0(self) -> float:
        """Reference mass density rho_0 = m d_0 (30, not Table IV's misprinted 12)."""
        return self.mass * self.d0

    @property
    def sound_speed(self) -> float:
        """Sound speed c = sqrt(P_0 nu / (m d_0)) at d = d_0 (paper: sqrt(P0 nu / d0))."""
        return math.sqrt(self.p0 * self.nu / (self.mass * self.d0))

    @property
    def kinematic_viscosity(self) -> float:
        """Kinematic viscosity eta / rho_0 (length^2 / time)."""
        return self.eta / self.rho0

    @property
    def gamma_prefactor(self) -> float:
        """20 eta / 7, the prefactor of gamma_ij = (20 eta / 7) F_ij / (d_i d_j), Eq. A2."""
        return 20.0 * self.eta / 7.0

    @property
    def pressure0(self) -> float:
        """Pressure at the reference density, P_0 - P_b."""
        return self.p0 - self.pb

    @property
    def acoustic_number(self) -> float:
        """c dt / h at d = d_0: the acoustic (CFL) number of the time step."""
        return self.sound_speed * self.dt / self.h

    @property
    def viscous_number(self) -> float:
        """(eta / rho_0) dt / h^2: the viscous (diffusion) number of the time step."""
        return self.kinematic_viscosity * self.dt / self.h**2

    def replace(self, **changes: Any) -> FluidParams:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    def at_density(self, d0: float) -> FluidParams:
        """The same fluid resolved by d0 particles per unit volume: mass rho_0 / d0, so that the
        mass density, viscosity, pressure and sound speed stay; the moment of inertia scales
        with mass x spacing^2, spacing = d0^(-1/3)."""
        if not (isinstance(d0, (int, float)) and d0 > 0 and math.isfinite(d0)):
            raise ValueError(f"d0 must be a finite number > 0, got {d0!r}")
        m = self.rho0 / d0
        inertia = self.inertia * (m / self.mass) * (self.d0 / d0) ** (2 / 3)
        return replace(self, d0=float(d0), mass=m, inertia=inertia)

    def to_dict(self) -> dict[str, float]:
        """JSON-serialisable dict of the fields."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FluidParams:
        """Inverse of `to_dict`; unknown keys raise ValueError."""
        names = {f.name for f in fields(cls)}
        bad = set(d) - names
        if bad:
            raise ValueError(f"unknown FluidParams keys {sorted(bad)}; allowed: {sorted(names)}")
        return cls(**{k: float(v) for k, v in d.items()})


@dataclass(frozen=True)
class NeighbourParams:
    """Verlet-list settings (numerical, not physics)."""

    skin: float = 0.2
    """Verlet skin (length): the list holds pairs closer than r_c + skin and is rebuilt when a
    particle has moved more than skin / 2 since the last build."""

    def __post_init__(self) -> None:
        _positive("skin", self.skin)


@dataclass(frozen=True)
class StabilityLimits:
    """Limits checked while running; breaking one stops the run with `StabilityError`.

    acoustic: max over particles of (c_i + |v_i|) dt / h, with the local sound speed
    c_i = sqrt(P_0 nu (d_i/d_0)^(nu-1) / (m d_0)). At Table IV (dt = 0.002) the value at rest is
    0.232. Measured (docs/sdpd_solver.md): a Table IV fluid stays stable up to
    dt = 0.008 (0.93 at rest) and breaks down at dt = 0.010 (1.16 at rest), so the default
    limit 1.0 marks the measured edge; at dt = 0.002 it is reached only if the local density
    exceeds 1.6 d_0 or a particle moves at about 3 times the sound speed.
    viscous: (eta / rho_0) dt / h^2, checked once before a run; Table IV gives 0.06.
    """

    acoustic: float = 1.0
    """Largest allowed acoustic number (c_i + |v_i|) dt / h."""
    viscous: float = 0.25
    """Largest allowed viscous number (eta / rho_0) dt / h^2."""

    def __post_init__(self) -> None:
        _positive("acoustic", self.acoustic)
        _positive("viscous", self.viscous)


TABLE_IV = FluidParams()
"""The paper's Table IV fluid (misprints corrected: module docstring)."""

PRESETS: dict[str, FluidParams] = {"table_iv": TABLE_IV}
"""Named presets, JSON-serialisable through `FluidParams.to_dict`."""
