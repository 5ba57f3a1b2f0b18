"""Fig. 5: learning curves with reward R1, cases I-IV, N_T in {2, 4}; and tests of every run.

    python -m experiments.fig05_r1_learning            # trains missing runs (1600 episodes each)
    python -m experiments.fig05_r1_learning --plot-only

Compute: for every (case, N_T, seed) the training run `runs/case<case>_NT<N_T>_R1_seed<seed>`
(trained here if missing), its per-episode return and gain, the mean return of its first and last
100 episodes, and a test of the trained model against the shortsighted strategy and the
alternating pattern on `n_tests` paired starts. Writes to `out/`: `curves.csv`, `learning.csv`,
`tests.csv` (one row per run and strategy), `gains.json` (per-test gains), and `fig05.png`
(moving average of the return, mean over seeds, shaded s.e. across seeds).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments import _common, test_model


@dataclass
class Args(_common.TestedRunsArgs):
    """Fig. 5: R1 learning curves (cases I-IV, N_T = 2, 4) and paired tests of the trained runs."""

    out: str = "runs/fig05"
    """output folder of the figure and its data"""
    cases: tuple[str, ...] = ("I", "II", "III", "IV")
    """Table II cases"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    window: int = 50
    """moving-average window of the plotted return (episodes)"""


REWARD = "R1"


def smoke_args(args: Args) -> Args:
    from dataclasses import replace

    if not args.smoke:
        return args
    return replace(
        args,
        seeds=args.seeds[:1],
        n_tests=3,
        runs_dir=str(Path(args.out) / "runs"),
        results_dir="",
        window=2,
    )


def compute(args, reward: str = REWARD) -> None:
    """Train missing runs, collect curves and learning summaries, test every run (also used by
    Fig. 16 with reward R2: `args` needs out, runs_dir, cases, n_memories, seeds, n_tests,
    test_seed, smoke, train_missing, results_dir)."""
    out = Path(args.out)
    curves, learning, tests = [], [], []
    gains: dict[str, dict[str, list[float]]] = {}
    for case in args.cases:
        for nt in args.n_memories:
            for seed in args.seeds:
                run = _common.ensure_run(
                    args.runs_dir,
                    case,
                    nt,
                    reward,
                    seed,
                    smoke=args.smoke,
                    train_missing=args.train_missing,
                )
                tag = {"case": case, "n_memory": nt, "reward": reward, "seed": seed}
                for r in _common.read_csv(run / "episodes.csv"):
                    curves.append(
                        {
                            **tag,
                            "episode": int(r["episode"]),
                            "episode_return": float(r["episode_return"]),
                            "gain": float(r["gain"]),
                        }
                    )
                learning.append({**tag, **_common.learning_summary(run)})
                res = test_model.compare(run, args.n_tests, args.test_seed)
                tests += _common.test_table_rows(tag, res)
                gains[run.name] = {k: v.gains.tolist() for k, v in res.items()}
    _common.write_csv(out / "curves.csv", curves)
    _common.write_csv(out / "learning.csv", learning)
    _common.write_tests(out, tests, gains, args.test_seed, args.results_dir, ["learning.csv"])


def plot_curves(out: Path, cases, n_memories, window: int, title: str, name: str) -> Path:
    """Learning curves from out/curves.csv: one panel per case, one line per N_T."""
    plt = _common.setup_matplotlib()
    rows = _common.read_csv(out / "curves.csv")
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
                per_seed.append(_common.moving_average(ret, window))
            n = min(len(c) for c in per_seed)
            arr = np.array([c[:n] for c in per_seed])
            mean = arr.mean(axis=0)
            ep = np.arange(1, n + 1)
            ax.plot(ep, mean, color=color, lw=1.2, label=f"$N_T$ = {nt} ({len(seeds)} seeds)")
            if len(seeds) > 1:
                sem = arr.std(axis=0, ddof=1) / np.sqrt(len(seeds))
                ax.fill_between(ep, mean - sem, mean + sem, color=color, alpha=0.25, lw=0)
        ax.set_title(f"case {case}")
        ax.set_xlabel("episode")
        ax.legend(fontsize=7)
    axes[0, 0].set_ylabel(f"accumulative reward ({window}-episode mean)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = out / name
    fig.savefig(path)
    plt.close(fig)
    return path


def main(args: Args) -> Path:
    args = smoke_args(args)
    out = Path(args.out)
    if not args.plot_only:
        compute(args)
    path = plot_curves(
        out, args.cases, args.n_memories, args.window, "Fig. 5: learning with R1", "fig05.png"
    )
    _common.print_tests(_common.read_csv(out / "tests.csv"))
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    main(_common.parse_args(Args))
