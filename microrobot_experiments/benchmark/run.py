"""The chemotaxis benchmark: a biological controller, the paper's double DQN and the RL algorithms
users reach for, side by side on the paper's settings.

    python -m microrobot_experiments.benchmark.run                    # everything (resumable)
    python -m microrobot_experiments.benchmark.run --settings IV-4-R1 I-2-R1 --seeds 0 1
    python -m microrobot_experiments.benchmark.run --settings IV-2-R1-xi0.08   # a variant
    python -m microrobot_experiments.benchmark.run --no-train         # the table from what exists
    python -m microrobot_experiments.benchmark.run --plot-only        # redraw the figure
    python -m microrobot_experiments.benchmark.run --limits-only      # oracle rows, limit, score
    python -m microrobot_experiments.benchmark.run --smoke            # seconds, for tests
    python -m microrobot_experiments.benchmark.run --ray-address auto # the trainings as Ray tasks
    microrobot-figure benchmark ...                               # the same

Methods. Fixed strategies (nothing trained): ``shortsighted`` (Algorithm 1, the reference),
``alternating`` and ``adaptive`` (:class:`~microrobot_env.policies.AdaptiveSignalling`, its
defaults chosen once by :mod:`~microrobot_experiments.sweeps.adaptive_scan` on training starts).
Learned:
``double_dqn`` (the paper's protocol, ``microrobot-train``; runs
``case<C>_NT<n>_<R>[_<variant>]_seed<s>`` under ``--paper-runs-dir``, a variant's environment
and decision noise given as ``microrobot-train``'s arguments) and five Stable-Baselines3 /
sb3-contrib algorithms with the RL-Zoo files ``microrobot_experiments/hyperparams/<file>.yml``,
each one
:class:`~microrobot_experiments.benchmark.methods.SB3Method` of :data:`METHODS`: ``a2c``, ``ppo``,
``recurrentppo`` (LSTM) on 16 swimmers of the native vector environment
(:class:`~microrobot_env.agents.vec_env.MicroRobotChemotaxisSB3VecEnv`), ``dqn`` and ``qrdqn`` on
one swimmer (their files have no ``n_envs``).

Budget: the same for every learned method, the paper's: ``episodes`` (1600) lifespans of the
setting's environment, i.e. ``1600 (n_decisions - n_warmup)`` decisions (1,516,800 in case IV,
N_T = 4; SB3 rounds up to whole rollouts). A file's ``n_timesteps`` is ignored, and its ``gamma``
(R1's 0.9) is replaced by the paper's discount for the setting's reward (0.9 R1, 0.1 R2); every
other entry is used as written.

Settings (:mod:`~microrobot_experiments.benchmark.settings`): the paper's ten ``case-N_T-reward``
and the seven variants that rank methods (``IV-2-R1-xi0.08``: with sensing noise 0.08; chosen
by :mod:`~microrobot_experiments.benchmark.pilot`). A variant is part of every name of its runs
and caches, and its decision noise (``eps<e>``) acts in training and in every test.

Tests: every method swims from the same ``n_tests`` (1000) starts of test seed 1000 (the seed of
every command of this project), paired with shortsighted as
:mod:`~microrobot_experiments.figures.claims`
pairs them (:func:`~microrobot_experiments.core.stats.paired_summary`). The SB3 runs are a sweep
(:mod:`~microrobot_experiments.sweeps.sweep`, task ``benchmark_train``: a complete run is skipped,
so an
interrupted benchmark continues with the next run; a run cut off half-way starts again), ordered
setting by setting in the order given, seed by seed, method by method. Each run writes
``<runs_dir>/<method>_case<C>_NT<n>_<R>[_<variant>]_seed<s>/``: ``model.zip``, ``summary.json``
(budget, wall and process CPU seconds of the training: ``train_seconds``, ``cpu_seconds``),
``monitor.csv`` (the learning curve: one row per episode, return ``r``, length ``l``, final gain
``gain``), ``progress.csv`` and ``events.out.tfevents.*`` (SB3's logger: CSV and
TensorBoard, ``tensorboard --logdir <runs_dir>``) and
``test_seed<seed>.json`` (the 1000 test gains).

The table ``--out`` (``results/benchmark.csv``): one row per (method, setting) with at least one
finished seed, ``setting`` naming it (``IV-4-R1``, ``IV-4-R1-xi0.08``); a run rewrites the rows
of its settings and methods and keeps every other row of the existing table (and of
``--seeds-out``); ``seeds``; ``mean`` (mean test gain; the mean over seeds of each seed's mean);
``sem`` (its standard error over seeds; over the starts for one seed or a fixed strategy);
``frac_positive`` (fraction of seeds whose paired mean difference to shortsighted is positive);
``train_seconds`` (median wall time of one training over the seeds, robust to a run slowed by a
busy or paused machine; 0 for fixed strategies); ``mean_diff`` and
``sem_diff`` (the paired difference to shortsighted pooled over seeds and starts), ``frac_better``
/ ``frac_worse`` (fractions of starts), ``n_tests``; the setting's ``limit`` (an upper bound of
every test's gain), ``hard_limit`` (top speed times lifespan) and ``drift_limit`` (the faster
helix's axis drift held for the lifespan, not a bound) and ``score`` (``mean / limit``), from
:mod:`~microrobot_experiments.benchmark.limits`. ``oracle``
(:class:`~microrobot_env.policies.Oracle`) is a privileged reference row, tested like the fixed
strategies. ``--limits-only`` adds the oracle rows and the limit columns to an existing table
without its runs. ``--seeds-out`` (``results/benchmark_seeds.csv``): one row per finished
training (:data:`SEED_COLUMNS`: its mean and the standard error over its starts, its CPU and wall
seconds). The figure ``--fig`` draws ``mean_diff``,
``<fig stem>_curves.png`` the learning curves (training gain per episode).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.benchmark.limits import ORACLE, add_limits, oracle_gains
from microrobot_experiments.benchmark.methods import (
    FIXED,
    METHODS,
    PAPER,
    BenchTrainTask,
    learned_methods,
    print_projection,
    projection,
    run_name,
    test_file,
)
from microrobot_experiments.benchmark.plots import curves_path, plot, plot_curves
from microrobot_experiments.benchmark.settings import (
    COLUMNS,
    SETTINGS,
    SMOKE_EPISODES,
    SMOKE_TESTS,
    Setting,
    budget,
    row_setting,
    setting_of,
)
from microrobot_experiments.benchmark.trainings import paper_sweep, sb3_sweep
from microrobot_experiments.core import stats
from microrobot_experiments.core.seeds import TEST_SEED

__all__ = [  # the benchmark's public names, including those of its helper modules
    "COLUMNS",
    "FIXED",
    "METHODS",
    "ORACLE",
    "PAPER",
    "SEED_COLUMNS",
    "SETTINGS",
    "SMOKE_EPISODES",
    "SMOKE_TESTS",
    "Args",
    "BenchTrainTask",
    "budget",
    "cli_main",
    "limits_only",
    "main",
    "plot",
    "projection",
    "seed_rows",
    "setting_of",
    "smoke_defaults",
    "table",
]


@dataclass
class Args:
    """The chemotaxis benchmark: fixed strategies, the paper's double DQN and SB3 algorithms."""

    settings: tuple[str, ...] = SETTINGS
    """settings case-N_T-reward[-variant], computed in this order (the rows of other settings
    and methods in --out and --seeds-out are kept)"""
    methods: tuple[str, ...] = (*FIXED, ORACLE, PAPER, *METHODS)
    """methods (fixed strategies, the oracle, double_dqn, SB3 algorithms)"""
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    """training seeds of every learned method"""
    episodes: int = 1600
    """the budget of every learned method, in lifespans (the paper's 1600 episodes)"""
    n_tests: int = 1000
    """paired test starts per run"""
    test_seed: int = TEST_SEED
    """seed of the test starts"""
    runs_dir: str = "runs/benchmark"
    """parent of the SB3 run folders (and the cached tests of the fixed strategies)"""
    paper_runs_dir: str = "runs"
    """parent of the double-DQN runs case<C>_NT<n>_<R>_seed<s> (microrobot-train's folders)"""
    train_paper: bool = True
    """train missing double-DQN runs into paper_runs_dir (off: use the existing ones only)"""
    train: bool = True
    """train missing SB3 runs (off: build the table from the finished runs only)"""
    workers: int = 1
    """sweep workers for the SB3 runs (1: one after the other in this process)"""
    ray_address: str = ""
    """run the trainings (double DQN and SB3) as Ray tasks on this cluster ("auto": the one this
    machine is part of; needs the ray extra)"""
    ray_local: bool = False
    """run the trainings as Ray tasks on a Ray instance started on this machine"""
    out: str = "results/benchmark.csv"
    """the table (CSV)"""
    fig: str = "results/benchmark.png"
    """the figure of the table (PNG)"""
    seeds_out: str = "results/benchmark_seeds.csv"
    """the per-seed table (CSV): one row per finished training, with its CPU and wall seconds"""
    plot_only: bool = False
    """redraw the figure from the table; compute nothing"""
    limits_only: bool = False
    """no runs needed: test the oracle, add its rows and the limit and score columns to the
    existing table --out (its other rows kept as they are)"""
    markdown: bool = False
    """also print the table's rows of --settings as Markdown"""
    smoke: bool = False
    """tiny sizes for tests: 3 episodes of 2 s, 8 tests; folders left at their defaults move
    under runs/benchmark_smoke/"""
    progress: bool = True
    """progress bars"""


