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

:func:`plot_trajectories` draws the recorded tests of ``evaluate(..., record=True)`` in one figure.

``python -m microrobot_env.rendering --out docs/img`` writes the example frames of the docs.

Matplotlib is imported inside the drawing functions only, so that ``import microrobot_env``
stays fast and a training run without rendering never loads it.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.frames import FRAME_DPI, SwimView

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from microrobot_env.env import MicroRobotChemotaxisEnv
    from microrobot_env.evaluation import EvalResult
    from microrobot_env.swimmer import SwimmerConfig, SwimmerState

__all__ = ["SwimPath", "plot_trajectories", "render", "require_matplotlib"]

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
        """After ``reset``: the start and the warm-up decisions (``reset_swimmer``'s history)."""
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


def _cube(ax: Any, pts: NDArray, planar: bool, pad: float, floor: float) -> tuple[NDArray, float]:
    """Equal-aspect limits around ``pts`` (k, 3), half-width at least ``floor``; in 3D the
    gradient arrow then goes to the low corner of the box."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = 0.5 * (lo + hi), max(0.5 * float(np.max(hi - lo)), floor) * pad
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    if planar:
        ax.set_aspect("equal")
    else:
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_box_aspect((1, 1, 1))
    return mid, half


def _gradient_arrow(ax: Any, planar: bool, grad: NDArray, mid: NDArray, half: float) -> None:
    """The direction of increasing concentration, in a corner of the panel."""
    if planar:
        base = np.array([0.1, 0.1])
        tip = base + 0.16 * grad[:2]
        ax.annotate(
            "",
            tip,
            base,
            xycoords="axes fraction",
            arrowprops=dict(arrowstyle="-|>", color="tab:orange", lw=2.4),
        )
        ax.annotate(
            r"$\nabla c$", tip + 0.02, xycoords="axes fraction", color="tab:orange", fontsize=13
        )
    else:
        base = mid - 0.9 * half
        vec = 0.45 * half * grad
        ax.quiver(*base, *vec, color="tab:orange", lw=2.6, arrow_length_ratio=0.3)
        ax.text(*(base + 1.2 * vec), r"$\nabla c$", color="tab:orange", fontsize=13)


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


def render(env: MicroRobotChemotaxisEnv, mode: str) -> NDArray[np.uint8] | None:
    """``env.render()``: a frame for ``rgb_array``; for ``human`` the frame in a window."""
    rec = env._path
    if rec.view is None:
        rec.view = SwimView()
    frame = rec.view.frame(env)
    if mode == "rgb_array":
        return frame
    rec.view.show(frame, env.metadata["render_fps"])
    return None


def plot_trajectories(
    result: EvalResult,
    tests: Sequence[int] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    title: str | None = None,
    ax: Any = None,
) -> Figure:
    """Paths of the recorded tests of ``evaluate(..., record=True)`` in one figure.

    ``tests``: which tests (default: the first 8). Uses the substep ``path`` when the evaluation
    kept one (``substep_stride > 0``), else the per-decision positions; each test is drawn with
    its helix centreline (dashed) and start (circle) and labelled with its final gain. The plane
    z = 0 is drawn for a planar evaluation (all z = 0), a 3D projection otherwise; with
    ``env_kwargs`` the gradient direction of its field is drawn as an arrow. Returns the figure.
    """
    from matplotlib.figure import Figure

    tr = result.trajectories
    if tr is None:
        raise ValueError("result has no trajectories: evaluate it with record=True")
    m = len(result.gains)
    tests = list(range(min(m, 8))) if tests is None else list(tests)
    bad = [i for i in tests if not (isinstance(i, (int, np.integer)) and 0 <= i < m)]
    if bad or not tests:
        raise ValueError(f"tests={tests!r} is not allowed: use indices in [0, {m})")
    pos, centre = tr["position"], tr["centre"]
    planar = bool(np.all(np.nan_to_num(pos[..., 2]) == 0.0))
    if ax is None:
        fig = Figure(figsize=(7.0, 6.0), dpi=FRAME_DPI)
        ax = fig.add_subplot(1, 1, 1, projection=None if planar else "3d")
    else:
        fig = ax.figure
    colours = [f"C{k % 10}" for k in range(len(tests))]
    dims = 2 if planar else 3
    for col, i in zip(colours, tests, strict=True):
        ok = np.isfinite(pos[i, :, 0])
        p = tr["path"][i] if "path" in tr else pos[i, ok]
        cen = centre[i, ok]
        ax.plot(*p[:, :dims].T, color=col, lw=1.0, label=f"test {i}: gain {result.gains[i]:+.1f}")
        ax.plot(*cen[:, :dims].T, "--", color=col, lw=0.8, alpha=0.7)
        ax.plot(*pos[i, ok][0, :dims, None], "o", color=col, ms=4)
    shown = pos[tests][np.isfinite(pos[tests][..., 0])]
    if "path" in tr:
        shown = np.concatenate([shown, tr["path"][tests].reshape(-1, 3)])
    mid, half = _cube(ax, shown, planar, 1.05, 1.0)
    if env_kwargs is not None:
        from microrobot_env.settings import make_config

        grad = make_config(**env_kwargs).field.gradient_direction(mid)
        _gradient_arrow(ax, planar, grad, mid, half)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if planar:
        ax.grid(alpha=0.3)
    else:
        ax.set_zlabel("z")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(
        title or f"{len(tests)} of {m} tests: mean gain {result.mean:.2f} +- {result.sem:.2f}",
        fontsize=11,
    )
    return fig


def _save_png(fig_or_frame: Any, path: Path) -> None:
    """Write a figure or an RGB frame to ``path`` atomically (temp file + os.replace)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        if isinstance(fig_or_frame, np.ndarray):
            from matplotlib.image import imsave

            imsave(tmp, fig_or_frame)
        else:
            fig_or_frame.savefig(tmp, dpi=FRAME_DPI)
        os.chmod(tmp, 0o644)  # mkstemp makes the file private
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def example_frames(out: Path, seed: int = 0) -> list[Path]:
    """The frames of the docs: cases I and IV with the shortsighted strategy, a few times."""
    import gymnasium as gym

    from microrobot_env.evaluation import evaluate
    from microrobot_env.policies import Shortsighted

    written = []
    for case, steps in (("I", (20, 120, 400)), ("IV", (20, 120, 400))):
        env = gym.make("MicroRobotChemotaxis-v0", case=case, n_memory=4, render_mode="rgb_array")
        policy = Shortsighted(env.unwrapped.config)
        obs, _ = env.reset(seed=seed)
        for k in range(1, max(steps) + 1):
            action, _ = policy.predict(obs)
            obs, *_ = env.step(int(action))
            if k in steps:
                path = out / f"case{case}_step{k:03d}.png"
                _save_png(env.render(), path)
                written.append(path)
        env.close()
    for case in ("I", "IV"):
        kw = dict(case=case, n_memory=4)
        res = evaluate("shortsighted", kw, n_tests=5, seed=seed, record=True, substep_stride=6)
        fig = plot_trajectories(
            res, env_kwargs=kw, title=f"case {case}, shortsighted strategy, 5 paired tests"
        )
        path = out / f"case{case}_evaluate_shortsighted.png"
        _save_png(fig, path)
        written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write example frames of MicroRobotChemotaxis-v0.")
    ap.add_argument("--out", type=Path, default=Path("docs/img"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for path in example_frames(args.out, args.seed):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
