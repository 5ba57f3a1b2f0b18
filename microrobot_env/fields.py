"""Chemoattractant fields: the concentration ``c(r)`` and the direction of its gradient.

Each field is a frozen dataclass that reduces to an integer kind and a small parameter vector,
so one jitted formula (:mod:`microrobot_env.field_kernels`) serves the step kernel and the
batched ``concentration`` and ``gradient_direction`` of plots and analysis. This module
imports no numba: the settings and the command lines check a field without compiling anything.
``k_c`` is the field's typical gradient magnitude ``|k_c|`` of Eqs. 13 and 16, used to normalise
observations and rewards.

- :class:`LinearField`: ``c = c0 + k_c (e . r)``, the paper's Eq. 15 with ``e = e_y``.
- :class:`RadialField`: a point source, ``c = c0 - k_c |r - s|`` (constant gradient magnitude,
  pointing at the source).
- :class:`GaussianField`: a Gaussian source, ``c = c0 + A exp(-|r - s|^2 / (2 w^2))``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from microrobot_env import checks

__all__ = ["GaussianField", "LinearField", "RadialField", "make_field"]


def _vec3(name: str, value: Any) -> tuple[float, float, float]:
    arr = checks.vector3(name, value)
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _finite(name: str, value: float, positive: bool = False) -> float:
    return checks.number(name, value, 0.0 if positive else None)


class _Field:
    kind: ClassVar[str]
    kind_id: ClassVar[int]

    def params(self) -> NDArray[np.float64]:
        raise NotImplementedError

    @property
    def k_c(self) -> float:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **asdict(self)}

    def magnitude_bound(self, reach: float) -> float:
        """An upper bound of ``|c|`` within distance ``reach`` of the origin."""
        raise NotImplementedError

    def concentration(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """``c`` at positions of shape (..., 3)."""
        from microrobot_env.field_kernels import field_values

        r = np.asarray(positions, dtype=float)
        return field_values(self.kind_id, self.params(), r.reshape(-1, 3)).reshape(r.shape[:-1])

    def gradient_direction(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unit gradient direction at positions of shape (..., 3)."""
        from microrobot_env.field_kernels import field_directions

        r = np.asarray(positions, dtype=float)
        out = field_directions(self.kind_id, self.params(), r.reshape(-1, 3))
        return out.reshape(r.shape)


@dataclass(frozen=True)
class LinearField(_Field):
    """Linear field ``c = c0 + gradient * (direction . r)`` (Eq. 15)."""

    kind: ClassVar[str] = "linear"
    kind_id: ClassVar[int] = 0  # field_kernels.LINEAR
    gradient: float = 1.0
    """``k_c``: concentration per length unit along ``direction`` (non-zero)."""
    c0: float = 20.0
    """Concentration at the origin."""
    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    """Unit vector of increasing concentration (normalised on construction)."""

    def __post_init__(self) -> None:
        g = _finite("field.gradient", self.gradient)
        if g == 0:
            raise ValueError("field.gradient=0 is not allowed: a flat field has no direction")
        object.__setattr__(self, "gradient", g)
        object.__setattr__(self, "c0", _finite("field.c0", self.c0))
        d = np.array(_vec3("field.direction", self.direction))
        norm = float(np.linalg.norm(d))
        if norm == 0:
            raise ValueError("field.direction=(0, 0, 0) is not allowed: it must be non-zero")
        object.__setattr__(self, "direction", tuple(float(x) for x in d / norm))

    @property
    def k_c(self) -> float:
        return abs(self.gradient)

    def magnitude_bound(self, reach: float) -> float:
        return abs(self.c0) + abs(self.gradient) * reach

    def params(self) -> NDArray[np.float64]:
        return np.array([self.gradient, self.c0, *self.direction])


