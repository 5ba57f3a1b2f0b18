"""Exact answers of the Frenet-Serret kernels: helices, planarity, orthonormality, convergence."""

import math

import numpy as np
import pytest

from microrobot_env import CASES, Gait
from microrobot_env import kinematics as kin

NO_NOISE = np.zeros((0, 2))


def start(t=(1.0, 0.0, 0.0), n=(0.0, 1.0, 0.0)):
    frame = np.zeros((4, 3))
    frame[1], frame[2] = t, n
    frame[3] = np.cross(frame[1], frame[2])
    return frame


def euler_path(gait: Gait, dt: float, n_sub: int, frame=None):
    frame = start() if frame is None else frame
    traj = np.zeros((n_sub, 3))
    kin.euler_substeps(frame, *gait.as_tuple(), dt, n_sub, NO_NOISE, 0.0, 0.0, traj, 1)
    return frame, traj


def helix_geometry(gait: Gait, frame0, points):
    """Radius, pitch of the points about the axis of the Darboux vector through their centre."""
    omega = gait.v * (gait.tau * frame0[1] + gait.kappa * frame0[3])
    k = omega / np.linalg.norm(omega)
    axial = points @ k
    perp = points - np.outer(axial, k)
    centre = perp.mean(axis=0)
    radius = np.linalg.norm(perp - centre, axis=1)
    return radius, axial


@pytest.mark.parametrize("case", ["II", "III", "IV"])
@pytest.mark.parametrize("g", [0, 1])
def test_constant_gait_is_the_analytic_helix(case, g):
    gait = CASES[case][g]
    w = gait.angular_frequency
    period = 2 * math.pi / w
    n_per = 4000
    dt = period / n_per
    frame0 = start()
    frame, pts = euler_path(gait, dt, 10 * n_per, frame0.copy())
    radius, axial = helix_geometry(gait, frame0, pts)
    # The Euler points lie on a helix whose radius is scaled by (w dt / 2) / sin(w dt / 2).
    assert np.allclose(radius, gait.radius, rtol=1e-4)
    pitch = axial[n_per:] - axial[:-n_per]
    assert np.allclose(pitch, gait.pitch, rtol=1e-4, atol=1e-12)
    # After exactly one period of the angular frequency v sqrt(kappa^2 + tau^2) the frame is back.
    assert np.allclose(frame[1:], frame0[1:], atol=1e-10)


@pytest.mark.parametrize("case", ["I", "II", "IV"])
def test_exact_interval_matches_helix_and_period(case):
    gait = CASES[case][0]
    period = 2 * math.pi / gait.angular_frequency
    frame0 = start()
    frame = frame0.copy()
    kin.exact_interval(frame, *gait.as_tuple(), period)
    assert np.allclose(frame[1:], frame0[1:], atol=1e-12)
    # one period advances exactly one pitch along the helix vector
    axis = gait.tau * frame0[1] + gait.kappa * frame0[3]
    axis /= np.linalg.norm(axis)
    assert np.dot(frame[0], axis) == pytest.approx(gait.pitch, abs=1e-12)
    # a quarter period: distance from the axis is the radius
    q = frame0.copy()
    kin.exact_interval(q, *gait.as_tuple(), period / 4)
    centre = frame0[0] + gait.radius * frame0[2]
    d = q[0] - centre
    assert np.linalg.norm(d - np.dot(d, axis) * axis) == pytest.approx(gait.radius, rel=1e-12)


def test_euler_converges_to_exact_first_order():
    gait = CASES["IV"][1]
    T = 0.5
    exact = start()
    kin.exact_interval(exact, *gait.as_tuple(), T)
    errors = []
    for n in (250, 500, 1000, 2000):
        frame, _ = euler_path(gait, T / n, n)
        errors.append(np.linalg.norm(frame[0] - exact[0]))
        assert np.allclose(frame[1:], exact[1:], atol=1e-10)  # the rotation itself is exact
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.allclose(ratios, 2.0, rtol=0.02)
    assert errors[-1] < 1e-3


def test_planar_case_stays_in_its_plane():
    frame, pts = euler_path(CASES["I"][1], 0.002, 100_000)
    assert np.all(pts[:, 2] == 0.0)
    assert np.array_equal(frame[3], [0.0, 0.0, 1.0]) or np.allclose(frame[3], [0, 0, 1], atol=1e-14)
    assert np.all(frame[1:3, 2] == 0.0)


def test_frame_stays_orthonormal_over_a_million_substeps():
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    frame = start(q[0], q[1])
    for noise in (np.zeros((0, 2)), rng.standard_normal((1_000_000, 2))):
        f = frame.copy()
        kin.euler_substeps(f, 2.1, 5.5, 7.7, 0.002, 1_000_000, noise, 0.4, 0.4, np.zeros((0, 3)), 1)
        tnb = f[1:]
        assert np.abs(tnb @ tnb.T - np.eye(3)).max() < 1e-10
        assert np.allclose(np.cross(f[1], f[2]), f[3], atol=1e-10)


def test_motility_noise_enters_as_euler_maruyama_increment():
    """One substep with noise equals a rotation by Omega dt + v (tau_xi t + kappa_xi b) sqrt(dt)."""
    gait = CASES["IV"][0]
    dt, sk, st = 0.002, 0.3, 0.5
    noise = np.array([[1.3, -0.7]])
    frame = start()
    kin.euler_substeps(frame, *gait.as_tuple(), dt, 1, noise, sk, st, np.zeros((0, 3)), 1)
    ref = start()
    v = gait.v
    w = v * (
        (gait.tau * dt + st * -0.7 * math.sqrt(dt)) * ref[1]
        + (gait.kappa * dt + sk * 1.3 * math.sqrt(dt)) * ref[3]
    )
    ref[0] += v * dt * ref[1]
    kin.rotate_frame(ref, *w)
    assert np.allclose(frame, ref, atol=1e-15)
    # Rodrigues against the matrix exponential of the skew matrix
    th = np.linalg.norm(w)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
    assert np.allclose(ref[1:], (R @ start()[1:].T).T, atol=1e-15)
