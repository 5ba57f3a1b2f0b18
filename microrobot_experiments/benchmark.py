"""The chemotaxis benchmark: a biological controller, the paper's double DQN and the RL algorithms
users reach for, side by side on the paper's settings.

    python -m microrobot_experiments.benchmark                    # everything (resumable)
    python -m microrobot_experiments.benchmark --settings IV-4-R1 I-2-R1 --seeds 0 1
    python -m microrobot_experiments.benchmark --no-train         # the table from what exists
    python -m microrobot_experiments.benchmark --plot-only        # redraw the figure
    python -m microrobot_experiments.benchmark --smoke            # seconds, for tests
    microrobot-figure benchmark ...                               # the same

Methods. Fixed strategies (nothing trained): ``shortsighted`` (Algorithm 1, the reference),
``alternating`` and ``adaptive`` (:class:`~microrobot_env.policies.AdaptiveSignalling`, its
defaults chosen once by :mod:`~microrobot_experiments.adaptive_scan` on training starts). Learned:
``double_dqn`` (the paper's protocol, ``microrobot-train``; runs ``case<C>_NT<n>_<R>_seed<s>``
under ``--paper-runs-dir``) and five Stable-Baselines3 / sb3-contrib algorithms with the RL-Zoo
files ``hyperparams/<file>.yml`` (:data:`METHODS`): ``a2c``, ``ppo``, ``recurrentppo`` (LSTM)
on 16 swimmers of the native vector environment
(:class:`~microrobot_env.agents.vec_env.MicroRobotChemotaxisSB3VecEnv`), ``dqn`` and ``qrdqn`` on
one swimmer (their files have no ``n_envs``).

Budget: the same for every learned method, the paper's: ``episodes`` (1600) lifespans of the
setting's environment, i.e. ``1600 (n_decisions - n_warmup)`` decisions (1,516,800 in case IV,
N_T = 4; SB3 rounds up to whole rollouts). A file's ``n_timesteps`` is ignored, and its ``gamma``
(R1's 0.9) is replaced by the paper's discount for the setting's reward (0.9 R1, 0.1 R2); every
other entry is used as written.

Tests: every method swims from the same ``n_tests`` (1000) starts of test seed 1000 (the seed of
every command of this project), paired with shortsighted as :mod:`~microrobot_experiments.claims`
pairs them (:func:`~microrobot_experiments.claims.paired_summary`). The SB3 runs are a sweep
(:mod:`~microrobot_experiments.sweep`, task ``benchmark_train``: a complete run is skipped, so an
interrupted benchmark continues with the next run; a run cut off half-way starts again), ordered
setting by setting in the order given, seed by seed, method by method. Each run writes
``<runs_dir>/<method>_case<C>_NT<n>_<R>_seed<s>/``: ``model.zip``, ``summary.json`` (budget,
training seconds), ``monitor.csv`` (the learning curve: one row per episode, return ``r``, length
``l``, final gain ``gain``), ``progress.csv`` and ``events.out.tfevents.*`` (SB3's logger: CSV and
TensorBoard, ``tensorboard --logdir <runs_dir>``) and
``test_seed<seed>.json`` (the 1000 test gains).

The table ``--out`` (``results/benchmark.csv``): one row per (method, setting) with at least one
finished seed; ``seeds``; ``mean`` (mean test gain; the mean over seeds of each seed's mean);
``sem`` (its standard error over seeds; over the starts for one seed or a fixed strategy);
``frac_positive`` (fraction of seeds whose paired mean difference to shortsighted is positive);
``train_seconds`` (mean wall time of one training, 0 for fixed strategies); ``mean_diff`` and
``sem_diff`` (the paired difference to shortsighted pooled over seeds and starts), ``frac_better``
/ ``frac_worse`` (fractions of starts) and ``n_tests``. The figure ``--fig`` draws ``mean_diff``,
``<fig stem>_curves.png`` the learning curves (training gain per episode).
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio

REPO = Path(__file__).resolve().parents[1]
HYPERPARAMS = REPO / "hyperparams"
ENV_ID = "MicroRobotChemotaxis-v0"

METHODS: dict[str, tuple[str, str, str]] = {
    "a2c": ("stable_baselines3", "A2C", "a2c.yml"),
    "ppo": ("stable_baselines3", "PPO", "ppo.yml"),
    "dqn": ("stable_baselines3", "DQN", "dqn.yml"),
    "qrdqn": ("sb3_contrib", "QRDQN", "qrdqn.yml"),
    "recurrentppo": ("sb3_contrib", "RecurrentPPO", "ppo_lstm.yml"),
}
"""SB3 methods: module, class and RL-Zoo hyperparameter file; cheapest to train first, so that
an interrupted benchmark holds the cheap methods' runs (benchmarks/bench_benchmark_methods.py)."""

