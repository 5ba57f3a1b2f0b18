"""Why the paper's double DQN climbs less than stock SB3 DQN: its loss and its learning rate, one
at a time.

In the chemotaxis benchmark (:mod:`microrobot_experiments.benchmark.run`) stock SB3 DQN, trained
with
the paper's network, buffer, batch, update frequency and target interval, climbs about six times
further than the paper's double DQN in case IV, N_T = 4, R1. Two of the remaining differences
are options of ``microrobot-train``: the loss (the paper's mean squared error against SB3's
Huber loss) and the learning rate (the paper's inverse-time decay per gradient step, ``0.01 /
(1 + 0.1 k)``, against a constant ``0.01``). This command trains the paper's double DQN with each
switched, alone and together, and tests every run on the benchmark's paired starts::

    python -m microrobot_experiments.benchmark.ablation          # results/benchmark_ablation.csv
    python -m microrobot_experiments.benchmark.ablation --workers 2
    python -m microrobot_experiments.benchmark.ablation --smoke  # seconds (the test)

Each variant's runs are ``microrobot-train`` folders under ``runs/benchmark_ablation/<variant>/``
(the ``paper`` variant uses the benchmark's and the claims table's own runs, ``--paper-runs-dir``),
trained by the sweep runner when missing: a finished run is skipped, an interrupted one resumes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.benchmark.run import cached_gains
from microrobot_experiments.benchmark.settings import COLUMNS as BENCHMARK_COLUMNS
from microrobot_experiments.benchmark.settings import SMOKE_TESTS, parse_setting
from microrobot_experiments.core import stats
from microrobot_experiments.core.seeds import TEST_SEED

__all__ = ["COLUMNS", "VARIANTS", "Args", "main", "plot", "table"]

VARIANTS: dict[str, Mapping[str, Any]] = {
    "paper": {},
    "constant_lr": {"lr_decay": 0.0},
    "huber": {"loss": "huber"},
    "huber_constant_lr": {"loss": "huber", "lr_decay": 0.0},
}
"""Variant name -> the ``microrobot-train`` options it changes from the paper's protocol."""

# the benchmark's columns without its limits (the ablation compares variants of one method)
_SHARED = BENCHMARK_COLUMNS[BENCHMARK_COLUMNS.index("case") : BENCHMARK_COLUMNS.index("limit")]
COLUMNS = ("variant", "loss", "lr_decay", *_SHARED)
"""Columns of the table, those of the benchmark's with the variant and its two options in place
of the method: ``mean``/``sem`` over seeds of each seed's mean test gain,
``mean_diff``/``sem_diff`` the paired difference to shortsighted pooled over seeds and starts,
``frac_positive`` the fraction of seeds whose paired mean difference is positive,
``train_seconds`` the median wall time of one training."""


@dataclass
class Args:
    """The paper's double DQN with SB3 DQN's loss and/or a constant learning rate."""

    settings: tuple[str, ...] = ("IV-4-R1",)
    """settings case-N_T-reward"""
    variants: tuple[str, ...] = tuple(VARIANTS)
    """variants: paper (Table III), constant_lr, huber, huber_constant_lr"""
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    """training seeds of every variant"""
    n_tests: int = 1000
    """paired test starts per run"""
    test_seed: int = TEST_SEED
    """seed of the test starts (the benchmark's)"""
    runs_dir: str = "runs/benchmark_ablation"
    """parent of the variants' run folders <variant>/case<C>_NT<n>_<R>_seed<s>"""
    paper_runs_dir: str = "runs"
    """parent of the paper variant's runs (microrobot-train's folders, shared with the benchmark)"""
    workers: int = 1
    """sweep workers for the missing trainings (0: one per core)"""
    out: str = "results/benchmark_ablation.csv"
    """the table (CSV); the figure goes beside it (.png)"""
    smoke: bool = False
    """tiny sizes for tests: 3 episodes of 2 s, 8 tests; folders left at their defaults move
    under runs/benchmark_ablation_smoke/"""
    progress: bool = True
    """progress bar over the tests"""


