"""Rigid bead bodies in Stokes flow: resistance matrices, slender-body and resistive-force theory,
and the two calibrations of the bead robot (filament spacing D and bead radius a).

A rigid body made of beads moves with ``u_i = U + Omega x (x_i - c)``, i.e. ``u = K (U, Omega)``
with ``K`` (3N x 6); the bead forces are ``F = M^-1 u`` and the body's resistance matrix (6 x 6,
force and torque about c per unit velocity and angular velocity) is ``R = K^T M^-1 K``
(:func:`rigid_resistance`). The reference answers the tests compare it with:

- a sphere: ``6 pi eta a`` (Stokes 1851);
- a straight slender rod of length L and radius b, slender-body theory to O(1 / ln^2):
  ``xi_perp = 4 pi eta / (ln(L / b) + ln 2 - 1/2)``, ``xi_par = 2 pi eta / (ln(L / b) + ln 2 -
  3/2)`` per length (Cox, J. Fluid Mech. 44, 791, 1970; Batchelor, J. Fluid Mech. 44, 419, 1970:
  the spheroid's 1/2 and -1/2 shifted by the log-mean radius of a cylinder);
- a helix rotating about its axis at Omega and held from translating: resistive-force theory with
  Lighthill's coefficients (Lighthill, SIAM Rev. 18, 161, 1976): per arc length ``xi_perp = 4 pi
  eta / (ln(2 q / b) + 1/2)``, ``xi_par = 2 pi eta / ln(2 q / b)``, ``q = 0.09 Lambda`` (Lambda
  the wavelength measured along the arc), and the axial force ``F = (xi_perp - xi_par) sin(th)
  cos(th) Omega R_helix s`` over arc length s, pitch angle th (Lauga & Powers, Rep. Prog. Phys. 72,
  096601, 2009, Sec. 4.2), and the torque ``Omega R_helix^2 s (xi_par sin^2 th + xi_perp cos^2
  th)``. RFT's local drag ignores the interactions between turns: its torque is good to a few
  per cent here, but its thrust, a difference of the two coefficients, comes out too high, by a
  factor that grows with the number of turns; that RFT misses the length dependence of the thrust
  is reported by Rodenborn, Chen, Swinney, Liu & Zhang (PNAS 110, E338, 2013).

Calibrations of the robot (:func:`calibrate_spacing`, :func:`calibrate_radius`): D so that the
fluid-free beam test of Eq. A5 (:func:`beam_kappa_f`, the test of ``sdpd.calibrate``) gives
kappa_f = 7938.6, then
the bead radius a so that the straight flagellum's rigid normal drag per length is xi_perp = 502.7
at eta = 100 (the paper's two calibration values). :func:`radius_for_drag` instead matches a
drag measured elsewhere (an SDPD drag test, normal or axial, in its periodic box).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..robot import RobotParams, build_robot, static_equilibrium
from .ewald import mobility
from .rpy import axial_slip_matrix, check_axial_slip, check_inputs

__all__ = [
    "radius_and_eta_for_drags",
    "radius_and_slip_for_drags",
    "rigid_resistance",
    "rod_positions",
    "helix_positions",
    "sbt_rod_drag",
    "rft_helix_thrust",
    "rft_helix_torque",
    "helix_thrust",
    "flagellum_drag",
    "radius_for_drag",
    "beam_kappa_f",
    "calibrate_spacing",
    "calibrate_radius",
    "PAPER_KAPPA_F",
    "PAPER_XI_PERP",
    "ETA",
]

PAPER_KAPPA_F = 7938.6
"""Bending stiffness of the paper's beam test (Eq. A5) [energy length]."""
PAPER_XI_PERP = 502.7
"""Normal drag coefficient per length of the paper's flagellum [force time / length^2]."""
ETA = 100.0
"""Shear viscosity of the SDPD fluid (Table IV) [mass / (length time)]."""


def _skew(d: NDArray) -> NDArray[np.float64]:
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


