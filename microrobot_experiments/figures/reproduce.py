"""Reproduce every RL figure and table of the paper from nothing, with the paper protocol.

    microrobot-reproduce                      # everything; skips what exists, resumes the rest
    microrobot-reproduce --only fig05 claims  # some steps
    microrobot-reproduce --smoke              # seconds, for tests

Each step is a figure script (:mod:`microrobot_experiments.figures.registry` lists them) called
with five
training seeds and the paper's 40 paired test starts for its panels, and the step ``claims``
tests every setting on ``claims_tests`` (1,000) paired starts against the shortsighted strategy
(:mod:`microrobot_experiments.figures.claims`), ten seeds under both initialisations for R2 case IV
at
N_T = 2. Training runs are shared by the steps (``runs/<setting>_seed<s>``) and trained once. A
finished step leaves ``<out>/<step>.done.json`` (with its wall time) and is skipped next time;
an interrupted one resumes its runs from their checkpoints. A progress bar runs over the steps
and the total time is printed at the end.
"""

from __future__ import annotations

import dataclasses
import importlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.figures import claims, registry, runs
from microrobot_experiments.sweeps.backends import map_local

STEPS = tuple(f.name for f in registry.reproduce_steps())
"""The steps, in order (:func:`~microrobot_experiments.figures.registry.reproduce_steps`)."""

R1_SETTINGS = [(c, n) for c in ("I", "II", "III", "IV") for n in (2, 4)]
R2_SETTINGS = [(c, n) for c in ("II", "IV") for n in (2, 4)]


@dataclass
class Args:
    """Reproduce every RL figure and table of the paper (paper protocol, Keras start)."""

    only: tuple[str, ...] = ()
    """run only these steps (prefixes allowed, e.g. fig05); default: all"""
    seeds: int = 5
    """training seeds per setting"""
    claims_tests: int = 1000
    """paired starts per run for the claims table"""
    runs_dir: str = "runs"
    """folder of the training runs (shared by all steps)"""
    out: str = "runs/reproduce"
    """where the step markers and the claims table go"""
    results_dir: str = "results"
    """copy the small tables here (empty: do not); only a full-size run does (see write_results)"""
    write_results: bool = False
    """copy the tables to results_dir at another size than the full one too (seeds, claims_tests)"""
    workers: int = 0
    """worker processes of the sweep steps (0: one per core)"""
    force: bool = False
    """redo steps that are marked done (their finished runs are still reused)"""
    smoke: bool = False
    """tiny sizes for tests: one seed, three tests, two-second lifespans"""


def _select(only: tuple[str, ...]) -> list[str]:
    if not only:
        return list(STEPS)
    picked = []
    for name in only:
        hits = [s for s in STEPS if s.startswith(name)]
        if len(hits) != 1:
            raise ValueError(f"only={name!r} is not allowed: use one of {', '.join(STEPS)}")
        picked.append(hits[0])
    return [s for s in STEPS if s in picked]


def _step_args(mod: Any, args: Args, runs_dir: str) -> Any:
    """The step's own Args with the reproduction's seeds, folders and size."""
    names = {f.name for f in dataclasses.fields(mod.Args)}
    wanted = {
        "seeds": tuple(range(args.seeds)),
        "runs_dir": runs_dir,
        "results_dir": args.results_dir,
        "write_results": args.write_results,
        "smoke": args.smoke,
        "workers": args.workers,
        "progress": False,
    }
    if mod.__name__.endswith("fig20_tau0_sweep"):
        wanted["seeds"] = tuple(range(args.seeds))
    kw = {k: v for k, v in wanted.items() if k in names}
    if args.smoke:
        kw.pop("results_dir", None)
        for key in ("out", "out_dir", "fig_dir", "traj_dir"):
            if key in names:
                kw[key] = str(Path(args.out) / mod.__name__.rsplit(".", 1)[1] / key)
    return mod.Args(**kw)


def _setting_claims(job: tuple) -> dict[str, Any]:
    *positional, smoke, extra = job
    return claims.setting_claims(*positional, smoke=smoke, **extra)


def run_claims(args: Args, runs_dir: str) -> list[dict[str, Any]]:
    """The claims table: every setting against shortsighted, seed fractions and 1,000 starts."""
    n_tests = 3 if args.smoke else args.claims_tests
    seeds = range(1 if args.smoke else args.seeds)
    todo: list[tuple[str, int, str, dict[str, Any], range]] = [
        (c, n, "R1", {}, seeds) for c, n in R1_SETTINGS
    ] + [(c, n, "R2", {}, seeds) for c, n in R2_SETTINGS]
    ten = range(1 if args.smoke else 2 * args.seeds)
    todo += [("IV", 2, "R2", {"init": init}, ten) for init in ("keras", "torch")]
    if args.smoke:
        todo = todo[-2:]
    points = [
        {"case": c, "n_memory": nt, "reward": reward, "seed": seed, **extra}
        for c, nt, reward, extra, sd in todo
        for seed in sd
    ]
    runs.train_runs(runs_dir, points, args.workers, args.smoke, "claims_train")
    jobs = [
        (runs_dir, case, nt, reward, list(sd), n_tests, TEST_SEED, args.smoke, extra)
        for case, nt, reward, extra, sd in todo
    ]
    rows = map_local(_setting_claims, jobs, args.workers)  # the settings' tests side by side
    out = Path(args.out)
    mrio.write_csv(out / "claims.csv", rows)
    mrio.write_json(out / "claims.json", {"n_tests": n_tests, "test_seed": TEST_SEED, "rows": rows})
    results = "" if args.smoke else cli.results_target(args)
    if results:
        mrio.write_csv(Path(results) / "claims.csv", rows)
    return rows


def main(args: Args) -> dict[str, float]:
    from tqdm.auto import tqdm

    steps = _select(args.only)
    out = Path(args.out)
    runs_dir = str(out / "runs") if args.smoke else args.runs_dir
    times: dict[str, float] = {}
    t_all = time.perf_counter()
    bar = tqdm(steps, unit="step", desc="reproduce", dynamic_ncols=True)
    for step in bar:
        marker = out / f"{step}.done.json"
        if marker.exists() and not args.force:
            times[step] = float(mrio.read_json(marker)["wall_s"])
            bar.write(f"{step}: done before ({times[step]:.0f} s), skipped")
            continue
        bar.set_postfix(step=step)
        t0 = time.perf_counter()
        fig = registry.by_name()[step]
        mod = importlib.import_module(fig.dotted)
        if fig.function == "main":
            mod.main(_step_args(mod, args, runs_dir))
        else:  # a step of this command's own (the claims table)
            getattr(mod, fig.function)(args, runs_dir)
        times[step] = round(time.perf_counter() - t0, 1)
        mrio.write_json(marker, {"step": step, "wall_s": times[step], "smoke": args.smoke})
        bar.write(f"{step}: {times[step]:.0f} s")
    total = time.perf_counter() - t_all
    mrio.write_json(out / "reproduce.json", {"steps": times, "wall_s_this_call": round(total, 1)})
    print(
        f"reproduce: {len(steps)} steps, {total / 60:.1f} min in this call; "
        f"outputs under {out} and {runs_dir}"
    )
    return times


def cli_main(argv: list[str] | None = None) -> int:
    """Console script ``microrobot-reproduce``."""
    return cli.run(main, Args, argv)


if __name__ == "__main__":
    raise SystemExit(cli_main())