def _validate(args: Args) -> list[Setting]:
    settings = [setting_of(s) for s in args.settings]
    if len({s.name for s in settings}) < len(settings):
        raise ValueError(f"settings={list(args.settings)!r}: a setting is given twice")
    known = (*FIXED, ORACLE, PAPER, *learned_methods())
    for m in args.methods:
        if m not in known:
            raise ValueError(f"method={m!r} is not allowed: use any of {', '.join(known)}")
    if not args.seeds or any(isinstance(s, bool) or s < 0 for s in args.seeds):
        raise ValueError(f"seeds={args.seeds!r} is not allowed: give integers >= 0")
    for name in ("episodes", "n_tests"):
        v = getattr(args, name)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name}={v!r} is not allowed: it must be an integer >= 1")
    if args.ray_address and args.ray_local:
        raise ValueError("give --ray-address or --ray-local, not both")
    if (args.ray_address or args.ray_local) and importlib.util.find_spec("ray") is None:
        raise ValueError(
            "ray is not installed: the Ray options need the ray extra, pip install "
            '"microrobot-chemotaxis[ray]"'
        )
    return settings


def same_gaits(stored: Mapping[str, Any] | None, current: Mapping[str, Any]) -> bool:
    """Whether an environment recorded with a run or a cache (``stored``: its ``gym.make``
    keyword arguments) has the ``gaits`` of ``current``: a variant's gaits come from a shipped
    gait table, which a regenerated table changes under the runs made with the old one. True
    where ``current`` sets no gaits."""
    if "gaits" not in current:
        return True
    if stored is None or "gaits" not in stored:
        return False
    a, b = np.asarray(stored["gaits"], dtype=float), np.asarray(current["gaits"], dtype=float)
    return a.shape == b.shape and bool(np.array_equal(a, b))


