"""Figs. 2 and 3 from the SDPD swimming runs: trajectories, and v, kappa, tau against time.

    microrobot-sdpd swim --preset cpu        # after microrobot_experiments.sdpd_jobs.gait_table
    microrobot-sdpd swim --preset cpu --plot-only

For each environment found (bulk: Fig. 2, wall: Fig. 3) it reads the gait-table job's runs,
`runs/sdpd_gaits_<preset>_<env>[_melt<steps>]/omega_<w>/result.npz`, computes (a) the
centre-of-mass trajectories, (b-d) v, kappa, tau of the body-frame twist over the last beat at
every sample (sliding one-beat window), the per-beat values, and their mean and standard error
after the start-up transient (dashed lines and error bars, as in the paper), and for the wall runs
the height above the wall.
Compute writes runs/<name>/fig02_03.npz-like JSON; plot draws fig02_sdpd.png / fig03_sdpd.png.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from microrobot_env import checks
from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.figures import plotting
from microrobot_experiments.sdpd_jobs import gait_table
from sdpd import analysis, swim


@dataclass
class Args:
    """Draw Figs. 2-3 from SDPD swimming runs."""

    preset: str = "tiny"
    """preset of the runs (folder runs/sdpd_gaits_<preset>_<env>, _melt<steps> when melted)"""
    melt_steps: int | None = None
    """melt steps of the runs, if not the preset's own (0: the lattice start)"""
    omegas: tuple[float, ...] = (0.6, 0.8, 1.0, 1.2)
    """beating frequencies to draw"""
    name: str = "fig02_03_sdpd"
    """output folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    plot_only: bool = False
    """only redraw from series.json"""
    smoke: bool = False
    """use the smoke runs of microrobot_experiments.sdpd_jobs.gait_table --smoke"""


def source(args: Args, env: str) -> Path:
    """The gait-table job's run folder of this preset and environment."""
    job = gait_table.Args(preset=args.preset, wall=env == "wall", runs_dir=args.runs_dir,
                          melt_steps=args.melt_steps, smoke=args.smoke)  # fmt: skip
    return gait_table.run_dir(job)


def compute(args: Args) -> dict:
    out: dict = {"args": asdict(args), "envs": {}}
    for env in ("bulk", "wall"):
        runs = {}
        for w in args.omegas:
            p = source(args, env) / f"omega_{w:g}" / "result.npz"
            if not p.exists():
                continue
            res = swim.load_result(p)
            entry = {
                "t": res.t.tolist(),
                "com": res.com.tolist(),
                "height": np.nan_to_num(res.height, nan=-1.0).tolist(),
                "t_start": res.t_start,
                "complete": bool(res.meta.get("complete")),
            }
            if res.t[-1] >= res.period:
                sl = analysis.sliding_series(res.t, res.com, res.rot, res.period)
                entry["sliding"] = {k: v.tolist() for k, v in sl.items()}
                beats = res.series()
                entry["beats"] = {k: v.tolist() for k, v in beats.items()}
            if res.t[-1] >= res.t_start + res.period - 1e-9:
                entry["gait"] = res.gait().to_dict()
            runs[f"{w:g}"] = entry
        if runs:
            out["envs"][env] = runs
    return out


def plot(run: Path) -> list[Path]:
    plt = plotting.setup_matplotlib()
    d = mrio.read_json(run / "series.json")
    paths = []
    for env, runs in d["envs"].items():
        fig = plt.figure(figsize=(9, 6.5))
        ax3 = fig.add_subplot(2, 2, 1, projection="3d")
        axes = [fig.add_subplot(2, 2, k) for k in (2, 3, 4)]
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for i, (w, e) in enumerate(runs.items()):
            c = colors[i % len(colors)]
            com = np.array(e["com"]) - np.array(e["com"][0])
            ax3.plot(com[:, 0], com[:, 1], com[:, 2], c=c, lw=1, label=f"omega = {w}")
            ax3.scatter(*com[-1], marker="*", c="r", s=30)
            if "sliding" not in e:
                continue
            for ax, key in zip(axes, ("v", "kappa", "tau"), strict=True):
                ax.plot(e["sliding"]["t"], e["sliding"][key], c=c, lw=1)
                ax.plot(e["beats"]["t"], e["beats"][key], "o", c=c, ms=3)
                if "gait" in e:
                    g = e["gait"]
                    err = g[key + "_err"]
                    ax.axhline(g[key], ls="--", c=c, lw=0.8)
                    ax.errorbar(
                        e["t"][-1], g[key], yerr=0 if err is None or np.isnan(err) else err,
                        fmt="s", c=c, ms=4, capsize=3,
                    )  # fmt: skip
                    ax.axvline(e["t_start"], ls=":", c=c, lw=0.6)
        ax3.scatter(0, 0, 0, c="k", s=20)
        ax3.set(xlabel="x", ylabel="y", zlabel="z", title="(a) centre of mass")
        ax3.legend(fontsize=7)
        for ax, lab, t in zip(
            axes,
            ("v", "kappa", "tau"),
            ("(b) speed", "(c) curvature", "(d) torsion"),
            strict=True,
        ):
            ax.set(xlabel="t (SDPD)", ylabel=lab, title=t)
        fig.suptitle(
            f"SDPD microrobot, {'near a wall' if env == 'wall' else 'bulk'} "
            f"(preset {d['args']['preset']}): one-beat windows (lines), beats (dots), "
            "mean +- s.e. after the transient",
            fontsize=8,
        )
        fig.tight_layout()
        p = run / ("fig03_sdpd.png" if env == "wall" else "fig02_sdpd.png")
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
        if env == "wall":
            fig, ax = plt.subplots(figsize=(4, 3))
            for i, (w, e) in enumerate(runs.items()):
                ax.plot(e["t"], e["height"], c=colors[i % len(colors)], label=f"omega = {w}")
            ax.set(xlabel="t", ylabel="centre-of-mass height above wall")
            ax.legend(fontsize=7)
            fig.tight_layout()
            p = run / "fig03_sdpd_height.png"
            fig.savefig(p)
            plt.close(fig)
            paths.append(p)
    return paths


def main(args: Args) -> list[Path]:
    if args.smoke:
        args.preset, args.omegas, args.name = "smoke", (3.0, 4.0), args.name + "_smoke"
    checks.choice("preset", args.preset, sorted(swim.PRESETS))
    run = Path(args.runs_dir) / args.name
    if not args.plot_only:
        mrio.write_json(run / "series.json", compute(args))
    return plot(run)


if __name__ == "__main__":
    for p in main(cli.parse_args(Args, description=__doc__)):
        print(p)