def _validate(args: Args) -> list[tuple[str, int, str]]:
    from microrobot_env import checks

    settings = [parse_setting(s) for s in args.settings]
    if not args.variants:
        raise ValueError("variants=() is not allowed: give at least one")
    for v in args.variants:
        checks.choice("variant", v, tuple(VARIANTS))
    if not args.seeds:
        raise ValueError("seeds=() is not allowed: give at least one")
    for seed in args.seeds:
        checks.integer("seed", seed, low=0)
    checks.integer("n_tests", args.n_tests, low=1)
    checks.integer("workers", args.workers, low=0)
    return settings


def smoke_defaults(args: Args) -> Args:
    """At smoke size, folders and files left at their defaults move under
    ``runs/benchmark_ablation_smoke/``: smoke runs carry the real runs' names."""
    if not args.smoke:
        return args
    from microrobot_experiments.core.cli import replace_defaults

    root = Path("runs/benchmark_ablation_smoke")
    return replace_defaults(
        args,
        runs_dir=str(root),
        paper_runs_dir=str(root / "paper"),
        out=str(root / "benchmark_ablation.csv"),
    )


def variant_dir(args: Args, variant: str) -> Path:
    return Path(args.paper_runs_dir) if variant == "paper" else Path(args.runs_dir) / variant


def _points(variant: str, settings, seeds: Sequence[int]) -> list[dict[str, Any]]:
    return [
        {"case": c, "n_memory": n, "reward": r, "seed": s, **VARIANTS[variant]}
        for c, n, r in settings
        for s in seeds
    ]


def table(args: Args, settings) -> list[dict[str, Any]]:
    """Test every variant's runs (which must exist) against shortsighted on the same starts."""
    from microrobot_experiments.figures import runs
    from microrobot_experiments.training import test_model
    from microrobot_experiments.training.train import Args as TrainArgs

    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    jobs = [(s, v) for s in settings for v in args.variants]
    if args.progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc="ablation tests", unit="variant")
    rows, shortsighted = [], {}
    for (case, nt, reward), variant in jobs:
        overrides = VARIANTS[variant]
        gains, walls, folders = [], [], []
        for seed in args.seeds:
            run = runs.ensure_run(
                variant_dir(args, variant), case, nt, reward, seed, smoke=args.smoke,
                train_missing=False, **overrides,
            )  # fmt: skip
            folders.append(run)
            cache = (
                Path(args.runs_dir)
                / "tests"
                / f"{variant}_{run.name}_test{args.test_seed}_n{n_tests}.json"
            )
            gains.append(
                cached_gains(
                    cache,
                    lambda run=run: test_model.compare(
                        run, n_tests, args.test_seed, strategies=("drl",)
                    )["drl"].gains.tolist(),
                )
            )
            walls.append(float(mrio.read_json(run / "summary.json")["wall_s"]))
            if (case, nt, reward) not in shortsighted:  # deterministic, the same starts
                ref = f"shortsighted_case{case}_NT{nt}_test{args.test_seed}_n{n_tests}.json"
                shortsighted[case, nt, reward] = cached_gains(
                    Path(args.runs_dir) / "tests" / ref,
                    lambda run=run: test_model.compare(
                        run, n_tests, args.test_seed, strategies=("shortsighted",)
                    )["shortsighted"].gains.tolist(),
                )
        ps = stats.paired_summary(gains, [shortsighted[case, nt, reward]] * len(gains))
        means = np.array([np.mean(g) for g in gains])
        spread = means if means.size > 1 else np.asarray(gains[0])  # one seed: over the starts
        sem = stats.sem(spread)
        defaults = TrainArgs()
        rows.append(
            {
                "variant": variant,
                "loss": overrides.get("loss", defaults.loss),
                "lr_decay": float(overrides.get("lr_decay", defaults.lr_decay)),
                "case": case,
                "n_memory": nt,
                "reward": reward,
                "seeds": len(gains),
                "mean": float(means.mean()),
                "sem": float(sem),
                "mean_diff": ps["mean_diff"],
                "sem_diff": ps["sem_diff"],
                "frac_positive": ps["frac_seeds_positive"],
                "frac_better": ps["frac_better"],
                "frac_worse": ps["frac_worse"],
                "train_seconds": float(np.median(walls)),
                "n_tests": ps["n_tests"],
                "seed_means": means.tolist(),  # for the figure, not columns
                "folders": folders,
                "shortsighted_mean": ps["shortsighted_mean"],
            }
        )
    return rows


