"""Gaits of the microrobot and the geometry of the helices they swim.

A gait is the triple ``(v, kappa, tau)`` of a Frenet-Serret trajectory (Eq. 2): speed, curvature
and torsion. A constant gait traces a helix of radius ``kappa / (kappa^2 + tau^2)`` (Eq. 7), pitch
``2 pi tau / (kappa^2 + tau^2)`` and angular frequency ``v sqrt(kappa^2 + tau^2)`` about the helix
vector ``h`` of Eq. 18. The paper's four cases (Table II) are the named presets in :data:`CASES`.
Units are those of the paper's Table II: length 100 micrometres, time 1 s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "CASES",
    "Gait",
    "as_gaits",
    "decision_omega",
    "helix_angle",
    "helix_vector",
    "steering_step",
    "theta_h",
]


@dataclass(frozen=True)
class Gait:
    """One swimming gait (Table I)."""

    v: float
    """Swimming speed (length unit per second, length unit = 100 um)."""
    kappa: float
    """Trajectory curvature (1 / length unit), >= 0."""
    tau: float
    """Trajectory torsion (1 / length unit); its sign is the helix handedness."""

    def __post_init__(self) -> None:
        for name in ("v", "kappa", "tau"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(
                value
            ):
                raise ValueError(
                    f"Gait.{name}={value!r} is not allowed: it must be a finite number"
                )
            object.__setattr__(self, name, float(value))
        if self.v <= 0:
            raise ValueError(f"Gait.v={self.v!r} is not allowed: the speed must be > 0")
        if self.kappa < 0:
            raise ValueError(
                f"Gait.kappa={self.kappa!r} is not allowed: the curvature must be >= 0"
            )
        if self.kappa == 0 and self.tau == 0:
            raise ValueError(
                "Gait(kappa=0, tau=0) is not allowed: a straight swimmer has no helix radius"
            )

    @property
    def radius(self) -> float:
        """Helix radius ``kappa / (kappa^2 + tau^2)`` (Eq. 7)."""
        return self.kappa / (self.kappa**2 + self.tau**2)

    @property
    def pitch(self) -> float:
        """Helix pitch ``2 pi tau / (kappa^2 + tau^2)`` (signed by the handedness)."""
        return 2.0 * math.pi * self.tau / (self.kappa**2 + self.tau**2)

    @property
    def angular_frequency(self) -> float:
        """Angular frequency ``|Omega| = v sqrt(kappa^2 + tau^2)`` of the frame rotation (Eq. 4)."""
        return self.v * math.hypot(self.kappa, self.tau)

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.v, self.kappa, self.tau)


#: The paper's cases (Table II): I planar, II flipping torsion, III negative, IV positive torsion.
CASES: dict[str, tuple[Gait, Gait]] = {
    "I": (Gait(2.1, 5.5, 0.0), Gait(1.9, 7.5, 0.0)),
    "II": (Gait(2.1, 5.5, 1.0), Gait(1.9, 7.5, -1.0)),
    "III": (Gait(2.1, 5.5, -5.7), Gait(1.9, 7.5, -7.7)),
    "IV": (Gait(2.1, 5.5, 7.7), Gait(1.9, 7.5, 5.7)),
}


_FORMS = (
    "give a sequence of Gait(v, kappa, tau), (v, kappa, tau) triples or 1-D arrays of three "
    "numbers, or a 2-D array of shape (n, 3)"
)


def as_gaits(gaits: Sequence[Gait | Sequence[float]], name: str = "gaits") -> tuple[Gait, ...]:
    """Turn gaits into :class:`Gait` objects, validated. Allowed forms: a sequence (list or
    tuple) of :class:`Gait`, ``(v, kappa, tau)`` triples, ``{"v", "kappa", "tau"}`` dicts or 1-D
    arrays of three numbers, or a 2-D array of shape ``(n, 3)``, one row per gait."""
    if isinstance(gaits, np.ndarray):
        if gaits.ndim != 2 or gaits.shape[1] != 3:
            raise ValueError(
                f"{name} is an array of shape {gaits.shape}: an array of gaits has shape (n, 3), "
                f"one (v, kappa, tau) row per gait; {_FORMS}"
            )
        gaits = gaits.tolist()
    if isinstance(gaits, (str, bytes)) or not isinstance(gaits, Sequence):
        raise ValueError(f"{name}={gaits!r} is not allowed: {_FORMS}")
    out = []
    for i, g in enumerate(gaits):
        if isinstance(g, Gait):
            out.append(g)
            continue
        if isinstance(g, dict):
            g = (g.get("v"), g.get("kappa"), g.get("tau"))
        if isinstance(g, np.ndarray):
            if g.shape != (3,):
                raise ValueError(
                    f"{name}[{i}] is an array of shape {g.shape}: a gait array is 1-D with three "
                    f"numbers (v, kappa, tau); {_FORMS}"
                )
            g = g.tolist()
        if not isinstance(g, Sequence) or len(g) != 3:
            raise ValueError(f"{name}[{i}]={g!r} is not allowed: {_FORMS}")
        try:
            out.append(Gait(*g))
        except (ValueError, TypeError) as err:
            raise ValueError(f"{name}[{i}]={g!r} is not allowed: {err}") from None
    if len(out) < 2:
        raise ValueError(
            f"{name} has {len(out)} gait(s): at least two gaits are needed to switch between"
        )
    return tuple(out)


def decision_omega(gaits: Sequence[Gait], convention: str = "midpoint") -> float:
    """Average helical frequency that sets the decision interval, ``N_T DeltaT = 2 pi / omega``.

    ``"midpoint"`` (the published figures): ``vbar sqrt(kbar^2 + taubar^2)`` of the mean gait;
    ``"eq5"``: Eq. 5 as printed, the mean of ``v_g sqrt(kappa_g^2 + tau_g^2)``.
    """
    if convention == "midpoint":
        vbar = float(np.mean([g.v for g in gaits]))
        kbar = float(np.mean([g.kappa for g in gaits]))
        tbar = float(np.mean([g.tau for g in gaits]))
        return vbar * math.hypot(kbar, tbar)
    if convention == "eq5":
        return float(np.mean([g.angular_frequency for g in gaits]))
    raise ValueError(f"omega_convention={convention!r} is not allowed: use 'midpoint' or 'eq5'")


def helix_angle(gait: Gait) -> float:
    """Helix angle ``theta0 = atan(tau / kappa)`` in radians (Eq. 18), in [-pi/2, pi/2]."""
    return math.atan2(gait.tau, gait.kappa)


def helix_vector(
    gait: Gait, tangent: NDArray[np.float64], binormal: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Unit helix vector ``h`` of Eq. 18 on the frame ``(t, b)``: the net direction of migration."""
    th = helix_angle(gait)
    s = 1.0 if th >= 0 else -1.0
    return s * (math.sin(th) * np.asarray(tangent) + math.cos(th) * np.asarray(binormal))