def stale_run_error(run: Path) -> ValueError:
    """The refusal of a run whose environment had other gaits than its setting has now."""
    return ValueError(
        f"{run} was trained on other gaits than its setting's shipped gait table gives now "
        "(the table was regenerated since): delete the folder to train it again, or use "
        "another --runs-dir"
    )


def cached_gains(cache: Path, compute, env_kwargs: Mapping[str, Any] | None = None) -> list[float]:
    """Test gains read from the JSON file ``cache``, or ``compute()``d and written there
    atomically (a rerun tests nothing twice). With ``env_kwargs`` that set gaits, the cache
    records them, and one made with other gaits (or before they were recorded) is computed
    again (`same_gaits`)."""
    gaits = {} if env_kwargs is None or "gaits" not in env_kwargs else env_kwargs
    if cache.is_file():
        stored = mrio.read_json(cache)
        if same_gaits(stored, gaits):
            return mrio.finite(mrio.entry(stored, cache, "gains"), cache, "gains").tolist()
    gains = compute()
    mrio.write_json(cache, {"gains": gains, **({"gaits": gaits["gaits"]} if gaits else {})})
    return list(gains)


def fixed_gains(args: Any, method: str, s: Setting) -> list[float] | None:
    """Test gains of a fixed strategy or the oracle in setting ``s``, cached under
    ``<args.runs_dir>/fixed/`` (``args``: the benchmark's or the pilot's, with ``runs_dir``,
    ``smoke``, ``n_tests`` and ``test_seed``); None for the oracle under decision noise, which
    its twin of the environment cannot follow."""
    from microrobot_env.evaluation import evaluate

    if method == ORACLE and s.epsilon > 0:
        return None
    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    # the fixed strategies do not depend on the reward: one test per (case, N_T, variant)
    tag = f"_{s.variant}" if s.variant else ""
    cache = (
        Path(args.runs_dir)
        / "fixed"
        / f"{method}_case{s.case}_NT{s.n_memory}{tag}_test{args.test_seed}_n{n_tests}.json"
    )
    ekw = s.env_kwargs(args.smoke)
    if method == ORACLE:
        return cached_gains(cache, lambda: oracle_gains(ekw, n_tests, args.test_seed), ekw)
    return cached_gains(
        cache,
        lambda: evaluate(
            method, ekw, n_tests=n_tests, seed=args.test_seed, epsilon=s.epsilon
        ).gains.tolist(),
        ekw,
    )


