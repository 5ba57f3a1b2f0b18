"""The Stokesian bead robot (sdpd.stokesian): exact RPY / RPY-Blake answers, rigid-body drag against
Stokes, slender-body and resistive-force theory, calibrations, swimming runs, shipped tables."""

import math

import numpy as np
import pytest

from sdpd.robot import RobotParams, build_robot
from sdpd.stokesian import bodies, rpy, swim
from sdpd.stokesian.rpy import blake_tensor, mobility, mobility_times_force, oseen_tensor
from sdpd.stokesian.validate import brenner_normal_drag, surface_average

ETA = 1.3
A = 0.7


def _surface_average(kernel, xi, xj, a=A, n=24):
    """<<G(xi + a s, xj + a s')>> over both sphere surfaces (Gauss-Legendre x uniform phi)."""
    return surface_average(kernel, xi, xj, a, n)


def _free(X, Y):
    return oseen_tensor(X - Y, ETA)


def _image(X, Y):
    return blake_tensor(X, Y, ETA, image_only=True)


def test_single_sphere_has_stokes_drag():
    R = bodies.rigid_resistance(np.array([[0.3, -1.0, 2.0]]), A, ETA)
    np.testing.assert_allclose(R[:3, :3], 6 * math.pi * ETA * A * np.eye(3), rtol=1e-14)


def test_robot_head_of_overlapping_beads_has_the_drag_of_its_sphere():
    p = RobotParams(head_spacing=0.437)
    r = build_robot(p)
    R = bodies.rigid_resistance(r.positions[r.head], swim.PAPER_RADIUS, 100.0)
    stokes = 6 * math.pi * 100.0 * p.head_radius
    assert R[0, 0] == pytest.approx(stokes, rel=0.02)  # measured: +0.4 %


@pytest.mark.parametrize("sep", [2.2, 3.0, 5.0, 9.0])
def test_pair_mobility_is_the_sphere_average_of_the_oseen_tensor(sep):
    xi = np.array([0.0, 0.0, 0.0])
    e = np.array([0.48, -0.6, 0.64])
    xj = xi + sep * A * e
    M = mobility(np.stack([xi, xj]), A, ETA)
    ref = _surface_average(_free, xi, xj)
    np.testing.assert_allclose(M[:3, 3:], ref, atol=1e-7 * np.abs(ref).max())
    np.testing.assert_allclose(M[:3, :3], np.eye(3) / (6 * math.pi * ETA * A), rtol=1e-14)


def test_overlapping_pair_is_continuous_and_tends_to_the_self_mobility():
    def pair(r):
        return mobility(np.array([[0, 0, 0], [r * 0.6, r * 0.8, 0.0]]), A, ETA)[:3, 3:]

    np.testing.assert_allclose(pair(2 * A * (1 - 1e-12)), pair(2 * A), rtol=1e-9)
    mu0 = 1 / (6 * math.pi * ETA * A)
    np.testing.assert_allclose(pair(1e-9), mu0 * np.eye(3), rtol=1e-8, atol=1e-9 * mu0)
    # closed form at r = a: mu0 [(1 - 9/32) I + 3/32 e e]
    e = np.array([0.6, 0.8, 0.0])
    ref = ((1 - 9 / 32) * np.eye(3) + 3 / 32 * np.outer(e, e)) / (6 * math.pi * ETA * A)
    np.testing.assert_allclose(pair(A), ref, rtol=1e-13)


@pytest.mark.parametrize("wall", [False, True])
def test_mobility_of_overlapping_beads_is_symmetric_positive_definite(wall):
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 2.5, (60, 3)) + np.array([0, 0, 1.2 * A])  # dense: many overlaps
    M = mobility(x, A, ETA, wall=wall)
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0


def test_blake_tensor_vanishes_on_the_wall():
    y = np.array([0.3, -0.2, 1.5])
    x = np.array([[1.0, 2.0, 0.0], [-3.0, 0.5, 0.0], [0.3, -0.2, 0.0]])
    assert np.abs(blake_tensor(x, y[None], ETA)).max() < 1e-15


