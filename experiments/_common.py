"""Helpers shared by the training and figure scripts: a command line built from an `Args`
dataclass (field docstrings become the help text), atomic file writes, provenance (package
versions, git commit) and small statistics."""

from __future__ import annotations

import argparse
import ast
import csv
import dataclasses
import inspect
import io
import json
import math
import platform
import subprocess
import sys
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")
REPO = Path(__file__).resolve().parents[1]


# ---- command line -------------------------------------------------------------------------------
def field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings of a dataclass (the string literal under each field), base classes
    first so that a subclass's own docstring of a field wins."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object or not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body  # type: ignore[attr-defined]
        for node, nxt in zip(body, body[1:], strict=False):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _parser_for(tp: Any) -> tuple[Any, dict[str, Any]]:
    """argparse `type` and extra kwargs for an annotation (after `from __future__` evaluation)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        conv, extra = _parser_for(inner[0])

        def optional(text: str, conv: Any = conv) -> Any:
            return None if text.lower() == "none" else conv(text)

        return optional, extra
    if origin is typing.Literal:
        return type(args[0]), {"choices": list(args)}
    if origin in (tuple, list, Sequence):
        return args[0] if args and args[0] is not Ellipsis else str, {"nargs": "+"}
    return tp, {}


def parse_args(cls: type[T], argv: Sequence[str] | None = None, description: str = "") -> T:
    """Parse `argv` into the dataclass `cls`: one `--kebab-case` option per field."""
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    parser = argparse.ArgumentParser(
        description=description or (cls.__doc__ or ""),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    for f in dataclasses.fields(cls):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        tp = hints[f.name]
        if tp is bool:
            parser.add_argument(
                flag,
                action=argparse.BooleanOptionalAction,
                default=default,
                help=docs.get(f.name, ""),
            )
            continue
        conv, extra = _parser_for(tp)
        parser.add_argument(flag, type=conv, default=default, help=docs.get(f.name, ""), **extra)
    ns = parser.parse_args(argv)
    values = {}
    for f in dataclasses.fields(cls):
        v = getattr(ns, f.name)
        if isinstance(v, list) and typing.get_origin(hints[f.name]) is tuple:
            v = tuple(v)
        values[f.name] = v
    return cls(**values)


@dataclasses.dataclass
class TestedRunsArgs:
    """Options shared by the figure scripts that train (if missing) and test a set of runs."""

    runs_dir: str = "runs"
    """folder of the training runs (shared by the figure scripts)"""
    seeds: tuple[int, ...] = (0, 1, 2)
    """training seeds"""
    n_tests: int = 40
    """paired test starts per run"""
    test_seed: int = 1000
    """seed of the test starts (the same for every strategy)"""
    results_dir: str = "results"
    """copy the small tables here (empty: do not)"""
    train_missing: bool = True
    """train runs that do not exist yet"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


# ---- files --------------------------------------------------------------------------------------
def atomic_write_bytes(path: Path | str, data: bytes) -> None:
    """Write `data` to a temporary file next to `path`, then rename it over `path`."""
    from microrobot_env.io import atomic_open

    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_write_text(path: Path | str, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"type": type(x).__name__, **_jsonable(dataclasses.asdict(x))}
    if isinstance(x, type):
        return f"{x.__module__}.{x.__qualname__}"
    if x is None or isinstance(x, bool | int | float | str):
        return x
    return repr(x)


def write_json(path: Path | str, obj: Any) -> None:
    atomic_write_text(path, json.dumps(_jsonable(obj), indent=2) + "\n")


def write_csv(path: Path | str, rows: Iterable[Mapping[str, Any]]) -> None:
    rows = list(rows)
    buf = io.StringIO()
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def read_csv(path: Path | str) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---- provenance ---------------------------------------------------------------------------------
def package_versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("numpy", "numba", "torch", "stable-baselines3", "gymnasium", "matplotlib"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_commit() -> dict[str, Any]:
    def run(*cmd: str) -> str:
        return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False).stdout

    commit = run("git", "rev-parse", "HEAD").strip() or "unknown"
    dirty = bool(run("git", "status", "--porcelain", "--untracked-files=no").strip())
    return {"commit": commit, "dirty": dirty}


def command_line() -> str:
    return " ".join(["python", "-m", _module_name(), *sys.argv[1:]])


def _module_name() -> str:
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    return spec.name if spec is not None else Path(sys.argv[0]).stem


