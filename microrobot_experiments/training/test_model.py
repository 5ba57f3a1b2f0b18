"""Test a trained model against the shortsighted strategy and the alternating pattern.

    microrobot-test --run runs/caseIV_NT4_R1_seed0

Every strategy swims from the same `n_tests` seeded random starts (paired tests,
`microrobot_env.evaluation.evaluate`), in the environment the model was trained in (read from the
run's `config.json`). Writes `runs/<run>/test_seed<seed>.json` (summary and per-test gains per
strategy) and `.csv` (one row per test), and prints the comparison.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.core import cli, provenance
from microrobot_experiments.core.seeds import TEST_SEED

STRATEGIES = ("drl", "shortsighted", "alternating")
CONFIG_REMEDY = "it is the run's record of its environment; restore it or train the run again"
"""What to do about a damaged config.json of a run."""
"""Seed of the paired test starts of every command (test, evaluate, the figures)."""


@dataclass
class Args:
    """Test a trained DoubleDQN model against the reference strategies on paired starts."""

    run: str = "runs/caseIV_NT4_R1_seed0"
    """run folder written by microrobot_experiments.training.train (holds model.zip and
    config.json), or its model.zip"""
    n_tests: int = 40
    """number of paired random starts"""
    seed: int = TEST_SEED
    """seed of the test starts (the same for every strategy)"""
    epsilon: float = 0.0
    """decision randomness during the tests (DecisionNoise)"""
    strategies: tuple[str, ...] = STRATEGIES
    """strategies to compare: drl, shortsighted, alternating, random, constant:<gait>"""
    record: bool = False
    """also save per-decision trajectories (.npz per strategy)"""
    t_life: float | None = None
    """test lifespan (s); default: the training lifespan"""


def load_model(run: Path):
    from microrobot_env.agents import DoubleDQN

    return DoubleDQN.load(run / "model.zip", device="cpu")


def check_model(model: Path, env_kwargs: dict[str, Any]) -> None:
    """Refuse a model whose recorded environment is not ``env_kwargs`` (one ``ValueError``
    naming both settings), before any work; a model saved without the record gets one line on
    stderr saying that its setting cannot be checked."""
    from microrobot_env.agents import model_file

    saved = model_file.read_record(model)
    note = model_file.check_record(model, saved, model_file.kwargs_record(env_kwargs))
    if note is not None:
        print(f"{Path(sys.argv[0]).name or 'microrobot'}: warning: {note}", file=sys.stderr)


def run_env_kwargs(run: Path, t_life: float | None = None) -> dict[str, Any]:
    path = Path(run) / "config.json"
    kw = mrio.entry(mrio.read_json(path, CONFIG_REMEDY), path, "env_kwargs", remedy=CONFIG_REMEDY)
    if t_life is not None:
        kw["t_life"] = t_life
    return kw


def compare(
    run: Path | str,
    n_tests: int = 40,
    seed: int = TEST_SEED,
    epsilon: float = 0.0,
    strategies: tuple[str, ...] = STRATEGIES,
    record: bool = False,
    t_life: float | None = None,
    substep_stride: int = 0,
) -> dict[str, Any]:
    """EvalResult per strategy on the same starts; 'drl' is the run's model (greedy)."""
    from microrobot_env.evaluation import evaluate

    run = Path(run)
    env_kw = run_env_kwargs(run, t_life)
    out = {}
    for name in strategies:
        policy: Any = load_model(run).greedy_policy() if name == "drl" else name
        out[name] = evaluate(
            policy,
            env_kw,
            n_tests=n_tests,
            seed=seed,
            epsilon=epsilon,
            record=record,
            substep_stride=substep_stride if record else 0,
        )
    return out


def summarise(results: dict[str, Any]) -> dict[str, dict[str, float]]:
    return {name: res.summary() for name, res in results.items()}


def table_header(width: int = 14) -> str:
    """The header of the gain table that ``microrobot-test`` and ``microrobot-evaluate`` print
    (one naming of the numbers of :meth:`~microrobot_env.evaluation.EvalResult.summary`)."""
    return f"{'strategy':>{width}} {'mean gain':>10} {'s.e.':>8} {'median':>9} {'frac>0':>7}"


def table_row(name: str, s: dict[str, float], width: int = 14) -> str:
    """One strategy's row of the gain table."""
    return (
        f"{name:>{width}} {s['mean']:10.3f} {s['sem']:8.3f} {s['median']:9.3f} "
        f"{s['frac_positive']:7.2f}"
    )


def print_table(summary: dict[str, dict[str, float]], title: str = "") -> None:
    if title:
        print(title)
    print(table_header())
    for name, s in summary.items():
        print(table_row(name, s))


def main(args: Args) -> dict[str, Any]:
    run = Path(args.run)
    if run.name == "model.zip" and run.is_file():  # the model file itself: its run folder
        run = run.parent
    if not (run / "model.zip").exists() and "drl" in args.strategies:
        raise ValueError(f"run={args.run!r}: no model.zip there (train it with microrobot-train)")
    if "drl" in args.strategies:
        check_model(run / "model.zip", run_env_kwargs(run))
    results = compare(
        run, args.n_tests, args.seed, args.epsilon, tuple(args.strategies), args.record, args.t_life
    )
    summary = summarise(results)
    stem = run / f"test_seed{args.seed}"
    mrio.write_json(
        stem.with_suffix(".json"),
        {
            "run": str(run),
            "n_tests": args.n_tests,
            "seed": args.seed,
            "epsilon": args.epsilon,
            "env_kwargs": run_env_kwargs(run, args.t_life),
            "summary": summary,
            "gains": {k: r.gains for k, r in results.items()},
            "seeds": results[args.strategies[0]].seeds,
            "command": provenance.command_line(),
        },
    )
    rows = []
    for i in range(args.n_tests):
        row: dict[str, Any] = {"test": i, "reset_seed": results[args.strategies[0]].seeds[i]}
        for k, r in results.items():
            row[f"gain_{k}"] = float(r.gains[i])
        rows.append(row)
    mrio.write_csv(stem.with_suffix(".csv"), rows)
    if args.record:
        for k, r in results.items():
            r.save(stem.parent / f"{stem.name}_{k.replace(':', '_')}.npz")
    print_table(summary, f"{run.name}: {args.n_tests} paired tests, seed {args.seed}")
    _ = np
    return summary


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-test``."""
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
