"""The beat schedule of a run: the time step, the steps and samples of one beat, and the beats
of the start-up transient and of the whole run, resolved once from the beating frequency.

Each beat is a whole number of steps N, a multiple of the samples per beat: N is the multiple
nearest T / dt_pref (T = 2 pi / omega; `steps_per_beat`) and dt = T / N. A `BeatSchedule` holds
omega and these numbers, so a run reads omega once (`SwimPreset.schedule`) and everything that
needs the step, the sampling or the run length reads the schedule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BeatSchedule", "steps_per_beat"]


def steps_per_beat(omega: float, samples_per_beat: int = 32, dt_pref: float = 0.002) -> int:
    """N: a multiple of samples_per_beat nearest to T / dt_pref (T = 2 pi / omega)."""
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega={omega!r}: the beating frequency must be finite and > 0")
    T = 2 * math.pi / omega
    return samples_per_beat * max(1, round(T / (dt_pref * samples_per_beat)))


@dataclass(frozen=True)
class BeatSchedule:
    """omega and the step, sampling and run length that follow from it (module docstring)."""

    omega: float
    """Beating frequency [1 / time]."""
    steps_per_beat: int
    """N, steps of one beat (a multiple of samples_per_beat)."""
    samples_per_beat: int
    """Trajectory samples per beat."""
    skip_beats: int
    """Beats of the start-up transient (not measured)."""
    total_beats: int
    """Beats of the whole run."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.omega) and self.omega > 0):
            raise ValueError(f"omega={self.omega!r}: the beating frequency must be finite and > 0")
        spb = self.samples_per_beat
        if spb < 1 or self.steps_per_beat < 1 or self.steps_per_beat % spb:
            raise ValueError(
                f"steps_per_beat={self.steps_per_beat!r} must be a positive multiple of "
                f"samples_per_beat={spb!r}"
            )
        if not 0 <= self.skip_beats < self.total_beats:
            raise ValueError(
                f"skip_beats={self.skip_beats!r} must be >= 0 and below total_beats="
                f"{self.total_beats!r}"
            )

    @property
    def period(self) -> float:
        """T = 2 pi / omega [time]."""
        return 2 * math.pi / self.omega

    @property
    def dt(self) -> float:
        """The time step T / N [time]."""
        return 2 * math.pi / self.omega / self.steps_per_beat

    @property
    def sample_every(self) -> int:
        """Steps between trajectory samples."""
        return self.steps_per_beat // self.samples_per_beat

    @property
    def total_steps(self) -> int:
        """Steps of the whole run."""
        return self.total_beats * self.steps_per_beat
