"""The periodic (Ewald) RPY mobility of `sdpd.stokesian.ewald` and its use in the swim loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sdpd.stokesian import PeriodicTable, mobility, periodic_times_force, swim
from sdpd.stokesian.ewald import check_box, span_on_circle
from sdpd.stokesian.rpy import mobility as free_mobility

HASIMOTO = 2.837297479  # Hasimoto (1959), simple cubic array


def _mu0(a: float, eta: float) -> float:
    return 1.0 / (6.0 * math.pi * eta * a)


@pytest.mark.parametrize("a_over_l", [0.02, 0.1, 0.2, 0.3])
def test_one_sphere_in_a_cube_is_hasimoto(a_over_l: float) -> None:
    a, eta = 0.3, 2.0
    L = a / a_over_l
    M = mobility(np.array([[0.1, 0.2, -0.3]]), a, eta, box=(L, L, L))
    expected = 1.0 - HASIMOTO * a_over_l + 4.0 * math.pi / 3.0 * a_over_l**3
    assert np.allclose(M / _mu0(a, eta), expected * np.eye(3), rtol=0, atol=2e-9)


def _beads(n: int = 25, seed: int = 3) -> np.ndarray:
    """Random beads, many overlapping (radius 0.3, in a 2 x 2 x 2 cube)."""
    return np.random.default_rng(seed).uniform(0.0, 2.0, (n, 3))


BOX = (4.0, 4.5, 5.0)


def test_symmetric_positive_definite_with_overlaps() -> None:
    x = _beads()
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    assert (d[np.triu_indices(len(x), 1)] < 0.6).sum() >= 5  # the overlapping branch is used
    M = mobility(x, 0.3, 1.0, box=BOX)
    assert np.abs(M - M.T).max() < 1e-15 * np.abs(M).max()
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_unchanged_when_a_bead_moves_by_a_box_vector() -> None:
    x = _beads()
    M = mobility(x, 0.3, 1.0, box=BOX)
    y = x.copy()
    y[4] += (BOX[0], -2 * BOX[1], 3 * BOX[2])
    y[7] -= (0.0, BOX[1], 0.0)
    assert np.abs(mobility(y, 0.3, 1.0, box=BOX) - M).max() < 1e-12 * np.abs(M).max()


def test_independent_of_the_splitting_parameter() -> None:
    x = _beads()
    ms = [mobility(x, 0.3, 1.0, box=BOX, xi=xi) for xi in (0.8, 1.4, 2.5)]
    scale = np.abs(ms[0]).max()
    assert np.abs(ms[1] - ms[0]).max() < 1e-10 * scale
    assert np.abs(ms[2] - ms[0]).max() < 1e-10 * scale


def test_tends_to_the_free_mobility_as_the_box_grows() -> None:
    x = _beads(12)
    free = free_mobility(x, 0.3, 1.0)
    diffs = [np.abs(mobility(x, 0.3, 1.0, box=tuple(s * b for b in BOX)) - free).max()
             for s in (5.0, 20.0, 80.0)]  # fmt: skip
    # the image flow falls as 1/L (Hasimoto's leading term): 4x the box, 1/4 the difference
    assert diffs[0] > 3.5 * diffs[1] > 3.5**2 * diffs[2]
    assert diffs[2] < 3e-3 * np.abs(free).max()


def test_overlapping_branch_kept_image_part_is_continuous_at_contact() -> None:
    # Delta M = M_periodic - M_free is smooth: it does not jump where the pair tensor changes
    # form at r = 2a (it would if the periodic sum used the far-field form for overlapping beads)
    a = 0.3
    parts = []
    for r in (2 * a * (1 - 1e-7), 2 * a * (1 + 1e-7), 0.5 * a):
        x = np.array([[0.0, 0.0, 0.0], [r, 0.0, 0.0]])
        parts.append(mobility(x, a, 1.0, box=BOX) - free_mobility(x, a, 1.0))
    assert np.abs(parts[0] - parts[1]).max() < 1e-8 * _mu0(a, 1.0)
    # deep overlap: still SPD, and Delta M there equals the smooth image part near r = 0
    assert np.abs(parts[2] - parts[0]).max() < 0.05 * _mu0(a, 1.0)


def test_box_too_small_is_a_value_error_naming_the_box() -> None:
    x = np.zeros((7, 3))
    x[:, 0] = 0.5 * np.arange(7)  # a chain 3.0 long: with its beads' diameter 3.6 > 3.5
    with pytest.raises(ValueError, match=r"box=\(3\.5, 5\.0, 5\.0\) is too small"):
        mobility(x, 0.3, 1.0, box=(3.5, 5.0, 5.0))
    with pytest.raises(ValueError, match="box="):
        mobility(x, 0.3, 1.0, box=(10.0, -1.0, 5.0))
    with pytest.raises(ValueError, match="wall=True"):
        mobility(x + 1.0, 0.3, 1.0, wall=True, box=(10.0, 10.0, 10.0))
    p = swim.PRESETS["smoke"].with_(box=(5.0, 5.0, 5.0))
    with pytest.raises(ValueError, match=r"box=\(5\.0, 5\.0, 5\.0\) is too small for the robot"):
        swim.run_stokes_swim(p, 4.0, progress=False)


def test_span_on_circle_is_shift_invariant() -> None:
    x = np.array([0.1, 0.5, 9.8])
    assert span_on_circle(x, 10.0)[0] == pytest.approx(0.7)
    assert span_on_circle(x + 10.0 * np.array([1, -3, 2]), 10.0)[0] == pytest.approx(0.7)
    check_box((10.0, 10.0, 10.0), np.c_[x, x, x], 0.1)


def _robot_and_box() -> tuple[np.ndarray, tuple[float, float, float], float]:
    p = swim.PRESETS["smoke"]
    return swim.build_bead_robot(p, 3.0).positions, (7.0, 4.5, 4.0), p.radius


@pytest.mark.parametrize(("order", "tol"), [(3, 5e-5), (1, 1.5e-3)])
def test_matrix_free_product_equals_the_dense_matrix(order: int, tol: float) -> None:
    # a tight box (images 2-3 bead diameters away): the image part is 60 % of U here; in the
    # SDPD `cpu` box the trilinear table's error is 9e-5 (docs/stokesian.md)
    x, box, a = _robot_and_box()
    x = x + np.random.default_rng(0).normal(0.0, 0.05, x.shape)  # not on the grid's symmetry
    f = np.random.default_rng(1).standard_normal(x.shape)
    dense = (mobility(x, a, 3.0, box=box) @ f.ravel()).reshape(-1, 3)
    table = PeriodicTable(box, a, spacing=0.25, order=order)
    assert table.covers(x)
    out = np.zeros_like(x)
    periodic_times_force(x, f, 3.0, table, out)
    assert np.abs(out - dense).max() < tol * np.abs(dense).max()
    # the image part is not small here, so the comparison tests it
    free = (free_mobility(x, a, 3.0) @ f.ravel()).reshape(-1, 3)
    assert np.abs(dense - free).max() > 0.3 * np.abs(dense).max()
    # and the interpolation converges: half the spacing, 1/4 (trilinear) or 1/16 the error
    fine = PeriodicTable(box, a, spacing=0.125, order=order)
    periodic_times_force(x, f, 3.0, fine, out)
    assert np.abs(out - dense).max() < (0.3 if order == 1 else 0.1) * tol * np.abs(dense).max()


def test_periodic_swim_runs_resumes_and_differs_from_free(tmp_path) -> None:
    p = swim.PRESETS["smoke"].with_(box=(7.0, 4.5, 4.0), measure_beats=1)
    full = swim.run_stokes_swim(p, 4.0, progress=False)
    part = swim.run_stokes_swim(p, 4.0, out_dir=tmp_path, progress=False, max_beats=1,
                                checkpoint_beats=1)  # fmt: skip
    assert not part.meta["complete"]
    done = swim.run_stokes_swim(p, 4.0, out_dir=tmp_path, progress=False)
    assert np.array_equal(done.com, full.com)
    free = swim.run_stokes_swim(p.with_(box=None), 4.0, progress=False)
    assert abs(full.gait().v / free.gait().v - 1.0) > 0.01
    with pytest.raises(ValueError, match="another configuration"):
        swim.run_stokes_swim(p.with_(box=(7.5, 4.5, 4.0)), 4.0, out_dir=tmp_path, progress=False)