@pytest.mark.parametrize(
    "xj", [[1.1, 0.9, 1.2], [0.0, 0.0, 3.6], [-2.5, 1.0, 0.9], [4.0, -3.0, 5.0]]
)
def test_rpy_blake_pair_is_the_sphere_average_of_blakes_tensor(xj):
    xi, xj = np.array([0.0, 0.0, 2.0]), np.array(xj)
    M = mobility(np.stack([xi, xj]), A, ETA, wall=True)
    for a, b, blk in ((xi, xj, M[:3, 3:]), (xj, xi, M[3:, :3])):
        ref = _surface_average(_free, a, b, n=16) + _surface_average(_image, a, b, n=16)
        # 16 x 32 nodes per sphere: quadrature error <= 1.3e-6 (2e-14 far from contact)
        np.testing.assert_allclose(blk, ref, atol=3e-6 * np.abs(ref).max())


@pytest.mark.parametrize("h", [0.9, 1.2, 1.6, 3.0])
def test_wall_self_mobility_is_the_sphere_average_and_swan_brady(h):
    x = np.array([0.2, 0.4, h])
    M = mobility(x[None], A, ETA, wall=True)
    ref = np.eye(3) / (6 * math.pi * ETA * A) + _surface_average(_image, x, x)
    np.testing.assert_allclose(M, ref, atol=1e-9 * np.abs(ref).max())
    par, nor = rpy.self_mobility_wall(h, A, ETA)
    np.testing.assert_allclose(np.diag(M), [par, par, nor], rtol=1e-14)


_brenner = brenner_normal_drag


def test_wall_self_mobility_agrees_with_faxen_and_brenner_to_third_order():
    mu0 = 1 / (6 * math.pi * ETA * A)
    assert _brenner(math.cosh(1.0)) == pytest.approx(3.0361, abs=2e-4)  # Brenner's table
    assert _brenner(math.cosh(2.0)) == pytest.approx(1.4129, abs=2e-4)
    gaps = []
    for h_over_a in (16.0, 32.0, 64.0):
        s = 1 / h_over_a
        par, nor = rpy.self_mobility_wall(h_over_a * A, A, ETA) / mu0
        faxen = 1 - 9 / 16 * s + s**3 / 8 - 45 / 256 * s**4 - s**5 / 16  # Faxen's series
        # RPY-Blake is exact through s^3: the first missing term of Faxen's series is
        # -45/256 s^4, and the exact normal mobility 1 / lambda (Brenner) differs at O(s^4)
        assert (par - faxen) / s**4 == pytest.approx(45 / 256, rel=1e-9)
        gaps.append((nor - 1 / _brenner(h_over_a)) / s**4)
    assert all(0.45 < g < 0.6 for g in gaps)  # measured 0.524, 0.527, 0.527
    assert gaps[2] == pytest.approx(gaps[1], rel=0.01)


@pytest.mark.parametrize("wall", [False, True])
def test_matrix_free_product_equals_the_dense_matrix(wall):
    r = build_robot(RobotParams(head_spacing=0.437), center=(0.3, -0.2, 2.4))
    x = r.positions
    f = np.random.default_rng(1).standard_normal(x.shape)
    u = np.zeros_like(x)
    mobility_times_force(x, f, 0.31, 100.0, wall, u)
    ref = (mobility(x, 0.31, 100.0, wall) @ f.reshape(-1)).reshape(-1, 3)
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_rpy_blake_is_invariant_under_wall_translations_and_rotations_about_z():
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 3, (12, 3)) + [0, 0, A]
    M = mobility(x, A, ETA, wall=True)
    c, s = math.cos(0.7), math.sin(0.7)
    Q = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    Mr = mobility(x @ Q.T + [1.5, -2.0, 0.0], A, ETA, wall=True)
    Qb = np.kron(np.eye(12), Q)
    np.testing.assert_allclose(Mr, Qb @ M @ Qb.T, atol=1e-13 * np.abs(M).max())


