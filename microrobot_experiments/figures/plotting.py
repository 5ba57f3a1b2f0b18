"""Matplotlib set-up and the panels shared by the figure scripts (trajectories, kappa(t), gains)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.core import stats

STRATEGY_STYLE = {
    "drl": dict(color="C3", label="DRL", ls="-"),
    "shortsighted": dict(color="C0", label="shortsighted", ls="-."),
    "alternating": dict(color="C2", label="alternating", ls="--"),
}


def save_figure(fig, path: str | Path, **savefig_kwargs) -> Path:
    """Render ``fig`` in memory (format from the file's suffix) and write it atomically and
    durably (:func:`microrobot_env.io.atomic_write_bytes`): a figure file is complete or absent,
    never half-drawn, and two scripts drawing the same file do not mix their bytes."""
    import io

    path = Path(path)
    fmt = savefig_kwargs.pop("format", None) or path.suffix.lstrip(".") or "png"
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, **savefig_kwargs)
    mrio.atomic_write_bytes(path, buf.getvalue())
    return path


def setup_matplotlib():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "figure.dpi": 110,
            "savefig.dpi": 130,
            "font.size": 9,
            "axes.grid": True,
            "grid.alpha": 0.3,
        }
    )
    return plt


def load_recorded(out: Path, prefix: str, strategies: Sequence[str] = tuple(STRATEGY_STYLE)):
    data = {}
    for name in strategies:
        path = out / f"{prefix}_{name}.npz"
        if path.exists():
            with np.load(path) as z:
                data[name] = {k: z[k] for k in z.files}
            if "gains" in data[name]:
                mrio.finite(data[name]["gains"], path, "gains")
    return data


def panel_kappa(ax, data, test: int, t_max: float) -> None:
    """kappa(t) of one test per strategy, offset vertically for legibility."""
    for j, (name, d) in enumerate(data.items()):
        t, k = d["time"], d["kappa"][test]
        sel = t <= t_max
        style = STRATEGY_STYLE[name]
        ax.step(
            t[sel],
            k[sel] + 3.0 * j,
            where="post",
            color=style["color"],
            lw=0.9,
            label=style["label"],
        )
    ax.set_xlabel("t")
    ax.set_ylabel(r"$\kappa$ (offset by 3 per strategy)")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 2.5)  # room for the legend above the traces
    ax.legend(
        fontsize=6.5,
        loc="upper center",
        ncol=len(data),
        frameon=False,
        handlelength=1.2,
        columnspacing=0.8,
    )


def panel_trajectory(ax, data, test: int, t_max: float | None = None, dims=(0, 1)) -> None:
    """Swimming path (substep positions if recorded) of one test, projected on `dims`."""
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        if "path" in d and test < d["path"].shape[0]:
            p = d["path"][test]
            if t_max is not None:
                frac = min(1.0, t_max / float(d["time"][-1]))
                p = p[: max(2, int(frac * len(p)))]
        else:
            p = d["position"][test]
            if t_max is not None:
                p = p[d["time"] <= t_max]
        ax.plot(
            p[:, dims[0]],
            p[:, dims[1]],
            color=style["color"],
            lw=0.6,
            ls=style["ls"],
            label=style["label"],
        )
        first_end = name == next(iter(data))
        end = "end" if first_end else None
        ax.plot(p[-1, dims[0]], p[-1, dims[1]], "*", color="red", ms=6, label=end)
    first = next(iter(data.values()))["position"][test][0]
    ax.plot(first[dims[0]], first[dims[1]], "o", color="k", ms=4, label="start")
    ax.set_xlabel("xyz"[dims[0]])
    ax.set_ylabel("xyz"[dims[1]] + " (gradient)" if dims[1] == 1 else "xyz"[dims[1]])
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def panel_series(ax, data, key: str, test: int, t_max: float | None, ylabel: str) -> None:
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        t, y = d["time"], d[key][test]
        sel = t <= (t_max if t_max is not None else np.inf)
        ax.plot(t[sel], y[sel], color=style["color"], ls=style["ls"], lw=1.0, label=style["label"])
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)


def panel_centrelines(ax, data, n_show: int) -> None:
    """Centrelines (Eq. 6) of the first n_show tests, each shifted to start at the origin."""
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        for i in range(min(n_show, d["centre"].shape[0])):
            c = d["centre"][i] - d["centre"][i][0]
            ax.plot(
                c[:, 0],
                c[:, 1],
                color=style["color"],
                ls=style["ls"],
                lw=0.7,
                label=style["label"] if i == 0 else None,
            )
    ax.set_xlabel("x - x0")
    ax.set_ylabel("y - y0 (gradient)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def panel_gains(ax, gains: Mapping[str, Sequence[float]]) -> None:
    """Final gains of every test per strategy (jittered), solid line at the mean."""
    rng = np.random.default_rng(0)
    for j, (name, g) in enumerate(gains.items()):
        g = np.asarray(g, dtype=float)
        style = STRATEGY_STYLE[name]
        ax.scatter(j + rng.uniform(-0.2, 0.2, g.size), g, s=9, color=style["color"], alpha=0.7)
        ax.hlines(g.mean(), j - 0.3, j + 0.3, color=style["color"], lw=2)
    ax.set_xticks(range(len(gains)), [STRATEGY_STYLE[n]["label"] for n in gains])
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel(r"$\Delta c = c(t_{life}) - c(0)$")


def plot_curves(out: Path, cases, n_memories, window: int, title: str, name: str) -> Path:
    """Learning curves from out/curves.csv: one panel per case, one line per N_T."""
    plt = setup_matplotlib()
    rows = mrio.read_csv(out / "curves.csv", finite_columns=("episode_return",))
    fig, axes = plt.subplots(1, len(cases), figsize=(3.2 * len(cases), 2.8), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        for nt, color in zip(n_memories, ("C0", "C3", "C2", "C1"), strict=False):
            sel = [r for r in rows if r["case"] == case and int(r["n_memory"]) == nt]
            seeds = sorted({r["seed"] for r in sel})
            if not seeds:
                continue
            per_seed = []
            for s in seeds:
                ret = [float(r["episode_return"]) for r in sel if r["seed"] == s]
                per_seed.append(stats.moving_average(ret, window))
            n = min(len(c) for c in per_seed)
            arr = np.array([c[:n] for c in per_seed])
            mean = arr.mean(axis=0)
            ep = np.arange(1, n + 1)
            ax.plot(ep, mean, color=color, lw=1.2, label=f"$N_T$ = {nt} ({len(seeds)} seeds)")
            if len(seeds) > 1:
                sem = stats.sem(arr, axis=0)
                ax.fill_between(ep, mean - sem, mean + sem, color=color, alpha=0.25, lw=0)
        ax.set_title(f"case {case}")
        ax.set_xlabel("episode")
        ax.legend(fontsize=7)
    axes[0, 0].set_ylabel(f"accumulative reward ({window}-episode mean)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = out / name
    save_figure(fig, path)
    plt.close(fig)
    return path


def figure_single(
    data, test: int, t_show: float, title: str, path: Path, delta_a: float | None = None
) -> Path:
    """Four panels of one test: kappa(t), 3D trajectory, gain(t), theta_h(t)."""
    plt = setup_matplotlib()
    fig = plt.figure(figsize=(14, 3.4))
    ax = [
        fig.add_subplot(1, 4, 1),
        fig.add_subplot(1, 4, 2, projection="3d"),
        fig.add_subplot(1, 4, 3),
        fig.add_subplot(1, 4, 4),
    ]
    panel_kappa(ax[0], data, test, t_show)
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        if "path" in d and test < d["path"].shape[0]:
            p = d["path"][test]
            frac = min(1.0, t_show / float(d["time"][-1]))
            p = p[: max(2, int(frac * len(p)))]
        else:
            p = d["position"][test][d["time"] <= t_show]
        ax[1].plot(
            p[:, 0],
            p[:, 2],
            p[:, 1],
            color=style["color"],
            lw=0.6,
            ls=style["ls"],
            label=style["label"],
        )
        first_end = name == next(iter(data))
        ax[1].scatter(
            [p[-1, 0]],
            [p[-1, 2]],
            [p[-1, 1]],
            marker="*",
            color="red",
            s=20,
            label="end" if first_end else None,
        )
    p0 = next(iter(data.values()))["position"][test][0]
    ax[1].scatter([p0[0]], [p0[2]], [p0[1]], color="k", s=10, label="start")
    handles, labels = ax[1].get_legend_handles_labels()
    handles = [h for h, lab in zip(handles, labels, strict=True) if lab in ("start", "end")]
    ax[1].legend(handles=handles, fontsize=7, loc="upper left")
    ax[1].set_xlabel("x")
    ax[1].set_ylabel("z")
    ax[1].set_zlabel("y (gradient)")
    panel_series(ax[2], data, "gain", test, t_show, r"$\Delta c = c(t) - c(0)$")
    panel_series(ax[3], data, "theta_h", test, t_show, r"$\theta_h$ (deg)")
    if delta_a is not None:
        ax[3].axhline(delta_a, color="k", lw=0.8, ls=":", label=r"$\Delta A$")
        ax[3].legend(fontsize=7)
    for x, label in zip(ax, "abcd", strict=True):
        x.set_title(f"({label})", loc="left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.subplots_adjust(wspace=0.45)
    save_figure(fig, path)
    plt.close(fig)
    return path
