"""What the benchmark trains, as sweeps (:mod:`microrobot_experiments.sweeps.sweep`): the SB3
methods' runs (task ``benchmark_train``) and the paper's double-DQN runs (task ``train``) of its
settings, each run named by :func:`~microrobot_experiments.benchmark.methods.run_name`, so that
a variant is part of the name of every run it changes."""

from __future__ import annotations

from typing import Any

from microrobot_experiments.benchmark.methods import PAPER, learned_methods, run_name
from microrobot_experiments.benchmark.settings import Setting, variant_changes

__all__ = ["paper_sweep", "paper_train_changes", "sb3_sweep"]


def sb3_sweep(args: Any, settings: list[Setting]):
    """The SB3 trainings of ``settings`` (``args``: the benchmark's) as a sweep of task
    ``benchmark_train``: setting by setting, seed by seed, method by method, each run named by
    :func:`run_name`; None when no SB3 method is asked for."""
    from microrobot_experiments.sweeps.grid import RunSpec, Sweep

    known = learned_methods()
    methods = [m for m in args.methods if m in known]
    if not methods:
        return None
    base = {
        "episodes": args.episodes,
        "n_tests": args.n_tests,
        "test_seed": args.test_seed,
        "smoke": args.smoke,
    }
    runs = []
    for s in settings:
        for seed in args.seeds:
            for m in methods:
                point = {"case": s.case, "n_memory": s.n_memory, "reward": s.reward,
                         "variant": s.variant, "seed": seed, "method": m}  # fmt: skip
                name = run_name(m, s.case, s.n_memory, s.reward, seed, s.variant)
                runs.append(RunSpec(name, {**base, **point}, point))
    return Sweep("benchmark_smoke" if args.smoke else "benchmark", "benchmark_train", tuple(runs))


def paper_train_changes(s: Setting) -> dict[str, Any]:
    """``microrobot-train``'s arguments of setting ``s``'s environment: the case, N_T and reward,
    the variant's environment (its gaits replace the case) and its decision noise."""
    v = variant_changes(s.variant)
    out: dict[str, Any] = {"case": None if "gaits" in v.env else s.case}
    out.update({"n_memory": s.n_memory, "reward": s.reward, **v.env})
    if v.epsilon > 0:
        out["decision_noise"] = v.epsilon
    return out


def paper_sweep(args: Any, settings: list[Setting]):
    """The paper's double-DQN trainings of ``settings`` (task ``train``, the shared runs
    ``case<C>_NT<n>_<R>[_<variant>]_seed<s>``)."""
    from microrobot_experiments.sweeps.grid import RunSpec, Sweep

    base: dict[str, Any] = {"smoke": True} if args.smoke else {}
    if args.episodes != 1600:
        base["episodes"] = args.episodes
    runs = []
    for s in settings:
        for seed in args.seeds:
            point = {"case": s.case, "n_memory": s.n_memory, "reward": s.reward,
                     "variant": s.variant, "seed": seed}  # fmt: skip
            params = {**base, **paper_train_changes(s), "seed": seed}
            name = run_name(PAPER, s.case, s.n_memory, s.reward, seed, s.variant)
            runs.append(RunSpec(name, params, point))
    name = "benchmark_paper_smoke" if args.smoke else "benchmark_paper"
    return Sweep(name, "train", tuple(runs))
