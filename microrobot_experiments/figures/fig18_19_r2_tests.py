"""Figs. 18-19: tests of the strategy learned with R2 in case IV, N_T = 4.

    microrobot-figure fig18_19_r2_tests
    microrobot-figure fig18_19_r2_tests --plot-only

Fig. 18: (a) final gains of `n_tests` paired tests (DRL of `fig_seed`, shortsighted,
alternating); (b) theta_h(t) of `n_theta` DRL robots with the steering step DeltaA_IV (Eq. 19).
Fig. 19: kappa(t), trajectory, gain(t), theta_h(t) of one test (first `t_show` s).
`theta.csv`: for every seed in `seeds` and every DRL test, the first time theta_h < DeltaA_IV
(NaN if never) and the final theta_h; `tests.csv`/`gains.json` as the other test scripts.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.core import cli, stats
from microrobot_experiments.figures import plotting, runs


@dataclass
class Args(cli.TestedRunsArgs):
    """Figs. 18-19: R2 case IV N_T = 4 tests and theta_h of the DRL robots."""

    out: str = "runs/fig18_19"
    """output folder"""
    case: str = "IV"
    """Table II case"""
    n_memory: int = 4
    """N_T"""
    fig_seed: int = 0
    """training seed of the run shown"""
    n_theta: int = 10
    """DRL robots in Fig. 18(b)"""
    t_theta: float = 20.0
    """time shown in Fig. 18(b) (s)"""
    test_index: int = 0
    """test shown in Fig. 19"""
    t_show: float = 10.0
    """time shown in Fig. 19 (s)"""
    align_within: float = 2.0
    """claim: theta_h falls below DeltaA within this time (s)"""


REWARD = "R2"


SMOKE = dict(n_theta=2, t_show=1.0, t_theta=1.0)
"""What ``--smoke`` shrinks beyond the common sizes of :func:`cli.smoke`."""


def delta_a(case: str) -> float:
    import microrobot_env as me

    return float(me.steering_step(*me.CASES[case]))


def first_below(time: np.ndarray, theta: np.ndarray, threshold: float) -> float:
    idx = np.flatnonzero(theta < threshold)
    return float(time[idx[0]]) if idx.size else math.nan


def compute(args: Args) -> None:
    out = Path(args.out)
    da = delta_a(args.case)
    rows, theta_rows, gains = [], [], {}
    for seed in args.seeds:
        run = runs.ensure_run(
            args.runs_dir,
            args.case,
            args.n_memory,
            REWARD,
            seed,
            smoke=args.smoke,
            train_missing=args.train_missing,
        )
        res = runs.record_tests(run, out, f"seed{seed}", args.n_tests, args.test_seed)
        tag = {"case": args.case, "n_memory": args.n_memory, "reward": REWARD, "seed": seed}
        rows += stats.test_table_rows(tag, res)
        gains[run.name] = {k: v.gains.tolist() for k, v in res.items()}
        tr = res["drl"].trajectories
        for i in range(args.n_tests):
            theta_rows.append(
                {
                    **tag,
                    "test": i,
                    "gain": float(res["drl"].gains[i]),
                    "t_below_delta_a": first_below(tr["time"], tr["theta_h"][i], da),
                    "theta_h_final": float(tr["theta_h"][i][-1]),
                    "delta_a": da,
                }
            )
    mrio.write_csv(out / "theta.csv", theta_rows)
    runs.write_tests(out, rows, gains, args.test_seed, args.results_dir, ["theta.csv"])


def theta_summary(out: Path, within: float) -> list[dict[str, float]]:
    rows = mrio.read_csv(out / "theta.csv")
    summary = []
    for seed in sorted({r["seed"] for r in rows}, key=int):
        t = np.array([float(r["t_below_delta_a"]) for r in rows if r["seed"] == seed])
        summary.append(
            {
                "seed": int(seed),
                "n": int(t.size),
                "frac_below_within": float(np.mean(np.nan_to_num(t, nan=np.inf) <= within)),
                "frac_ever_below": float(np.mean(np.isfinite(t))),
                "median_t_below": float(np.nanmedian(t)) if np.isfinite(t).any() else math.nan,
            }
        )
    return summary


def plot(args: Args) -> list[Path]:
    plt = plotting.setup_matplotlib()
    out = Path(args.out)
    da = delta_a(args.case)
    data = plotting.load_recorded(out, f"seed{args.fig_seed}")
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    plotting.panel_gains(ax[0], {k: d["gains"] for k, d in data.items()})
    d = data["drl"]
    sel = d["time"] <= args.t_theta
    for i in range(min(args.n_theta, d["theta_h"].shape[0])):
        ax[1].plot(d["time"][sel], d["theta_h"][i][sel], lw=0.8)
    ax[1].axhline(da, color="k", ls=":", lw=1, label=rf"$\Delta A_{{{args.case}}}$ = {da:.1f}°")
    ax[1].axvline(args.align_within, color="grey", lw=0.6)
    ax[1].set_xlabel("t")
    ax[1].set_ylabel(r"$\theta_h$ (deg)")
    ax[1].legend(fontsize=7)
    ax[0].set_title(f"(a) final gains of {len(d['gains'])} tests", loc="left")
    ax[1].set_title(f"(b) DRL, {args.n_theta} robots", loc="left")
    fig.suptitle(
        f"Fig. 18: R2, case {args.case}, $N_T$ = {args.n_memory} (training seed {args.fig_seed})"
    )
    fig.tight_layout()
    paths = [out / "fig18.png"]
    plotting.save_figure(fig, paths[0])
    plt.close(fig)
    paths.append(
        plotting.figure_single(
            data,
            args.test_index,
            args.t_show,
            f"Fig. 19: R2, case {args.case}, $N_T$ = {args.n_memory}, one test "
            f"(first {args.t_show:g} s)",
            out / "fig19.png",
            da,
        )
    )
    return paths


def main(args: Args) -> list[Path]:
    args = cli.smoke(args, **SMOKE)
    out = Path(args.out)
    if not args.plot_only:
        compute(args)
    paths = plot(args)
    runs.print_tests(runs.read_tests(out))
    summary = theta_summary(out, args.align_within)
    mrio.write_json(out / "theta_summary.json", summary)
    print(json.dumps(summary, indent=1))
    if not args.plot_only:
        runs.copy_results(out, args.results_dir, ["theta_summary.json"])
    for p in paths:
        print(f"wrote {p}")
    return paths


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
