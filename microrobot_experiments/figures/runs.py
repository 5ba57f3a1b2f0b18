"""Training runs and recorded paired tests shared by the figure scripts.

The figure scripts call :func:`ensure_run` for each (case, N_T, reward, seed) they show: it
trains the run if it is missing (resuming an interrupted one) and returns its folder.
:func:`record_tests` tests a run against the reference strategies on paired starts and keeps the
trajectories.
"""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio
from microrobot_env.io import atomic_write_bytes, write_csv, write_json
from microrobot_experiments.core import stats
from microrobot_experiments.core.provenance import command_line
from microrobot_experiments.core.stats import pooled_rows
from microrobot_experiments.training import test_model, train


def ensure_run(
    runs_dir: str | Path,
    case: str,
    n_memory: int,
    reward: str,
    seed: int,
    smoke: bool = False,
    train_missing: bool = True,
    **overrides: Any,
) -> Path:
    """Folder of the training run with these settings; train (or resume) it if it is missing."""
    args = train.Args(
        runs_dir=str(runs_dir),
        case=case,
        n_memory=n_memory,
        reward=reward,
        seed=seed,
        smoke=smoke,
        progress=False,
        **overrides,
    )
    args = train.resolve(args)
    run = Path(runs_dir) / args.name
    if (run / "model.zip").exists():
        return run
    if not train_missing:
        raise FileNotFoundError(
            f"{run}/model.zip missing: train it with "
            f"python -m microrobot_experiments.training.train --case {case} --n-memory {n_memory}"
            f" --reward {reward} --seed {seed}"
        )
    return train.main(dataclasses.replace(args, resume=train.has_checkpoint(run)))


def train_runs(
    runs_dir: str | Path,
    points: Sequence[Mapping[str, Any]],
    workers: int = 0,
    smoke: bool = False,
    name: str = "train",
) -> None:
    """Train the missing runs of ``points`` (each a dict of ``microrobot-train`` arguments), up to
    ``workers`` at a time (0: one per core) on the sweep runner, into the folders where
    :func:`ensure_run` looks; complete runs are skipped, interrupted ones resume. The sweep's
    table goes to ``runs_dir/<name>_sweep.csv``."""
    from microrobot_experiments.sweeps import sweep as sweep_mod

    specs = []
    for point in points:
        params = {**point, "smoke": True} if smoke else dict(point)
        args = train.resolve(train.Args(runs_dir=str(runs_dir), progress=False, **params))
        specs.append(sweep_mod.RunSpec(args.name, params, dict(point)))
    sweep = sweep_mod.Sweep(name, "train", tuple(specs))
    rows = sweep_mod.run_sweep(sweep, runs_dir, workers, progress=False)
    failed = [r["run"] for r in rows if r["status"] == "failed"]
    if failed:
        raise RuntimeError(
            f"training failed: {', '.join(failed)} (see {runs_dir}/{name}_sweep.csv)"
        )


def copy_results(src: Path, results_dir: str | Path, names: Sequence[str]) -> None:
    """Copy small tables from a figure's run folder into the committed results folder."""
    if not results_dir:
        return
    dst = Path(results_dir) / src.name
    dst.mkdir(parents=True, exist_ok=True)
    for name in names:
        atomic_write_bytes(dst / name, (src / name).read_bytes())


def read_gains(path: Path) -> dict[str, dict[str, Any]]:
    """The per-test gains of a ``gains.json`` (run name -> strategy -> gains), every one a
    finite number (else a ``ValueError`` naming the file and the key)."""
    data = mrio.entry(mrio.read_json(path), path, "gains")
    return {
        run: {k: mrio.finite(g, path, f"gains[{run!r}][{k!r}]") for k, g in per.items()}
        for run, per in data.items()
    }


def read_tests(out: Path) -> list[dict[str, str]]:
    """The rows of ``out/tests.csv``, their mean gains and fractions finite numbers (``sem`` is
    undefined for a single test and may be NaN)."""
    return mrio.read_csv(out / "tests.csv", finite_columns=("mean", "median", "frac_positive"))


