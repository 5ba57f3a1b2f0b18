"""Trajectory analysis recovers the gait of synthetic helices (sdpd.analysis)."""

import numpy as np
import pytest

from sdpd import analysis as an

GAITS = [(1.0, 0.5, 0.3), (0.37, 1.3, -0.8), (2.0, 6.5, 1.0), (0.05, 0.2, 0.0)]


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("gait", GAITS)
def test_body_frame_twist_recovers_helix(gait):
    v, kappa, tau = gait
    rng = np.random.default_rng(1)
    period = 0.4 / (v * np.hypot(kappa, tau))  # 0.4 rad of helix turn per beat
    t = np.arange(0, 6 * period + 1e-12, period / 10)
    pos, rot = an.synthetic_helix(t, v, kappa, tau, r0=rng.normal(size=3), R0=_random_rotation(rng))
    g = an.estimate_gait(t, pos, rot, period, t_start=period)
    assert g.n_beats == 5
    np.testing.assert_allclose([g.v, g.kappa, g.tau], gait, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("gait", GAITS[:3])
def test_trajectory_fit_recovers_helix_with_wobble(gait):
    """A body-fixed wobble inside each beat (the head's yaw) moves the stroboscopic helix; averaging
    over stroboscopic phases recovers kappa and tau to 1e-3."""
    v, kappa, tau = gait
    period = 0.3 / (v * np.hypot(kappa, tau))
    radius = an.helix_geometry(v, kappa, tau)["radius"]
    t = np.arange(0, 12 * period + 1e-12, period / 32)
    pos, rot = an.synthetic_helix(t, v, kappa, tau)
    ph = 2 * np.pi * t / period
    eps = 0.01 * radius
    wob = eps * np.stack([np.sin(ph), np.cos(ph), np.sin(2 * ph)], axis=1)
    com = pos + np.einsum("nij,nj->ni", rot, wob)
    fit = an.trajectory_helix(t, com, period, t_start=period, n_phases=16)
    assert abs(fit["kappa"] - kappa) <= 1e-3 * kappa
    assert abs(fit["tau"] - tau) <= 1e-3 * max(abs(tau), kappa)
    assert abs(fit["v"] - v) <= 1e-3 * v


def test_trajectory_fit_exact_without_wobble():
    t = np.linspace(0, 10, 201)
    pos, _ = an.synthetic_helix(t, 0.8, 0.9, -0.4)
    fit = an.trajectory_helix(t, pos, period=0.5, n_phases=1)
    np.testing.assert_allclose([fit["v"], fit["kappa"], fit["tau"]], [0.8, 0.9, -0.4], rtol=1e-9)


def test_helix_geometry_and_twist_formula():
    g = an.helix_geometry(2.0, 6.5, 1.0)
    assert g["radius"] == pytest.approx(6.5 / (6.5**2 + 1))
    assert g["pitch"] == pytest.approx(2 * np.pi / (6.5**2 + 1))
    v, k, tau = an.helix_from_twist([0.0, 2.0, 0.0], [0.0, 0.4, 1.2])
    assert (v, k, tau) == pytest.approx((2.0, 0.6, 0.2))  # |W x U| = 2.4, W . U = 0.8
    with pytest.raises(ValueError, match="U = 0"):
        an.helix_from_twist(np.zeros(3), np.ones(3))


def test_rotvec_kabsch_roundtrip():
    rng = np.random.default_rng(0)
    for _ in range(5):
        w = rng.normal(size=3)
        w *= 2.5 / np.linalg.norm(w) * rng.uniform()
        np.testing.assert_allclose(an.rotvec(an.rotation_from_rotvec(w)), w, atol=1e-10)
    A = rng.normal(size=(20, 3))
    R = _random_rotation(rng)
    R_fit, c = an.kabsch(A, A @ R.T + [1.0, 2.0, 3.0])
    np.testing.assert_allclose(R_fit, R, atol=1e-12)
    np.testing.assert_allclose(c, [1.0, 2.0, 3.0], atol=1e-12)


def test_missing_samples_rejected():
    t = np.linspace(0, 1, 11)
    pos, rot = an.synthetic_helix(t, 1, 1, 0)
    with pytest.raises(ValueError, match="whole number of samples per beat"):
        an.beat_series(t, pos, rot, period=0.33)
    with pytest.raises(ValueError, match="need 3 beats"):
        an.trajectory_helix(t, pos, period=0.4)


def test_mean_sem():
    assert an.mean_sem([1.0, 3.0]) == pytest.approx((2.0, 1.0))
    m, s = an.mean_sem([2.0])
    assert m == 2.0 and np.isnan(s)


def test_sliding_series_constant_on_helix():
    period = 0.5
    t = np.arange(0, 3 + 1e-12, period / 8)
    pos, rot = an.synthetic_helix(t, 0.7, 1.1, -0.3)
    s = an.sliding_series(t, pos, rot, period)
    assert len(s["t"]) == len(t) - 8
    np.testing.assert_allclose(s["kappa"], 1.1, rtol=1e-9)
    np.testing.assert_allclose(s["tau"], -0.3, rtol=1e-9)