def test_bad_input_is_rejected_before_any_work():
    x = np.zeros((2, 3)) + [0, 0, 1.0]
    x[1, 0] = 1.0
    with pytest.raises(ValueError, match="radius=-1"):
        mobility(x, -1.0, ETA)
    with pytest.raises(ValueError, match="eta=0"):
        mobility(x, A, 0.0)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        mobility(np.zeros((4, 2)), A, ETA)
    with pytest.raises(ValueError, match="z > radius"):
        mobility(x, 1.5, ETA, wall=True)
    with pytest.raises(ValueError, match="omega=-1"):
        swim.run_stokes_swim("smoke", -1.0)
    with pytest.raises(ValueError, match="preset='nope'"):
        swim.run_stokes_swim("nope", 1.0)
    with pytest.raises(ValueError, match="dt=0"):
        swim.run_stokes_swim("smoke", 1.0, dt=0.0)
    with pytest.raises(ValueError, match="max_beats=0"):
        swim.run_stokes_swim("smoke", 1.0, max_beats=0)
    with pytest.raises(ValueError, match="checkpoint_beats=0"):
        swim.run_stokes_swim("smoke", 1.0, checkpoint_beats=0)
    with pytest.raises(ValueError, match="StokesPreset.radius"):
        swim.StokesPreset("x", radius=0.0)


@pytest.mark.parametrize("n", [20, 40, 80])
def test_straight_rod_drag_matches_slender_body_theory(n):
    a, eta = 1.0, 1.0
    x = bodies.rod_positions(n, a)  # overlapping beads, spacing a: a cylinder of radius ~a
    L = n * a
    R = bodies.rigid_resistance(x, a, eta)
    perp, par = bodies.sbt_rod_drag(L, a, eta)
    assert R[1, 1] / L == pytest.approx(perp, rel=0.02)  # measured: within 1.2 %
    assert R[0, 0] / L == pytest.approx(par, rel=0.03)  # measured: within 2.3 %


def test_rotating_helix_torque_matches_rft_and_its_thrust_is_below_rft():
    ratios = []
    for turns in (1, 2, 4):
        x = bodies.helix_positions(1.0, 6.0, turns, 0.2)
        arc = turns * math.hypot(2 * math.pi, 6.0)
        F, T = bodies.helix_thrust(x, 0.1, 1.0, 1.0)
        rft_t = bodies.rft_helix_torque(1.0, 6.0, arc, 0.1, 1.0, 1.0)
        assert T == pytest.approx(rft_t, rel=0.08)  # measured: +1.3, -3.4, -5.9 %
        ratios.append(F / bodies.rft_helix_thrust(1.0, 6.0, arc, 0.1, 1.0, 1.0))
    # same direction; RFT ignores the interactions between turns, which lower the thrust more
    # the longer the helix (Rodenborn et al. 2013): measured 0.61, 0.50, 0.42
    assert all(0.3 < r < 0.8 for r in ratios)
    assert ratios[0] > ratios[1] > ratios[2]


def test_calibrations_give_the_papers_kappa_f_xi_perp_and_sperm_numbers():
    base = RobotParams(head_spacing=0.437)
    D = bodies.calibrate_spacing(base)
    assert D == pytest.approx(swim.PAPER_SPACING, abs=1e-5)
    p = base.with_(filament_spacing=swim.PAPER_SPACING)
    assert bodies.beam_kappa_f(p) == pytest.approx(7938.6, rel=1e-6)
    drag = bodies.flagellum_drag(p, swim.PAPER_RADIUS)
    assert drag["xi_perp"] == pytest.approx(502.7, rel=1e-6)
    a = bodies.calibrate_radius(p)
    assert a == pytest.approx(swim.PAPER_RADIUS, abs=1e-5)
    sp = [10.0 * (drag["xi_perp"] * w / 7938.6) ** 0.25 for w in (0.6, 1.2)]
    assert 4.40 < sp[0] < sp[1] < 5.26  # the paper's Sp range 4.41-5.25


