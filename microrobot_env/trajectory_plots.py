"""Paths of the recorded tests of ``evaluate(..., record=True)`` in one matplotlib figure.

:func:`plot_trajectories` draws each test's path coloured per test, its helix centreline
(dashed) and start (circle), on the plane z = 0 for a planar evaluation and in a 3D projection
otherwise, with the gradient direction of the field when the env's keywords are given. An
evaluation plot, apart from the environment's own frames (:mod:`microrobot_env.rendering`).
Matplotlib is imported inside the function only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env.frames import FRAME_DPI

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from microrobot_env.evaluation import EvalResult

__all__ = ["plot_trajectories"]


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