def _curve(run: Path, window: int) -> np.ndarray:
    gain = np.array([float(r["gain"]) for r in mrio.read_csv(run / "episodes.csv")])
    w = min(window, gain.size)
    return np.convolve(gain, np.ones(w) / w, mode="valid")


def plot(settings, rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """(a) each variant's test gain per seed and mean; (b) training gain per episode (50-episode
    means, mean over seeds) of the first setting."""
    from microrobot_experiments.figures import plotting

    plt = plotting.setup_matplotlib()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    case, nt, reward = settings[0]
    first = [r for r in rows if (r["case"], r["n_memory"], r["reward"]) == (case, nt, reward)]
    for j, r in enumerate(first):
        colour = f"C{list(VARIANTS).index(r['variant'])}"
        ax.errorbar(j, r["mean"], yerr=r["sem"], fmt="o", color=colour, capsize=4, ms=8)
        seeds = r["seed_means"]
        ax.plot(np.full(len(seeds), j + 0.15), seeds, "x", color=colour, ms=5)
        curves = [_curve(run, 50) for run in r["folders"]]
        n = min(c.size for c in curves)
        bx.plot(np.mean([c[:n] for c in curves], axis=0), color=colour, label=r["variant"])
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.axhline(first[0]["shortsighted_mean"], color="0.3", ls="-.", lw=1.0, label="shortsighted")
    ax.legend(fontsize=8, frameon=False, loc="upper left")
    ax.set_xticks(range(len(first)), [r["variant"].replace("_", "\n") for r in first])
    ax.set_ylabel("test gain (mean over seeds, ± s.e.)")
    ax.set_title(f"(a) case {case}, N_T = {nt}, {reward}: greedy tests (x: seeds)", fontsize=10)
    bx.set_xlabel("training episode")
    bx.set_ylabel("training gain (50-episode mean)")
    bx.set_title("(b) learning curves, mean over seeds", fontsize=10)
    bx.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    plotting.save_figure(fig, path, dpi=130)
    plt.close(fig)
    return path


def print_table(rows: Sequence[Mapping[str, Any]]) -> None:
    print(f"{'variant':>18} {'loss':>6} {'lr_decay':>8} setting     seeds  mean    s.e.  diff")
    for r in rows:
        print(
            f"{r['variant']:>18} {r['loss']:>6} {r['lr_decay']:>8g} "
            f"{r['case']:>3} {r['n_memory']} {r['reward']}  {r['seeds']:>5} "
            f"{r['mean']:7.2f} {r['sem']:6.2f} {r['mean_diff']:+7.2f} ± {r['sem_diff']:.2f}"
        )


def main(args: Args) -> list[dict[str, Any]]:
    from microrobot_experiments.figures import runs

    settings = _validate(args)
    args = smoke_defaults(args)
    for variant in args.variants:
        runs.train_runs(
            variant_dir(args, variant),
            _points(variant, settings, args.seeds),
            workers=args.workers,
            smoke=args.smoke,
            name=f"benchmark_ablation_{variant}",
        )
    rows = table(args, settings)
    out = Path(args.out)
    mrio.write_csv(out, [{c: r[c] for c in COLUMNS} for r in rows])
    fig = plot(settings, rows, out.with_suffix(".png"))
    print_table(rows)
    print(f"wrote {out} and {fig}")
    return rows


if __name__ == "__main__":
    from microrobot_experiments.core import cli

    raise SystemExit(cli.run(main, Args))