def theta_h(helix: NDArray[np.float64], direction: NDArray[np.float64]) -> float:
    """Angle in degrees between the helix vector and the gradient direction."""
    cos = float(np.dot(helix, direction)) / (np.linalg.norm(helix) * np.linalg.norm(direction))
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def steering_step(gait_a: Gait | Sequence[float], gait_b: Gait | Sequence[float]) -> float:
    """Steering step ``DeltaA = acos(h_a . h_b)`` in degrees, both on a common frame (Eq. 19)."""
    a, b = as_gaits([gait_a, gait_b], name="steering_step gaits")
    t, bn = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return theta_h(helix_vector(a, t, bn), helix_vector(b, t, bn))


TAU0 = (-6.7, -4.7, -2.7, -0.7, 0.7, 2.7, 4.7, 6.7)
"""The mean torsions tau_0 of Fig. 20's sweep (6.7 is case IV, -6.7 case III)."""


def tau0_gaits(tau0: float, dtau: float = 2.0) -> list[list[float]]:
    """The two gaits of Fig. 20's sweep: Table II's ``v = (2.1, 1.9)`` and ``kappa = (5.5, 7.5)``,
    torsions ``tau_0 +- dtau / 2``, as ``[v, kappa, tau]`` rows (plain JSON for ``gym.make``)."""
    return [[2.1, 5.5, tau0 + dtau / 2], [1.9, 7.5, tau0 - dtau / 2]]
