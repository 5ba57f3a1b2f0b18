"""Figs. 14 and 15: the effect of stochasticity on the DRL and shortsighted strategies (Sec. IV.C).

    microrobot-figure fig14_15_noise               # compute + tables + figures
    microrobot-figure fig14_15_noise --plot-only   # redraw from results/ and runs/fig14_15/
    microrobot-figure fig14_15_noise --smoke       # seconds, for tests

For cases II (Fig. 14) and IV (Fig. 15), N_T = 2 and 4, the R1 strategy learned by DRL (greedy
policy of ``runs/case<case>_NT<N_T>_R1_seed<drl_seed>``, trained without noise; trained here under
``runs/fig14_15_...`` through :mod:`microrobot_experiments.sweeps.sweep` if absent) and the
shortsighted
strategy
(Algorithm 1) are tested on the same 40 seeded starts under each noise separately (Sec. IV.C):
decision randomness epsilon (panel a), sensing noise xi (b), motility noise sigma* (c; in case II
``sigma_tau = sigma* |taubar| = 0``, so only the curvature fluctuates). Bars: mean and standard
error of the final gain ``c(t_life) - c(0)``. Each condition is also re-run on ``n_check`` starts
(default 400) to tell trends from the sampling noise of 40 tests. Panel (d): trajectories of 10
DRL-guided robots at N_T = 4 under sigma* = 0.06 (case II) or xi = 0.08 (case IV).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.core.identity import RunKey
from microrobot_experiments.core.seeds import TEST_SEED
from microrobot_experiments.figures import plotting
from microrobot_experiments.sweeps import sweep as sweep_mod

NOISES = ("epsilon", "xi", "sigma")
NOISE_SYMBOL = {"epsilon": r"\epsilon", "xi": r"\xi", "sigma": r"\sigma^*"}
"""TeX symbol of each noise (Sec. IV.C)."""
NOISE_LABEL = {
    "epsilon": f"decision randomness ${NOISE_SYMBOL['epsilon']}$",
    "xi": f"sensing noise ${NOISE_SYMBOL['xi']}$",
    "sigma": f"motility noise ${NOISE_SYMBOL['sigma']}$",
}
PANEL_D = {"II": ("sigma", 0.06), "IV": ("xi", 0.08)}
STRATEGIES = ("DRL", "shortsighted")


@dataclass
class Args:
    """Figs. 14-15: DRL and shortsighted strategies under decision, sensing and motility noise."""

    cases: tuple[str, ...] = ("II", "IV")
    """Table II cases (Fig. 14: II, Fig. 15: IV)"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    epsilon: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5)
    """decision randomness levels"""
    xi: tuple[float, ...] = (0.0, 0.02, 0.04, 0.08, 0.16, 0.32)
    """sensing noise levels (units of |k_c|)"""
    sigma: tuple[float, ...] = (0.0, 0.015, 0.03, 0.06, 0.12, 0.24)
    """motility noise levels sigma*"""
    n_tests: int = 40
    """paired tests per bar (paper: 40)"""
    n_check: int = 400
    """paired tests of the large-sample check (0: skip)"""
    test_seed: int = TEST_SEED
    """seed of the test starts (shared by every bar)"""
    drl_seed: int = 0
    """training seed of the DRL runs"""
    runs_dir: str = "runs"
    """folder of the training runs"""
    train_missing: bool = True
    """train DRL runs that are missing (as runs/fig14_15_case<c>_NT<n>_R1_seed<s>)"""
    workers: int = 0
    """worker processes for missing trainings and for the bars (0: one per core)"""
    out_dir: str = "results"
    """tables (CSV/JSON)"""
    traj_dir: str = "runs/fig14_15"
    """panel (d) trajectories (.npz)"""
    fig_dir: str = "runs/figures"
    """PNGs"""
    plot_only: bool = False
    """redraw from saved results"""
    smoke: bool = False
    """tiny sizes for tests (3-episode DRL runs, 3 tests, two levels)"""


