"""Fig. 11: tests of the strategies learned with R1 in cases II and IV, N_T = 2 and 4.

    microrobot-figure fig11_tests
    microrobot-figure fig11_tests --plot-only

Final gains c(t_life) - c(0) of `n_tests` paired tests for DRL (the run of `fig_seed`), the
shortsighted strategy and the alternating pattern, one panel per (case, N_T); `tests.csv` and
`gains.json` hold the tests of every seed in `seeds`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from microrobot_experiments.core import cli, stats
from microrobot_experiments.core.identity import RunKey
from microrobot_experiments.figures import plotting, runs
from microrobot_experiments.training import test_model


@dataclass
class Args(cli.TestedRunsArgs):
    """Fig. 11: paired tests of the R1 strategies of cases II and IV."""

    out: str = "runs/fig11"
    """output folder"""
    cases: tuple[str, ...] = ("II", "IV")
    """Table II cases"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    fig_seed: int = 0
    """training seed of the runs shown in the figure"""
    reward: str = "R1"
    """reward the runs were trained with"""


SMOKE = dict()
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def compute(args: Args) -> None:
    out = Path(args.out)
    rows, gains = [], {}
    for case in args.cases:
        for nt in args.n_memories:
            for seed in args.seeds:
                run = runs.ensure_run(
                    args.runs_dir,
                    case,
                    nt,
                    args.reward,
                    seed,
                    smoke=args.smoke,
                    train_missing=args.train_missing,
                )
                res = test_model.compare(run, args.n_tests, args.test_seed)
                tag = {"case": case, "n_memory": nt, "reward": args.reward, "seed": seed}
                rows += stats.test_table_rows(tag, res)
                gains[run.name] = {k: v.gains.tolist() for k, v in res.items()}
    runs.write_tests(out, rows, gains, args.test_seed, args.results_dir)


def plot(args: Args) -> Path:

    plt = plotting.setup_matplotlib()
    out = Path(args.out)
    gains = runs.read_gains(out / "gains.json")
    panels = [(c, nt) for c in args.cases for nt in args.n_memories]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.3 * len(panels), 3.2), squeeze=False)
    for ax, (case, nt), label in zip(axes[0], panels, "abcdefgh", strict=False):
        name = RunKey(case, nt, args.reward, args.fig_seed).name
        if name in gains:
            plotting.panel_gains(ax, gains[name])
        ax.set_title(f"({label}) case {case}, $N_T$ = {nt}", loc="left")
    fig.suptitle(
        f"Fig. 11: tests of the learned strategies ({args.reward}, training seed {args.fig_seed})"
    )
    fig.tight_layout()
    path = out / "fig11.png"
    plotting.save_figure(fig, path)
    plt.close(fig)
    return path


def main(args: Args) -> Path:
    args = cli.smoke(args, **SMOKE)
    if not args.plot_only:
        compute(args)
    path = plot(args)
    runs.print_tests(runs.read_tests(Path(args.out)))
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
