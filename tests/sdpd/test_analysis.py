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


def test_estimate_is_the_helix_of_the_mean_twist_with_jackknife_errors():
    """Beats with scattered rotations and displacements: the estimate is helix_from_twist of the
    mean body-frame twist (not the mean of per-beat helices, biased up in kappa), and its error the
    leave-one-beat-out jackknife."""
    rng = np.random.default_rng(7)
    period, n = 1.0, 6
    rot = [_random_rotation(rng)]
    pos = [rng.normal(size=3)]
    for _ in range(n):
        axis = np.array([0.1, 0.0, 0.4]) + 0.3 * rng.normal(size=3)
        ang = np.linalg.norm(axis) * 0.05
        k = axis / np.linalg.norm(axis)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        dR = np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K
        rot.append(rot[-1] @ dR)
        pos.append(pos[-1] + rot[-2] @ (np.array([0.02, 0.001, 0.0]) + 0.003 * rng.normal(size=3)))
    t = np.arange(n + 1) * period
    pos, rot = np.array(pos), np.array(rot)
    tw = [an.twist_per_beat(rot[k], rot[k + 1], pos[k + 1] - pos[k], period) for k in range(n)]
    U = np.array([u for u, _ in tw])
    W = np.array([w for _, w in tw])
    g = an.estimate_gait(t, pos, rot, period, t_start=0.0)
    assert g.n_beats == n
    np.testing.assert_allclose([g.v, g.kappa, g.tau], an.helix_from_twist(U.mean(0), W.mean(0)),
                               rtol=1e-12)  # fmt: skip
    loo = [an.helix_from_twist(np.delete(U, m, 0).mean(0), np.delete(W, m, 0).mean(0))
           for m in range(n)]  # fmt: skip
    jack = np.sqrt((n - 1) / n * ((np.array(loo) - np.mean(loo, 0)) ** 2).sum(0))
    np.testing.assert_allclose([g.v_err, g.kappa_err, g.tau_err], jack, rtol=1e-10)
    per_beat = np.mean([an.helix_from_twist(u, w)[1] for u, w in tw])
    assert per_beat > g.kappa  # the per-beat mean is biased up by the scatter of W