def test_beam_test_equals_sdpd_calibrate():
    from sdpd.calibrate import beam_deflection

    p = RobotParams(head_spacing=0.437, filament_spacing=1.4)
    assert bodies.beam_kappa_f(p) == pytest.approx(beam_deflection(p)["kappa_f"], rel=1e-10)


def test_planar_beat_stays_planar_and_straight_robot_does_not_move():
    pre = swim.PRESETS["smoke"].with_(measure_beats=1, robot={**swim.PRESETS["smoke"].robot,
                                                               "b2": 0.0})  # fmt: skip
    res = swim.run_stokes_swim(pre, 4.0, progress=False)
    assert np.abs(res.com[:, 2]).max() < 1e-12  # b2 = 0: the beat stays in the xy plane
    assert np.abs(res.com[:, 0] - res.com[0, 0]).max() > 1e-4  # and the robot swims
    still = pre.with_(robot={**pre.robot, "amplitude": 0.0, "b1": 0.0})
    res = swim.run_stokes_swim(still, 4.0, progress=False)
    assert np.abs(res.com - res.com[0]).max() < 1e-12


def test_time_step_convergence_is_first_order():
    pre = swim.PRESETS["smoke"].with_(measure_beats=1)
    dt0 = 0.5 * swim.stability_limit(swim.build_bead_robot(pre, 4.0), pre, False)
    ends = [swim.run_stokes_swim(pre, 4.0, dt=dt0 / m, progress=False).com[-1] for m in (1, 2, 4)]
    e1, e2 = np.linalg.norm(ends[0] - ends[1]), np.linalg.norm(ends[1] - ends[2])
    assert 1.6 < e1 / e2 < 2.4  # forward Euler: halving dt halves the error
    assert e2 < 1e-3 * np.linalg.norm(ends[2] - swim.build_bead_robot(pre, 4.0).positions.mean(0))


def test_interrupted_run_resumes_bit_for_bit(tmp_path):
    pre = swim.PRESETS["smoke"]
    full = swim.run_stokes_swim(pre, 4.0, progress=False)
    assert swim.finished_result(tmp_path) is None  # no run yet
    swim.run_stokes_swim(pre, 4.0, out_dir=tmp_path, progress=False, max_beats=1)
    assert swim.finished_result(tmp_path) is None  # interrupted: not finished
    assert swim.run_or_finished(pre, 4.0, tmp_path, assemble_only=True) is None  # nor run on
    res = swim.run_stokes_swim(pre, 4.0, out_dir=tmp_path, progress=False, checkpoint_beats=1)
    assert res.meta["complete"]
    np.testing.assert_array_equal(swim.finished_result(tmp_path).com, full.com)
    np.testing.assert_array_equal(swim.run_or_finished(pre, 4.0, tmp_path, True).com, full.com)
    np.testing.assert_array_equal(res.com, full.com)
    np.testing.assert_array_equal(res.rot, full.rot)
    again, state = swim.load_stokes_result(tmp_path / "result.npz")
    np.testing.assert_array_equal(again.t, full.t)
    with pytest.raises(ValueError, match="another configuration"):
        swim.run_stokes_swim(pre.with_(radius=0.2), 4.0, out_dir=tmp_path, progress=False)


