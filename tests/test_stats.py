"""The one statistics helper: standard errors with one rule for n < 2, paired differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from microrobot_env.stats import mean_sem, paired_difference, sem


def test_sem_is_the_sample_std_over_root_n():
    x = [1.0, 2.0, 4.0, 7.0]
    assert sem(x) == pytest.approx(np.std(x, ddof=1) / 2.0, rel=1e-15)
    assert mean_sem([1.0, 3.0]) == (2.0, 1.0)


def test_fewer_than_two_values_have_no_standard_error():
    # NaN, not 0: one value measures no spread, and a 0 would read as an exact result.
    assert math.isnan(sem([5.0]))
    assert math.isnan(sem([]))
    m, s = mean_sem([5.0])
    assert m == 5.0 and math.isnan(s)
    assert all(math.isnan(v) for v in mean_sem([]))


def test_sem_along_an_axis_is_per_column():
    arr = np.array([[1.0, 10.0, 0.0], [3.0, 14.0, 0.0]])
    np.testing.assert_array_equal(sem(arr, axis=0), np.array([1.0, 2.0, 0.0]))
    assert np.isnan(sem(arr[:1], axis=0)).all() and sem(arr[:1], axis=0).shape == (3,)


def test_paired_differences_pair_the_same_starts():
    np.testing.assert_array_equal(paired_difference([3.0, 1.0], [1.0, 1.5]), [2.0, -0.5])
    with pytest.raises(ValueError, match=r"shapes \(2,\) and \(3,\)"):
        paired_difference([1.0, 2.0], [1.0, 2.0, 3.0])
