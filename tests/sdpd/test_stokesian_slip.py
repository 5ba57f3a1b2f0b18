"""The filament beads' axial slip (StokesPreset.axial_slip, rpy.add_axial_slip): the matrix-free
term equals its dense matrix, keeps the mobility positive definite, lowers only the tangential
drag of a straight flagellum, and with zero slip the swimming run is the plain one bit for bit."""

import math

import numpy as np
import pytest

from sdpd.robot import RobotParams, build_robot
from sdpd.stokesian import bodies, rpy, swim

ETA = 100.0
A = 0.311


def _bent_robot():
    r = build_robot(RobotParams(head_spacing=0.437))
    x = r.positions.copy()
    x[:, 1] += 0.05 * x[:, 0] ** 2  # a curved flagellum: tangents off the x axis
    x += 0.01 * np.random.default_rng(3).standard_normal(x.shape)
    return r, x


def test_matrix_free_slip_equals_its_dense_matrix_of_tangent_projectors():
    r, x = _bent_robot()
    f = np.random.default_rng(1).standard_normal(x.shape)
    u = np.zeros_like(x)
    rpy.add_axial_slip(x, r.sections, 0.7, f, u)
    S = rpy.axial_slip_matrix(x, r.sections, 0.7)
    np.testing.assert_allclose(u.reshape(-1), S @ f.reshape(-1), rtol=1e-13, atol=1e-15)
    assert np.abs(u[r.head]).max() == 0.0  # the head beads do not slip
    s, fil = 5, 2  # brute force for one bead: mu (t . f) t, t its neighbours' chord
    i = r.sections[s, fil]
    t = x[r.sections[s + 1, fil]] - x[r.sections[s - 1, fil]]
    t /= np.linalg.norm(t)
    np.testing.assert_allclose(u[i], 0.7 * (t @ f[i]) * t, rtol=1e-13)
    block = S[3 * i : 3 * i + 3, 3 * i : 3 * i + 3]
    assert np.linalg.eigvalsh(block) == pytest.approx([0.0, 0.0, 0.7], abs=1e-13)


def test_slip_keeps_the_mobility_symmetric_positive_definite():
    r, x = _bent_robot()
    mu = 2.0 / (6 * math.pi * ETA * A)
    M = rpy.mobility(x, A, ETA) + rpy.axial_slip_matrix(x, r.sections, mu)
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0


def test_slip_lowers_the_tangential_drag_not_the_normal_one():
    p = RobotParams(head_spacing=0.437, filament_spacing=1.2)
    drags = [bodies.flagellum_drag(p, A, ETA, axial_slip=s) for s in (0.0, 0.5, 2.0)]
    par = [d["xi_par"] for d in drags]
    perp = [d["xi_perp"] for d in drags]
    assert par[0] > par[1] > par[2]
    assert par[2] < 0.9 * par[0]
    # the normal pull loads the beads along their filament only through the beads' interactions
    assert perp[2] == pytest.approx(perp[0], rel=5e-3)
    assert (perp[0] - perp[2]) / perp[0] < 0.1 * (par[0] - par[2]) / par[0]


def test_zero_slip_is_the_plain_run_and_slip_changes_the_swim():
    pre = swim.PRESETS["smoke"].with_(measure_beats=1)
    plain = swim.run_stokes_swim(pre, 4.0, progress=False)
    zero = swim.run_stokes_swim(pre.with_(axial_slip=0.0), 4.0, progress=False)
    np.testing.assert_array_equal(zero.com, plain.com)
    slip = swim.run_stokes_swim(pre.with_(axial_slip=1.0), 4.0, progress=False)
    assert np.all(np.isfinite(slip.com))
    assert np.abs(slip.com[-1] - plain.com[-1]).max() > 1e-6


def test_negative_or_nan_slip_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match=r"axial_slip=-0\.1"):
        swim.StokesPreset("x", axial_slip=-0.1)
    with pytest.raises(ValueError, match="axial_slip=nan"):
        bodies.flagellum_drag(RobotParams(), A, ETA, axial_slip=math.nan)


def test_the_sdpd_anisotropy_slip_is_that_of_the_committed_drags():
    """gait_xcheck.SDPD_ANISOTROPY_SLIP gives the paper's beads in the `cpu` box the melted SDPD
    flagellum's normal-to-axial drag ratio of results/gait_xcheck_drag.csv (to 3 digits), and
    the slip cases run with it and with the fitted slip."""
    from scipy.optimize import brentq

    from microrobot_env import io as mrio
    from microrobot_experiments.sdpd_jobs import gait_xcheck as xc

    rows = {(r["model"], r["case"]): r for r in mrio.read_csv(
        xc.REPO / "results" / "gait_xcheck_drag.csv")}  # fmt: skip
    normal, axial = rows[("sdpd", "cpu_melt5000_t20")], rows[("sdpd", "cpu_axial_melt5000_t20")]
    target = float(normal["xi"]) / float(axial["xi"])
    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)

    def ratio(s: float) -> float:
        d = bodies.flagellum_drag(params, swim.PRESETS["sdpd_cpu"].radius, ETA, box=xc.CPU_BOX,
                                  axial_slip=s)  # fmt: skip
        return d["xi_y_free"] / d["xi_par"]

    slip = brentq(lambda s: ratio(s) - target, 0.0, 5.0, xtol=1e-5)
    assert xc.SDPD_ANISOTROPY_SLIP == pytest.approx(slip, abs=5e-4)
    assert xc.CASES["periodic_slip_sdpd"][1]["axial_slip"] == xc.SDPD_ANISOTROPY_SLIP
    assert xc.CASES["periodic_slip0.8"][1]["axial_slip"] == xc.FITTED_SLIP
    assert ratio(xc.FITTED_SLIP) < target  # the fitted slip is below the drags' one
