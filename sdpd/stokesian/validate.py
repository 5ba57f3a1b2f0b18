"""The exact and reference checks of the Stokesian bead model, as numbers (the tests assert them).

    NUMBA_NUM_THREADS=1 python -m sdpd.stokesian.validate        # prints one JSON document

- RPY pair and RPY-Blake pair / self blocks against the Oseen and Blake tensors averaged over both
  sphere surfaces by quadrature (the definition of the RPY tensor; exact for the image part);
- the wall self-mobility against Swan & Brady's closed form, Faxen's series (parallel) and
  Brenner's exact series (normal);
- the drag of a sphere (one bead: Stokes), of the robot's head of 81 overlapping beads (6 pi eta
  R_h), of straight bead rods (slender-body theory), the torque and thrust of rotating bead helices
  (resistive-force theory);
- the calibrations (D for kappa_f, bead radius for xi_perp) and the sperm numbers;
- time-step convergence of a short swimming run (forward Euler: first order).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robot import RobotParams, build_robot
from . import bodies, swim
from .rpy import blake_tensor, mobility, oseen_tensor, self_mobility_wall

__all__ = ["sphere_rule", "surface_average", "brenner_normal_drag", "report"]


def sphere_rule(n: int = 24) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points (2 n^2, 3) and weights (sum 1) on the unit sphere: Gauss-Legendre in cos(theta)
    times the uniform rule in phi."""
    x, w = np.polynomial.legendre.leggauss(n)
    ct = np.repeat(x, 2 * n)
    ph = np.tile((np.arange(2 * n) + 0.5) * np.pi / n, n)
    st = np.sqrt(1 - ct**2)
    return np.stack([st * np.cos(ph), st * np.sin(ph), ct], 1), np.repeat(w, 2 * n) / (4 * n)


def surface_average(kernel, xi: NDArray, xj: NDArray, a: float, n: int = 24) -> NDArray:
    """<< kernel(xi + a s, xj + a s') >> over both sphere surfaces, (3, 3)."""
    p, w = sphere_rule(n)
    X, Y = xi + a * p, xj + a * p
    return np.einsum("i,j,ijab->ab", w, w, kernel(X[:, None, :], Y[None, :, :]))


def brenner_normal_drag(h_over_a: float) -> float:
    """Brenner's (1961) exact drag factor of a sphere moving normal to a no-slip plane."""
    al = math.acosh(h_over_a)
    s = 0.0
    for n in range(1, 10_000):
        if (2 * n + 1) * al > 600:  # the remaining terms vanish like exp(-(2n + 1) alpha)
            break
        num = 2 * math.sinh((2 * n + 1) * al) + (2 * n + 1) * math.sinh(2 * al)
        den = 4 * math.sinh((n + 0.5) * al) ** 2 - (2 * n + 1) ** 2 * math.sinh(al) ** 2
        s += n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * (num / den - 1)
    return 4.0 / 3.0 * math.sinh(al) * s


def _rel(a: NDArray, b: NDArray) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


def _mobility_checks(a: float = 0.7, eta: float = 1.3) -> dict[str, Any]:
    def free(X, Y):
        return oseen_tensor(X - Y, eta)

    def image(X, Y):
        return blake_tensor(X, Y, eta, image_only=True)

    out: dict[str, Any] = {}
    e = np.array([0.48, -0.6, 0.64])
    out["rpy_pair_vs_oseen_average"] = {
        f"{s:g}a": _rel(mobility(np.stack([np.zeros(3), s * a * e]), a, eta)[:3, 3:],
                        surface_average(free, np.zeros(3), s * a * e, a))
        for s in (2.2, 3.0, 5.0, 9.0)
    }  # fmt: skip
    xi = np.array([0.0, 0.0, 2.0])
    pairs = {}
    for xj in ([1.1, 0.9, 1.2], [0.0, 0.0, 3.6], [-2.5, 1.0, 0.9]):
        xj = np.array(xj)
        M = mobility(np.stack([xi, xj]), a, eta, wall=True)[:3, 3:]
        ref = surface_average(free, xi, xj, a) + surface_average(image, xi, xj, a)
        pairs[str(xj.tolist())] = _rel(M, ref)
    out["rpy_blake_pair_vs_blake_average"] = pairs
    selfs = {}
    for h in (0.9, 1.2, 3.0):
        x = np.array([0.0, 0.0, h])
        ref = np.eye(3) / (6 * math.pi * eta * a) + surface_average(image, x, x, a)
        selfs[f"h={h:g}"] = _rel(mobility(x[None], a, eta, wall=True), ref)
    out["rpy_blake_self_vs_blake_average"] = selfs
    series = {}
    for hoa in (2.0, 4.0, 16.0):
        s = 1 / hoa
        par, nor = self_mobility_wall(hoa, 1.0, 1.0) * 6 * math.pi
        faxen = 1 - 9 / 16 * s + s**3 / 8 - 45 / 256 * s**4 - s**5 / 16
        series[f"h/a={hoa:g}"] = {"parallel": par, "faxen": faxen, "normal": nor,
                                  "brenner_exact": 1 / brenner_normal_drag(hoa)}  # fmt: skip
    out["wall_self_mobility_over_mu0"] = series
    return out