def _paper_gains(args: Args, run: Path, s: Setting) -> list[float]:
    from microrobot_experiments.training import test_model

    ekw = test_model.run_env_kwargs(run)  # the run's own environment, the one it is tested in
    if not same_gaits(ekw, s.env_kwargs(args.smoke)):
        raise stale_run_error(run)
    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    cache = Path(args.runs_dir) / "double_dqn" / f"{run.name}_test{args.test_seed}_n{n_tests}.json"
    return cached_gains(
        cache,
        lambda: test_model.compare(
            run, n_tests, args.test_seed, epsilon=s.epsilon, strategies=("drl",)
        )["drl"].gains.tolist(),
        ekw,
    )


class SeedRun(NamedTuple):
    """One finished training of a learned method: its seed, test gains, and the wall and process
    CPU seconds of its training (None where the run did not record them)."""

    seed: int
    gains: list[float]
    wall: float
    cpu: float | None


SEED_COLUMNS = (
    "method", "setting", "seed", "mean", "sem", "n_tests", "cpu_seconds", "wall_seconds",
)  # fmt: skip
"""Columns of the per-seed table ``--seeds-out``: one row per finished training; ``sem`` is the
standard error over its test starts."""


def _learned(args: Args, method: str, s: Setting) -> list[SeedRun]:
    """Per finished seed: test gains and training seconds."""
    out = []
    for seed in args.seeds:
        name = run_name(method, s.case, s.n_memory, s.reward, seed, s.variant)
        if method == PAPER:
            run = Path(args.paper_runs_dir) / name
            if not ((run / "model.zip").is_file() and (run / "summary.json").is_file()):
                continue
            sf = run / "summary.json"
            summary = mrio.read_json(sf)
            wall = float(mrio.finite(mrio.entry(summary, sf, "wall_s"), sf, "wall_s"))
            # the CPU time of the whole training: recorded since 2026-12-24, of a run that
            # never resumed (a resumed one records its last invocation's only)
            whole = summary.get("resumed_from_episode") == 0 and "cpu_s" in summary
            cpu = float(mrio.finite(summary["cpu_s"], sf, "cpu_s")) if whole else None
            out.append(SeedRun(seed, _paper_gains(args, run, s), wall, cpu))
        else:
            run = Path(args.runs_dir) / name
            f = test_file(run, args.test_seed)
            if not ((run / "summary.json").is_file() and f.is_file()):
                continue
            sf = run / "summary.json"
            summary = mrio.read_json(sf)
            if bool(summary.get("smoke", False)) != args.smoke:
                raise ValueError(
                    f"{run} is a {'smoke' if summary.get('smoke') else 'full-size'} run: keep "
                    "smoke and full-size runs in separate --runs-dir folders"
                )
            tests = mrio.read_json(f)
            if not same_gaits(tests.get("env_kwargs"), s.env_kwargs(args.smoke)):
                raise stale_run_error(run)
            gains = mrio.finite(mrio.entry(tests, f, "gains"), f, "gains")
            seconds = mrio.finite(mrio.entry(summary, sf, "train_seconds"), sf, "train_seconds")
            cpu = summary.get("cpu_seconds")  # runs from before it was recorded have none
            if cpu is not None:
                cpu = float(mrio.finite(cpu, sf, "cpu_seconds"))
            out.append(SeedRun(seed, gains.tolist(), float(seconds), cpu))
    return out


