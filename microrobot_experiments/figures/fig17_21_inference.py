"""Figs. 17 and 21: inference error I_err of theta_h against the steering step DeltaA (Sec. V).

    microrobot-figure fig17_21_inference                 # compute (sweep) + tables + figures
    microrobot-figure fig17_21_inference --plot-only     # redraw from results/
    microrobot-figure fig17_21_inference --smoke         # seconds, for tests

Fig. 17: cases II and IV at N_T = 2 and 4 (paper: 33.8, 13.3, 18.9, 3.5 degrees). Fig. 21: the
tau_0 sweep of Fig. 20 (tau_1 - tau_2 = 2). Each (setting, N_T) is one regression run of
:func:`microrobot_experiments.figures.inference.inference_error` in
``runs/fig17_21_<setting>_NT<N_T>_<regression>_seed<s>/`` (``result.json``), run through
:mod:`microrobot_experiments.sweeps.sweep` (resumable; ``--ray-address`` scales it
out). If ``results/fig20_tau0_sweep.json`` exists, the Fig. 21 table also carries Fig. 20's
verdicts, to check the paper's explanation: learning succeeds where DeltaA > I_err and DeltaA is
moderate (not the ~160 degrees of a torsion sign flip).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from microrobot_env import io as mrio
from microrobot_env.gaits import TAU0, tau0_gaits
from microrobot_experiments.figures import plotting
from microrobot_experiments.sweeps import sweep as sweep_mod

PAPER_I_ERR = {("II", 2): 33.8, ("II", 4): 13.3, ("IV", 2): 18.9, ("IV", 4): 3.5}
#: "moderate" steering step: below the ~160 degrees of a torsion sign flip (Fig. 10, 21).
MODERATE_DELTA_A = 90.0


def env_kwargs_of(params: Mapping[str, Any]) -> dict[str, Any]:
    case, tau0 = params.get("case", ""), params.get("tau0")
    if bool(case) == (tau0 is not None):
        raise ValueError(
            f"case={case!r}, tau0={tau0!r}: give exactly one of case (a Table II name) or tau0"
        )
    kw: dict[str, Any] = {"n_memory": int(params["n_memory"])}
    if case:
        kw["case"] = case
    else:
        kw["gaits"] = tau0_gaits(float(tau0))
    return kw


class InferenceTask:
    """Sweep task: one I_err regression, written to ``run_dir/result.json``."""

    def fields(self) -> dict[str, Any]:
        return {
            "case": "",
            "tau0": None,
            "n_memory": 4,
            "n_samples": 50_000,
            "per_swimmer": 10,
            "test_fraction": 0.2,
            "seed": 0,
            "epochs": 60,
            "batch_size": 512,
            "learning_rate": 3e-3,
            "patience": 10,
            "regression": "converged",
        }

    def run(self, params: Mapping[str, Any], run_dir: Path) -> dict[str, Any]:
        from microrobot_env import make_config, steering_step
        from microrobot_env.io import write_json
        from microrobot_experiments.figures.inference import (
            RegressionConfig,
            inference_error,
            regression_preset,
        )

        p = {**self.fields(), **params}
        kw = env_kwargs_of(p)
        if p["regression"] == "converged":
            cfg = RegressionConfig(
                epochs=int(p["epochs"]),
                batch_size=int(p["batch_size"]),
                learning_rate=float(p["learning_rate"]),
                patience=int(p["patience"]),
                seed=int(p["seed"]),
            )
        else:  # a fixed protocol: the paper's regression ignores the optimiser fields above
            cfg = regression_preset(str(p["regression"]), int(p["seed"]))
        run_dir.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        res = inference_error(
            kw,
            int(p["n_samples"]),
            float(p["test_fraction"]),
            int(p["seed"]),
            cfg,
            per_swimmer=int(p["per_swimmer"]),
        )
        g = make_config(**kw).gaits
        res.update(
            delta_A_deg=steering_step(g[0], g[1]),
            env_kwargs=kw,
            params=p,
            wall_s=round(time.perf_counter() - t0, 3),
        )
        write_json(run_dir / "result.json", res)
        return self.collect(run_dir)

    def is_complete(self, run_dir: Path) -> bool:
        return (run_dir / "result.json").is_file()

    def collect(self, run_dir: Path) -> dict[str, Any]:
        r = mrio.read_json(run_dir / "result.json")
        keys = (
            "I_err",
            "I_err_sem",
            "I_err_median",
            "train_err",
            "uninformed_err",
            "delta_A_deg",
            "n_train",
            "n_test",
            "epochs_run",
            "wall_s",
        )
        return {k: r[k] for k in keys}


@dataclass
class Args(sweep_mod.FigureSweepArgs):
    """Figs. 17 and 21: inference error of theta_h (regression on random-action data)."""

    n_samples: int = 50_000
    """samples per setting (the paper: about 50,000)"""
    per_swimmer: int = 10
    """samples per swimmer of the converged regression, every N_T random actions (the paper
    regression always takes 1: one sample per swimmer, the paper's protocol)"""
    seed: int = 0
    """seed of the data and of the regressor"""
    epochs: int = 60
    """maximum training epochs (early stopping on a validation split)"""
    tau0: tuple[float, ...] = TAU0
    """mean torsions of Fig. 21"""
    regressions: tuple[str, ...] = ("converged", "paper")
    """regression protocols: converged (the information limit) and paper (the paper's Keras
    regression: Adam 0.01 with inverse-time decay 0.1 per step, batch 32, 100 epochs, one sample
    per swimmer)"""


def grid(args: Args) -> dict[str, Any]:
    base = {
        "n_samples": args.n_samples,
        "per_swimmer": args.per_swimmer,
        "seed": args.seed,
        "epochs": args.epochs,
    }
    settings: list[dict[str, Any]] = [
        {"case": ["II", "IV"], "n_memory": [2, 4]},
        {"tau0": list(args.tau0), "n_memory": [2, 4]},
    ]
    name = "fig17_21"
    if args.smoke:
        base.update(n_samples=120, per_swimmer=3, epochs=1)
        settings = [{"case": ["IV"], "n_memory": [2]}, {"tau0": [2.7], "n_memory": [4]}]
        name = "fig17_21smoke"
    grids: list[dict[str, Any]] = []
    per_swimmer = base.pop("per_swimmer")
    for reg in args.regressions:
        # The paper's data are one sample per swimmer; the converged fit reuses swimmers.
        ps = 1 if reg == "paper" else per_swimmer
        grids += [{**g, "regression": [reg], "per_swimmer": [ps]} for g in settings]
    return {
        "name": name,
        "task": "fig17_inference",
        "base": base,
        "grid": grids,
        "run_name": name + "_{case}{tau0}_NT{n_memory}_{regression}_seed{seed}",
    }


def tables(rows: list[dict[str, Any]], fig20: Path) -> tuple[list[dict], list[dict]]:
    verdicts = {}
    if fig20.is_file():
        for s in mrio.read_json(fig20)["settings"]:
            verdicts[(round(float(s["tau0"]), 1), int(s["n_memory"]))] = s["verdict"]
    f17, f21 = [], []
    for r in rows:
        if r.get("status") == "failed":
            continue
        base = {
            "regression": r.get("regression", "converged"),
            "n_memory": int(r["n_memory"]),
            "I_err": round(r["I_err"], 3),
            "I_err_sem": round(r["I_err_sem"], 3),
            "uninformed_err": round(r["uninformed_err"], 2),
            "delta_A_deg": round(r["delta_A_deg"], 3),
        }
        if r.get("case"):
            f17.append(
                {
                    "case": r["case"],
                    **base,
                    "paper_I_err": PAPER_I_ERR.get((r["case"], int(r["n_memory"])), ""),
                }
            )
        else:
            t = round(float(r["tau0"]), 1)
            dA, ie = r["delta_A_deg"], r["I_err"]
            predicted = "learns" if (dA > ie and dA < MODERATE_DELTA_A) else "fails"
            f21.append(
                {
                    "tau0": t,
                    **base,
                    "delta_A_gt_I_err": bool(dA > ie),
                    "moderate_delta_A": bool(dA < MODERATE_DELTA_A),
                    "criterion_predicts": predicted,
                    "fig20_verdict": verdicts.get((t, int(r["n_memory"])), ""),
                }
            )
    f17.sort(key=lambda d: (d["regression"], d["case"], d["n_memory"]))
    f21.sort(key=lambda d: (d["regression"], d["n_memory"], d["tau0"]))
    return f17, f21


def plot(f17: list[dict], f21: list[dict], fig_dir: Path, stem: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    cases = sorted({d["case"] for d in f17})
    fig, axes = plt.subplots(1, len(cases), figsize=(4.2 * len(cases), 3.6), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        regs = sorted({d["regression"] for d in f17})
        ds = [d for d in f17 if d["case"] == case and d["regression"] == regs[0]]
        x = np.arange(len(ds))
        width = 0.8 / (len(regs) + 1)
        for k, reg in enumerate(regs):
            dr = [d for d in f17 if d["case"] == case and d["regression"] == reg]
            ax.bar(
                x + (k - len(regs) / 2) * width,
                [d["I_err"] for d in dr],
                width,
                yerr=[d["I_err_sem"] for d in dr],
                label=f"this code, {reg} regression",
            )
        ax.bar(
            x + (len(regs) / 2) * width,
            [d["paper_I_err"] or 0 for d in ds],
            width,
            label="paper (Fig. 17)",
            alpha=0.6,
        )
        ax.axhline(ds[0]["delta_A_deg"], ls="--", color="k", label=r"$\Delta A$")
        ax.set_xticks(x, [f"$N_T$={d['n_memory']}" for d in ds])
        ax.set_yscale("log")
        ax.set_ylabel(r"$I_{err}$ (deg)")
        ax.set_title(f"case {case}")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=len(labels), frameon=False)
    fig.suptitle(r"Fig. 17: inference error $I_{err}$ of $\theta_h$ and the steering step")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    plotting.save_figure(fig, fig_dir / f"{stem.replace('17_21', '17')}.png", dpi=110)
    plt.close(fig)
    if not f21:
        return
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for reg, ls in zip(sorted({d["regression"] for d in f21}), ("-", ":"), strict=False):
        for nm, marker in ((2, "o"), (4, "s")):
            ds = [d for d in f21 if d["n_memory"] == nm and d["regression"] == reg]
            if ds:
                ax.plot(
                    [d["tau0"] for d in ds],
                    [d["I_err"] for d in ds],
                    marker=marker,
                    ls=ls,
                    label=f"$I_{{err}}$, $N_T$={nm}, {reg}",
                )
    first = (f21[0]["n_memory"], f21[0]["regression"])
    ds = [d for d in f21 if (d["n_memory"], d["regression"]) == first]
    ax.plot([d["tau0"] for d in ds], [d["delta_A_deg"] for d in ds], "k--", label=r"$\Delta A$")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\tau_0 = (\tau_1 + \tau_2)/2$")
    ax.set_ylabel("angle (deg)")
    ax.set_title(r"Fig. 21: $I_{err}$ and $\Delta A$ across $\tau_0$")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    plotting.save_figure(fig, fig_dir / f"{stem.replace('17_21', '21')}.png", dpi=110)
    plt.close(fig)


def main(args: Args) -> tuple[list[dict], list[dict]]:
    from microrobot_env.io import write_csv, write_json

    g = grid(args)
    stem = g["name"] + "_inference"
    out = Path(args.out_dir)
    if args.plot_only:
        path = out / f"{stem}.json"
        saved = mrio.read_json(path)
        f17, f21 = (
            mrio.finite_rows(mrio.entry(saved, path, k), path, ("I_err", "delta_A_deg"))
            for k in ("fig17", "fig21")
        )
    else:
        rows = sweep_mod.run_figure_sweep(g, args)
        f17, f21 = tables(rows, out / "fig20_tau0_sweep.json")
        write_csv(out / f"{stem}_fig17.csv", f17)
        write_csv(out / f"{stem}_fig21.csv", f21)
        write_json(
            out / f"{stem}.json",
            {
                "grid": g,
                "fig17": f17,
                "fig21": f21,
                "wall_s_total": round(sum(r.get("wall_s", 0) for r in rows), 1),
            },
        )
    plot(f17, f21, Path(args.fig_dir), stem)
    for d in f17:
        print(
            f"{d['regression']:>9} case {d['case']:>3} N_T={d['n_memory']}  "
            f"I_err={d['I_err']:6.2f}  "
            f"paper={d['paper_I_err']}  DeltaA={d['delta_A_deg']:.2f}"
        )
    for d in f21:
        print(
            f"{d['regression']:>9} tau0={d['tau0']:+.1f} N_T={d['n_memory']}  "
            f"I_err={d['I_err']:6.2f}  "
            f"DeltaA={d['delta_A_deg']:7.2f}  predicts {d['criterion_predicts']:>6}  "
            f"fig20 {d['fig20_verdict']}"
        )
    return f17, f21


if __name__ == "__main__":
    from microrobot_experiments.core import cli
    from microrobot_experiments.figures import fig17_21_inference as _self

    raise SystemExit(cli.run(_self.main, _self.Args))
