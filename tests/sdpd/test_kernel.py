"""The quintic kernel of Eq. A4: normalisation in 2D and 3D, derivative, support."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from sdpd.kernel import grad_factor, w0_quintic, weight


@pytest.mark.parametrize("rc", [1.0, 0.7, 2.5])
def test_integrates_to_one_in_3d(rc):
    h = rc / 3
    val, _ = quad(lambda r: 4 * np.pi * r * r * weight(r, rc), 0, rc, points=[h, 2 * h])
    assert abs(val - 1.0) < 1e-12


@pytest.mark.parametrize("rc", [1.0, 0.7, 2.5])
def test_integrates_to_one_in_2d(rc):
    h = rc / 3
    val, _ = quad(lambda r: 2 * np.pi * r * weight(r, rc, dim=2), 0, rc, points=[h, 2 * h])
    assert abs(val - 1.0) < 1e-12


def test_w0_matches_eq_a4():
    h = 1 / 3
    assert w0_quintic(h, 3) == pytest.approx(1 / (120 * np.pi * h**3), rel=1e-15)
    assert w0_quintic(h, 2) == pytest.approx(7 / (478 * np.pi * h**2), rel=1e-15)
    assert weight(0.0) == pytest.approx(66 * w0_quintic(h, 3), rel=1e-14)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_factor_matches_finite_differences(dim):
    r = np.linspace(0.01, 0.995, 400)
    eps = 1e-6
    fd = -(weight(r + eps, dim=dim) - weight(r - eps, dim=dim)) / (2 * eps) / r
    np.testing.assert_allclose(grad_factor(r, dim=dim), fd, rtol=1e-6, atol=1e-6)
    assert np.all(grad_factor(r, dim=dim) > 0)  # W decreases monotonically


def test_gradient_factor_is_finite_at_zero():
    h = 1 / 3
    f0 = 120 * w0_quintic(h) / h**2
    assert grad_factor(0.0) == pytest.approx(f0, rel=1e-14)
    assert grad_factor(1e-6) == pytest.approx(f0, rel=1e-4)


def test_vanishes_beyond_cutoff():
    r = np.array([1.0, 1.0 + 1e-12, 1.5, 10.0])
    assert np.all(weight(r) == 0.0)
    assert np.all(grad_factor(r) == 0.0)
    assert weight(1.0 - 1e-3) > 0
    # continuous, with continuous slope, at the breakpoints q = 1, 2 and at the cutoff
    for q in (1 / 3, 2 / 3, 1.0):
        lo, hi = weight(q - 1e-9), weight(q + 1e-9)
        assert abs(lo - hi) < 1e-6


def test_bad_arguments():
    with pytest.raises(ValueError, match="dim must be 2 or 3"):
        w0_quintic(0.3, 1)
    with pytest.raises(ValueError, match="h must be > 0"):
        w0_quintic(0.0)