SMOKE = dict(
    cases=("IV",),
    n_memories=(4,),
    epsilon=(0.0, 0.5),
    xi=(0.0, 0.08),
    sigma=(0.0, 0.06),
    n_tests=3,
    n_check=5,
)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def drl_runs(args: Args) -> dict[tuple[str, int], Path]:
    """The R1 run of each (case, N_T): the training helper's, else ours (trained if missing)."""
    runs, missing = {}, []
    for case in args.cases:
        for nm in args.n_memories:
            theirs = Path(args.runs_dir) / RunKey(case, nm, "R1", args.drl_seed).name
            ours = Path(args.runs_dir) / RunKey(case, nm, "R1", args.drl_seed, "fig14_15").name
            if not args.smoke and (theirs / "model.zip").is_file():
                runs[case, nm] = theirs
            else:
                runs[case, nm] = ours
                if not (ours / "model.zip").is_file():
                    missing.append({"case": [case], "n_memory": [nm]})
    if missing:
        if not args.train_missing:
            raise ValueError(f"DRL runs missing and train_missing=False: {missing}")
        base: dict[str, Any] = {"reward": "R1", "seed": args.drl_seed}
        if args.smoke:
            base["smoke"] = True
        grid = {
            "name": "fig14_15",
            "base": base,
            "grid": missing,
            "run_name": RunKey.template("fig14_15", reward="R1"),
        }
        rows = sweep_mod.run_sweep(
            grid,
            args.runs_dir,
            args.workers,
            progress=False,
            out=Path(args.runs_dir) / "fig14_15_sweep.csv",
        )
        bad = [r for r in rows if r["status"] == "failed"]
        if bad:
            raise RuntimeError(f"DRL training failed: {bad}")
    return runs


def _policies(run: Path, smoke: bool) -> dict[str, Any]:
    from microrobot_env.agents import DoubleDQN

    model = DoubleDQN.load(run / "model.zip", device="cpu")
    return {"DRL": model.greedy_policy(), "shortsighted": "shortsighted"}


def _env(case: str, nm: int, noise: str, level: float, smoke: bool) -> tuple[dict, float]:
    kw: dict[str, Any] = {"case": case, "n_memory": nm}
    if smoke:
        kw["t_life"] = 2.0
    eps = 0.0
    if noise == "xi":
        kw["sensing_noise"] = level
    elif noise == "sigma":
        kw["motility_noise"] = level
    else:
        eps = level
    return kw, eps


def _group_rows(job: tuple[Args, str, int, str]) -> list[dict[str, Any]]:
    """The bars of one (case, N_T): every noise level and strategy (a pool worker's job)."""
    from microrobot_env.evaluation import evaluate

    args, case, nm, run = job
    pols = _policies(Path(run), args.smoke)
    rows = []
    for noise in NOISES:
        for level in getattr(args, noise):
            kw, eps = _env(case, nm, noise, level, args.smoke)
            for strat in STRATEGIES:
                res = evaluate(pols[strat], kw, args.n_tests, args.test_seed, eps)
                row = {
                    "case": case,
                    "n_memory": nm,
                    "strategy": strat,
                    "noise": noise,
                    "level": level,
                    "n_tests": args.n_tests,
                    "mean": res.mean,
                    "sem": res.sem,
                    "median": res.median,
                    "frac_positive": res.frac_positive,
                    "drl_run": Path(run).name,
                }
                if args.n_check:
                    big = evaluate(pols[strat], kw, args.n_check, args.test_seed + 1, eps)
                    row.update(
                        check_n=args.n_check,
                        check_mean=big.mean,
                        check_sem=big.sem,
                        check_sd=float(np.std(big.gains, ddof=1)),
                        check_frac_positive=big.frac_positive,
                    )
                rows.append(row)
    return rows


