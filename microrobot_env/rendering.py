"""Pictures of swims: the environment's ``rgb_array`` / ``human`` frames and evaluation plots.

``gym.make("MicroRobotChemotaxis-v0", render_mode="rgb_array")`` records the swim (only then:
without a render mode nothing is kept) in a :class:`SwimPath`: the start, the warm-up decisions,
and the position every few substeps of each interval, taken from the kernel's trajectory output,
so rendering does not change a single bit of the dynamics (tested). ``render()`` draws, on the
plane z = 0 for a planar case (case I) and in a 3D projection otherwise: the path so far
coloured by the true concentration, the helix centreline (the points ``r + R n`` of each decision,
``R = kappa / (kappa^2 + tau^2)`` the radius of the gait swum, Eq. 7), the start, the robot with
its tangent, the direction of the concentration gradient, and the time, gait and concentration
gain in the title. The figure persists and is blitted (:class:`microrobot_env.frames.SwimView`).
``render_mode="human"`` shows the same picture in a matplotlib window, drawn by every ``reset``
and ``step`` (Gymnasium's convention), with one warning when matplotlib has no display.

A render mode needs matplotlib (the ``figures`` extra): without it ``gym.make`` raises
``gymnasium.error.DependencyNotInstalled`` naming the extra.

The recorded tests of an evaluation are drawn by :mod:`microrobot_env.trajectory_plots`, the
docs' example frames by ``python -m microrobot_experiments.figures.example_frames``.

Matplotlib is imported inside the drawing functions only, so that ``import microrobot_env``
stays fast and a training run without rendering never loads it.
"""

from __future__ import annotations

import importlib.util
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.frames import RenderedEnv, SwimView

if TYPE_CHECKING:  # pragma: no cover
    from microrobot_env.engine import SwimmerState
    from microrobot_env.swimmer import SwimmerConfig

__all__ = ["SwimPath", "render", "require_matplotlib"]

#: Positions kept per decision interval (the kernel records every n_sub // this many substeps).
POINTS_PER_INTERVAL = 8


class SwimPath:
    """The swim of one episode as the renderer needs it: positions along the path (every
    ``stride`` substeps), and per decision the time, position, helix centre, gait and
    concentration."""

    def __init__(self, cfg: SwimmerConfig) -> None:
        self.cfg = cfg
        # the largest stride that divides the interval and keeps POINTS_PER_INTERVAL points, so
        # that the last point of an interval is the decision's position
        n = cfg.n_substeps
        self.stride = (
            max(d for d in range(1, n + 1) if n % d == 0 and d * POINTS_PER_INTERVAL <= n)
            if n >= POINTS_PER_INTERVAL
            else 1
        )
        self._buf = np.zeros((cfg.n_substeps // self.stride, 3))
        self._radius = np.array([g.radius for g in cfg.gaits])
        self.points: list[NDArray[np.float64]] = []
        self.decisions: list[tuple[float, NDArray, NDArray, int, float]] = []
        self.warmup_end = 0
        self.episode = 0  # counts the resets, so that a view knows when to start over
        self.view: SwimView | None = None  # the figure of the frames, made on the first render

    def _decision(self, t: float, frame: NDArray, gait: int, out: NDArray) -> None:
        centre = frame[0] + self._radius[gait] * frame[2]
        self.decisions.append((t, frame[0].copy(), centre, gait, float(out[kin.OUT_C_TRUE])))

    def start(self, history: list, state: SwimmerState) -> None:
        """After ``reset``: the start and the warm-up decisions (the ``history`` of
        :meth:`~microrobot_env.engine.Swimmers.reset`)."""
        dt = self.cfg.decision_interval
        self.points, self.decisions = [], []
        for k, (frame, gait, out) in enumerate(history):
            self.points.append(frame[0][None].copy())
            self._decision(k * dt, frame, gait, out)
        self.warmup_end = len(self.points)
        self.c_start = state.c_start
        self.episode += 1

    def buffer(self) -> tuple[NDArray[np.float64], int]:
        """The kernel's trajectory output for the next interval and its substep stride."""
        return self._buf, self.stride

    def step(self, state: SwimmerState) -> None:
        """After ``step``: the interval's positions and its decision."""
        self.points.append(self._buf.copy())
        self._decision(
            state.decisions * self.cfg.decision_interval, state.frame, state.gait, state.out
        )

    def path(self, last: int | None = None) -> NDArray[np.float64]:
        """Positions (k, 3) from the end of the warm-up on (only the ``last`` intervals)."""
        first = max(self.warmup_end - 1, 0)
        if last is not None:
            first = max(first, len(self.points) - last - 1)
        return np.concatenate(self.points[first:])

    def warmup(self) -> NDArray[np.float64]:
        """The start and the positions at the warm-up decisions (k, 3)."""
        return np.concatenate(self.points[: self.warmup_end])

    def close(self) -> None:
        if self.view is not None:
            self.view.close()
            self.view = None


def require_matplotlib(render_mode: str) -> None:
    """Raise Gymnasium's ``DependencyNotInstalled``, naming the extra, when matplotlib is missing
    (checked at construction, so that ``gym.make(..., render_mode=...)`` fails, not the first
    ``render()``). Looks the package up without importing it."""
    try:
        found = importlib.util.find_spec("matplotlib") is not None
    except (ImportError, ValueError):  # a module blocked in sys.modules
        found = False
    if not found:
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            f"render_mode={render_mode!r} needs matplotlib: install the figures extra, "
            'pip install "microrobot-chemotaxis[figures]" (or ".[figures]" in a clone)'
        )


def render(env: RenderedEnv, mode: str) -> NDArray[np.uint8] | None:
    """``env.render()``: a frame for ``rgb_array``; for ``human`` the frame in a window."""
    rec = env._path
    if rec.view is None:
        rec.view = SwimView()
    frame = rec.view.frame(env)
    if mode == "rgb_array":
        return frame
    rec.view.show(frame, env.metadata["render_fps"])
    return None