FIXED = ("shortsighted", "alternating", "adaptive")
"""Strategies that are not trained (evaluated once per setting)."""
PAPER = "double_dqn"
"""The paper's double DQN (microrobot-train)."""

SETTINGS = (
    "IV-4-R1",
    "I-2-R1",
    "I-4-R1",
    "II-2-R1",
    "II-4-R1",
    "III-2-R1",
    "III-4-R1",
    "IV-2-R1",
    "IV-4-R2",
    "IV-2-R2",
)
"""The benchmark's settings ``case-N_T-reward``, in the order they are computed."""

COLUMNS = (
    "method",
    "case",
    "n_memory",
    "reward",
    "seeds",
    "mean",
    "sem",
    "frac_positive",
    "train_seconds",
    "mean_diff",
    "sem_diff",
    "frac_better",
    "frac_worse",
    "n_tests",
)

SMOKE_T_LIFE = 2.0  # the lifespan of microrobot-train --smoke
SMOKE_EPISODES = 3
SMOKE_TESTS = 8
ON_POLICY_SMOKE = {"n_envs": 2, "n_steps": 16}
"""Smoke sizes of the on-policy methods (a rollout fits the tiny budget)."""


def parse_setting(text: str) -> tuple[str, int, str]:
    """``'IV-4-R1'`` -> ``('IV', 4, 'R1')``; ValueError for anything else."""
    from microrobot_env.gaits import CASES

    parts = str(text).split("-")
    ok = len(parts) == 3 and parts[0] in CASES and parts[1].isdigit() and parts[2] in ("R1", "R2")
    if not ok or int(parts[1]) < 2:
        raise ValueError(
            f"setting={text!r} is not allowed: write case-N_T-reward, e.g. 'IV-4-R1' (case in "
            f"{', '.join(CASES)}, N_T >= 2, reward R1 or R2)"
        )
    return parts[0], int(parts[1]), parts[2]


def env_kwargs(case: str, n_memory: int, reward: str, smoke: bool = False) -> dict[str, Any]:
    kw: dict[str, Any] = {"case": case, "n_memory": n_memory, "reward": reward}
    if smoke:
        kw["t_life"] = SMOKE_T_LIFE
    return kw


def budget(case: str, n_memory: int, episodes: int, smoke: bool = False) -> int:
    """Decisions of ``episodes`` lifespans (the agent's decisions; the warm-up is the env's)."""
    from microrobot_env.settings import make_config

    cfg = make_config(**env_kwargs(case, n_memory, "R1", smoke))
    return int(episodes * (cfg.n_decisions - cfg.n_warmup))


# ---- hyperparameter files ----------------------------------------------------------------------
def _linear(start: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def load_hyperparams(method: str) -> dict[str, Any]:
    """The entry of ``hyperparams/<file>.yml`` for the environment, as written."""
    import yaml

    if method not in METHODS:
        raise ValueError(f"method={method!r} is not allowed: use one of {', '.join(METHODS)}")
    path = HYPERPARAMS / METHODS[method][2]
    return dict(yaml.safe_load(path.read_text())[ENV_ID])


def algo_kwargs(method: str, reward: str, smoke: bool = False) -> tuple[dict[str, Any], int]:
    """SB3 keyword arguments from the method's file, the way RL Zoo reads it (``lin_<x>``
    schedules, ``dict(...)`` strings of ``*_kwargs``, lists as tuples), and ``n_envs``."""
    from torch import nn

    from microrobot_env.agents.protocol import GAMMAS

    hp = load_hyperparams(method)
    for key in ("n_timesteps", "env_kwargs"):
        hp.pop(key, None)
    n_envs = int(hp.pop("n_envs", 1))
    out: dict[str, Any] = {}
    for key, value in hp.items():
        if isinstance(value, str) and value.startswith("lin_"):
            value = _linear(float(value[4:]))
        elif key.endswith("_kwargs") and isinstance(value, str):
            value = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn})  # RL Zoo's syntax
        elif isinstance(value, list):
            value = tuple(value)
        out[key] = value
    out["gamma"] = GAMMAS[reward]
    if smoke and "n_steps" in out:
        n_envs = ON_POLICY_SMOKE["n_envs"]
        out["n_steps"] = ON_POLICY_SMOKE["n_steps"]
        if "batch_size" in out:
            out["batch_size"] = n_envs * out["n_steps"]
    return out, n_envs


