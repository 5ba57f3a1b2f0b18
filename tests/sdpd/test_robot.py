"""The bead-spring microrobot (sdpd.robot): geometry, Eq. 1 rest lengths, force invariants."""

import numpy as np
import pytest

from sdpd.robot import (
    RobotParams,
    build_robot,
    dry_dynamics,
    filament_rest_lengths,
    static_equilibrium,
)


def _forces(robot, pos, t):
    f = np.zeros_like(pos)
    robot.compute(pos, t, f)
    return f


def test_geometry_follows_appendix():
    p = RobotParams()
    r = build_robot(p, center=(5.0, 6.0, 7.0))
    assert p.n_segments == 23 and r.sections.shape == (24, 4)
    x = r.positions
    head, fl = x[r.head], x[r.flagellum]
    assert np.all(np.linalg.norm(head - [5, 6, 7], axis=1) <= p.head_radius + 1e-9)
    assert fl[:, 0].min() == pytest.approx(5 + p.head_radius)  # head towards -x
    assert fl[:, 0].max() == pytest.approx(5 + p.head_radius + 23 * p.l_b)
    f1, f2, f3, f4 = (x[r.sections[:, k]] for k in range(4))
    np.testing.assert_allclose(f1[:, 2], 7.0)  # filaments 1, 3 in the xy plane
    np.testing.assert_allclose(f3[:, 2], 7.0)
    np.testing.assert_allclose(f2[:, 1], 6.0)  # filaments 2, 4 in the xz plane
    np.testing.assert_allclose(f4[:, 1], 6.0)
    np.testing.assert_allclose(f1[:, 1] - f3[:, 1], p.filament_spacing)


@pytest.mark.parametrize("t", [0.0, 7.3])
def test_straight_unactuated_robot_feels_no_force(t):
    r = build_robot(RobotParams(b1=0.0, b2=0.0, amplitude=0.0))
    assert np.max(np.abs(_forces(r, r.positions, t))) < 1e-9


def test_ramp_starts_from_rest():
    """At t = 0 the ramp C (1 - exp(-t/tau_r)) is zero: the straight robot is at rest."""
    r = build_robot(RobotParams())
    assert np.max(np.abs(_forces(r, r.positions, 0.0))) < 1e-9
    assert np.max(np.abs(_forces(r, r.positions, 5.0))) > 1.0


def test_rest_lengths_follow_eq1():
    p = RobotParams(omega=0.8, tau_r=10.0)
    out = np.empty((4, p.n_segments))
    t = 13.7
    filament_rest_lengths(t, p.l_b, p.amplitude, p.wave_number, p.b1, p.b2, p.omega, p.tau_r, out)
    i = np.arange(1, p.n_segments + 1)
    c = 1 - np.exp(-t / p.tau_r)
    s = np.sin(p.wave_number * p.l_b * i - p.omega * t)
    np.testing.assert_allclose(out[0], p.l_b + c * (p.amplitude * s + p.b1), rtol=1e-14)
    np.testing.assert_allclose(out[1], p.l_b + c * p.b2, rtol=1e-14)
    np.testing.assert_allclose(out[2], p.l_b - c * (p.amplitude * s + p.b1), rtol=1e-14)
    np.testing.assert_allclose(out[3], p.l_b - c * p.b2, rtol=1e-14)


def test_internal_forces_sum_to_zero_and_no_torque():
    r = build_robot(RobotParams(omega=1.2))
    rng = np.random.default_rng(3)
    pos = r.positions + 0.05 * rng.normal(size=r.positions.shape)
    f = _forces(r, pos, 4.2)
    assert np.abs(f).max() > 100.0
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-8)
    np.testing.assert_allclose(np.cross(pos, f).sum(axis=0), 0.0, atol=1e-7)


def test_forces_land_at_offset_in_global_array():
    r = build_robot(RobotParams())
    rng = np.random.default_rng(0)
    local = r.positions + 0.02 * rng.normal(size=r.positions.shape)
    f_local = _forces(r, local, 3.0)
    r.place(offset=10)
    glob = np.concatenate([np.zeros((10, 3)), local, np.zeros((5, 3))])
    f_glob = _forces(r, glob, 3.0)
    np.testing.assert_allclose(f_glob[10:-5], f_local, rtol=1e-12)
    assert not f_glob[:10].any() and not f_glob[-5:].any()


def test_intrinsic_curvature_in_beating_plane():
    """b1 alone bends the free flagellum into an arc of curvature 2 b1 / (l_b D) in the xy plane."""
    p = RobotParams(amplitude=0.0, b2=0.0)
    r = build_robot(p)
    x = static_equilibrium(r, 1e9, fixed=r.head, n_load_steps=4)
    cl = r.centerline(x)
    d = np.diff(cl, axis=0)
    turn = np.diff(np.arctan2(d[:, 1], d[:, 0])) / np.linalg.norm(d[1:], axis=1)
    np.testing.assert_allclose(-turn, 2 * p.b1 / (p.l_b * p.filament_spacing), rtol=2e-3)
    assert np.abs(cl[:, 2]).max() < 1e-9


@pytest.mark.parametrize("b2", [0.0, 0.015])
def test_b2_zero_keeps_beat_planar(b2):
    """Actuated with b2 = 0 the flagellum beats in the xy plane only; b2 != 0 leaves it."""
    p = RobotParams(b2=b2, omega=3.0, tau_r=0.0)
    r = build_robot(p)
    x = dry_dynamics(r, r.positions, 0.0, 1.0, dt=1e-3, gamma=2000.0, fixed=r.head)
    cl = r.centerline(x)
    assert np.ptp(cl[:, 1]) > 0.05  # it beats
    if b2 == 0.0:
        assert np.abs(cl[:, 2] - cl[0, 2]).max() < 1e-10
    else:
        assert np.abs(cl[:, 2] - cl[0, 2]).max() > 1e-3


def test_bad_parameters_rejected():
    with pytest.raises(ValueError, match="head_radius"):
        RobotParams(head_radius=-1.0)
    with pytest.raises(ValueError, match="non-positive rest length"):
        RobotParams(amplitude=0.4, b1=0.05)
    with pytest.raises(ValueError, match="junction_cutoff"):
        build_robot(RobotParams(junction_cutoff=0.01))


def test_beam_calibration_fits_eq_a5():
    """The fluid-free beam test is linear elastic: the Eq. A5 fit leaves residuals far below the
    deflection, kappa_f does not depend on q, and a synthetic Eq. A5 curve is fitted exactly."""
    from sdpd.calibrate import beam_deflection, fit_eq_a5, sperm_number

    a = beam_deflection(q=0.1)
    b = beam_deflection(q=0.05)
    assert a["rms_residual"] < 0.01 * a["tip_deflection"]
    assert b["kappa_f"] == pytest.approx(a["kappa_f"], rel=1e-3)
    xp = np.linspace(0, 10, 24)
    dz = 0.1 * xp**2 * (600 - 40 * xp + xp**2) / (24 * 7938.6)
    k, err, rms = fit_eq_a5(xp, dz, 0.1, 10.0)
    assert k == pytest.approx(7938.6, rel=1e-12) and err < 1e-6 and rms < 1e-15
    assert sperm_number(10.0, 502.7, 0.6, 7938.6) == pytest.approx(4.41, abs=0.01)
    assert sperm_number(10.0, 502.7, 1.2, 7938.6) == pytest.approx(5.25, abs=0.01)