def rigid_resistance(
    positions: NDArray,
    radius: float,
    eta: float,
    wall: bool = False,
    center: NDArray | None = None,
    box: tuple[float, float, float] | None = None,
    axial_slip: float = 0.0,
    sections: NDArray | None = None,
) -> NDArray[np.float64]:
    """6 x 6 resistance (F, T about center) per (U, Omega) of a rigid body of beads (n, 3):
    R = K^T M^-1 K, M the RPY (or RPY-Blake, or periodic in box) mobility; center defaults to
    the bead centroid. axial_slip > 0 adds axial_slip / (6 pi eta a) along the filaments of
    sections ((N + 1, 4) bead indices; `rpy.add_axial_slip`)."""
    x = check_inputs(positions, radius, eta, wall)
    check_axial_slip(axial_slip)
    if axial_slip > 0 and sections is None:
        raise ValueError(f"axial_slip={axial_slip!r} needs the sections of the filaments")
    c = x.mean(axis=0) if center is None else np.asarray(center, dtype=np.float64)
    n = x.shape[0]
    K = np.zeros((3 * n, 6))
    for i in range(n):
        K[3 * i : 3 * i + 3, :3] = np.eye(3)
        K[3 * i : 3 * i + 3, 3:] = -_skew(x[i] - c)  # Omega x d = -[d]x Omega
    M = mobility(x, radius, eta, wall, box=box)
    if axial_slip > 0:
        M += axial_slip_matrix(x, sections, axial_slip / (6 * math.pi * eta * radius))
    cho = np.linalg.cholesky(M)
    Y = np.linalg.solve(cho, K)
    return Y.T @ Y


def rod_positions(n: int, spacing: float) -> NDArray[np.float64]:
    """n beads on the x axis, spacing apart, centred at the origin."""
    if n < 1 or not spacing > 0:
        raise ValueError(f"rod_positions: n={n!r} >= 1 and spacing={spacing!r} > 0 expected")
    x = np.zeros((n, 3))
    x[:, 0] = (np.arange(n) - 0.5 * (n - 1)) * spacing
    return x


def helix_positions(
    helix_radius: float, pitch: float, turns: float, spacing: float
) -> NDArray[np.float64]:
    """Beads spaced ``spacing`` apart in arc length on a right-handed helix about the x axis."""
    if min(helix_radius, pitch, turns, spacing) <= 0:
        raise ValueError(
            f"helix_positions: helix_radius={helix_radius!r}, pitch={pitch!r}, turns={turns!r}, "
            f"spacing={spacing!r} must all be > 0"
        )
    arc_per_turn = math.hypot(2.0 * math.pi * helix_radius, pitch)
    n = int(round(turns * arc_per_turn / spacing)) + 1
    phi = np.linspace(0.0, 2.0 * math.pi * turns, n)
    return np.stack(
        [pitch * phi / (2 * math.pi), helix_radius * np.cos(phi), helix_radius * np.sin(phi)], 1
    )


def sbt_rod_drag(length: float, radius: float, eta: float) -> tuple[float, float]:
    """(xi_perp, xi_par) per length of a slender cylinder (Cox 1970) to O(1 / ln^2)."""
    lg = math.log(length / radius)
    return (
        4.0 * math.pi * eta / (lg + math.log(2.0) - 0.5),
        2.0 * math.pi * eta / (lg + math.log(2.0) - 1.5),
    )


def rft_helix_thrust(
    helix_radius: float, pitch: float, arc_length: float, radius: float, eta: float, omega: float
) -> float:
    """Axial force of a helix rotating at omega about its axis, held in place, by resistive-force
    theory with Lighthill's coefficients (module docstring): the force the right-handed helix of
    helix_positions exerts on the fluid along its axis (negative for omega > 0)."""
    wavelength_arc = math.hypot(2.0 * math.pi * helix_radius, pitch)
    q = 0.09 * wavelength_arc
    lg = math.log(2.0 * q / radius)
    xi_perp = 4.0 * math.pi * eta / (lg + 0.5)
    xi_par = 2.0 * math.pi * eta / lg
    th = math.atan2(2.0 * math.pi * helix_radius, pitch)  # angle between tangent and axis
    # Force on the fluid along +x of the right-handed helix of helix_positions: u . t > 0 and
    # t_x > 0, so f_x = (xi_par - xi_perp)(u . t) t_x < 0.
    return -(xi_perp - xi_par) * math.sin(th) * math.cos(th) * omega * helix_radius * arc_length


def helix_thrust(
    positions: NDArray, radius: float, eta: float, omega: float
) -> tuple[float, float]:
    """(axial force, axial torque) that a rigid bead helix about the x axis, rotating at omega
    about it and not translating, exerts on the fluid: (R (0, Omega))_x and its torque."""
    R = rigid_resistance(positions, radius, eta, center=np.zeros(3))
    return float(R[0, 3] * omega), float(R[3, 3] * omega)


def rft_helix_torque(
    helix_radius: float, pitch: float, arc_length: float, radius: float, eta: float, omega: float
) -> float:
    """Axial torque of the rotating helix by resistive-force theory (module docstring)."""
    q = 0.09 * math.hypot(2.0 * math.pi * helix_radius, pitch)
    lg = math.log(2.0 * q / radius)
    xi_perp = 4.0 * math.pi * eta / (lg + 0.5)
    xi_par = 2.0 * math.pi * eta / lg
    th = math.atan2(2.0 * math.pi * helix_radius, pitch)
    s2, c2 = math.sin(th) ** 2, math.cos(th) ** 2
    return omega * helix_radius**2 * arc_length * (xi_par * s2 + xi_perp * c2)