def compute(args: Args) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    from microrobot_env.evaluation import evaluate
    from microrobot_experiments.sweeps.backends import map_local

    runs = drl_runs(args)
    jobs = [(args, c, nm, str(runs[c, nm])) for c in args.cases for nm in args.n_memories]
    rows = [row for group in map_local(_group_rows, jobs, args.workers) for row in group]
    traj = {}
    Path(args.traj_dir).mkdir(parents=True, exist_ok=True)
    for case in args.cases:
        noise, level = PANEL_D.get(case, ("xi", 0.08))
        nm = max(args.n_memories)
        kw, eps = _env(case, nm, noise, level, args.smoke)
        pol = _policies(runs[case, nm], args.smoke)["DRL"]
        res = evaluate(
            pol, kw, n_tests=10, seed=args.test_seed, epsilon=eps, record=True, substep_stride=5
        )
        res.save(Path(args.traj_dir) / f"panel_d_case{case}.npz")
        th = res.trajectories["theta_h"]
        traj[case] = {
            "noise": noise,
            "level": level,
            "n_memory": nm,
            "n_tests": 10,
            "mean_gain": res.mean,
            "frac_positive": res.frac_positive,
            "theta_h_start_mean": float(th[:, nm - 1].mean()),
            "theta_h_end_mean": float(th[:, -1].mean()),
        }
    return rows, traj


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (case, noise): does noise raise the mean and lower the s.e.? Who wins?"""
    out = []
    for case in sorted({r["case"] for r in rows}):
        for noise in NOISES:
            sel = [r for r in rows if r["case"] == case and r["noise"] == noise]
            if not sel:
                continue
            combos = sorted({(r["strategy"], r["n_memory"]) for r in sel})
            per = []
            for s, nm in combos:
                rs = sorted(
                    [r for r in sel if r["strategy"] == s and r["n_memory"] == nm],
                    key=lambda r: r["level"],
                )
                zero = next(r for r in rs if r["level"] == 0)
                noisy = [r for r in rs if r["level"] > 0]
                best = max(noisy, key=lambda r: r["mean"]) if noisy else zero
                per.append(
                    {
                        "strategy": s,
                        "n_memory": nm,
                        "mean_0": zero["mean"],
                        "sem_0": zero["sem"],
                        "best_level": best["level"],
                        "mean_best": best["mean"],
                        "sem_best": best["sem"],
                        "mean_noisy_avg": (
                            float(np.mean([r["mean"] for r in noisy])) if noisy else math.nan
                        ),
                        "n_levels_mean_up": sum(r["mean"] > zero["mean"] for r in noisy),
                        "n_levels_sem_down": sum(r["sem"] < zero["sem"] for r in noisy),
                        "n_levels": len(noisy),
                        "check_mean_0": zero.get("check_mean"),
                        "check_mean_best": max(
                            (r.get("check_mean", math.nan) for r in noisy), default=math.nan
                        ),
                        "check_level_best": max(noisy, key=lambda r: r.get("check_mean", -1e9))[
                            "level"
                        ]
                        if noisy
                        else 0.0,
                        "check_n_levels_mean_up": sum(
                            r.get("check_mean", -1e9) > zero.get("check_mean", 1e9) for r in noisy
                        ),
                        "check_n_levels_sd_down": sum(
                            r.get("check_sd", 1e9) < zero.get("check_sd", -1e9) for r in noisy
                        ),
                    }
                )
            bar_winner = max(
                (r for r in sel if r["level"] > 0), key=lambda r: r["mean"], default=None
            )
            avg_winner = max(per, key=lambda p: p["mean_noisy_avg"])
            out.append(
                {
                    "case": case,
                    "noise": noise,
                    "per_strategy": per,
                    "best_bar": None
                    if bar_winner is None
                    else {
                        k: bar_winner[k] for k in ("strategy", "n_memory", "level", "mean", "sem")
                    },
                    "best_on_average": {
                        "strategy": avg_winner["strategy"],
                        "n_memory": avg_winner["n_memory"],
                        "mean_noisy_avg": avg_winner["mean_noisy_avg"],
                    },
                }
            )
    return out


def plot(args: Args, rows: list[dict[str, Any]], traj_meta: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir = Path(args.fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    for case in sorted({r["case"] for r in rows}):
        fig = plt.figure(figsize=(15, 3.8))
        combos = sorted({(r["strategy"], r["n_memory"]) for r in rows if r["case"] == case})
        for pi, noise in enumerate(NOISES):
            ax = fig.add_subplot(1, 4, pi + 1)
            levels = sorted({r["level"] for r in rows if r["case"] == case and r["noise"] == noise})
            x = np.arange(len(levels))
            w = 0.8 / max(1, len(combos))
            for ci, (s, nm) in enumerate(combos):
                rs = {
                    r["level"]: r
                    for r in rows
                    if r["case"] == case
                    and r["noise"] == noise
                    and r["strategy"] == s
                    and r["n_memory"] == nm
                }
                ax.bar(
                    x + (ci - (len(combos) - 1) / 2) * w,
                    [rs[lv]["mean"] for lv in levels],
                    w,
                    yerr=[rs[lv]["sem"] for lv in levels],
                    capsize=2,
                    label=f"{s} $N_T$={nm}",
                )
            ax.set_xticks(x, [f"{lv:g}" for lv in levels])
            ax.set_xlabel(NOISE_LABEL[noise])
            ax.set_ylabel(r"$\Delta c$ (mean $\pm$ s.e.)")
            ax.set_title(f"({'abc'[pi]}) case {case}")
            if pi == 0:
                ax.legend(fontsize=7)
        f = Path(args.traj_dir) / f"panel_d_case{case}.npz"
        if f.is_file():
            d = np.load(f)
            ax = fig.add_subplot(1, 4, 4, projection="3d")
            path = d["path"] if "path" in d else d["position"]
            for i in range(path.shape[0]):
                ax.plot(path[i, :, 0], path[i, :, 1], path[i, :, 2], lw=0.6)
                ax.scatter(*path[i, -1], color="k", s=8, label="end" if i == 0 else None)
            m = traj_meta.get(case, {})
            symbol = NOISE_SYMBOL.get(str(m.get("noise")), str(m.get("noise")))
            ax.set_title(f"(d) DRL $N_T$ = {m.get('n_memory')}, ${symbol}$ = {m.get('level')}")
            ax.legend(fontsize=7, loc="upper left")
            ax.set_xlabel("x")
            ax.set_ylabel("y (gradient)")
        fig.tight_layout()
        num = {"II": 14, "IV": 15}.get(case, 0)
        png = fig_dir / f"fig{num}_noise_case{case}{'_smoke' if args.smoke else ''}.png"
        plotting.save_figure(fig, png, dpi=110)
        plt.close(fig)


def main(args: Args) -> dict[str, Any]:
    from microrobot_env.io import write_csv, write_json

    args = cli.smoke(args, **SMOKE)
    stem = "fig14_15_noise" + ("_smoke" if args.smoke else "")
    out = Path(args.out_dir)
    if args.plot_only:
        path = out / f"{stem}.json"
        saved = mrio.read_json(path)
        rows = mrio.finite_rows(mrio.entry(saved, path, "rows"), path, ("level", "mean"))
        traj = mrio.entry(saved, path, "panel_d")
    else:
        rows, traj = compute(args)
    summary = summarise(rows)
    if not args.plot_only:
        write_csv(out / f"{stem}.csv", rows)
        write_json(
            out / f"{stem}.json",
            {"rows": rows, "panel_d": traj, "summary": summary, "test_seed": args.test_seed},
        )
    plot(args, rows, traj)
    for s in summary:
        print(
            f"case {s['case']} {s['noise']:>7}: best bar {s['best_bar']}  "
            f"best on average {s['best_on_average']}"
        )
        for p in s["per_strategy"]:
            print(
                f"    {p['strategy']:>12} N_T={p['n_memory']}  mean0={p['mean_0']:7.2f}"
                f"+-{p['sem_0']:.2f}  best={p['mean_best']:7.2f}+-{p['sem_best']:.2f}"
                f" @ {p['best_level']:g}  up {p['n_levels_mean_up']}/{p['n_levels']}"
                f"  sem down {p['n_levels_sem_down']}/{p['n_levels']}"
            )
    return {"rows": rows, "summary": summary, "panel_d": traj}


if __name__ == "__main__":
    from microrobot_experiments.core import cli
    from microrobot_experiments.figures import fig14_15_noise as _self

    raise SystemExit(cli.run(_self.main, _self.Args))
