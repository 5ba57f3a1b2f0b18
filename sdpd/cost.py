"""What an SDPD run will cost, printed before it starts: particle-steps and minutes at the
measured speed of the solver.

The speed is the one `benchmarks/bench_sdpd.py` measures on a periodic box of Table IV fluid
(30,000 particles, one numba thread): about 5.5e5 particle-steps per CPU-second on the
development machine on 2026-12-24 (2.8e5 before the speed work of docs/benchmarks.md;
`NUMBA_NUM_THREADS=1 python benchmarks/bench_sdpd.py --sizes 30000 --threads 1 --repeats 5
--steps 30`, median of the per-CPU-second column). Robot springs,
callbacks and output add a little; a loaded machine, more. Set `SDPD_RATE` (particle-steps per
second) to use the speed of another machine.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

__all__ = ["MEASURED_RATE", "Cost", "estimate", "rate"]

MEASURED_RATE = 5.5e5
"""Particle-steps per second of one numba thread (module docstring)."""


def rate() -> float:
    """The speed used for estimates: $SDPD_RATE if set (a number > 0), else MEASURED_RATE."""
    text = os.environ.get("SDPD_RATE", "")
    if not text:
        return MEASURED_RATE
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ValueError(
            f"SDPD_RATE must be a number > 0 (particle-steps per second), got {text!r}"
        )
    return value


@dataclass(frozen=True)
class Cost:
    """The size of a run: particles x steps, and the minutes that takes at `rate`."""

    particle_steps: float
    rate: float
    """Particle-steps per second assumed."""

    @property
    def minutes(self) -> float:
        return self.particle_steps / self.rate / 60.0

    def __add__(self, other: Cost) -> Cost:
        return Cost(self.particle_steps + other.particle_steps, self.rate)

    def __str__(self) -> str:
        return (
            f"{self.particle_steps:.3g} particle-steps, about {self.minutes:.3g} min at "
            f"{self.rate:.3g} particle-steps/s (one thread; SDPD_RATE overrides)"
        )


def estimate(particles: float, steps: float, *, speed: float | None = None) -> Cost:
    """Cost of `steps` steps of `particles` particles (speed: particle-steps/s, default
    `rate()`)."""
    if not (particles >= 0 and steps >= 0):
        raise ValueError(f"particles={particles!r} and steps={steps!r} must be >= 0")
    return Cost(float(particles) * float(steps), rate() if speed is None else float(speed))