def print_tests(rows: Sequence[Mapping[str, str]]) -> None:
    """Print a tests.csv table: one line per run, mean gain per strategy."""
    runs: dict[tuple, dict[str, str]] = {}
    for r in rows:
        key = tuple(r[k] for k in ("case", "n_memory", "reward", "seed"))
        runs.setdefault(key, {})[r["strategy"]] = (
            f"{float(r['mean']):7.2f} ({float(r['frac_positive']):.2f})"
        )
    strategies = list(dict.fromkeys(r["strategy"] for r in rows))
    print("case N_T rew seed " + " ".join(f"{s:>16}" for s in strategies) + "   mean gain (frac>0)")
    for key, vals in runs.items():
        print(
            f"{key[0]:>4} {key[1]:>3} {key[2]:>3} {key[3]:>4} "
            + " ".join(f"{vals.get(s, ''):>16}" for s in strategies)
        )


TRAJ_KEYS = ("time", "position", "centre", "kappa", "gain", "theta_h")


def record_tests(
    run: Path,
    out: Path,
    prefix: str,
    n_tests: int,
    seed: int,
    substep_stride: int = 6,
    n_path: int = 3,
) -> dict[str, Any]:
    """Paired tests of a run with trajectories; saves `<prefix>_<strategy>.npz` under out/."""
    res = test_model.compare(run, n_tests, seed, record=True, substep_stride=substep_stride)
    for name, r in res.items():
        tr = r.trajectories
        arrays = {k: tr[k] for k in TRAJ_KEYS}
        arrays["gains"] = r.gains
        if "path" in tr:
            arrays["path"] = tr["path"][:n_path]
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        atomic_write_bytes(out / f"{prefix}_{name}.npz", buf.getvalue())
    return res


def write_tests(
    out: Path,
    rows: list[dict],
    gains: dict,
    test_seed: int,
    results_dir: str | Path,
    extra: Sequence[str] = (),
) -> None:
    """tests.csv, gains.json and pooled.csv under out/, copied to results_dir/<out name>/."""
    write_csv(out / "tests.csv", rows)
    write_json(
        out / "gains.json", {"test_seed": test_seed, "command": command_line(), "gains": gains}
    )
    str_rows = [{k: str(v) for k, v in r.items()} for r in rows]
    write_csv(out / "pooled.csv", pooled_rows(str_rows, gains))
    copy_results(out, results_dir, ["tests.csv", "gains.json", "pooled.csv", *extra])


def learning_grid(args: Any, reward: str) -> None:
    """Train missing runs of a (case, N_T, seed) grid, collect curves and learning summaries,
    test every run (Figs. 5 and 16). ``args``: a
    :class:`~microrobot_experiments.core.cli.LearningArgs`; writes curves.csv,
    learning.csv and the test tables under ``args.out``."""
    out = Path(args.out)
    if args.train_missing:  # every missing run first, args.workers at a time
        points = [
            {"case": c, "n_memory": nt, "reward": reward, "seed": seed}
            for c in args.cases
            for nt in args.n_memories
            for seed in args.seeds
        ]
        train_runs(args.runs_dir, points, args.workers, args.smoke, f"{out.name}_train")
    curves, learning, tests = [], [], []
    gains: dict[str, dict[str, list[float]]] = {}
    for case in args.cases:
        for nt in args.n_memories:
            for seed in args.seeds:
                run = ensure_run(
                    args.runs_dir,
                    case,
                    nt,
                    reward,
                    seed,
                    smoke=args.smoke,
                    train_missing=args.train_missing,
                )
                tag = {"case": case, "n_memory": nt, "reward": reward, "seed": seed}
                for r in mrio.read_csv(run / "episodes.csv"):
                    curves.append(
                        {
                            **tag,
                            "episode": int(r["episode"]),
                            "episode_return": float(r["episode_return"]),
                            "gain": float(r["gain"]),
                        }
                    )
                learning.append({**tag, **stats.learning_summary(run)})
                res = test_model.compare(run, args.n_tests, args.test_seed)
                tests += stats.test_table_rows(tag, res)
                gains[run.name] = {k: v.gains.tolist() for k, v in res.items()}
    mrio.write_csv(out / "curves.csv", curves)
    mrio.write_csv(out / "learning.csv", learning)
    write_tests(out, tests, gains, args.test_seed, args.results_dir, ["learning.csv"])


def learning_figure(args: Any, reward: str, title: str, png: str) -> Path:
    """Figs. 5 and 16: train and test the grid (unless ``plot_only``), draw the learning curves,
    print the tests; ``args`` is a :class:`~microrobot_experiments.core.cli.LearningArgs`."""
    from microrobot_experiments.figures import plotting

    out = Path(args.out)
    if not args.plot_only:
        learning_grid(args, reward)
    path = plotting.plot_curves(out, args.cases, args.n_memories, args.window, title, png)
    print_tests(read_tests(out))
    print(f"wrote {path}")
    return path