# ---- one SB3 training and its test --------------------------------------------------------------
def run_name(method: str, case: str, n_memory: int, reward: str, seed: int) -> str:
    if method == PAPER:
        return f"case{case}_NT{n_memory}_{reward}_seed{seed}"
    return f"{method}_case{case}_NT{n_memory}_{reward}_seed{seed}"


def test_file(run_dir: Path, test_seed: int) -> Path:
    return Path(run_dir) / f"test_seed{test_seed}.json"


test_file.__test__ = False  # type: ignore[attr-defined]  # not a pytest test


def train_sb3(params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
    """Train one SB3 method on one setting with the benchmark's budget; test it; write the run."""
    import importlib

    import torch
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv
    from microrobot_env.evaluation import evaluate

    method, case, nt, reward = (
        params["method"],
        params["case"],
        params["n_memory"],
        params["reward"],
    )
    seed, smoke = int(params["seed"]), bool(params["smoke"])
    episodes = SMOKE_EPISODES if smoke else int(params["episodes"])
    n_tests = SMOKE_TESTS if smoke else int(params["n_tests"])
    parse_setting(f"{case}-{nt}-{reward}")
    module, cls_name, _ = METHODS[method]
    cls = getattr(importlib.import_module(module), cls_name)
    kwargs, n_envs = algo_kwargs(method, reward, smoke)
    policy = kwargs.pop("policy")
    if run_dir.exists():  # a run cut off half-way starts again (its folder is the benchmark's)
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    torch.set_num_threads(1)
    ekw = env_kwargs(case, nt, reward, smoke)
    venv = VecMonitor(
        MicroRobotChemotaxisSB3VecEnv(n_envs, **ekw),
        filename=str(run_dir / "monitor.csv"),
        info_keywords=("gain",),
    )
    model = cls(policy, venv, seed=seed, device="cpu", verbose=0, **kwargs)
    model.set_logger(configure(str(run_dir), ["csv", "tensorboard"]))
    total = budget(case, nt, episodes, smoke)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total, progress_bar=False)
    train_s = time.perf_counter() - t0
    venv.close()
    model.save(run_dir / "model.zip")
    res = evaluate(model, ekw, n_tests=n_tests, seed=int(params["test_seed"]))
    mrio.write_json(
        test_file(run_dir, int(params["test_seed"])),
        {
            "n_tests": n_tests,
            "seed": int(params["test_seed"]),
            "env_kwargs": ekw,
            "gains": res.gains,
            "seeds": res.seeds,
        },
    )
    summary = {
        "method": method,
        "case": case,
        "n_memory": nt,
        "reward": reward,
        "seed": seed,
        "episodes": episodes,
        "budget_decisions": total,
        "num_timesteps": int(model.num_timesteps),
        "n_envs": n_envs,
        "train_seconds": round(train_s, 3),
        "test_mean": res.mean,
        "test_sem": res.sem,
        "hyperparams": METHODS[method][2],
        "smoke": smoke,
    }
    mrio.write_json(run_dir / "summary.json", summary)  # last: marks the run complete
    return summary


class BenchTrainTask:
    """Sweep task ``benchmark_train``: one SB3 training of the benchmark and its test."""

    def fields(self) -> dict[str, Any]:
        return {
            "method": "ppo",
            "case": "IV",
            "n_memory": 4,
            "reward": "R1",
            "seed": 0,
            "episodes": 1600,
            "n_tests": 1000,
            "test_seed": 1000,
            "smoke": False,
        }

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        p = {**self.fields(), **params}
        if p["method"] not in METHODS:
            raise ValueError(
                f"method={p['method']!r} is not allowed: use one of {', '.join(METHODS)}"
            )
        return self._flat(train_sb3(p, Path(run_dir)))

    def is_complete(self, run_dir: Path) -> bool:
        return (run_dir / "model.zip").is_file() and (run_dir / "summary.json").is_file()

    def collect(self, run_dir: Path) -> dict[str, Any]:
        return self._flat(json.loads((run_dir / "summary.json").read_text()))

    @staticmethod
    def _flat(summary: Mapping[str, Any]) -> dict[str, Any]:
        keys = ("budget_decisions", "num_timesteps", "train_seconds", "test_mean", "test_sem")
        return {k: summary[k] for k in keys}

    def units(self, params: Mapping[str, Any]) -> int:
        return SMOKE_EPISODES if params.get("smoke") else int(params.get("episodes", 1600))

    def units_done(self, run_dir: Path) -> int:
        try:
            with open(run_dir / "monitor.csv", "rb") as fh:
                return max(0, sum(1 for _ in fh) - 2)  # a JSON line and the header
        except OSError:
            return 0


