"""Mean, standard error and paired differences of test gains: the one statistics helper.

Every standard error in the environment's evaluation and the experiments' tables is
:func:`sem`: the sample standard deviation (``ddof = 1``) over ``sqrt(n)``. One rule for fewer
than two values: the standard error is NaN ("not measured"), never 0, which would read as an
exact result. The writers of :mod:`microrobot_env.io` write that NaN as ``null`` in JSON (and
``nan`` in CSV), so it cannot pass for a measured spread. Paired statistics
(:func:`paired_difference`) are those of ``a - b`` over the same starts, which is why the
strategies of one table share their test starts.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["mean_sem", "paired_difference", "sem"]


def sem(values: ArrayLike, axis: int | None = None) -> float | NDArray[np.float64]:
    """Standard error of the mean, ``std(ddof=1) / sqrt(n)``; NaN for fewer than two values.

    ``axis``: the axis of the samples (``None``: all values, a float); along an axis the result
    is an array of the other axes' shape.
    """
    x = np.asarray(values, dtype=float)
    n = x.size if axis is None else x.shape[axis]
    if n < 2:
        if axis is None:
            return math.nan
        return np.full(np.delete(x.shape, axis), math.nan)
    if axis is None:
        return float(x.std(ddof=1) / math.sqrt(n))
    return x.std(axis=axis, ddof=1) / math.sqrt(n)


def mean_sem(values: ArrayLike) -> tuple[float, float]:
    """Mean and :func:`sem` of the values (both NaN for none, the sem NaN for one)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    return float(x.mean()), float(sem(x))


def paired_difference(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The paired differences ``a - b``, start by start: the gains of two strategies from the
    same test starts (same shape, else a ``ValueError`` naming both shapes)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"paired gains of shapes {x.shape} and {y.shape}: pair the same starts")
    return x - y
