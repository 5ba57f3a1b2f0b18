"""The environment's frames: one persistent matplotlib figure per environment, blitted.

:class:`SwimView` draws what :func:`microrobot_env.rendering.render` returns for
``render_mode="rgb_array"`` and shows in the window of ``render_mode="human"``. A figure rebuilt
per frame costs 0.35-0.5 s of CPU in case IV; a blitted frame here about 20 ms (measured by
``benchmarks/bench_rendering.py``, numbers in the docs), so that ``gymnasium.wrappers.RecordVideo``
records an episode of case IV (948 decisions) in about 40 s of CPU, the mp4 included.
Matplotlib is imported inside the methods only.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numba import njit
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover
    from microrobot_env.engine import SwimmerState
    from microrobot_env.settings import EnvSettings
    from microrobot_env.swimmer import SwimmerConfig

__all__ = ["FRAME_DPI", "FRAME_SIZE", "HEADLESS_BACKENDS", "RenderedEnv", "SwimView"]


class RenderedEnv(Protocol):
    """What a frame reads of the environment it draws (:class:`MicroRobotChemotaxisEnv` is one;
    declared here so that drawing needs no import of the environment that calls it)."""

    settings: EnvSettings
    config: SwimmerConfig
    metadata: dict[str, Any]
    _state: SwimmerState | None
    _path: Any  # the environment's microrobot_env.rendering.SwimPath


#: Pixel size of an ``rgb_array`` frame (width, height) and its resolution.
FRAME_SIZE = (1000, 560)
FRAME_DPI = 100
#: Matplotlib backends that draw no window (``human`` mode then warns once).
HEADLESS_BACKENDS = frozenset({"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"})


@njit(cache=True)
def _rgb(rgba: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The RGB channels of an (H, W, 4) picture as a new (H, W, 3) array (numpy's strided copy
    of ``rgba[:, :, :3]`` costs ten times as much, a quarter of a blitted frame)."""
    h, w = rgba.shape[0], rgba.shape[1]
    out = np.empty((h, w, 3), dtype=np.uint8)
    for i in range(h):
        for j in range(w):
            out[i, j, 0] = rgba[i, j, 0]
            out[i, j, 1] = rgba[i, j, 1]
            out[i, j, 2] = rgba[i, j, 2]
    return out


def title(env: RenderedEnv) -> str:
    case = env.settings.case or ("IV" if env.settings.gaits is None else "custom")
    return f"MicroRobotChemotaxis-v0, case {case}, N_T = {env.config.n_memory}"


def _arrow(base: NDArray, vec: NDArray, dims: int) -> NDArray[np.float64]:
    """An arrow from ``base`` along ``vec`` as three segments (shaft and two head strokes),
    shape (3, 2, dims)."""
    tip = base + vec
    length = float(np.linalg.norm(vec))
    if length == 0.0:
        return np.repeat(np.stack([base, tip])[None], 3, axis=0)[..., :dims]
    u = vec / length
    side = np.cross(u, (0.0, 0.0, 1.0)) if dims == 3 else np.array([-u[1], u[0], 0.0])
    if np.linalg.norm(side) < 1e-6:  # along z: any perpendicular
        side = np.cross(u, (1.0, 0.0, 0.0))
    side /= np.linalg.norm(side)
    back = 0.28 * length * (np.cos(0.45) * u)
    wing = 0.28 * length * np.sin(0.45) * side
    segs = np.stack([[base, tip], [tip, tip - back + wing], [tip, tip - back - wing]])
    return segs[..., :dims]


def _segments(pts: NDArray, dims: int) -> NDArray[np.float64]:
    """Consecutive points (k, 3) as k - 1 segments (k - 1, 2, dims)."""
    return np.stack([pts[:-1, :dims], pts[1:, :dims]], axis=1)