def _row(method: str, s: Setting, per_seed, ref) -> dict[str, Any]:
    """One row of the table from per-seed (gains, training seconds), paired with ``ref``."""
    gains = [np.asarray(g, float) for g, _ in per_seed]
    ps = stats.paired_summary(gains, [ref] * len(gains))
    means = np.array([g.mean() for g in gains])
    sem = stats.sem(means if len(gains) > 1 else gains[0])  # one seed: over the starts
    return {
        "setting": s.name,
        "method": method,
        "case": s.case,
        "n_memory": s.n_memory,
        "reward": s.reward,
        "seeds": len(gains),
        "mean": float(means.mean()),
        "sem": sem,
        "frac_positive": ps["frac_seeds_positive"],
        "train_seconds": float(np.median([w for _, w in per_seed])),
        "mean_diff": ps["mean_diff"],
        "sem_diff": ps["sem_diff"],
        "frac_better": ps["frac_better"],
        "frac_worse": ps["frac_worse"],
        "n_tests": ps["n_tests"],
    }


def learned_runs(args: Args, settings) -> dict[tuple[str, Setting], list[SeedRun]]:
    """The finished trainings of every learned method in ``settings``, read once, keyed by
    (method, setting): what :func:`table` and :func:`seed_rows` both summarise."""
    return {(method, s): _learned(args, method, s) for s in settings for method in args.methods
            if method not in (*FIXED, ORACLE)}  # fmt: skip


def table(args: Args, settings, learned=None) -> list[dict[str, Any]]:
    """The benchmark table from the cached tests and the finished runs (``learned``: those of
    :func:`learned_runs`, read here when not given), with each setting's limits and every row's
    score (:func:`~microrobot_experiments.benchmark.limits.add_limits`)."""
    learned = learned_runs(args, settings) if learned is None else learned
    rows = []
    for s in settings:
        ref = fixed_gains(args, "shortsighted", s)
        for method in args.methods:
            if method in (*FIXED, ORACLE):
                gains = fixed_gains(args, method, s)
                per_seed = [] if gains is None else [(gains, 0.0)]
            else:
                per_seed = [(r.gains, r.wall) for r in learned[(method, s)]]
            if per_seed:
                rows.append(_row(method, s, per_seed, ref))
    return add_limits(rows, args.smoke, _n_tests(args), args.test_seed)


def _n_tests(args: Args) -> int:
    return SMOKE_TESTS if args.smoke else args.n_tests


