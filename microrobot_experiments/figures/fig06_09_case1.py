"""Figs. 6-9: case I (planar), R1: DRL vs the shortsighted strategy vs the alternating pattern.

    microrobot-figure fig06_09_case1
    microrobot-figure fig06_09_case1 --plot-only

For N_T = 2 (Figs. 6, 7) and N_T = 4 (Figs. 8, 9), with the run of `fig_seed`:
- Fig. 6/8: kappa(t), the trajectories and the gain c(t) - c(0) of one test (`test_index`);
- Fig. 7/9: centrelines (Eq. 6) of `n_centrelines` tests and the final gains of `n_tests` tests.
All strategies swim from the same starts. Also tests the runs of every seed in `seeds`
(`tests.csv`, `gains.json`) for the claim "DRL > shortsighted > alternating (about 0)".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from microrobot_experiments.core import cli, stats
from microrobot_experiments.figures import plotting, runs
from microrobot_experiments.training import test_model


@dataclass
class Args(cli.TestedRunsArgs):
    """Figs. 6-9: case I tests of the learned strategy against the reference strategies."""

    out: str = "runs/fig06_09"
    """output folder"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values (2: Figs. 6-7, 4: Figs. 8-9)"""
    fig_seed: int = 0
    """training seed of the run shown in the figures"""
    test_index: int = 0
    """test shown in Figs. 6 and 8"""
    t_show: float = 10.0
    """time shown in Figs. 6 and 8 (s)"""
    n_centrelines: int = 6
    """tests whose centrelines are drawn in Figs. 7 and 9"""


CASE, REWARD = "I", "R1"


SMOKE = dict(n_centrelines=2, t_show=1.0)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def compute(args: Args) -> None:
    out = Path(args.out)
    rows, gains = [], {}
    for nt in args.n_memories:
        for seed in args.seeds:
            run = runs.ensure_run(
                args.runs_dir,
                CASE,
                nt,
                REWARD,
                seed,
                smoke=args.smoke,
                train_missing=args.train_missing,
            )
            tag = {"case": CASE, "n_memory": nt, "reward": REWARD, "seed": seed}
            if seed == args.fig_seed:
                res = runs.record_tests(run, out, f"NT{nt}", args.n_tests, args.test_seed)
            else:
                res = test_model.compare(run, args.n_tests, args.test_seed)
            rows += stats.test_table_rows(tag, res)
            gains[run.name] = {k: v.gains.tolist() for k, v in res.items()}
    runs.write_tests(out, rows, gains, args.test_seed, args.results_dir)


def plot(args: Args) -> list[Path]:
    plt = plotting.setup_matplotlib()
    out = Path(args.out)
    paths = []
    figs = {2: (6, 7), 4: (8, 9)}
    for nt in args.n_memories:
        data = plotting.load_recorded(out, f"NT{nt}")
        a, b = figs.get(nt, (f"NT{nt}a", f"NT{nt}b"))
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.2))
        plotting.panel_kappa(ax[0], data, args.test_index, args.t_show)
        plotting.panel_trajectory(ax[1], data, args.test_index, args.t_show)
        plotting.panel_series(
            ax[2], data, "gain", args.test_index, args.t_show, r"$\Delta c = c(t) - c(0)$"
        )
        for x, label in zip(ax, "abc", strict=True):
            x.set_title(f"({label})", loc="left")
        fig.suptitle(f"Fig. {a}: case I, $N_T$ = {nt}, one test (first {args.t_show:g} s)")
        fig.tight_layout()
        paths.append(out / f"fig{a:02d}.png" if isinstance(a, int) else out / f"fig{a}.png")
        plotting.save_figure(fig, paths[-1])
        plt.close(fig)

        fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
        plotting.panel_centrelines(ax[0], data, args.n_centrelines)
        plotting.panel_gains(ax[1], {k: d["gains"] for k, d in data.items()})
        ax[0].set_title("(a) centrelines", loc="left")
        ax[1].set_title(f"(b) final gains of {len(data['drl']['gains'])} tests", loc="left")
        fig.suptitle(f"Fig. {b}: case I, $N_T$ = {nt}")
        fig.tight_layout()
        paths.append(out / f"fig{b:02d}.png" if isinstance(b, int) else out / f"fig{b}.png")
        plotting.save_figure(fig, paths[-1])
        plt.close(fig)
    return paths


def main(args: Args) -> list[Path]:
    args = cli.smoke(args, **SMOKE)
    if not args.plot_only:
        compute(args)
    paths = plot(args)
    runs.print_tests(runs.read_tests(Path(args.out)))
    for p in paths:
        print(f"wrote {p}")
    return paths


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
