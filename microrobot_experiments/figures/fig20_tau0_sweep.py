"""Fig. 20: R2 learning curves across the mean torsion tau_0 = (tau_1 + tau_2) / 2 (Sec. V).

    microrobot-figure fig20_tau0_sweep                       # compute (sweep) + table + figure
    microrobot-figure fig20_tau0_sweep --seeds 0 1 2 --workers 2
    microrobot-figure fig20_tau0_sweep --plot-only           # redraw from runs/ and results/
    microrobot-figure fig20_tau0_sweep --smoke               # seconds, for tests

Gaits: Table II's speeds and curvatures, ``tau_1 = tau_0 + 1``, ``tau_2 = tau_0 - 1``
(``tau_0 = 6.7`` is case IV, ``-6.7`` is case III). Training: R2, 400 episodes, epsilon decay
0.992, target copy every 15 episodes, the rest of Table III. Each (tau_0, N_T,
seed) is one ``microrobot_experiments.training.train`` run in
``runs/fig20_tau0<tau_0>_NT<N_T>_seed<seed>/``,
run by :mod:`microrobot_experiments.sweeps.sweep` (so an interrupted sweep resumes and
``--ray-address`` scales it out).

:class:`Tau0TrainTask` turns the sweep's ``tau0`` parameter into
``microrobot_experiments.training.train``'s
``--gaits`` (the two gait triples as JSON), so each run's ``config.json`` records its gaits.

Judging a run ("learns"): the greedy policy of the final model is tested on 40 paired starts and
scored by its mean R2 per decision, i.e. the mean cos(theta_h) over the lifespan after warm-up; the
same starts swum with random gaits are the control (about 0). A setting *learns* when the mean over
seeds of (greedy - random) exceeds ``learn_threshold`` (0.3) and *is poor* when it is positive but
below it. The learning curve's first/last 50-episode means are reported alongside.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env.gaits import TAU0, tau0_gaits
from microrobot_experiments.core import stats
from microrobot_experiments.figures import plotting
from microrobot_experiments.sweeps import sweep as sweep_mod

#: Paper, Fig. 20 text: N_T = 2 all fail; N_T = 4 all learn except -6.7, and +-0.7 are poor.
PAPER = {
    2: {t: "fails" for t in TAU0},
    4: {**{t: "learns" for t in TAU0}, -6.7: "fails", -0.7: "poor", 0.7: "poor"},
}


def tau0_gaits_json(tau0: Any) -> str:
    """The sweep's gaits for ``microrobot-train --gaits``; refuses a non-finite ``tau0``."""
    ok = isinstance(tau0, (int, float)) and not isinstance(tau0, bool) and math.isfinite(tau0)
    if not ok:
        raise ValueError(f"tau0={tau0!r} is not allowed: it must be a finite number")
    return json.dumps(tau0_gaits(round(float(tau0), 1)))


class Tau0TrainTask(sweep_mod.TrainTask):
    """``microrobot_experiments.training.train`` with a ``tau0`` argument in place of ``case``."""

    def fields(self) -> dict[str, Any]:
        out = super().fields()
        out.pop("case")
        return {"tau0": 0.0, **out}

    def args(self, params: Mapping[str, Any], run_dir: Path):
        p = dict(params)
        p["gaits"] = tau0_gaits_json(p.pop("tau0"))
        return super().args(p, run_dir)


@dataclass
class Args(sweep_mod.FigureSweepArgs):
    """Fig. 20: R2 learning across tau_0 for N_T = 2 and 4 (400 episodes each)."""

    seeds: tuple[int, ...] = (0,)
    """training seeds per setting"""
    tau0: tuple[float, ...] = TAU0
    """mean torsions tau_0 (tau_1 - tau_2 = 2)"""
    n_memory: tuple[int, ...] = (2, 4)
    """N_T values"""
    episodes: int = 400
    """training episodes (Fig. 20: 400)"""
    epsilon_decay: float = 0.992
    """exploration decay per episode (Fig. 20: 0.992)"""
    target_update_episodes: int = 15
    """target copy interval in episodes (Fig. 20: 15)"""
    n_tests: int = 40
    """paired greedy tests per trained model"""
    learn_threshold: float = 0.3
    """greedy minus random mean cos(theta_h) above which a setting 'learns'"""