class SwimView:
    """The frames of one environment from one persistent matplotlib figure (Agg, off screen).

    The axes, ticks, legend and colour bar are drawn only when the view changes (a new episode,
    the path leaving the box of the whole-swim panel, the concentration leaving the colour
    scale, the recent path outgrowing or shrinking well inside the zoom box); each limit then
    gets room to grow, so that this happens a few times per episode. Every other frame restores
    the saved picture, adds the new interval of the path to it (the saved picture then holds
    the whole path so far), and draws the artists that move: the zoomed path, the robot and its
    tangent, the gradient arrows and the title. The zoom panel shows the last two helix periods
    as offsets from the centre of their box, so its ticks stay put while the robot swims.
    """

    def __init__(self) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        w, h = FRAME_SIZE
        self.fig = Figure(figsize=(w / FRAME_DPI, h / FRAME_DPI), dpi=FRAME_DPI)
        self.canvas = FigureCanvasAgg(self.fig)
        self.episode = -1  # the episode the figure holds (SwimPath.episode)
        self.full_draws = 0  # views drawn in full (all frames: SwimPath.decisions)
        self.window: Any = None  # human mode: the matplotlib window and its image
        self.image: Any = None
        self.warned = False

    # --- the frame -------------------------------------------------------------------------
    def frame(self, env: RenderedEnv) -> NDArray[np.uint8]:
        """The swim so far of ``env`` as an (H, W, 3) uint8 picture."""
        rec = env._path
        if env._state is None or not rec.decisions:
            self.fig.clf()
            self.fig.suptitle(title(env) + "\ncall reset() to start a swim", fontsize=12)
            self.episode = -1
            self.canvas.draw()
        elif self.episode != rec.episode:
            self._build(env)
            self._redraw(env)
        else:
            self._advance(env)
        return _rgb(np.asarray(self.canvas.buffer_rgba()))

    def _build(self, env: RenderedEnv) -> None:
        """New axes and artists for the episode now recorded."""
        from matplotlib import colormaps
        from matplotlib.colors import Normalize
        from matplotlib.ticker import MaxNLocator

        cfg, rec = env.config, env._path
        fig = self.fig
        fig.clf()
        self.episode = rec.episode
        self.planar = planar = cfg.dim == 2
        self.dims = 2 if planar else 3
        self.radius = max(g.radius for g in cfg.gaits)
        # least half-width of the whole-swim box: helices, 2 N_T intervals of the fastest gait
        self.floor = max(
            4.0 * self.radius,
            2.0 * cfg.n_memory * cfg.decision_interval * max(g.v for g in cfg.gaits),
        )
        proj = None if planar else "3d"
        if planar:
            from matplotlib.collections import LineCollection as Lines
        else:
            from mpl_toolkits.mplot3d.art3d import Line3DCollection as Lines
        self.norm = Normalize(0.0, 1.0)
        cmap = colormaps["viridis"]
        fig.subplots_adjust(left=0.06, right=0.88, bottom=0.08, top=0.84, wspace=0.25)
        self.ax = ax = fig.add_subplot(1, 2, 1, projection=proj)
        self.zoom = zoom = fig.add_subplot(1, 2, 2, projection=proj)

        def lines(target: Any, animated: bool, **kw: Any) -> Any:
            lc = Lines([], animated=animated, **kw)
            target.add_collection(lc, autolim=False) if planar else target.add_collection3d(
                lc, autolim=False
            )
            return lc

        path_kw = dict(cmap=cmap, norm=self.norm, linewidths=1.6)
        self.path_old = lines(ax, False, **path_kw)  # the path at the last full draw
        self.path_new = lines(ax, True, **path_kw)  # the intervals swum since
        self.path_zoom = lines(zoom, True, **path_kw)
        self.arrows = [lines(a, True, colors="black", linewidths=1.3) for a in (ax, zoom)]
        self.grads = [lines(a, True, colors="tab:orange", linewidths=2.4) for a in (ax, zoom)]
        # the labels of the gradient arrows stay at the corner where the arrows start
        self.grad_labels = [
            a.text(*np.zeros(self.dims), "∇c", color="tab:orange", fontsize=13, va="top")
            for a in (ax, zoom)
        ]
        nan = [np.nan] * self.dims
        self.centres_old = ax.plot(*nan, "-", color="0.2", lw=0.9, label="helix centreline")[0]
        self.centres_new = ax.plot(*nan, "-", color="0.2", lw=0.9, animated=True)[0]
        self.centres_zoom = zoom.plot(*nan, "--", color="0.2", lw=1.0, animated=True)[0]
        warm = rec.warmup()
        ax.plot(*warm[:1, : self.dims].T, "o", color="tab:red", ms=6, label="start")
        if len(warm) > 1:
            ax.plot(
                *warm[:, : self.dims].T, ":", color="tab:red", lw=1.2, label="warm-up decisions"
            )
        self.robots = [
            a.plot(*nan, "o", color="black", ms=6, animated=True, label=label)[0]
            for a, label in ((ax, "robot, tangent"), (zoom, None))
        ]
        labels = ("x", "y", "z") if not planar else ("x", "y")
        for a, prefix in ((ax, ""), (zoom, "Δ")):
            a.set_xlabel(prefix + labels[0])
            a.set_ylabel(prefix + labels[1])
            axes = (a.xaxis, a.yaxis)
            if planar:
                a.grid(alpha=0.3)
            else:
                a.set_zlabel(prefix + labels[2])
                a.view_init(elev=22, azim=-60)
                axes += (a.zaxis,)
            for axis in axes:
                axis.set_major_locator(MaxNLocator(5))
        ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
        ax.set_title("whole swim", fontsize=10)
        zoom.set_title("last two helix periods (offsets from their centre)", fontsize=10)
        fig.colorbar(
            self.path_old, cax=fig.add_axes((0.91, 0.15, 0.02, 0.6)), label="concentration c"
        )
        gaits = ", ".join(
            f"{k}: kappa = {g.kappa:g}, tau = {g.tau:g}" for k, g in enumerate(cfg.gaits)
        )
        fig.suptitle(
            title(env) + (f"   (gait {gaits})" if cfg.n_gaits <= 3 else ""), fontsize=11, y=0.975
        )
        self.title = fig.text(0.5, 0.925, "", fontsize=12, ha="center", va="top", animated=True)

    def _redraw(self, env: RenderedEnv) -> None:
        """New limits with room to grow, then the frame in full."""
        rec = env._path
        path = rec.path()
        self.c = env.config.field.concentration(path)
        centres = self._centres(rec)
        pts = np.concatenate([rec.warmup(), path, centres])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        need = max(0.5 * float(np.max(hi - lo)), self.floor)
        # twice the room the points need, the spare half mostly ahead of the robot
        self.half = 2.0 * need
        mid = 0.5 * (lo + hi)
        ahead = path[-1] - mid
        if self.planar:
            ahead[2] = 0.0
        self.mid = mid + 0.5 * need * ahead / max(float(np.max(np.abs(ahead))), 1e-12)
        # the colour scale: the path's concentrations with room to climb (a swim up the gradient
        # doubles its range before the next full draw)
        c_lo, c_hi = float(self.c.min()), float(self.c.max())
        span = max(c_hi - c_lo, 1.0)
        self.norm.vmin, self.norm.vmax = c_lo - 0.1 * span, c_hi + span
        self.zhalf = 1.3 * self._zoom_need(rec)
        for a, mid, half in (
            (self.ax, self.mid, self.half),
            (self.zoom, 0.0 * self.mid, self.zhalf),
        ):
            a.set_xlim(mid[0] - half, mid[0] + half)
            a.set_ylim(mid[1] - half, mid[1] + half)
            if self.planar:
                a.set_aspect("equal")
            else:
                a.set_zlim(mid[2] - half, mid[2] + half)
                a.set_box_aspect((1, 1, 1))
        for label, mid, half in zip(
            self.grad_labels, (self.mid, 0.0 * self.mid), (self.half, self.zhalf), strict=True
        ):
            at = mid - 0.95 * half
            label.set_position(at[:2])
            if not self.planar:
                label.set_3d_properties(at[2], None)
        self.draw_full(env)

    def draw_full(self, env: RenderedEnv) -> None:
        """The frame drawn in full within the present limits (what blitting saves)."""
        rec = env._path
        path = rec.path()
        self.c = env.config.field.concentration(path)
        centres = self._centres(rec)
        self.path_old.set_segments(_segments(path, self.dims))
        self.path_old.set_array(0.5 * (self.c[:-1] + self.c[1:]))
        self.centres_old.set_data(*centres[:, :2].T)
        if not self.planar:
            self.centres_old.set_3d_properties(centres[:, 2])
        self.canvas.draw()
        self.full_draws += 1
        self.saved = self.canvas.copy_from_bbox(self.fig.bbox)
        self.n_saved, self.n_centres = len(path), len(centres)
        self._moving(env)

    def _advance(self, env: RenderedEnv) -> None:
        """The next frame of the same episode: blit onto the saved picture, or redraw."""
        rec = env._path
        path = rec.path()
        new = path[self.n_saved - 1 :]
        centres = self._centres(rec)[self.n_centres - 1 :]
        c_new = env.config.field.concentration(new[1:])
        pts = np.concatenate([new, centres])
        if (
            np.any(np.abs(pts - self.mid) > self.half)
            or c_new.min(initial=np.inf) < self.norm.vmin
            or c_new.max(initial=-np.inf) > self.norm.vmax
            or not 0.35 * self.zhalf <= self._zoom_need(rec) <= self.zhalf
        ):
            self._redraw(env)
            return
        self.c = np.concatenate([self.c, c_new])
        c = self.c[len(self.c) - len(new) :]
        self.canvas.restore_region(self.saved)
        self.path_new.set_segments(_segments(new, self.dims))
        self.path_new.set_array(0.5 * (c[:-1] + c[1:]))
        self._set_line(self.centres_new, centres)
        self._draw(self.ax, self.path_new, self.centres_new)
        self.saved = self.canvas.copy_from_bbox(self.fig.bbox)
        self.n_saved, self.n_centres = len(path), self.n_centres + len(centres) - 1
        self._moving(env)

    def _moving(self, env: RenderedEnv) -> None:
        """Draw what moves every frame onto the picture: zoom, robot, arrows, title."""
        cfg, rec, st = env.config, env._path, env._state
        t, robot, _, gait, conc = rec.decisions[-1]
        # short: drawing text is the dearest part of a frame (about 0.1 ms a character)
        self.title.set_text(
            f"t = {t:.2f}   gait {gait}   gain c - c(start) = {conc - rec.c_start:+.2f}"
        )
        recent = rec.path(last=2 * cfg.n_memory)
        ref = 0.5 * (recent.min(axis=0) + recent.max(axis=0))
        c = cfg.field.concentration(recent)
        self.path_zoom.set_segments(_segments(recent - ref, self.dims))
        self.path_zoom.set_array(0.5 * (c[:-1] + c[1:]))
        centres = self._centres(rec)
        self._set_line(self.centres_zoom, centres[-min(len(centres), 2 * cfg.n_memory + 1) :] - ref)
        grad = cfg.field.gradient_direction(robot)
        tangent = st.frame[1]
        for k, (a, at, mid, half) in enumerate(
            ((self.ax, robot, self.mid, self.half), (self.zoom, robot - ref, 0.0 * ref, self.zhalf))
        ):
            self._set_line(self.robots[k], at[None])
            self.arrows[k].set_segments(_arrow(at, 0.12 * half * tangent, self.dims))
            base, vec = mid - 0.9 * half, 0.35 * half * grad
            self.grads[k].set_segments(_arrow(base, vec, self.dims))
            self._draw(a, self.robots[k], self.arrows[k], self.grads[k])
        self._draw(self.zoom, self.path_zoom, self.centres_zoom)
        self.fig.draw_artist(self.title)

    # --- helpers ---------------------------------------------------------------------------
    @staticmethod
    def _centres(rec: Any) -> NDArray[np.float64]:
        return np.array([d[2] for d in rec.decisions[max(rec.warmup_end - 1, 0) :]])

    def _zoom_need(self, rec: Any) -> float:
        recent = rec.path(last=2 * rec.cfg.n_memory)
        return max(0.5 * float(np.ptp(recent, axis=0).max()), 2.0 * self.radius)

    def _set_line(self, line: Any, pts: NDArray) -> None:
        line.set_data(*pts[:, :2].T)
        if not self.planar:
            line.set_3d_properties(pts[:, 2])

    @staticmethod
    def _draw(ax: Any, *artists: Any) -> None:
        for a in artists:
            if hasattr(a, "do_3d_projection") and hasattr(a, "set_segments"):
                a.do_3d_projection()  # collections are projected by Axes3D.draw, not by draw()
            ax.draw_artist(a)

    # --- the window ------------------------------------------------------------------------
    def show(self, frame: NDArray[np.uint8], fps: float) -> None:
        """``human`` mode: ``frame`` in a matplotlib window (one warning when there is no
        display: the window then stays off screen)."""
        import matplotlib
        import matplotlib.pyplot as plt

        if self.window is None or not plt.fignum_exists(self.window.number):
            w, h = FRAME_SIZE
            self.window = plt.figure(
                "MicroRobotChemotaxis-v0", figsize=(w / FRAME_DPI, h / FRAME_DPI), dpi=FRAME_DPI
            )
            ax = self.window.add_axes((0, 0, 1, 1))
            ax.set_axis_off()
            self.image = ax.imshow(frame, interpolation="none")
        else:
            self.image.set_data(frame)
        if matplotlib.get_backend().lower() in HEADLESS_BACKENDS:
            if not self.warned:
                warnings.warn(
                    f"render_mode='human': no display (matplotlib backend "
                    f"{matplotlib.get_backend()!r}), so the window is drawn off screen; use "
                    "render_mode='rgb_array' to record frames",
                    stacklevel=4,
                )
                self.warned = True
            return
        plt.pause(1.0 / fps)  # draws the window and handles its events

    def close(self) -> None:
        if self.window is not None:
            import matplotlib.pyplot as plt

            plt.close(self.window)
            self.window = self.image = None