def test_beat_mean_shape_recovers_the_mean_of_a_beating_body_on_a_helix():
    """Body-frame points beating sinusoidally about a mean shape, carried along a helix: the beat
    average is the mean shape relative to the first point, every beat; a drift of the mean
    shows up as the change from beat to beat."""
    period = 0.7
    t = np.arange(0, 4 * period + 1e-12, period / 16)
    pos, rot = an.synthetic_helix(t, 0.6, 1.1, -0.4, R0=_random_rotation(np.random.default_rng(3)))
    s = np.linspace(0.0, 1.0, 5)
    mean = np.stack([s, 0.3 * s**2, -0.1 * s], axis=1)  # (5, 3), first point at the origin
    ph = 2 * np.pi * t / period
    beat = 0.2 * np.sin(ph)[:, None, None] * np.stack([0 * s, s, s**2], axis=1)[None]
    drift = 0.05 * t[:, None, None] * np.stack([0 * s, 0 * s, s], axis=1)[None]
    body = mean[None] + beat + drift
    lab = pos[:, None, :] + np.einsum("kij,kmj->kmi", rot, body) + np.array([1.0, -2.0, 0.5])
    shapes = an.beat_mean_shape(t, lab, rot, period)
    assert shapes.shape == (4, 5, 3)
    for b in range(4):
        t_mid = np.mean(t[16 * b : 16 * (b + 1)])
        np.testing.assert_allclose(shapes[b], mean + drift[0] + 0.05 * t_mid * np.stack(
            [0 * s, 0 * s, s], axis=1), atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(shapes[1:, -1, 2] - shapes[:-1, -1, 2], 0.05 * period, rtol=1e-9)
    with pytest.raises(ValueError, match="points"):
        an.beat_mean_shape(t, lab[:, :, :2], rot, period)
    with pytest.raises(ValueError, match="rot"):
        an.beat_mean_shape(t, lab, rot[:-1], period)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_heading_is_the_cosine_of_the_body_frame_velocity_with_the_flagellum_chord(sign):
    """A rotated, translating body whose flagellum points along body +x (with a beat that
    averages out): +1 moving towards the flagellum, -1 moving head first, 0 sideways."""
    rng = np.random.default_rng(3)
    R = _random_rotation(rng)
    period, n_beats, per = 2.0, 6, 16
    t = np.arange(n_beats * per + 1) * (period / per)
    flag = np.stack([np.linspace(0, 5, 11), np.zeros(11), np.zeros(11)], axis=1)
    beat = np.sin(2 * np.pi * t / period)[:, None] * np.array([0.0, 0.3, 0.0])
    body = flag[None] + beat[:, None, :] * np.linspace(0, 1, 11)[None, :, None]
    u_body = np.array([sign * 0.02, 0.0, 0.0])
    com = t[:, None] * (R @ u_body)[None]
    points = np.einsum("ij,kmj->kmi", R, body) + com[:, None]
    rot = np.broadcast_to(R, (t.size, 3, 3))
    assert an.heading(t, com, rot, points, period, 2.0) == pytest.approx(sign, abs=1e-9)
    side = t[:, None] * (R @ np.array([0.0, 0.0, 0.02]))[None]
    assert an.heading(t, side, rot, points + (side - com)[:, None], period, 2.0) == pytest.approx(
        0.0, abs=1e-9
    )
    assert np.isnan(an.heading(t, com, rot, points, period, t[-1]))  # no whole beat


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_beat_waveform_recovers_the_amplitude_phase_and_direction_of_a_travelling_wave(direction):
    """A flagellum along body x carrying y = a(s) cos(omega t - direction k s) and an axial
    oscillation b s sin(omega t), in a rotating, translating body frame: the first harmonic's
    transverse and axial amplitudes are a(s) and b s, the phase falls (direction +1, a wave
    towards the tip) or rises along s, the wave speed is direction / k and the normal is body y."""
    rng = np.random.default_rng(5)
    period, per, n_beats, k = 1.5, 32, 4, 0.7
    omega = 2 * np.pi / period
    t = np.arange(n_beats * per + 1) * (period / per) + 0.3
    s = np.linspace(0.0, 6.0, 13)
    a = 0.05 * s + 0.01 * s**2  # the junction (s = 0) does not move: positions are relative to it
    y = a[None] * np.cos(omega * t[:, None] - direction * k * s[None])
    x = s[None] + 0.02 * s[None] * np.sin(omega * t[:, None])
    body = np.stack([x, y, 0.0 * y], axis=-1)
    rot = np.stack([_random_rotation(rng)] * t.size)  # any fixed body orientation
    shift = np.array([2.0, -1.0, 0.5]) + 0.01 * t[:, None, None]  # the body swims
    lab = np.einsum("kij,kmj->kmi", rot, body) + shift
    wf = an.beat_waveform(t, lab, rot, period, t_start=0.3)
    np.testing.assert_allclose(wf.transverse_amplitude, a, atol=1e-12)
    np.testing.assert_allclose(wf.axial_amplitude, 0.02 * s, atol=1e-12)
    np.testing.assert_allclose(abs(wf.normal @ np.array([0.0, 1.0, 0.0])), 1.0, atol=1e-12)
    np.testing.assert_allclose(wf.mean[:, 0], s, atol=1e-12)
    ph = wf.phase - wf.phase[1]  # phase relative to the first moving point
    np.testing.assert_allclose(ph[1:], -direction * k * (s[1:] - s[1]), atol=1e-9)
    assert wf.wave_speed(s_min=0.5) == pytest.approx(direction / k, rel=1e-9)
    with pytest.raises(ValueError, match="no whole beat"):
        an.beat_waveform(t, lab, rot, period, t_start=t[-1])
    with pytest.raises(ValueError, match="points"):
        an.beat_waveform(t, lab[:, :, :2], rot, period, 0.3)