def seed_rows(args: Args, settings, learned=None) -> list[dict[str, Any]]:
    """The per-seed table: every finished training of a learned method in ``settings``
    (``learned`` as in :func:`table`), its mean test gain and the standard error over its
    starts, and what the training cost."""
    learned = learned_runs(args, settings) if learned is None else learned
    rows = []
    for (method, s), runs in learned.items():
        for r in runs:
            g = np.asarray(r.gains, float)
            rows.append({
                "method": method, "setting": s.name, "seed": r.seed,
                "mean": float(g.mean()), "sem": float(stats.sem(g)), "n_tests": g.size,
                "cpu_seconds": r.cpu, "wall_seconds": r.wall,
            })  # fmt: skip
    return rows


def limits_only(args: Args, settings) -> list[dict[str, Any]]:
    """The existing table ``args.out`` with an oracle row per setting in ``settings`` (tested
    here, placed after the setting's fixed strategies) and the limit and score columns on every
    row: what this step adds without the training runs (the other rows are kept as read)."""
    old = [{**r, "setting": row_setting(r)} for r in mrio.read_csv(args.out)]
    old = [r for r in old if r["method"] != ORACLE]
    order = list(dict.fromkeys(r["setting"] for r in old))
    for s in settings:
        if s.name not in order:
            raise ValueError(
                f"setting={s.name!r} has no rows in {args.out}: build the table first "
                "(python -m microrobot_experiments.benchmark.run --no-train)"
            )
    chosen = {s.name: s for s in settings}
    rows: list[dict[str, Any]] = []
    for key in order:
        mine = [r for r in old if r["setting"] == key]
        if key in chosen and (gains := fixed_gains(args, ORACLE, chosen[key])) is not None:
            ref = fixed_gains(args, "shortsighted", chosen[key])
            oracle = _row(ORACLE, chosen[key], [(gains, 0.0)], ref)
            at = sum(1 for r in mine if r["method"] in FIXED)
            mine = [*mine[:at], oracle, *mine[at:]]
        rows.extend(mine)
    return add_limits(rows, args.smoke, _n_tests(args), args.test_seed)


def merged(
    path: str | Path, rows: list[dict[str, Any]], args: Args, settings
) -> list[dict[str, Any]]:
    """``rows``, computed for ``settings`` x ``args.methods``, with every other row of the
    existing table ``path``: a run rewrites the (setting, method) pairs it covers (a pair with no
    finished run loses its row) and keeps the rest, settings in the table's order (a new one at
    the end), methods in the benchmark's order."""
    covered = {(s.name, m) for s in settings for m in args.methods}
    old = mrio.read_csv(path) if Path(path).is_file() else []
    old = [{**r, "setting": row_setting(r)} for r in old]
    every = [r for r in old if (r["setting"], r["method"]) not in covered] + list(rows)
    order = list(dict.fromkeys(r["setting"] for r in [*old, *rows]))
    rank = {m: i for i, m in enumerate((*FIXED, ORACLE, PAPER, *METHODS))}

    def key(r: Mapping[str, Any]) -> tuple[int, int, int]:
        seed = int(r["seed"]) if "seed" in r else 0
        return order.index(r["setting"]), rank.get(r["method"], len(rank)), seed

    return sorted(every, key=key)


def print_table(rows: list[Mapping[str, Any]]) -> None:
    print(
        f"{'setting':>18} {'method':>13} {'seeds':>5} {'mean':>8} {'sem':>6} "
        f"{'diff':>8} {'frac+':>5} {'train_s':>8} {'limit':>7} {'score':>5}"
    )
    for r in rows:
        print(
            f"{row_setting(r):>18} {r['method']:>13} {r['seeds']:>5} "
            f"{float(r['mean']):8.3f} {float(r['sem']):6.3f} "
            f"{float(r['mean_diff']):8.3f} {float(r['frac_positive']):5.2f} "
            f"{float(r['train_seconds']):8.1f} {float(r['limit']):7.2f} {float(r['score']):5.3f}"
        )


