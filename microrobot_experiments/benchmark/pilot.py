"""The pilot that picks the benchmark's new settings: which variants of the paper's settings still
rank methods (docs/benchmark.md, "The pilot").

    python -m microrobot_experiments.benchmark.pilot                  # about 1 h of one core (PPO)
    python -m microrobot_experiments.benchmark.pilot --settings IV-4-R1-xi0.08 --methods ppo a2c
    python -m microrobot_experiments.benchmark.pilot --table-only     # the table from the runs
    python -m microrobot_experiments.benchmark.pilot --smoke          # seconds, for tests

Per candidate setting (:data:`CANDIDATES`, variants of :mod:`.settings`): its limits
(:func:`~microrobot_experiments.benchmark.limits.setting_limits`), the test gains of
shortsighted and of the oracle on the benchmark's paired starts, and one seed of each method of
``--methods`` trained with the benchmark's budget (default ``ppo``: within 0.4 % of the best
mean on IV-4-R1, at a seventh of RecurrentPPO's cost). ``score = mean / limit``; a candidate
ranks methods when the best trained method's score is below :data:`RANKS_BELOW`.

The trainings are runs of the benchmark's sweep task, named and placed as the benchmark's
(``runs/benchmark/<method>_case<C>_NT<n>_<R>_<variant>_seed<s>/``: model, summary, monitor.csv,
TensorBoard events; resumable, a finished run is skipped), and the fixed tests are the
benchmark's cached ones, so an interrupted pilot goes on where it stopped and the benchmark
reuses what the pilot trained. The table
``--out`` (``results/benchmark_pilot.csv``, :data:`COLUMNS`, written atomically) has one row per
(setting, method); ``--fig`` draws the scores.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.benchmark.limits import ORACLE, setting_limits
from microrobot_experiments.benchmark.methods import BenchTrainTask, method, run_name, test_file
from microrobot_experiments.benchmark.run import fixed_gains
from microrobot_experiments.benchmark.settings import SMOKE_TESTS, setting_of
from microrobot_experiments.core import stats
from microrobot_experiments.core.seeds import TEST_SEED

__all__ = ["CANDIDATES", "COLUMNS", "RANKS_BELOW", "Args", "main", "rows_of"]

CANDIDATES = (
    "IV-4-R1-xi0.08",
    "II-4-R1-xi0.08",
    "IV-4-R1-sigma0.06",
    "II-4-R1-sigma0.06",
    "IV-4-R1-eps0.1",
    "II-4-R1-eps0.1",
    "IV-4-R1-radial",
    "IV-4-R1-gaussian",
    "IV-4-R1-stokes",
    "IV-4-R1-sdpd",
    "IV-4-R1-T40",
    "IV-2-R1-xi0.08",
    "IV-2-R1-sigma0.06",
)
"""Candidates of the new settings: the noises of Sec. IV.C at the paper's levels (xi = 0.08,
sigma* = 0.06, epsilon = 0.1) in cases II and IV (and two of them at N_T = 2 in case IV), the
two sources, the project's two gait tables and half the lifespan, each a variant of a paper
setting."""
RANKS_BELOW = 0.85
"""A setting ranks methods when the best trained method's score is below this."""
COLUMNS = (
    "setting", "method", "seeds", "mean", "sem", "n_tests", "limit", "hard_limit",
    "drift_limit", "score", "train_seconds", "cpu_seconds",
)  # fmt: skip
"""Columns of the pilot's table; ``sem`` is the standard error over the test starts."""
REFERENCES = ("shortsighted", ORACLE)


@dataclass
class Args:
    """The benchmark's pilot: which variants of the paper's settings rank methods."""

    settings: list[str] = field(default_factory=lambda: list(CANDIDATES))
    """candidate settings, case-N_T-reward-variant (docs/benchmark.md)"""
    methods: list[str] = field(default_factory=lambda: ["ppo"])
    """learned methods trained on each candidate (one seed each)"""
    seed: int = 0
    """training seed"""
    episodes: int = 1600
    """training budget in lifespans (the benchmark's)"""
    n_tests: int = 1000
    """paired test starts"""
    test_seed: int = TEST_SEED
    """seed of the test starts"""
    runs_dir: str = "runs/benchmark"
    """the runs and cached tests (the benchmark's: a pilot run is the benchmark's run of that
    method, setting and seed; at smoke size runs/benchmark_smoke)"""
    out: str = "results/benchmark_pilot.csv"
    """the table"""
    fig: str = "results/benchmark_pilot.png"
    """the figure of the scores"""
    table_only: bool = False
    """no new runs: the table from the finished ones"""
    smoke: bool = False
    """tiny sizes, for tests"""
    progress: bool = True
    """show a progress bar over the candidates"""


def _check(args: Args) -> None:
    for text in args.settings:
        setting_of(text)
    for m in args.methods:
        method(m)
    if args.episodes < 1 or args.n_tests < 1:
        raise ValueError(
            f"episodes={args.episodes}, n_tests={args.n_tests} are not allowed: both must be >= 1"
        )


def _gains(path: Path) -> list[float]:
    return mrio.finite(mrio.entry(mrio.read_json(path), path, "gains"), path, "gains").tolist()