def grid(args: Args) -> dict[str, Any]:
    base: dict[str, Any] = {
        "reward": "R2",
        "episodes": args.episodes,
        "epsilon_decay": args.epsilon_decay,
        "target_update_episodes": args.target_update_episodes,
        "checkpoint_every": 100,
    }
    tau0, nm, seeds = list(args.tau0), list(args.n_memory), list(args.seeds)
    name = "fig20"
    if args.smoke:
        base.update(smoke=True, episodes=3)
        tau0, nm, seeds, name = tau0[-1:], nm[-1:], seeds[:1], "fig20smoke"
    return {
        "name": name,
        "task": "fig20_tau0_train",
        "base": base,
        "grid": {"tau0": tau0, "n_memory": nm, "seed": seeds},
        "run_name": name + "_tau0{tau0}_NT{n_memory}_seed{seed}",
    }


def greedy_alignment(run_dir: Path, tau0: float, n_memory: int, n_tests: int, t_life: float):
    """Mean cos(theta_h) after warm-up of the final greedy policy and of random gaits, paired."""
    from microrobot_env.agents import DoubleDQN
    from microrobot_env.evaluation import evaluate

    env_kwargs = {"gaits": tau0_gaits(tau0), "n_memory": n_memory, "reward": "R2", "t_life": t_life}
    model = DoubleDQN.load(run_dir / "model.zip", device="cpu")
    out = {}
    for label, pol in (("greedy", model.greedy_policy()), ("random", "random")):
        res = evaluate(pol, env_kwargs, n_tests=n_tests, seed=12345, record=True)
        k0 = n_memory - 1  # warm-up entries
        cos = np.cos(np.radians(res.trajectories["theta_h"][:, k0 + 1 :]))
        per_test = cos.mean(axis=1)
        out[f"{label}_cos"] = float(per_test.mean())
        out[f"{label}_cos_sem"] = stats.sem(per_test)
        out[f"{label}_gain"] = res.mean
    return out