# ---- the benchmark ------------------------------------------------------------------------------
@dataclass
class Args:
    """The chemotaxis benchmark: fixed strategies, the paper's double DQN and SB3 algorithms."""

    settings: tuple[str, ...] = SETTINGS
    """settings case-N_T-reward, computed in this order"""
    methods: tuple[str, ...] = (*FIXED, PAPER, *METHODS)
    """methods (fixed strategies, double_dqn, SB3 algorithms)"""
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    """training seeds of every learned method"""
    episodes: int = 1600
    """the budget of every learned method, in lifespans (the paper's 1600 episodes)"""
    n_tests: int = 1000
    """paired test starts per run"""
    test_seed: int = 1000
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
    out: str = "results/benchmark.csv"
    """the table (CSV)"""
    fig: str = "results/benchmark.png"
    """the figure of the table (PNG)"""
    plot_only: bool = False
    """redraw the figure from the table; compute nothing"""
    markdown: bool = False
    """also print the table as Markdown"""
    smoke: bool = False
    """tiny sizes for tests: 3 episodes of 2 s, 8 tests; folders left at their defaults move
    under runs/benchmark_smoke/"""
    progress: bool = True
    """progress bars"""


def _validate(args: Args) -> list[tuple[str, int, str]]:
    settings = [parse_setting(s) for s in args.settings]
    known = (*FIXED, PAPER, *METHODS)
    for m in args.methods:
        if m not in known:
            raise ValueError(f"method={m!r} is not allowed: use any of {', '.join(known)}")
    if not args.seeds or any(isinstance(s, bool) or s < 0 for s in args.seeds):
        raise ValueError(f"seeds={args.seeds!r} is not allowed: give integers >= 0")
    for name in ("episodes", "n_tests"):
        v = getattr(args, name)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name}={v!r} is not allowed: it must be an integer >= 1")
    return settings


def sb3_grid(args: Args, settings) -> dict[str, Any] | None:
    methods = [m for m in args.methods if m in METHODS]
    if not methods:
        return None
    grids = [
        {"case": [c], "n_memory": [n], "reward": [r], "seed": list(args.seeds), "method": methods}
        for c, n, r in settings
    ]
    return {
        "name": "benchmark_smoke" if args.smoke else "benchmark",
        "task": "benchmark_train",
        "base": {
            "episodes": args.episodes,
            "n_tests": args.n_tests,
            "test_seed": args.test_seed,
            "smoke": args.smoke,
        },
        "grid": grids,
        "run_name": "{method}_case{case}_NT{n_memory}_{reward}_seed{seed}",
    }


def paper_grid(args: Args, settings) -> dict[str, Any]:
    base: dict[str, Any] = {"smoke": True} if args.smoke else {}
    if args.episodes != 1600:
        base["episodes"] = args.episodes
    return {
        "name": "benchmark_paper_smoke" if args.smoke else "benchmark_paper",
        "task": "train",
        "base": base,
        "grid": [
            {"case": [c], "n_memory": [n], "reward": [r], "seed": list(args.seeds)}
            for c, n, r in settings
        ],
        "run_name": "case{case}_NT{n_memory}_{reward}_seed{seed}",
    }


def _cached_gains(cache: Path, compute) -> list[float]:
    if cache.is_file():
        return json.loads(cache.read_text())["gains"]
    gains = compute()
    mrio.write_json(cache, {"gains": gains})
    return list(gains)