def markdown_table(rows: list[Mapping[str, Any]]) -> str:
    """The table as Markdown (the docs page's)."""
    head = (
        "| setting | method | seeds | mean gain | s.e. | minus shortsighted | frac > 0 | train s "
        "| limit | score |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {row_setting(r)} | {r['method']} | {r['seeds']} | "
            f"{float(r['mean']):.2f} | {float(r['sem']):.2f} | "
            f"{float(r['mean_diff']):+.2f} ± {float(r['sem_diff']):.2f} | "
            f"{float(r['frac_positive']):.2f} | {float(r['train_seconds']):.0f} | "
            f"{float(r['limit']):.1f} | {float(r['score']):.3f} |"
        )
    return "\n".join(lines)


def smoke_defaults(args: Args) -> Args:
    """At smoke size, the folders and files left at their defaults move under
    ``runs/benchmark_smoke/``: smoke runs carry the real runs' names and must never be taken
    for them (nor the smoke table for the committed one)."""
    if not args.smoke:
        return args
    from microrobot_experiments.core.cli import replace_defaults

    root = Path("runs/benchmark_smoke")
    return replace_defaults(
        args,
        runs_dir=str(root),
        paper_runs_dir=str(root / "paper"),
        out=str(root / "benchmark.csv"),
        fig=str(root / "benchmark.png"),
        seeds_out=str(root / "benchmark_seeds.csv"),
    )


def settings_markdown(rows: list[dict[str, Any]], settings: list[str]) -> str:
    """The Markdown table of the rows of `settings` (--markdown)."""
    return markdown_table([r for r in rows if row_setting(r) in settings])


def main(args: Args) -> list[dict[str, Any]]:
    from microrobot_experiments.sweeps import sweep

    settings = _validate(args)
    args = smoke_defaults(args)
    out, fig = Path(args.out), Path(args.fig)
    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    title = f"benchmark: {n_tests} paired tests (seed {args.test_seed})"
    try:  # one torch thread: the 4 x 32 networks gain nothing from more
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    if args.plot_only:
        rows = mrio.read_csv(out)
        plot(rows, fig, title)
        plot_curves(args, settings, curves_path(fig))
        print_table(rows)
        if args.markdown:
            print(settings_markdown(rows, args.settings))
        return rows
    if args.limits_only:
        rows = limits_only(args, settings)
        mrio.write_csv(out, [{c: r[c] for c in COLUMNS} for r in rows])
        print_table(rows)
        print(f"wrote {out}")
        return rows
    ray = {"ray_address": args.ray_address or None, "ray_local": args.ray_local}
    if PAPER in args.methods and args.train_paper:
        runs = paper_sweep(args, settings)
        sweep.run_sweep(
            runs,
            args.paper_runs_dir,
            1,
            progress=args.progress,
            out=Path(args.runs_dir) / f"{runs.name}_sweep.csv",
            **ray,
        )
    if args.train and (runs := sb3_sweep(args, settings)) is not None:
        sweep.run_sweep(runs, args.runs_dir, args.workers, progress=args.progress, **ray)
    learned = learned_runs(args, settings)  # every run's tests read once, for both tables
    rows = merged(out, table(args, settings, learned), args, settings)
    mrio.write_csv(out, [{c: r[c] for c in COLUMNS} for r in rows])
    per_seed = merged(args.seeds_out, seed_rows(args, settings, learned), args, settings)
    mrio.write_csv(args.seeds_out, [[r[c] for c in SEED_COLUMNS] for r in per_seed], SEED_COLUMNS)
    if rows:
        plot(rows, fig, title)
        plot_curves(args, settings, curves_path(fig))
    print_table(rows)
    if args.markdown:
        print(settings_markdown(rows, args.settings))
    print_projection(projection(args, settings))
    print(f"wrote {out}, {args.seeds_out} and {fig}")
    return rows


def cli_main(argv: list[str] | None = None) -> int:
    from microrobot_experiments.core import cli

    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
