"""Reference-strategy panels of Figs. 6-9 and 12-13: alternating pattern vs shortsighted strategy.

    microrobot-figure reference_strategies              # cases I-IV, N_T 2 and 4, both omegas
    microrobot-figure reference_strategies --plot-only     # redraw from runs/reference/
    microrobot-figure reference_strategies --cases I --n-memories 2 --conventions midpoint

For each (case, N_T, omega convention) both strategies swim from the same ``n_tests`` paired,
seeded starts (the evaluation module's protocol). Compute writes to ``out/``: ``summary.csv`` (mean,
standard error, median and fraction of positive final gains per strategy), ``gains.json`` (the
per-test gains) and ``<tag>.npz`` (per-decision trajectories of every test, and the substep path of
the first ``n_paths`` tests). Plot writes ``<tag>.png`` per setting: (a) kappa(t) of test 0,
(b) its trajectory, (c) the centrelines (Eq. 6) of ``n_paths`` tests, (d) gain(t) of test 0,
(e) theta_h(t) of test 0 (3D cases), (f) final gains of all tests with their means.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from microrobot_env import io as mrio
from microrobot_env.evaluation import evaluate
from microrobot_env.io import write_csv, write_json, write_npz
from microrobot_experiments.core import cli
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.figures import plotting

STRATEGIES = ("alternating", "shortsighted")
COLORS = {"alternating": "tab:gray", "shortsighted": "tab:orange"}


@dataclass
class Args:
    """Reference strategies (alternating, shortsighted) on paired starts for cases I-IV."""

    out: str = "runs/reference"
    """output folder"""
    cases: tuple[str, ...] = ("I", "II", "III", "IV")
    """Table II cases"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    conventions: tuple[str, ...] = ("midpoint", "eq5")
    """omega conventions that set the decision interval"""
    n_tests: int = 40
    """paired random starts per setting"""
    seed: int = TEST_SEED
    """seed of the starts (the DRL test scripts use the same default)"""
    n_paths: int = 10
    """tests whose substep path and centreline are kept for plots"""
    t_plot: float = 10.0
    """time window (s) of the kappa(t), gain(t) and theta_h(t) panels"""
    t_life: float = 80.0
    """lifespan (s)"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


def tag(case: str, n_memory: int, convention: str) -> str:
    return f"case{case}_NT{n_memory}_{convention}"


def compute(args: Args) -> list[dict]:
    out = Path(args.out)
    rows, gains = [], {}
    settings = [(c, n, v) for c in args.cases for n in args.n_memories for v in args.conventions]
    for case, nt, conv in tqdm(settings, desc="reference strategies"):
        kw = dict(case=case, n_memory=nt, omega_convention=conv, t_life=args.t_life)
        arrays = {}
        for name in STRATEGIES:
            res = evaluate(name, kw, n_tests=args.n_tests, seed=args.seed, record=True)
            paths = evaluate(
                name,
                kw,
                n_tests=min(args.n_paths, args.n_tests),
                seed=args.seed,
                record=True,
                substep_stride=2,
            ).trajectories["path"]
            rows.append(
                {
                    "case": case,
                    "n_memory": nt,
                    "omega_convention": conv,
                    "strategy": name,
                    **{k: v for k, v in res.summary().items() if k not in ("epsilon",)},
                }
            )
            gains[f"{tag(case, nt, conv)}/{name}"] = res.gains
            for key, value in res.trajectories.items():
                arrays[f"{name}/{key}"] = value
            arrays[f"{name}/path"] = paths
            arrays[f"{name}/gains"] = res.gains
        write_npz(out / f"{tag(case, nt, conv)}.npz", arrays)
    header = list(rows[0])
    write_csv(out / "summary.csv", ([r[k] for k in header] for r in rows), header)
    write_json(out / "gains.json", gains)
    return rows


def plot_setting(plt, path: Path, t_plot: float) -> Path:
    data = np.load(path)
    case = path.stem.split("_")[0].removeprefix("case")
    planar = case == "I"
    fig = plt.figure(figsize=(11, 6.2))
    axes = [
        fig.add_subplot(2, 3, 1),
        fig.add_subplot(2, 3, 2, projection=None if planar else "3d"),
        fig.add_subplot(2, 3, 3, projection=None if planar else "3d"),
        fig.add_subplot(2, 3, 4),
        fig.add_subplot(2, 3, 5),
        fig.add_subplot(2, 3, 6),
    ]
    for name in STRATEGIES:
        col = COLORS[name]
        t = data[f"{name}/time"]
        sel = t <= t_plot
        axes[0].step(t[sel], data[f"{name}/kappa"][0, sel], where="pre", color=col, label=name)
        p = data[f"{name}/path"][0]
        p = p[: max(2, int(len(p) * t_plot / t[-1]))]  # the first t_plot seconds, as in the paper
        pos0 = data[f"{name}/position"][0, 0]
        dims = 2 if planar else 3
        axes[1].plot(*p[:, :dims].T, color=col, lw=0.6)
        axes[1].plot(*pos0[:dims], "ko", ms=4)
        axes[1].plot(*p[-1, :dims], "r*", ms=8)
        cent = data[f"{name}/centre"]
        for i in range(min(len(cent), data[f"{name}/path"].shape[0])):
            axes[2].plot(
                *cent[i, :, :dims].T, color=col, lw=0.7, ls="-" if name == "shortsighted" else "--"
            )
        axes[3].plot(t[sel], data[f"{name}/gain"][0, sel], color=col)
        if not planar:
            axes[4].plot(t[sel], data[f"{name}/theta_h"][0, sel], color=col)
        g = data[f"{name}/gains"]
        axes[5].plot(np.arange(len(g)), g, "o", color=col, ms=4)
        axes[5].axhline(g.mean(), color=col, label=f"{name}: {g.mean():.2f}")
    axes[0].set(xlabel="t (s)", ylabel=r"$\kappa$", title="(a) curvature, test 0")
    axes[0].legend(fontsize=7)
    axes[1].set(title=f"(b) trajectory, test 0, t <= {t_plot:g} s", xlabel="x", ylabel="y")
    axes[2].set(title="(c) centrelines (Eq. 6)", xlabel="x", ylabel="y")
    if planar:
        axes[1].set_aspect("equal", "datalim")
        axes[2].set_aspect("equal", "datalim")
    axes[3].set(xlabel="t (s)", ylabel=r"$\Delta c$", title="(d) gain, test 0")
    if planar:
        axes[4].text(
            0.5, 0.5, r"planar case: $\theta_h = 90°$", ha="center", transform=axes[4].transAxes
        )
    axes[4].set(xlabel="t (s)", ylabel=r"$\theta_h$ (deg)", title="(e) helix-gradient angle")
    axes[5].set(xlabel="test", ylabel=r"$\Delta c(t_{life})$", title="(f) final gains")
    axes[5].legend(fontsize=7)
    fig.suptitle(path.stem.replace("_", "  "))
    fig.tight_layout()
    png = path.with_suffix(".png")
    plotting.save_figure(fig, png)
    plt.close(fig)
    return png


def plot_summary(plt, out: Path) -> Path:
    rows = mrio.read_csv(out / "summary.csv")
    labels = list(
        dict.fromkeys(f"{r['case']}/{r['n_memory']}/{r['omega_convention']}" for r in rows)
    )
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(labels)), 3.4))
    x = np.arange(len(labels))
    for k, name in enumerate(STRATEGIES):
        sel = [r for r in rows if r["strategy"] == name]
        ax.bar(
            x + (k - 0.5) * 0.38,
            [float(r["mean"]) for r in sel],
            0.38,
            yerr=[float(r["sem"]) for r in sel],
            color=COLORS[name],
            label=name,
            capsize=2,
        )
    ax.set_xticks(x, labels, rotation=60, fontsize=7)
    ax.set_ylabel(r"mean $\Delta c(t_{life})$ ± s.e.")
    ax.legend()
    fig.tight_layout()
    png = out / "summary.png"
    plotting.save_figure(fig, png)
    plt.close(fig)
    return png


def main(args: Args) -> list[Path]:
    if args.smoke:
        args.cases, args.n_memories, args.conventions = ("I", "IV"), (2,), ("midpoint",)
        args.n_tests, args.n_paths, args.t_life, args.t_plot = 3, 2, 3.0, 2.0
    out = Path(args.out)
    if not args.plot_only:
        rows = compute(args)
        for r in rows:
            print(
                f"{r['case']:>3} N_T={r['n_memory']} {r['omega_convention']:>8} "
                f"{r['strategy']:>12}: {r['mean']:7.2f} ± {r['sem']:.2f} "
                f"(median {r['median']:.2f}, frac>0 {r['frac_positive']:.2f})"
            )
    plt = plotting.setup_matplotlib()
    pngs = [plot_setting(plt, p, args.t_plot) for p in sorted(out.glob("case*.npz"))]
    pngs.append(plot_summary(plt, out))
    print(f"wrote {len(pngs)} figures to {out}")
    return pngs


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
