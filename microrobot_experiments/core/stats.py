"""Statistics of test gains and learning curves shared by the figure scripts: pooled and paired
summaries built on :mod:`microrobot_env.stats` (mean, standard error, paired differences; NaN for
fewer than two values)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env.io import read_csv
from microrobot_env.stats import mean_sem, paired_difference, sem
from microrobot_experiments.core.identity import RunKey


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


def learning_summary(run: Path, window: int = 100) -> dict[str, float]:
    """Mean return and gain over the first and the last `window` episodes of a run."""
    rows = read_csv(Path(run) / "episodes.csv", finite_columns=("episode_return", "gain"))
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


def pooled_rows(tests_rows: Sequence[Mapping[str, str]], gains: Mapping[str, Any]) -> list[dict]:
    """Per (case, N_T, reward, strategy): gains pooled over the training seeds.

    `mean`, `sem`, `frac_positive` over all seeds x tests (identical gain lists, as the reference
    strategies give for every seed, counted once); `seed_means` and `sem_seeds` (the s.e. of the
    per-seed means) show how much the training seed matters.
    """
    groups: dict[tuple, dict[str, list]] = {}
    for r in tests_rows:
        key = (r["case"], r["n_memory"], r["reward"], r["strategy"])
        run = RunKey.of(r).name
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


TIE = 1e-9
"""Paired differences below this count as identical trajectories."""


def paired_summary(drl: Sequence[Sequence[float]], ref: Sequence[Sequence[float]]) -> dict:
    """Seed fractions and pooled paired statistics of per-seed gain arrays (seeds x starts)."""
    d = [paired_difference(a, b) for a, b in zip(drl, ref, strict=True)]
    pooled = np.concatenate(d)
    seed_means = np.array([x.mean() for x in d])
    return {
        "seeds": len(d),
        "n_tests": int(d[0].size),
        "frac_seeds_positive": float(np.mean(seed_means > 0)),
        "frac_seeds_at_or_above": float(np.mean(seed_means >= -TIE)),
        "mean_diff": float(pooled.mean()),
        "sem_diff": sem(pooled),
        "frac_better": float(np.mean(pooled > TIE)),
        "frac_identical": float(np.mean(np.abs(pooled) <= TIE)),
        "frac_worse": float(np.mean(pooled < -TIE)),
        "drl_mean": float(np.mean([np.mean(a) for a in drl])),
        "shortsighted_mean": float(np.mean([np.mean(b) for b in ref])),
    }