def analyse(args: Args, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per run: greedy test; per setting: verdict against the paper."""
    from microrobot_env import steering_step

    t_life = 2.0 if args.smoke else 80.0
    per_run = []
    for r in rows:
        if r.get("status") == "failed":
            continue
        run_dir = Path(args.runs_dir) / r["run"]
        per_run.append(
            {
                **r,
                **greedy_alignment(
                    run_dir, float(r["tau0"]), int(r["n_memory"]), args.n_tests, t_life
                ),
            }
        )
    settings = []
    for nm in sorted({int(r["n_memory"]) for r in per_run}):
        for t in sorted({float(r["tau0"]) for r in per_run}):
            rs = [r for r in per_run if int(r["n_memory"]) == nm and float(r["tau0"]) == t]
            if not rs:
                continue
            d = np.array([r["greedy_cos"] - r["random_cos"] for r in rs])
            verdict = (
                "learns"
                if d.mean() > args.learn_threshold
                else "poor"
                if d.mean() > 0.05
                else "fails"
            )
            g = tau0_gaits(t)
            settings.append(
                {
                    "tau0": t,
                    "n_memory": nm,
                    "n_seeds": len(rs),
                    "delta_A_deg": round(steering_step(g[0], g[1]), 3),
                    "greedy_cos": round(float(np.mean([r["greedy_cos"] for r in rs])), 4),
                    "random_cos": round(float(np.mean([r["random_cos"] for r in rs])), 4),
                    "improvement": round(float(d.mean()), 4),
                    "improvement_min": round(float(d.min()), 4),
                    "curve_first50": round(
                        float(np.mean([r["per_decision_first"] for r in rs])), 4
                    ),
                    "curve_last50": round(float(np.mean([r["per_decision_last"] for r in rs])), 4),
                    "verdict": verdict,
                    "paper": PAPER.get(nm, {}).get(round(t, 1), ""),
                    "wall_s_mean": round(float(np.mean([r["wall_s"] for r in rs])), 2),
                }
            )
    return per_run, settings


def plot(args: Args, settings: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from microrobot_env import io as mrio

    nms = sorted({s["n_memory"] for s in settings})
    fig, axes = plt.subplots(1, len(nms), figsize=(5.5 * len(nms), 4), squeeze=False)
    cmap = plt.get_cmap("coolwarm")
    for ax, nm in zip(axes[0], nms, strict=True):
        for s in [s for s in settings if s["n_memory"] == nm]:
            t = s["tau0"]
            curves = []
            for seed in args.seeds:
                name = f"{'fig20smoke' if args.smoke else 'fig20'}_tau0{t:g}_NT{nm}_seed{seed}"
                f = Path(args.runs_dir) / name / "episodes.csv"
                if f.exists():
                    curves.append([float(r["episode_return"]) for r in mrio.read_csv(f)])
            if not curves:
                continue
            n = min(map(len, curves))
            mean = np.mean([c[:n] for c in curves], axis=0)
            colour = cmap((t - min(TAU0)) / (max(TAU0) - min(TAU0)))
            ax.plot(
                np.arange(1, n + 1),
                stats.moving_average(mean, 20),
                color=colour,
                label=f"$\\tau_0$={t:+.1f} ({s['verdict']})",
            )
        ax.set_title(f"$N_T$ = {nm} (R2, mean of {len(args.seeds)} seed(s), 20-ep. average)")
        ax.set_xlabel("episode")
        ax.set_ylabel("accumulative reward")
        ax.legend(fontsize=7)
    fig.suptitle(r"Fig. 20: R2 learning curves across $\tau_0$ (verdict from the greedy tests)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    plotting.save_figure(fig, path, dpi=110)
    plt.close(fig)


def main(args: Args) -> list[dict[str, Any]]:
    from microrobot_env.io import write_csv, write_json

    g = grid(args)
    stem = "fig20smoke_tau0_sweep" if args.smoke else "fig20_tau0_sweep"
    out_dir = Path(args.out_dir)
    table = out_dir / f"{stem}.json"
    if args.plot_only:
        from microrobot_env import io as mrio

        saved = mrio.read_json(table)
        settings = mrio.finite_rows(
            mrio.entry(saved, table, "settings"), table, ("tau0", "delta_A_deg")
        )
    else:
        rows = sweep_mod.run_figure_sweep(g, args)
        per_run, settings = analyse(args, rows)
        write_csv(out_dir / f"{stem}_runs.csv", per_run)
        write_csv(out_dir / f"{stem}.csv", settings)
        write_json(
            table,
            {
                "grid": g,
                "seeds": list(args.seeds),
                "learn_threshold": args.learn_threshold,
                "settings": settings,
                "train_wall_s_total": round(sum(r["wall_s"] for r in per_run), 1),
            },
        )
    plot(args, settings, Path(args.fig_dir) / f"{stem}.png")
    print(f"{'N_T':>3} {'tau0':>5} {'dA':>7} {'greedy':>7} {'random':>7} {'verdict':>7} paper")
    for s in settings:
        print(
            f"{s['n_memory']:>3} {s['tau0']:+5.1f} {s['delta_A_deg']:7.2f} {s['greedy_cos']:7.3f} "
            f"{s['random_cos']:7.3f} {s['verdict']:>7} {s['paper']}"
        )
    return settings


if __name__ == "__main__":
    from microrobot_experiments.core import cli
    from microrobot_experiments.figures import fig20_tau0_sweep as _self

    raise SystemExit(cli.run(_self.main, _self.Args))