def _fixed_gains(args: Args, method: str, case: str, nt: int, reward: str) -> list[float]:
    from microrobot_env.evaluation import evaluate

    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    # the fixed strategies do not depend on the reward: one test per (case, N_T)
    cache = (
        Path(args.runs_dir)
        / "fixed"
        / f"{method}_case{case}_NT{nt}_test{args.test_seed}_n{n_tests}.json"
    )
    ekw = env_kwargs(case, nt, reward, args.smoke)
    return _cached_gains(
        cache, lambda: evaluate(method, ekw, n_tests=n_tests, seed=args.test_seed).gains.tolist()
    )


def _paper_gains(args: Args, run: Path) -> list[float]:
    from microrobot_experiments import test_model

    n_tests = SMOKE_TESTS if args.smoke else args.n_tests
    cache = Path(args.runs_dir) / "double_dqn" / f"{run.name}_test{args.test_seed}_n{n_tests}.json"
    return _cached_gains(
        cache,
        lambda: test_model.compare(run, n_tests, args.test_seed, strategies=("drl",))[
            "drl"
        ].gains.tolist(),
    )


def _learned(args: Args, method: str, case: str, nt: int, reward: str):
    """Per finished seed: test gains and training seconds."""
    out = []
    for seed in args.seeds:
        if method == PAPER:
            run = Path(args.paper_runs_dir) / run_name(PAPER, case, nt, reward, seed)
            if not ((run / "model.zip").is_file() and (run / "summary.json").is_file()):
                continue
            wall = float(json.loads((run / "summary.json").read_text())["wall_s"])
            out.append((_paper_gains(args, run), wall))
        else:
            run = Path(args.runs_dir) / run_name(method, case, nt, reward, seed)
            f = test_file(run, args.test_seed)
            if not ((run / "summary.json").is_file() and f.is_file()):
                continue
            summary = json.loads((run / "summary.json").read_text())
            if bool(summary.get("smoke", False)) != args.smoke:
                raise ValueError(
                    f"{run} is a {'smoke' if summary.get('smoke') else 'full-size'} run: keep "
                    "smoke and full-size runs in separate --runs-dir folders"
                )
            out.append((json.loads(f.read_text())["gains"], float(summary["train_seconds"])))
    return out


def table(args: Args, settings) -> list[dict[str, Any]]:
    """The benchmark table from the cached tests and the finished runs."""
    from microrobot_experiments.claims import paired_summary

    rows = []
    for case, nt, reward in settings:
        ref = _fixed_gains(args, "shortsighted", case, nt, reward)
        for method in args.methods:
            if method in FIXED:
                per_seed = [(_fixed_gains(args, method, case, nt, reward), 0.0)]
            else:
                per_seed = _learned(args, method, case, nt, reward)
            if not per_seed:
                continue
            gains = [np.asarray(g, float) for g, _ in per_seed]
            ps = paired_summary(gains, [ref] * len(gains))
            means = np.array([g.mean() for g in gains])
            if len(gains) > 1:
                sem = float(means.std(ddof=1) / math.sqrt(len(means)))
            else:
                sem = float(gains[0].std(ddof=1) / math.sqrt(gains[0].size))
            rows.append(
                {
                    "method": method,
                    "case": case,
                    "n_memory": nt,
                    "reward": reward,
                    "seeds": len(gains),
                    "mean": float(means.mean()),
                    "sem": sem,
                    "frac_positive": ps["frac_seeds_positive"],
                    "train_seconds": float(np.mean([w for _, w in per_seed])),
                    "mean_diff": ps["mean_diff"],
                    "sem_diff": ps["sem_diff"],
                    "frac_better": ps["frac_better"],
                    "frac_worse": ps["frac_worse"],
                    "n_tests": ps["n_tests"],
                }
            )
    return rows