def test_gait_table_script_smoke_writes_a_loadable_table(tmp_path):
    from microrobot_env.gait_table import gaits_from_table, load_gait_table
    from microrobot_experiments.sdpd_jobs import stokes_gait_table as sgt

    path = sgt.main(sgt.Args(smoke=True, runs_dir=str(tmp_path), progress=False))
    table = load_gait_table(path)
    assert table.omegas == (3.0, 4.0) and table.meta["command"].startswith("python -m")
    assert all(r["n_beats"] == 2 and r["v"] > 0 for r in table.rows)
    assert len(gaits_from_table(table, omegas=(3.0, 4.0))) == 2
    again = sgt.main(sgt.Args(smoke=True, runs_dir=str(tmp_path), progress=False))  # resumes
    assert load_gait_table(again).rows == table.rows
    with pytest.raises(ValueError, match="preset='nope'"):
        sgt.main(sgt.Args(preset="nope"))
    with pytest.raises(ValueError, match="slip=-0.5"):
        sgt.main(sgt.Args(slip=-0.5, runs_dir=str(tmp_path / "never")))
    assert sgt.preset_of(sgt.Args(slip=0.8)).axial_slip == 0.8


@pytest.mark.parametrize("env", ["stokes_bulk", "stokes_wall"])
def test_shipped_stokes_tables_are_converged_and_drive_the_env(env):
    import gymnasium as gym

    import microrobot_env  # noqa: F401  (registers the env)
    from microrobot_env.gait_table import gaits_from_table, load_gait_table, shipped_table_path

    table = load_gait_table(shipped_table_path(env))
    assert table.omegas == (0.6, 0.8, 1.0, 1.2) and table.meta["preset"] == "stokes_paper"
    assert table.environment == env.split("_")[1]
    for r in table.rows:
        assert r["n_beats"] >= 20 and r["kappa_err"] < 0.05 * r["kappa"]
    with pytest.raises(ValueError, match="environment='stokes'"):
        shipped_table_path("stokes")
    planar = gaits_from_table(table, omegas=(0.6, 1.2), planar=True)
    assert all(g[2] == 0.0 for g in planar)
    for gaits, dim in ((gaits_from_table(table, omegas=(0.6, 1.2)), 3), (planar, 2)):
        e = gym.make("MicroRobotChemotaxis-v0", gaits=gaits)
        obs, _ = e.reset(seed=0)
        assert e.unwrapped.config.dim == dim
        obs, *_ = e.step(0)
        assert np.all(np.isfinite(obs))
        e.close()


def test_shipped_thin_bead_table_is_converged_and_has_the_trends_of_fig2():
    """The thin-bead table (the SDPD `cpu` geometry, bead radius 0.12): converged rows at omega
    0.4-1.6, and on Table IV's 0.6-1.2 the four trends of Fig. 2 that the docs claim for it:
    the speed rises, the curvature falls, the torsion rises and flips from left- to
    right-handed."""
    import gymnasium as gym

    import microrobot_env  # noqa: F401  (registers the env)
    from microrobot_env.gait_table import gaits_from_table, load_gait_table, shipped_table_path

    table = load_gait_table(shipped_table_path("stokes_thin_bulk"))
    assert table.omegas == tuple(round(0.4 + 0.1 * k, 10) for k in range(13))
    assert table.meta["preset"] == "stokes_sdpd_cpu" and table.environment == "bulk"
    assert table.meta["resolution"]["bead_radius"] == 0.12
    for r in table.rows:
        assert r["n_beats"] >= 20 and r["kappa_err"] < 1e-3 * r["kappa"]
    rows = [r for r in table.rows if 0.6 - 1e-9 <= r["omega"] <= 1.2 + 1e-9]
    v, kappa, tau = (np.array([r[k] for r in rows]) for k in ("v", "kappa", "tau"))
    assert np.all(np.diff(v) > 0) and np.all(np.diff(kappa) < 0) and np.all(np.diff(tau) > 0)
    assert tau[0] < 0 < tau[-1]
    e = gym.make("MicroRobotChemotaxis-v0", gaits=gaits_from_table(table, omegas=(0.6, 1.2)))
    obs, _ = e.reset(seed=0)
    obs, *_ = e.step(1)
    assert np.all(np.isfinite(obs))
    e.close()