def _body_checks() -> dict[str, Any]:
    out: dict[str, Any] = {}
    R = bodies.rigid_resistance(np.zeros((1, 3)), 0.7, 1.3)
    out["sphere_drag_over_6pi_eta_a"] = float(R[0, 0] / (6 * math.pi * 1.3 * 0.7))
    p = RobotParams(head_spacing=0.437)
    r = build_robot(p)
    Rh = bodies.rigid_resistance(r.positions[r.head], swim.PAPER_RADIUS, 100.0)
    out["head_drag"] = {"beads": len(r.head), "drag": float(Rh[0, 0]),
                        "six_pi_eta_R_h": 6 * math.pi * 100.0 * p.head_radius}  # fmt: skip
    rods = {}
    for n in (20, 40, 80):
        x = bodies.rod_positions(n, 1.0)
        Rr = bodies.rigid_resistance(x, 1.0, 1.0)
        perp, par = bodies.sbt_rod_drag(float(n), 1.0, 1.0)
        rods[f"L/a={n}"] = {"perp_over_sbt": float(Rr[1, 1] / n / perp),
                            "par_over_sbt": float(Rr[0, 0] / n / par)}  # fmt: skip
    out["rod_spacing_a_vs_slender_body"] = rods
    hel = {}
    for turns in (1, 2, 4):
        x = bodies.helix_positions(1.0, 6.0, turns, 0.2)
        arc = turns * math.hypot(2 * math.pi, 6.0)
        F, T = bodies.helix_thrust(x, 0.1, 1.0, 1.0)
        hel[f"turns={turns}"] = {
            "thrust_over_rft": F / bodies.rft_helix_thrust(1.0, 6.0, arc, 0.1, 1.0, 1.0),
            "torque_over_rft": T / bodies.rft_helix_torque(1.0, 6.0, arc, 0.1, 1.0, 1.0),
        }
    out["helix_R1_pitch6_a0.1_vs_rft"] = hel
    return out


def _calibration_checks() -> dict[str, Any]:
    base = RobotParams(head_spacing=0.437)
    D = bodies.calibrate_spacing(base)
    p = base.with_(filament_spacing=D)
    a = bodies.calibrate_radius(p)
    drag = bodies.flagellum_drag(p, a)
    sp = {f"{w:g}": 10.0 * (drag["xi_perp"] * w / bodies.beam_kappa_f(p)) ** 0.25
          for w in (0.6, 0.8, 1.0, 1.2)}  # fmt: skip
    d12 = bodies.flagellum_drag(base.with_(filament_spacing=1.2), a)
    return {"D": D, "kappa_f": bodies.beam_kappa_f(p), "bead_radius": a, **drag, "Sp": sp,
            "D=1.2": {"kappa_f": bodies.beam_kappa_f(base.with_(filament_spacing=1.2)),
                      "xi_perp": d12["xi_perp"]}}  # fmt: skip


def _timestep_check() -> dict[str, Any]:
    pre = swim.PRESETS["smoke"].with_(measure_beats=1)
    dt0 = 0.5 * swim.stability_limit(swim.build_bead_robot(pre, 4.0), pre, False)
    ends = [swim.run_stokes_swim(pre, 4.0, dt=dt0 / m, progress=False).com[-1] for m in (1, 2, 4)]
    e1, e2 = float(np.linalg.norm(ends[0] - ends[1])), float(np.linalg.norm(ends[1] - ends[2]))
    return {"dt": dt0, "end_change_dt_to_dt/2": e1, "end_change_dt/2_to_dt/4": e2,
            "ratio": e1 / e2}  # fmt: skip


def report() -> dict[str, Any]:
    """All the checks as one JSON-serialisable dict."""
    return {"mobility": _mobility_checks(), "bodies": _body_checks(),
            "calibration": _calibration_checks(), "time_step": _timestep_check()}  # fmt: skip


if __name__ == "__main__":
    print(json.dumps(report(), indent=1, default=float))