# ---- statistics ---------------------------------------------------------------------------------
def mean_sem(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error (ddof=1) of the mean; sem is nan for fewer than two values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    sem = float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan
    return float(x.mean()), sem


def moving_average(x: Sequence[float], window: int) -> np.ndarray:
    """Trailing moving average (window shrinks at the start), as used for learning curves."""
    x = np.asarray(x, dtype=float)
    if window <= 1 or x.size == 0:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.empty_like(x)
    for i in range(x.size):
        lo = max(0, i + 1 - window)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out


# ---- runs shared by the figure scripts ----------------------------------------------------------
STRATEGY_STYLE = {
    "drl": dict(color="C3", label="DRL", ls="-"),
    "shortsighted": dict(color="C0", label="shortsighted", ls="-."),
    "alternating": dict(color="C2", label="alternating", ls="--"),
}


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
    from experiments import train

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
            f"python -m experiments.train --case {case} --n-memory {n_memory}"
            f" --reward {reward} --seed {seed}"
        )
    resume = (run / "checkpoints").exists()
    return train.main(dataclasses.replace(args, resume=resume))


def learning_summary(run: Path, window: int = 100) -> dict[str, float]:
    """Mean return and gain over the first and the last `window` episodes of a run."""
    rows = read_csv(Path(run) / "episodes.csv")
    ret = np.array([float(r["episode_return"]) for r in rows])
    gain = np.array([float(r["gain"]) for r in rows])
    w = min(window, len(rows))
    return {
        "episodes": len(rows),
        "return_first": float(ret[:w].mean()),
        "return_last": float(ret[-w:].mean()),
        "gain_first": float(gain[:w].mean()),
        "gain_last": float(gain[-w:].mean()),
    }


def test_table_rows(tag: dict[str, Any], results: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per strategy: tag columns + mean, sem, median, frac_positive."""
    rows = []
    for name, res in results.items():
        s = res.summary()
        rows.append(
            {
                **tag,
                "strategy": name,
                "n_tests": s["n_tests"],
                "mean": s["mean"],
                "sem": s["sem"],
                "median": s["median"],
                "frac_positive": s["frac_positive"],
            }
        )
    return rows


def pooled(rows_gains: Mapping[tuple, Sequence[float]]) -> dict[tuple, dict[str, float]]:
    """Mean, s.e., fraction > 0 of gains pooled over seeds, per key."""
    out = {}
    for key, gains in rows_gains.items():
        g = np.asarray(gains, dtype=float)
        m, s = mean_sem(g)
        out[key] = {"n": int(g.size), "mean": m, "sem": s, "frac_positive": float(np.mean(g > 0))}
    return out


def copy_results(src: Path, results_dir: str | Path, names: Sequence[str]) -> None:
    """Copy small tables from a figure's run folder into the committed results folder."""
    if not results_dir:
        return
    dst = Path(results_dir) / src.name
    dst.mkdir(parents=True, exist_ok=True)
    for name in names:
        atomic_write_bytes(dst / name, (src / name).read_bytes())


def setup_matplotlib():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "figure.dpi": 110,
            "savefig.dpi": 130,
            "font.size": 9,
            "axes.grid": True,
            "grid.alpha": 0.3,
        }
    )
    return plt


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


# ---- recorded tests and their panels ------------------------------------------------------------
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
    from experiments import test_model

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


def load_recorded(out: Path, prefix: str, strategies: Sequence[str] = tuple(STRATEGY_STYLE)):
    data = {}
    for name in strategies:
        path = out / f"{prefix}_{name}.npz"
        if path.exists():
            with np.load(path) as z:
                data[name] = {k: z[k] for k in z.files}
    return data


def panel_kappa(ax, data, test: int, t_max: float) -> None:
    """kappa(t) of one test per strategy, offset vertically for legibility."""
    for j, (name, d) in enumerate(data.items()):
        t, k = d["time"], d["kappa"][test]
        sel = t <= t_max
        style = STRATEGY_STYLE[name]
        ax.step(
            t[sel],
            k[sel] + 3.0 * j,
            where="post",
            color=style["color"],
            lw=0.9,
            label=style["label"],
        )
    ax.set_xlabel("t")
    ax.set_ylabel(r"$\kappa$ (offset by 3 per strategy)")
    ax.legend(fontsize=7)