@dataclass(frozen=True)
class RadialField(_Field):
    """Point source at ``source``: ``c = c0 - gradient * |r - source|``."""

    kind: ClassVar[str] = "radial"
    kind_id: ClassVar[int] = 1  # field_kernels.RADIAL
    source: tuple[float, float, float] = (5.0, 30.0, 0.0)
    """Position of the source (length units)."""
    gradient: float = 1.0
    """``k_c``: concentration drop per length unit of distance (> 0)."""
    c0: float = 60.0
    """Concentration at the source."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "source", _vec3("field.source", self.source))
        object.__setattr__(self, "gradient", _finite("field.gradient", self.gradient, True))
        object.__setattr__(self, "c0", _finite("field.c0", self.c0))

    @property
    def k_c(self) -> float:
        return self.gradient

    def magnitude_bound(self, reach: float) -> float:
        return abs(self.c0) + self.gradient * (float(np.linalg.norm(self.source)) + reach)

    def params(self) -> NDArray[np.float64]:
        return np.array([self.gradient, self.c0, *self.source])


@dataclass(frozen=True)
class GaussianField(_Field):
    """Gaussian source: ``c = c0 + amplitude exp(-|r - source|^2 / (2 width^2))``."""

    kind: ClassVar[str] = "gaussian"
    kind_id: ClassVar[int] = 2  # field_kernels.GAUSSIAN
    source: tuple[float, float, float] = (5.0, 30.0, 0.0)
    """Position of the source (length units)."""
    amplitude: float = 100.0
    """Peak height above ``c0`` (> 0)."""
    width: float = 20.0
    """Standard deviation of the Gaussian (length units, > 0)."""
    c0: float = 0.0
    """Background concentration."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "source", _vec3("field.source", self.source))
        object.__setattr__(self, "amplitude", _finite("field.amplitude", self.amplitude, True))
        object.__setattr__(self, "width", _finite("field.width", self.width, True))
        object.__setattr__(self, "c0", _finite("field.c0", self.c0))
        # exp(-d^2 / (2 w^2)) and the gradient amplitude / w^2 must stay finite numbers
        w2 = self.width * self.width
        if not (math.isfinite(self.k_c) and w2 > 0.0 and math.isfinite(1.0 / (2.0 * w2))):
            raise ValueError(
                f"field.width={self.width!r} is not allowed: with amplitude={self.amplitude!r} "
                "its gradient or 1 / (2 width^2) is not a finite number; use a wider source"
            )

    def magnitude_bound(self, reach: float) -> float:
        return abs(self.c0) + self.amplitude

    @property
    def k_c(self) -> float:
        """The largest gradient magnitude, ``amplitude / (width sqrt(e))``."""
        return self.amplitude / (self.width * math.sqrt(math.e))

    def params(self) -> NDArray[np.float64]:
        return np.array([self.amplitude, self.c0, *self.source, self.width])


_KINDS: dict[str, type[_Field]] = {
    "linear": LinearField,
    "radial": RadialField,
    "gaussian": GaussianField,
}
Field = LinearField | RadialField | GaussianField


def make_field(field: Field | Mapping[str, Any] | str | None) -> Field:
    """Build a field from an instance, a kind name, or a JSON-style dict ``{"kind": ..., ...}``."""
    if field is None:
        return LinearField()
    if isinstance(field, _Field):
        return field  # type: ignore[return-value]
    if isinstance(field, str):
        field = {"kind": field}
    if not isinstance(field, Mapping):
        raise ValueError(
            f"field={field!r} is not allowed: give a field object, a kind name "
            f"({', '.join(_KINDS)}) or a dict with a 'kind' key"
        )
    spec = dict(field)
    kind = spec.pop("kind", "linear")
    if kind not in _KINDS:
        raise ValueError(f"field kind={kind!r} is not allowed: use one of {', '.join(_KINDS)}")
    cls = _KINDS[kind]
    for key in ("source", "direction"):
        if key in spec and isinstance(spec[key], Sequence):
            spec[key] = tuple(spec[key])
    try:
        return cls(**spec)  # type: ignore[return-value]
    except TypeError as err:
        raise ValueError(f"field={field!r} is not allowed: {err}") from None
