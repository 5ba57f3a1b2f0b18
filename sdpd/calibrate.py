"""Calibrations of the microrobot (Appendix): bending stiffness, normal drag, Sp and Re.

- Beam deflection (Eq. A5): the head is held, no actuation and no intrinsic curvature, a force
  ``f e_z`` on every flagellum bead, ``q = N_f f / L``. The centreline deflection is fitted with
  ``delta_z = q x'^2 (6 L^2 - 4 L x' + x'^2) / (24 kappa_f)``, linear in ``1 / kappa_f``, by least
  squares; the standard error of the fit is reported. ``x'`` is measured from the clamped end, the
  head surface ``x_h + R_h`` (the paper prints ``x - x_h + R_h``, which would put the clamp a head
  diameter behind the head; the fit with the printed formula is reported too).
  :func:`beam_deflection` solves the fluid-free static equilibrium of the springs (the fluid at rest
  exerts no net force on a static beam; its pair forces between robot particles are left out).
- Normal drag: a straight flagellum pulled through the fluid normal to its axis by a total force
  ``F_r`` moves at ``v``; ``xi_perp = F_r / (L v)`` (paper: 1840, 0.366, 502.7). Needs the SDPD
  solver: ``sdpd.drag.normal_drag``.
- ``Sp = L (xi_perp omega / kappa_f)^(1/4)`` and ``Re = rho L V / eta``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .robot import RobotParams, build_robot, static_equilibrium

__all__ = ["beam_deflection", "fit_eq_a5", "sperm_number", "reynolds_number", "PAPER"]

PAPER = {
    "kappa_f": 7938.6,
    "q": 0.1,
    "F_r": 1840.0,
    "v_drag": 0.366,
    "xi_perp": 502.7,
    "Sp": (4.41, 5.25),
    "Re": (0.02, 0.05),
}
"""The Appendix's calibration values (SDPD units)."""


def _eq_a5_shape(xp: NDArray, L: float) -> NDArray[np.float64]:
    """x'^2 (6 L^2 - 4 L x' + x'^2) / 24: the deflection of Eq. A5 times kappa_f / q."""
    return xp**2 * (6 * L**2 - 4 * L * xp + xp**2) / 24.0


def fit_eq_a5(xp: NDArray, dz: NDArray, q: float, L: float) -> tuple[float, float, float]:
    """Least-squares kappa_f of Eq. A5 to deflections dz at x' (both (m,)).

    Returns (kappa_f, its standard error from the residuals, rms residual). The model is linear in
    c = q / kappa_f: dz = c g(x'); se(kappa_f) = kappa_f^2 se(c) / q.
    """
    g = _eq_a5_shape(np.asarray(xp, dtype=np.float64), L)
    dz = np.asarray(dz, dtype=np.float64)
    c = float(g @ dz) / float(g @ g)
    res = dz - c * g
    dof = max(len(dz) - 1, 1)
    se_c = math.sqrt(float(res @ res) / dof / float(g @ g))
    kappa = q / c
    return kappa, kappa**2 * se_c / q, math.sqrt(float(np.mean(res**2)))


def beam_deflection(params: RobotParams | None = None, q: float = 0.1) -> dict[str, object]:
    """Fluid-free beam test of Eq. A5 with uniform load q; returns kappa_f, its error, the
    deflection curve and the fit with the paper's printed x' for comparison."""
    if not (math.isfinite(q) and q > 0):
        raise ValueError(f"q={q!r}: the uniform load must be finite and > 0")
    p = (params or RobotParams()).with_(amplitude=0.0, b1=0.0, b2=0.0)
    robot = build_robot(p)
    L = p.n_segments * p.l_b
    n_f = robot.flagellum.size
    ext = np.zeros_like(robot.positions)
    ext[robot.flagellum, 2] = q * L / n_f  # q = N_f f / L
    x = static_equilibrium(robot, 0.0, external=ext, fixed=robot.head, n_load_steps=1)
    cl0 = robot.centerline(robot.positions)
    cl = robot.centerline(x)
    x_h = robot.center[0]
    xp = cl0[:, 0] - (x_h + p.head_radius)
    dz = cl[:, 2] - cl0[:, 2]
    kappa, err, rms = fit_eq_a5(xp, dz, q, L)
    kappa_printed, _, rms_printed = fit_eq_a5(cl0[:, 0] - x_h + p.head_radius, dz, q, L)
    return {
        "kappa_f": kappa,
        "kappa_f_err": err,
        "rms_residual": rms,
        "tip_deflection": float(dz[-1]),
        "kappa_f_printed_xprime": kappa_printed,
        "rms_residual_printed_xprime": rms_printed,
        "x_prime": xp,
        "deflection": dz,
        "q": q,
        "L": L,
        "filament_spacing": p.filament_spacing,
    }


def sperm_number(L: float, xi_perp: float, omega: float, kappa_f: float) -> float:
    """Sp = L (xi_perp omega / kappa_f)^(1/4) (Sec. II)."""
    if min(L, xi_perp, omega, kappa_f) <= 0:
        raise ValueError(
            f"sperm_number: L={L!r}, xi_perp={xi_perp!r}, omega={omega!r}, kappa_f={kappa_f!r} "
            "must all be > 0"
        )
    return L * (xi_perp * omega / kappa_f) ** 0.25


def reynolds_number(rho: float, L: float, V: float, eta: float) -> float:
    """Re = rho L V / eta (Appendix)."""
    if eta <= 0:
        raise ValueError(f"reynolds_number: eta={eta!r} must be > 0")
    return rho * L * abs(V) / eta