def plot(rows: list[Mapping[str, Any]], path: Path, title: str) -> Path:
    """One panel per setting (its own scale): each method's paired mean difference to
    shortsighted, error bars one standard error (over seeds; over starts for one seed)."""
    from microrobot_experiments import plotting

    plt = plotting.setup_matplotlib()
    settings = list(dict.fromkeys((r["case"], int(r["n_memory"]), r["reward"]) for r in rows))
    order = [m for m in (*FIXED, PAPER, *METHODS) if m != "shortsighted"]
    methods = [m for m in order if any(r["method"] == m for r in rows)]
    by = {(r["method"], r["case"], int(r["n_memory"]), r["reward"]): r for r in rows}
    ncols = min(5, len(settings))
    nrows = math.ceil(len(settings) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(2.4 * ncols + 0.6, 2.6 * nrows + 0.6), squeeze=False
    )
    for ax, s in zip(axes.flat, settings, strict=False):
        for j, m in enumerate(methods):
            r = by.get((m, *s))
            if r is None:
                continue
            err = float(r["sem"]) if int(r["seeds"]) > 1 else float(r["sem_diff"])
            colour = f"C{order.index(m)}"  # the same colour in every figure
            ax.bar(j, float(r["mean_diff"]), 0.8, yerr=err, color=colour, capsize=2)
            ax.text(j, 0, f"{int(r['seeds'])}", ha="center", va="bottom", fontsize=6)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks(range(len(methods)))
        ax.set_xticklabels(methods, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"case {s[0]}, N_T = {s[1]}, {s[2]}", fontsize=8)
    for ax in axes.flat[len(settings) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("gain - shortsighted")
    fig.suptitle(f"{title}; numbers: seeds", fontsize=9)
    fig.tight_layout()
    out = plotting.save_figure(fig, path)
    plt.close(fig)
    return out


def curve(args: Args, method: str, case: str, n_memory: int, reward: str, seed: int):
    """Training gain per episode of one finished run (None if missing): SB3 runs from
    ``monitor.csv`` (episodes in the order they ended), double DQN from ``episodes.csv``."""
    if method == PAPER:
        f = Path(args.paper_runs_dir) / run_name(method, case, n_memory, reward, seed)
        f = f / "episodes.csv"
    else:
        f = Path(args.runs_dir) / run_name(method, case, n_memory, reward, seed) / "monitor.csv"
    if not f.is_file() or not (f.parent / "summary.json").is_file():
        return None
    lines = [line for line in f.read_text().splitlines() if not line.startswith("#")]
    import csv

    rows = list(csv.DictReader(lines))
    return np.array([float(r["gain"]) for r in rows])


def plot_curves(args: Args, settings, path: Path, window: int = 50) -> Path | None:
    """Learning curves: per setting, each learned method's training gain per episode (moving
    average over ``window`` episodes, mean over the finished seeds)."""
    from microrobot_experiments import plotting, stats

    learned = [m for m in (PAPER, *METHODS) if m in args.methods]
    panels = []
    for s in settings:
        lines = {}
        for m in learned:
            cs = [c for seed in args.seeds if (c := curve(args, m, *s, seed)) is not None]
            if cs:
                n = min(len(c) for c in cs)
                lines[m] = (np.mean([stats.moving_average(c[:n], window) for c in cs], 0), len(cs))
        if lines:
            panels.append((s, lines))
    if not panels:
        return None
    plt = plotting.setup_matplotlib()
    ncols = min(5, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(2.6 * ncols + 0.6, 2.3 * nrows + 0.8), squeeze=False
    )
    for ax, (s, lines) in zip(axes.flat, panels, strict=False):
        for m, (y, k) in lines.items():
            j = (*FIXED, PAPER, *METHODS).index(m) - 1
            ax.plot(np.arange(1, len(y) + 1), y, color=f"C{j}", lw=1, label=f"{m} ({k})")
        ax.set_title(f"case {s[0]}, N_T = {s[1]}, {s[2]}", fontsize=8)
        ax.set_xlabel("episode", fontsize=7)
        ax.legend(fontsize=5)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel(f"training gain ({window}-episode mean)", fontsize=7)
    fig.suptitle("learning curves (number of seeds in brackets)", fontsize=9)
    fig.tight_layout()
    out = plotting.save_figure(fig, path)
    plt.close(fig)
    return out


def print_table(rows: list[Mapping[str, Any]]) -> None:
    print(
        f"{'method':>13} {'case':>4} {'N_T':>3} {'rew':>3} {'seeds':>5} {'mean':>8} {'sem':>6} "
        f"{'diff':>8} {'frac+':>5} {'train_s':>8}"
    )
    for r in rows:
        print(
            f"{r['method']:>13} {r['case']:>4} {r['n_memory']:>3} {r['reward']:>3} "
            f"{r['seeds']:>5} {float(r['mean']):8.3f} {float(r['sem']):6.3f} "
            f"{float(r['mean_diff']):8.3f} {float(r['frac_positive']):5.2f} "
            f"{float(r['train_seconds']):8.1f}"
        )


def curves_path(fig: Path) -> Path:
    """The learning-curve figure next to the table's: ``<fig stem>_curves.png``."""
    return fig.with_name(f"{fig.stem}_curves{fig.suffix}")


def markdown_table(rows: list[Mapping[str, Any]]) -> str:
    """The table as Markdown (the docs page's)."""
    head = (
        "| setting | method | seeds | mean gain | s.e. | minus shortsighted | frac > 0 | train s |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['case']} N_T={r['n_memory']} {r['reward']} | {r['method']} | {r['seeds']} | "
            f"{float(r['mean']):.2f} | {float(r['sem']):.2f} | "
            f"{float(r['mean_diff']):+.2f} ± {float(r['sem_diff']):.2f} | "
            f"{float(r['frac_positive']):.2f} | {float(r['train_seconds']):.0f} |"
        )
    return "\n".join(lines)


def projection(args: Args, settings) -> dict[str, Any]:
    """The SB3 runs still missing and their one-core time, from each method's measured training
    seconds per decision (methods with no finished run: not projected)."""
    rate: dict[str, float] = {}
    missing: dict[str, int] = {}
    for method in (m for m in args.methods if m in METHODS):
        done, todo = [], 0
        for case, nt, reward in settings:
            for seed in args.seeds:
                f = Path(args.runs_dir) / run_name(method, case, nt, reward, seed) / "summary.json"
                if f.is_file():
                    s = json.loads(f.read_text())
                    done.append(s["train_seconds"] / s["budget_decisions"])
                else:
                    episodes = SMOKE_EPISODES if args.smoke else args.episodes
                    todo += budget(case, nt, episodes, args.smoke)
        missing[method] = todo
        if done:
            rate[method] = float(np.mean(done))
    seconds = {m: missing[m] * rate[m] for m in missing if m in rate}
    return {
        "missing_decisions": missing,
        "seconds_per_decision": rate,
        "projected_seconds": seconds,
        "unprojected": [m for m in missing if m not in rate and missing[m]],
    }


def print_projection(p: Mapping[str, Any]) -> None:
    total = sum(p["projected_seconds"].values())
    print("still to train (one core, from the measured seconds per decision):")
    for m, n in p["missing_decisions"].items():
        sec = p["projected_seconds"].get(m)
        when = f"{sec / 3600:6.2f} h" if sec is not None else "   (no finished run yet)"
        print(f"  {m:>13}: {n:>10,d} decisions {when}")
    print(f"  total: {total / 3600:.2f} h" + (" + unprojected" if p["unprojected"] else ""))


def smoke_defaults(args: Args) -> Args:
    """At smoke size, the folders and files left at their defaults move under
    ``runs/benchmark_smoke/``: smoke runs carry the real runs' names and must never be taken
    for them (nor the smoke table for the committed one)."""
    if not args.smoke:
        return args
    import dataclasses

    root = Path("runs/benchmark_smoke")
    moved = {
        "runs_dir": str(root),
        "paper_runs_dir": str(root / "paper"),
        "out": str(root / "benchmark.csv"),
        "fig": str(root / "benchmark.png"),
    }
    defaults = Args()
    return dataclasses.replace(
        args, **{k: v for k, v in moved.items() if getattr(args, k) == getattr(defaults, k)}
    )


def main(args: Args) -> list[dict[str, Any]]:
    from microrobot_experiments import sweep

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
            print(markdown_table(rows))
        return rows
    if PAPER in args.methods:
        grid = paper_grid(args, settings)
        if args.train_paper:
            sweep.run_sweep(
                grid,
                args.paper_runs_dir,
                1,
                progress=args.progress,
                out=Path(args.runs_dir) / f"{grid['name']}_sweep.csv",
            )
    if args.train:
        grid = sb3_grid(args, settings)
        if grid is not None:
            sweep.run_sweep(grid, args.runs_dir, args.workers, progress=args.progress)
    rows = table(args, settings)
    mrio.write_csv(out, [{c: r[c] for c in COLUMNS} for r in rows])
    if rows:
        plot(rows, fig, title)
        plot_curves(args, settings, curves_path(fig))
    print_table(rows)
    if args.markdown:
        print(markdown_table(rows))
    print_projection(projection(args, settings))
    print(f"wrote {out} and {fig}")
    return rows


def cli_main(argv: list[str] | None = None) -> int:
    from microrobot_experiments import cli

    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