def panel_trajectory(ax, data, test: int, t_max: float | None = None, dims=(0, 1)) -> None:
    """Swimming path (substep positions if recorded) of one test, projected on `dims`."""
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        if "path" in d and test < d["path"].shape[0]:
            p = d["path"][test]
            if t_max is not None:
                frac = min(1.0, t_max / float(d["time"][-1]))
                p = p[: max(2, int(frac * len(p)))]
        else:
            p = d["position"][test]
            if t_max is not None:
                p = p[d["time"] <= t_max]
        ax.plot(
            p[:, dims[0]],
            p[:, dims[1]],
            color=style["color"],
            lw=0.6,
            ls=style["ls"],
            label=style["label"],
        )
        ax.plot(p[-1, dims[0]], p[-1, dims[1]], "*", color="red", ms=6)
    first = next(iter(data.values()))["position"][test][0]
    ax.plot(first[dims[0]], first[dims[1]], "o", color="k", ms=4)
    ax.set_xlabel("xyz"[dims[0]])
    ax.set_ylabel("xyz"[dims[1]] + " (gradient)" if dims[1] == 1 else "xyz"[dims[1]])
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def panel_series(ax, data, key: str, test: int, t_max: float | None, ylabel: str) -> None:
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        t, y = d["time"], d[key][test]
        sel = t <= (t_max if t_max is not None else np.inf)
        ax.plot(t[sel], y[sel], color=style["color"], ls=style["ls"], lw=1.0, label=style["label"])
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)


def panel_centrelines(ax, data, n_show: int) -> None:
    """Centrelines (Eq. 6) of the first n_show tests, each shifted to start at the origin."""
    for name, d in data.items():
        style = STRATEGY_STYLE[name]
        for i in range(min(n_show, d["centre"].shape[0])):
            c = d["centre"][i] - d["centre"][i][0]
            ax.plot(
                c[:, 0],
                c[:, 1],
                color=style["color"],
                ls=style["ls"],
                lw=0.7,
                label=style["label"] if i == 0 else None,
            )
    ax.set_xlabel("x - x0")
    ax.set_ylabel("y - y0 (gradient)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def panel_gains(ax, gains: Mapping[str, Sequence[float]]) -> None:
    """Final gains of every test per strategy (jittered), solid line at the mean."""
    rng = np.random.default_rng(0)
    for j, (name, g) in enumerate(gains.items()):
        g = np.asarray(g, dtype=float)
        style = STRATEGY_STYLE[name]
        ax.scatter(j + rng.uniform(-0.2, 0.2, g.size), g, s=9, color=style["color"], alpha=0.7)
        ax.hlines(g.mean(), j - 0.3, j + 0.3, color=style["color"], lw=2)
    ax.set_xticks(range(len(gains)), [STRATEGY_STYLE[n]["label"] for n in gains])
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel(r"$\Delta c = c(t_{life}) - c(0)$")


def pooled_rows(tests_rows: Sequence[Mapping[str, str]], gains: Mapping[str, Any]) -> list[dict]:
    """Per (case, N_T, reward, strategy): gains pooled over the training seeds.

    `mean`, `sem`, `frac_positive` over all seeds x tests (identical gain lists, as the reference
    strategies give for every seed, counted once); `seed_means` and `sem_seeds` (the s.e. of the
    per-seed means) show how much the training seed matters.
    """
    groups: dict[tuple, dict[str, list]] = {}
    for r in tests_rows:
        key = (r["case"], r["n_memory"], r["reward"], r["strategy"])
        run = f"case{r['case']}_NT{r['n_memory']}_{r['reward']}_seed{r['seed']}"
        g = gains[run][r["strategy"]]
        d = groups.setdefault(key, {"gains": [], "seed_means": [], "seeds": [], "lists": []})
        # A reference strategy gives the same gains for every training seed (same starts):
        # count those tests once.
        if list(g) not in d["lists"]:
            d["gains"] += list(g)
            d["lists"].append(list(g))
        d["seed_means"].append(float(np.mean(g)))
        d["seeds"].append(r["seed"])
    rows = []
    for (case, nt, reward, strategy), d in groups.items():
        m, s = mean_sem(d["gains"])
        _, s_seeds = mean_sem(d["seed_means"])
        rows.append(
            {
                "case": case,
                "n_memory": nt,
                "reward": reward,
                "strategy": strategy,
                "n_seeds": len(d["seeds"]),
                "n": len(d["gains"]),
                "mean": m,
                "sem": s,
                "sem_seeds": s_seeds,
                "frac_positive": float(np.mean(np.asarray(d["gains"]) > 0)),
                "seed_means": " ".join(f"{x:.2f}" for x in d["seed_means"]),
            }
        )
    return rows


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
