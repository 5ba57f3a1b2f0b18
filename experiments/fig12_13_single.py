"""Figs. 12-13: one test in case II (Fig. 12) and case IV (Fig. 13), R1, N_T = 4.

    python -m experiments.fig12_13_single
    python -m experiments.fig12_13_single --plot-only

For DRL (the run of `fig_seed`), the shortsighted strategy and the alternating pattern from the
same start: (a) kappa(t), (b) the 3D trajectory, (c) the gain c(t) - c(0), (d) theta_h(t), the
angle between the helix vector and the gradient; first `t_show` seconds as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from experiments import _common


@dataclass
class Args:
    """Figs. 12-13: kappa, trajectory, gain and theta_h of one test, cases II and IV."""

    out: str = "runs/fig12_13"
    """output folder"""
    runs_dir: str = "runs"
    """folder of the training runs"""
    cases: tuple[str, ...] = ("II", "IV")
    """cases (II: Fig. 12, IV: Fig. 13)"""
    n_memory: int = 4
    """N_T"""
    reward: str = "R1"
    """reward the runs were trained with"""
    fig_seed: int = 0
    """training seed of the run shown"""
    n_tests: int = 10
    """paired tests recorded (the figure shows one)"""
    test_seed: int = 1000
    """seed of the test starts"""
    test_index: int = 0
    """test shown"""
    t_show: float = 10.0
    """time shown (s)"""
    train_missing: bool = True
    """train runs that do not exist yet"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


FIG_NUMBER = {"II": 12, "IV": 13}


def smoke_args(args: Args) -> Args:
    if not args.smoke:
        return args
    return replace(args, n_tests=2, runs_dir=str(Path(args.out) / "runs"), t_show=1.0)


def compute(args: Args) -> None:
    out = Path(args.out)
    for case in args.cases:
        run = _common.ensure_run(
            args.runs_dir,
            case,
            args.n_memory,
            args.reward,
            args.fig_seed,
            smoke=args.smoke,
            train_missing=args.train_missing,
        )
        _common.record_tests(run, out, f"case{case}", args.n_tests, args.test_seed)


def figure_single(
    data, test: int, t_show: float, title: str, path: Path, delta_a: float | None = None
) -> Path:
    """Four panels of one test: kappa(t), 3D trajectory, gain(t), theta_h(t)."""
    plt = _common.setup_matplotlib()
    fig = plt.figure(figsize=(14, 3.4))
    ax = [
        fig.add_subplot(1, 4, 1),
        fig.add_subplot(1, 4, 2, projection="3d"),
        fig.add_subplot(1, 4, 3),
        fig.add_subplot(1, 4, 4),
    ]
    _common.panel_kappa(ax[0], data, test, t_show)
    for name, d in data.items():
        style = _common.STRATEGY_STYLE[name]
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
        ax[1].scatter([p[-1, 0]], [p[-1, 2]], [p[-1, 1]], marker="*", color="red", s=20)
    p0 = next(iter(data.values()))["position"][test][0]
    ax[1].scatter([p0[0]], [p0[2]], [p0[1]], color="k", s=10)
    ax[1].set_xlabel("x")
    ax[1].set_ylabel("z")
    ax[1].set_zlabel("y (gradient)")
    _common.panel_series(ax[2], data, "gain", test, t_show, r"$\Delta c = c(t) - c(0)$")
    _common.panel_series(ax[3], data, "theta_h", test, t_show, r"$\theta_h$ (deg)")
    if delta_a is not None:
        ax[3].axhline(delta_a, color="k", lw=0.8, ls=":", label=r"$\Delta A$")
        ax[3].legend(fontsize=7)
    for x, label in zip(ax, "abcd", strict=True):
        x.set_title(f"({label})", loc="left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.subplots_adjust(wspace=0.45)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot(args: Args) -> list[Path]:
    import microrobot_env as me

    out = Path(args.out)
    paths = []
    for case in args.cases:
        data = _common.load_recorded(out, f"case{case}")
        n = FIG_NUMBER.get(case, case)
        da = me.steering_step(*me.CASES[case])
        paths.append(
            figure_single(
                data,
                args.test_index,
                args.t_show,
                f"Fig. {n}: case {case}, {args.reward}, $N_T$ = {args.n_memory}, one test "
                f"(first {args.t_show:g} s)",
                out / f"fig{n}.png",
                da,
            )
        )
        gains = {k: float(np.asarray(d["gains"])[args.test_index]) for k, d in data.items()}
        print(f"case {case} test {args.test_index}: final gains {gains}")
    return paths


def main(args: Args) -> list[Path]:
    args = smoke_args(args)
    if not args.plot_only:
        compute(args)
    paths = plot(args)
    for p in paths:
        print(f"wrote {p}")
    return paths


if __name__ == "__main__":
    main(_common.parse_args(Args))