def flagellum_drag(
    params: RobotParams,
    radius: float,
    eta: float = ETA,
    box: tuple[float, float, float] | None = None,
    head: bool = False,
    axial_slip: float = 0.0,
) -> dict[str, float]:
    """Rigid drag of the straight flagellum alone (head removed; head=True: of the whole
    straight robot, still per flagellum length): per length L = N l_b, normal (xi_perp, mean of
    the two normal directions) and tangential (xi_par), held from rotating; xi_y_free:
    F_y / (L U_y) of the body free to rotate (the SDPD drag test's protocol). In a periodic box
    the k = 0 mode is left out: a net force is balanced by the mean pressure gradient, as the
    SDPD test's counter-force on the fluid balances the pull. axial_slip: the filament beads'
    extra self-mobility along their filament (`StokesPreset.axial_slip`)."""
    robot = build_robot(params.with_(amplitude=0.0, b1=0.0, b2=0.0))
    if not head:
        robot = robot.without_head()
    R = rigid_resistance(robot.positions, radius, eta, box=box, axial_slip=axial_slip,
                         sections=robot.sections)  # fmt: skip
    L = params.n_segments * params.l_b
    return {"xi_perp": 0.5 * (R[1, 1] + R[2, 2]) / L, "xi_par": R[0, 0] / L, "L": L,
            "xi_y_free": 1.0 / (L * np.linalg.inv(R)[1, 1])}  # fmt: skip


def beam_kappa_f(params: RobotParams, q: float = 0.1) -> float:
    """kappa_f of the fluid-free beam test (Eq. A5): head held, no actuation, a force on every
    flagellum bead totalling q L along z; least-squares fit of the centreline deflection to
    dz = q x'^2 (6 L^2 - 4 L x' + x'^2) / (24 kappa_f), x' from the head surface."""
    if not (math.isfinite(q) and q > 0):
        raise ValueError(f"q={q!r}: the uniform load must be finite and > 0")
    p = params.with_(amplitude=0.0, b1=0.0, b2=0.0)
    robot = build_robot(p)
    L = p.n_segments * p.l_b
    ext = np.zeros_like(robot.positions)
    ext[robot.flagellum, 2] = q * L / robot.flagellum.size
    x = static_equilibrium(robot, 0.0, external=ext, fixed=robot.head, n_load_steps=1)
    cl0, cl = robot.centerline(robot.positions), robot.centerline(x)
    xp = cl0[:, 0] - (robot.center[0] + p.head_radius)
    g = xp**2 * (6 * L**2 - 4 * L * xp + xp**2) / 24.0  # Eq. A5 times kappa_f / q
    dz = cl[:, 2] - cl0[:, 2]
    return float(q * (g @ g) / (g @ dz))


def calibrate_spacing(
    base: RobotParams | None = None, kappa_f: float = PAPER_KAPPA_F, bracket=(1.0, 2.0)
) -> float:
    """Filament spacing D at which the fluid-free beam test (Eq. A5, head clamped, x' from the
    head surface, q = 0.1) gives kappa_f; brentq in bracket."""
    p = base or RobotParams()

    def excess(D: float) -> float:
        return beam_kappa_f(p.with_(filament_spacing=D)) - kappa_f

    return float(brentq(excess, *bracket, xtol=1e-6))


def calibrate_radius(
    params: RobotParams, xi_perp: float = PAPER_XI_PERP, eta: float = ETA, bracket=(0.05, 1.5)
) -> float:
    """Bead radius a at which the straight flagellum's rigid normal drag per length is xi_perp."""

    def excess(a: float) -> float:
        return flagellum_drag(params, a, eta)["xi_perp"] - xi_perp

    return float(brentq(excess, *bracket, xtol=1e-6))


