"""Schedules of the double-DQN agent, counted in episodes and gradient steps.

They are small frozen dataclasses, so they pickle into ``model.zip`` and survive
``save()``/``load()``; SB3's per-step machinery never overwrites them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ExponentialEpsilon", "InverseTimeDecay"]


@dataclass(frozen=True)
class ExponentialEpsilon:
    """Exploration rate of episode `e` (0-based): `max(minimum, initial * decay**e)` (Table III)."""

    initial: float = 1.0
    """epsilon of the first episode"""
    decay: float = 0.998
    """factor per episode"""
    minimum: float = 0.1
    """floor (epsilon_min)"""

    def __post_init__(self) -> None:
        for name, lo, hi in (("initial", 0.0, 1.0), ("decay", 0.0, 1.0), ("minimum", 0.0, 1.0)):
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise ValueError(f"ExponentialEpsilon.{name}={value!r}: must lie in [{lo}, {hi}]")

    def __call__(self, episode: int) -> float:
        return max(self.minimum, self.initial * self.decay**episode)


@dataclass(frozen=True)
class InverseTimeDecay:
    """Learning rate at gradient step `k` (0-based): `initial / (1 + rate * k)`.

    Keras' `InverseTimeDecay(initial, decay_steps=1, decay_rate=rate)`, the "learning-rate decay
    0.1" of Table III read per gradient step.
    """

    initial: float = 0.01
    """learning rate of the first gradient step"""
    rate: float = 0.1
    """decay rate per gradient step"""

    def __post_init__(self) -> None:
        if not self.initial > 0.0:
            raise ValueError(f"InverseTimeDecay.initial={self.initial!r}: must be > 0")
        if not self.rate >= 0.0:
            raise ValueError(f"InverseTimeDecay.rate={self.rate!r}: must be >= 0")

    def __call__(self, step: int) -> float:
        return self.initial / (1.0 + self.rate * step)
