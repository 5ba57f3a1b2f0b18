"""The samples of a swimming run (`sdpd.swim.run_swim`) and what they give: per-beat and
beat-averaged gaits (`sdpd.analysis`), saved atomically as one npz. `sdpd.swim` re-exports
`SwimResult` and `load_result`.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import analysis
from .files import atomic_write_bytes

__all__ = ["SwimResult", "load_result"]


@dataclass
class SwimResult:
    """Samples of a run and its meta data (omega, preset, wall, dt, steps_per_beat, ...)."""

    t: NDArray[np.float64]
    com: NDArray[np.float64]
    """(n, 3) centre of mass of the robot."""
    rot: NDArray[np.float64]
    """(n, 3, 3) rotation of the head relative to the start (columns: body axes in lab)."""
    centerline: NDArray[np.float64]
    """(n, N + 1, 3) flagellum centreline."""
    height: NDArray[np.float64]
    """(n,) centre-of-mass height above the wall surface (nan in bulk)."""
    meta: dict[str, Any]

    @property
    def period(self) -> float:
        return 2 * math.pi / self.meta["omega"]

    @property
    def t_start(self) -> float:
        return self.meta["skip_beats"] * self.period

    def series(self) -> dict[str, NDArray[np.float64]]:
        """Per-beat v, kappa, tau from t = 0 (sdpd.analysis.beat_series)."""
        return analysis.beat_series(self.t, self.com, self.rot, self.period, 0.0)

    def gait(self) -> analysis.GaitEstimate:
        """Helix of the beat-averaged body-frame twist after the transient, jackknife errors
        (sdpd.analysis.estimate_gait)."""
        return analysis.estimate_gait(self.t, self.com, self.rot, self.period, self.t_start)

    def mean_shapes(self) -> NDArray[np.float64]:
        """Beat-averaged flagellum centreline in the body frame, (n_beats, N + 1, 3) from t = 0
        (sdpd.analysis.beat_mean_shape)."""
        return analysis.beat_mean_shape(self.t, self.centerline, self.rot, self.period)

    def heading(self) -> float:
        """+1 swimming tail first (towards the flagellum), -1 head first: the cosine between
        the beat-averaged body-frame velocity after the transient and the flagellum's chord
        (sdpd.analysis.heading)."""
        return analysis.heading(
            self.t, self.com, self.rot, self.centerline, self.period, self.t_start
        )

    def thrust(self) -> dict[str, Any]:
        """A held run's stall force after the transient: the fluid's force on the held robot
        per beat in its body frame and along its axis, > 0 head first (sdpd.analysis.held_thrust;
        the preset's held=True records the hold's impulse in meta["hold_impulse"])."""
        if "hold_impulse" not in self.meta:
            raise ValueError("thrust: this run did not hold its robot (its preset has held=False)")
        impulse = np.asarray(self.meta["hold_impulse"], dtype=np.float64).reshape(-1, 3)
        return analysis.held_thrust(
            self.t, impulse, self.rot, self.centerline, self.period, self.t_start
        )

    def waveform(self) -> analysis.BeatWaveform:
        """First harmonic of the flagellum centreline's beat in the head frame after the
        transient (sdpd.analysis.beat_waveform)."""
        return analysis.beat_waveform(self.t, self.centerline, self.rot, self.period, self.t_start)

    def windows(self, window: int = 3) -> dict[str, NDArray[np.float64]]:
        """Gait and beat amplitude per window of ``window`` beats from t = 0: is the run
        steady? (sdpd.analysis.beat_windows)."""
        return analysis.beat_windows(
            self.t, self.com, self.rot, self.centerline, self.period, window
        )

    def trajectory_fit(self) -> dict[str, float] | None:
        """Helix fitted to the stroboscopic centre of mass after the transient (>= 3 beats)."""
        try:
            return analysis.trajectory_helix(self.t, self.com, self.period, self.t_start)
        except ValueError:
            return None

    def save(self, path: str | os.PathLike[str], state: NDArray | None = None) -> None:
        """Write atomically and durably (sdpd.files.atomic_write_bytes); ``state``: positions to
        resume from (the Stokesian runs keep them)."""
        arrays = dict(t=self.t, com=self.com, rot=self.rot, centerline=self.centerline,
                      height=self.height)  # fmt: skip
        if state is not None:
            arrays["state"] = state
        buf = io.BytesIO()
        np.savez(buf, meta=np.frombuffer(json.dumps(self.meta).encode(), np.uint8), **arrays)
        atomic_write_bytes(path, buf.getvalue())


def load_result(path: str | os.PathLike[str]) -> SwimResult:
    with np.load(path) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        return SwimResult(z["t"], z["com"], z["rot"], z["centerline"], z["height"], meta)