def _run_dir(args: Args, name: str, setting: str) -> Path:
    s = setting_of(setting)
    return Path(args.runs_dir) / run_name(name, s.case, s.n_memory, s.reward, args.seed, s.variant)


def _train(args: Args, name: str, setting: str) -> None:
    """One training of ``name`` on ``setting`` (skipped when finished; resumes a checkpoint)."""
    run_dir = _run_dir(args, name, setting)
    task = BenchTrainTask()
    if task.is_complete(run_dir):
        return
    s = setting_of(setting)
    params = {
        **task.fields(), "method": name, "case": s.case, "n_memory": s.n_memory,
        "reward": s.reward, "seed": args.seed, "episodes": args.episodes,
        "n_tests": args.n_tests, "test_seed": args.test_seed, "smoke": args.smoke,
        "variant": s.variant,
    }  # fmt: skip
    task.run(params, run_dir)


def _row(setting: str, name: str, gains: Sequence[float], lim, train=None) -> dict[str, Any]:
    mean = float(sum(gains) / len(gains))
    return {
        "setting": setting, "method": name, "seeds": 1, "mean": mean, "sem": stats.sem(gains),
        "n_tests": len(gains), "limit": lim.limit, "hard_limit": lim.hard_limit,
        "drift_limit": lim.drift_limit, "score": mean / lim.limit,
        "train_seconds": (train or {}).get("train_seconds", 0.0),
        "cpu_seconds": (train or {}).get("cpu_seconds", 0.0),
    }  # fmt: skip


def rows_of(args: Args, setting: str) -> list[dict[str, Any]]:
    """The table's rows of one candidate: the references, then every finished training."""
    from microrobot_env.evaluation import test_seeds

    s = setting_of(setting)
    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    lim = setting_limits(s.env_kwargs(args.smoke), test_seeds(args.test_seed, n_tests))
    rows = []
    for name in REFERENCES:
        gains = fixed_gains(args, name, s)
        if gains is not None:
            rows.append(_row(setting, name, gains, lim))
    for name in args.methods:
        run_dir = _run_dir(args, name, setting)
        if not BenchTrainTask().is_complete(run_dir):
            continue
        summary = mrio.read_json(run_dir / "summary.json")
        gains = _gains(test_file(run_dir, args.test_seed))
        rows.append(_row(setting, name, gains, lim, summary))
    return rows


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    """Scores per candidate: one bar per method, the line at :data:`RANKS_BELOW`."""
    from microrobot_experiments.figures import plotting

    plt = plotting.setup_matplotlib()
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    by = {(r["setting"], r["method"]): float(r["score"]) for r in rows}
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * len(settings), 3.4))
    width = 0.8 / max(1, len(methods))
    for j, m in enumerate(methods):
        xs = [i for i, s in enumerate(settings) if (s, m) in by]
        ax.bar([x + (j - (len(methods) - 1) / 2) * width for x in xs],
               [by[(settings[x], m)] for x in xs], width, label=m, color=f"C{j}")  # fmt: skip
    ax.axhline(RANKS_BELOW, color="k", lw=0.8, ls="--")
    ax.set_xticks(range(len(settings)))
    ax.set_xticklabels(settings, rotation=45, ha="right", fontsize=7)
    ax.set_ylabel("score = mean gain / limit")
    ax.legend(fontsize=7, ncol=len(methods))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    return plotting.save_figure(fig, path)


def main(args: Args) -> int:
    from tqdm import tqdm

    from microrobot_experiments.core.cli import replace_defaults

    _check(args)
    if args.smoke:  # smoke runs carry the real runs' names: never beside them
        root = "runs/benchmark_smoke"
        out, fig = f"{root}/benchmark_pilot.csv", f"{root}/benchmark_pilot.png"
        args = replace_defaults(args, runs_dir=root, out=out, fig=fig)
    rows: list[dict[str, Any]] = []
    for setting in tqdm(args.settings, desc="pilot", disable=not args.progress):
        if not args.table_only:
            for name in args.methods:
                _train(args, name, setting)
        rows.extend(rows_of(args, setting))
    mrio.write_csv(args.out, [[r[c] for c in COLUMNS] for r in rows], COLUMNS)
    plot(rows, Path(args.fig))
    for s in dict.fromkeys(r["setting"] for r in rows):
        mine = {r["method"]: r for r in rows if r["setting"] == s}
        learned = [r["score"] for m, r in mine.items() if m not in REFERENCES]
        best = max(learned) if learned else math.nan
        verdict = "ranks" if best < RANKS_BELOW else ("saturated" if learned else "not trained")
        oracle = mine.get(ORACLE, {}).get("score", math.nan)
        limit = mine["shortsighted"]["limit"]
        print(f"{s:>20}: limit {limit:7.1f}, best learned score {best:5.2f}, oracle {oracle:5.2f}: "
              f"{verdict}")  # fmt: skip
    print(f"wrote {args.out} and {args.fig}")
    return 0


def cli_main(argv: Sequence[str] | None = None) -> int:
    from microrobot_experiments.core import cli

    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
