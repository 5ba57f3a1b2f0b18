"""Conversion of user input, one helper per kind of parameter, each naming the parameter.

Every helper returns the value in its canonical Python type or raises a ``ValueError`` of the
form ``"<name>=<value> is not allowed: <what is allowed>"`` before any work starts. numpy scalars
and arrays are accepted where they are natural (numbers, vectors); bools are never numbers.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["choice", "integer", "mapping", "number", "vector3"]


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def choice(
    name: str, value: Any, allowed: Sequence[str], casefold: bool = False, quote: bool = True
) -> str:
    """``value`` if it is one of the strings ``allowed`` (matched case-insensitively with
    ``casefold``, returned in the spelling of ``allowed``; ``quote`` the options in the error)."""
    if isinstance(value, str):
        for option in allowed:
            if value == option or (casefold and value.casefold() == option.casefold()):
                return option
    options = ", ".join(map(repr, allowed) if quote else allowed)
    raise ValueError(f"{name}={_show(value)} is not allowed: use one of {options}")


def integer(
    name: str,
    value: Any,
    low: int | None = None,
    high: int | None = None,
    label: str = "it",
) -> int:
    """``value`` as an int in ``[low, high]``; floats, bools and strings are refused. ``label``
    names the quantity in the error (e.g. "N_T")."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}={_show(value)} is not allowed: {label} must be an integer")
    v = operator.index(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "" if low is None else f">= {low}"
        hi = "" if high is None else f"<= {high:,}"
        allowed = " and ".join(x for x in (lo, hi) if x)
        raise ValueError(
            f"{name}={_show(value)} is not allowed: {label} must be an integer {allowed}"
        )
    return int(v)


def number(
    name: str,
    value: Any,
    low: float | None = None,
    strict: bool = True,
    high: float | None = None,
) -> float:
    """``value`` as a finite float, ``> low`` (``>= low`` unless ``strict``) and ``<= high``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if ok:
        try:
            ok = math.isfinite(value)
        except OverflowError:  # an int too large for a float
            ok = False
    if not ok:
        raise ValueError(f"{name}={_show(value)} is not allowed: it must be a finite number")
    if low is not None and (value <= low if strict else value < low):
        op = ">" if strict else ">="
        raise ValueError(f"{name}={_show(value)} is not allowed: it must be {op} {low}")
    if high is not None and value > high:
        raise ValueError(f"{name}={_show(value)} is not allowed: it must be <= {high:g}")
    return float(value)


def vector3(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a float array of 3 finite numbers."""
    if isinstance(value, (str, bytes, Mapping)):
        arr = None
    else:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}={_show(value)} is not allowed: it must be 3 finite numbers")
    return arr


def mapping(name: str, value: Any) -> dict[str, Any]:
    """``value`` (a mapping, or None for an empty one) as a dict with string keys."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ValueError(
            f"{name}={_show(value)} is not allowed: it must be a dict with string keys"
        )
    return dict(value)