def radius_for_drag(
    params: RobotParams,
    xi: float,
    pull: str = "normal",
    box: tuple[float, float, float] | None = None,
    eta: float = ETA,
    bracket=(0.005, 1.5),
    head: bool = False,
) -> float:
    """Bead radius a at which the straight flagellum pulled as in the SDPD drag test
    (`sdpd.drag.pulled_drag`; head=True: the whole straight robot) has the drag per length xi:
    normal (along y, free to rotate: `flagellum_drag`'s xi_y_free) or axial (xi_par), in a
    periodic box or free space. A drag outside what the bracket's radii give is a ValueError
    naming it."""
    key = {"normal": "xi_y_free", "axial": "xi_par"}.get(pull)
    if key is None:
        raise ValueError(f"radius_for_drag: pull={pull!r}: choose 'normal' or 'axial'")

    def excess(a: float) -> float:
        return flagellum_drag(params, a, eta, box=box, head=head)[key] - xi

    lo, hi = excess(bracket[0]), excess(bracket[1])
    if not (math.isfinite(xi) and lo < 0 < hi):
        raise ValueError(
            f"radius_for_drag: xi={xi!r} ({pull}) lies outside {xi + lo:.4g}..{xi + hi:.4g}, "
            f"the drags of bead radii {bracket[0]}..{bracket[1]}"
        )
    return float(brentq(excess, *bracket, xtol=1e-6))


def radius_and_eta_for_drags(
    params: RobotParams,
    xi_perp: float,
    xi_par: float,
    box: tuple[float, float, float] | None = None,
    bracket=(0.005, 1.5),
) -> tuple[float, float]:
    """Bead radius a and viscosity eta at which the straight flagellum has both drags per
    length of the SDPD drag test, normal (free to rotate) and axial, in a periodic box or free
    space. Stokes drag is linear in eta, so the ratio xi_perp / xi_par fixes a alone and eta
    then follows from xi_perp. A ratio that no radius in the bracket gives is a ValueError
    naming the ratio and the range the bead model spans."""
    if not (math.isfinite(xi_perp) and math.isfinite(xi_par) and xi_perp > 0 and xi_par > 0):
        raise ValueError(f"radius_and_eta_for_drags: xi_perp={xi_perp!r}, xi_par={xi_par!r} "
                         "must be finite and > 0")  # fmt: skip
    target = xi_perp / xi_par

    def ratio(a: float) -> float:
        d = flagellum_drag(params, a, ETA, box=box)
        return d["xi_y_free"] / d["xi_par"]

    lo, hi = ratio(bracket[0]), ratio(bracket[1])
    if not lo < target < hi:
        raise ValueError(
            f"radius_and_eta_for_drags: xi_perp / xi_par = {target:.4g} lies outside "
            f"{lo:.4g}..{hi:.4g}, the ratios of bead radii {bracket[0]}..{bracket[1]}: no bead "
            "model of this flagellum has both drags"
        )
    a = float(brentq(lambda r: ratio(r) - target, *bracket, xtol=1e-6))
    return a, ETA * xi_perp / flagellum_drag(params, a, ETA, box=box)["xi_y_free"]


def radius_and_slip_for_drags(
    params: RobotParams,
    xi_perp: float,
    xi_par: float,
    box: tuple[float, float, float] | None = None,
    eta: float = ETA,
    radius_bracket=(0.05, 1.0),
    slip_bracket=(0.0, 50.0),
) -> tuple[float, float]:
    """Bead radius a and axial slip s (`StokesPreset.axial_slip`) at which the straight
    flagellum in a fluid of viscosity eta has both drags per length of the SDPD drag test,
    normal (free to rotate) and axial: the slip lowers the axial drag alone (nearly), so for
    each radius it is the slip that gives xi_par, and the radius is the one whose normal drag at
    that slip is xi_perp (a radius too thin for xi_par without slip takes none). Drags no pair in
    the brackets gives are a ValueError naming them."""
    if not (math.isfinite(xi_perp) and math.isfinite(xi_par) and xi_perp > 0 and xi_par > 0):
        raise ValueError(f"radius_and_slip_for_drags: xi_perp={xi_perp!r}, xi_par={xi_par!r} "
                         "must be finite and > 0")  # fmt: skip

    def slip(a: float) -> float:
        def excess(s: float) -> float:
            return flagellum_drag(params, a, eta, box=box, axial_slip=s)["xi_par"] - xi_par

        lo, hi = excess(slip_bracket[0]), excess(slip_bracket[1])
        if lo <= 0:  # a bead this thin is below xi_par without slip
            return slip_bracket[0]
        if hi > 0:
            raise ValueError(
                f"radius_and_slip_for_drags: xi_par={xi_par!r} lies outside "
                f"{xi_par + hi:.4g}..{xi_par + lo:.4g}, the axial drags of radius {a:.4g} at "
                f"slips {slip_bracket[0]}..{slip_bracket[1]}"
            )
        return float(brentq(excess, *slip_bracket, xtol=1e-7))

    def normal_excess(a: float) -> float:
        return flagellum_drag(params, a, eta, box=box, axial_slip=slip(a))["xi_y_free"] - xi_perp

    a = float(brentq(normal_excess, *radius_bracket, xtol=1e-6))
    return a, slip(a)
