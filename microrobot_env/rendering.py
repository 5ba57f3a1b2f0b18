"""Pictures of swims: the environment's ``rgb_array`` / ``human`` frames and evaluation plots.

``gym.make("MicroRobotChemotaxis-v0", render_mode="rgb_array")`` records the swim (only then:
without a render mode nothing is kept) in a :class:`SwimPath`: the start, the warm-up decisions,
and the position every few substeps of each interval, taken from the kernel's trajectory output,
so rendering does not change a single bit of the dynamics (tested). ``render()`` draws, on the
plane z = 0 for a planar case (case I) and in a 3D projection otherwise: the path so far
coloured by the true concentration, the helix centreline (the points ``r + R n`` of each decision,
``R = kappa / (kappa^2 + tau^2)`` the radius of the gait swum, Eq. 7), the start, the robot with
its tangent, the direction of the concentration gradient, and the time, gait and concentration
gain in the title. ``render_mode="human"`` shows the same picture in a matplotlib window.

:func:`plot_trajectories` draws the recorded tests of ``evaluate(..., record=True)`` in one figure.

``python -m microrobot_env.rendering --out docs/img`` writes the example frames of the docs.

Matplotlib is imported inside the drawing functions only, so that ``import microrobot_env``
stays fast and a training run without rendering never loads it.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env import kinematics as kin

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from microrobot_env.env import MicroRobotChemotaxisEnv
    from microrobot_env.evaluation import EvalResult
    from microrobot_env.swimmer import SwimmerConfig, SwimmerState

__all__ = ["SwimPath", "plot_trajectories", "render", "render_frame"]

#: Positions kept per decision interval (the kernel records every n_sub // this many substeps).
POINTS_PER_INTERVAL = 8
#: Pixel size of an ``rgb_array`` frame (width, height) and its resolution.
FRAME_SIZE = (1000, 560)
FRAME_DPI = 100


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
        self.figure: Any = None  # the human-mode window, created on the first render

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
        if self.figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self.figure)
            self.figure = None


def _title(env: MicroRobotChemotaxisEnv) -> str:
    case = env.settings.case or ("IV" if env.settings.gaits is None else "custom")
    return f"MicroRobotChemotaxis-v0, case {case}, N_T = {env.config.n_memory}"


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


def _panel(ax, planar, path, c, norm, centres, robot, tangent, arrow, warmup):
    """One view of the swim: path coloured by ``c``, centreline, robot and tangent; with a
    ``warmup`` path (k, 3) also the start and the warm-up (positions at its decisions only)."""
    from matplotlib import colormaps
    from matplotlib.ticker import MaxNLocator

    dims = 2 if planar else 3
    segs = np.stack([path[:-1, :dims], path[1:, :dims]], axis=1)
    if planar:
        from matplotlib.collections import LineCollection as Lines
    else:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection as Lines
    if len(path) > 1:
        lc = Lines(segs, cmap=colormaps["viridis"], norm=norm, linewidths=1.6)
        lc.set_array(0.5 * (c[:-1] + c[1:]))
        ax.add_collection(lc) if planar else ax.add_collection3d(lc)
    else:  # just reset: nothing swum yet, but the colour scale of the bar
        from matplotlib.cm import ScalarMappable

        lc = ScalarMappable(norm=norm, cmap=colormaps["viridis"])
    ax.plot(*centres[:, :dims].T, "--", color="0.2", lw=1.0, label="helix centreline")
    if warmup is not None:
        ax.plot(*warmup[:1, :dims].T, "o", color="tab:red", ms=6, label="start")
        if len(warmup) > 1:
            ax.plot(*warmup[:, :dims].T, ":", color="tab:red", lw=1.2, label="warm-up decisions")
    ax.plot(*robot[:dims, None], "o", color="black", ms=6, label="robot, tangent")
    if planar:
        ax.annotate(
            "",
            robot[:2] + arrow * tangent[:2],
            robot[:2],
            arrowprops=dict(arrowstyle="->", color="black", lw=1.3),
        )
        ax.grid(alpha=0.3)
    else:
        ax.quiver(*robot, *(arrow * tangent), color="black", lw=1.3)
        ax.set_zlabel("z")
        ax.view_init(elev=22, azim=-60)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    for axis in (ax.xaxis, ax.yaxis) if planar else (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    if warmup is not None:
        ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    return lc


def draw_swim(fig: Figure, env: MicroRobotChemotaxisEnv) -> None:
    """Draw the swim so far of ``env`` (rendering enabled) into ``fig``: the whole path on the
    left, the last two helix periods around the robot on the right (the helices of the 3D cases
    are far smaller than the path)."""
    from matplotlib.colors import Normalize

    cfg, rec, st = env.config, env._path, env._state
    fig.clf()
    planar = cfg.dim == 2
    proj = None if planar else "3d"
    if st is None or not rec.decisions:
        fig.suptitle(_title(env) + "\ncall reset() to start a swim", fontsize=12)
        return
    t, robot, _, gait, conc = rec.decisions[-1]
    g = cfg.gaits[gait]
    fig.suptitle(
        f"{_title(env)}\nt = {t:.2f}   gait {gait} (kappa = {g.kappa:g}, tau = {g.tau:g})   "
        f"gain c - c(start) = {conc - rec.c_start:+.2f}",
        fontsize=12,
    )
    path = rec.path()
    c = cfg.field.concentration(path)
    hi = float(c.max()) if c.max() > c.min() else float(c.min()) + 1.0
    norm = Normalize(float(c.min()), hi)
    centres = np.array([d[2] for d in rec.decisions])[max(rec.warmup_end - 1, 0) :]
    grad = cfg.field.gradient_direction(robot)
    tangent = st.frame[1]
    radius = max(gg.radius for gg in cfg.gaits)
    # whole swim
    ax = fig.add_subplot(1, 2, 1, projection=proj)
    span = max(float(np.ptp(path, axis=0).max()), 8.0 * radius)
    warm = rec.warmup()
    lc = _panel(ax, planar, path, c, norm, centres, robot, tangent, 0.12 * span, warm)
    _gradient_arrow(
        ax, planar, grad, *_cube(ax, np.concatenate([warm, path, centres]), planar, 1.1, 4 * radius)
    )
    ax.set_title("whole swim", fontsize=10)
    # the last two helix periods (2 N_T intervals)
    k = 2 * cfg.n_memory
    recent = rec.path(last=k)
    n_c = min(len(centres), k + 1)
    zoom = fig.add_subplot(1, 2, 2, projection=proj)
    zspan = max(float(np.ptp(recent, axis=0).max()), 4.0 * radius)
    cz = cfg.field.concentration(recent)
    _panel(zoom, planar, recent, cz, norm, centres[-n_c:], robot, tangent, 0.15 * zspan, None)
    _gradient_arrow(zoom, planar, grad, *_cube(zoom, recent, planar, 1.15, 2.0 * radius))
    zoom.set_title("last two helix periods", fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.88, bottom=0.08, top=0.84, wspace=0.25)
    cax = fig.add_axes((0.91, 0.15, 0.02, 0.6))
    fig.colorbar(lc, cax=cax, label="concentration c")


def render_frame(env: MicroRobotChemotaxisEnv) -> NDArray[np.uint8]:
    """The swim so far of ``env`` as an (H, W, 3) uint8 picture (matplotlib Agg, off screen)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = FRAME_SIZE
    fig = Figure(figsize=(w / FRAME_DPI, h / FRAME_DPI), dpi=FRAME_DPI)
    canvas = FigureCanvasAgg(fig)
    draw_swim(fig, env)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def render(env: MicroRobotChemotaxisEnv, mode: str) -> NDArray[np.uint8] | None:
    """``env.render()``: a frame for ``rgb_array``; for ``human`` a matplotlib window."""
    if mode == "rgb_array":
        return render_frame(env)
    import matplotlib.pyplot as plt

    rec = env._path
    if rec.figure is None or not plt.fignum_exists(rec.figure.number):
        w, h = FRAME_SIZE
        rec.figure = plt.figure(figsize=(w / FRAME_DPI, h / FRAME_DPI), dpi=FRAME_DPI)
    draw_swim(rec.figure, env)
    rec.figure.canvas.draw_idle()
    plt.pause(1.0 / env.metadata["render_fps"])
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
