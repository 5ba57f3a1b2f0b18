"""Calibrations of the SDPD microrobot (Appendix): bending stiffness, normal drag, Sp and Re.

    NUMBA_NUM_THREADS=1 python -m microrobot_experiments.sdpd_jobs.calibrate    # compute + plot
    microrobot-sdpd calibrate --plot-only                    # redraw the figure

- beam: the fluid-free beam test of Eq. A5 (head held, q = 0.1), kappa_f with its fit error, also
  with the paper's printed x' = x - x_h + R_h;
- drag: a straight flagellum pulled normal to its axis by F_r = 1840 through the fluid of a
  swimming preset; v and xi_perp = F_r / (L v) with the standard error of 4 blocks of the
  steady second half;
- Sp = L (xi_perp omega / kappa_f)^(1/4) at omega = 0.6 and 1.2, and Re = rho L V / eta with the
  speeds of a gait table (if given / present).

Writes runs/<name>/calibration.json and calibration.png.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from microrobot_env import io as mrio
from microrobot_experiments.core import cli, provenance
from microrobot_experiments.figures import plotting
from microrobot_experiments.sdpd_jobs import gait_table
from sdpd import calibrate
from sdpd.cost import estimate
from sdpd.drag import normal_drag
from sdpd.swim_presets import PRESETS


@dataclass
class Args:
    """Measure the Appendix calibrations."""

    name: str = "sdpd_calibrate"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    preset: str = "tiny"
    """swimming preset whose fluid (box, resolution) the drag test uses"""
    q: float = 0.1
    """uniform load of the beam test (Appendix: 0.1)"""
    force: float = 1840.0
    """total pulling force F_r of the drag test (Appendix: 1840)"""
    t_run: float = 4.0
    """simulated time of the drag test"""
    drag: bool = True
    """run the (wet, SDPD) drag test; otherwise only the beam test and the paper's xi_perp"""
    gait_table: str = ""
    """gait table for Re (default: the gait-table job's bulk table of the preset, if present)"""
    seed: int = 0
    """seed of the fluid lattice jitter"""
    plot_only: bool = False
    """only redraw the figure from calibration.json"""
    smoke: bool = False
    """seconds-long check: smoke preset, short drag run"""
    progress: bool = True
    """show progress bars"""


def compute(args: Args) -> dict:
    beam = calibrate.beam_deflection(q=args.q)
    out: dict = {
        "paper": calibrate.PAPER,
        "beam": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in beam.items()},
    }
    xi = calibrate.PAPER["xi_perp"]
    if args.drag:
        preset = PRESETS[args.preset]
        c = estimate(preset.n_particles(), round(args.t_run / preset.dt_pref))
        print(f"normal drag ({args.preset}): {c}", flush=True)
        drag = normal_drag(
            args.preset, force_total=args.force, t_run=args.t_run, seed=args.seed,
            progress=args.progress,
        )  # fmt: skip
        out["drag"] = drag
        xi = drag["xi_perp"]
    L = 10.0
    kf = beam["kappa_f"]
    out["Sp"] = {
        f"{w:g}": {
            "measured": calibrate.sperm_number(L, xi, w, kf),
            "measured_printed_xprime": calibrate.sperm_number(
                L, xi, w, beam["kappa_f_printed_xprime"]
            ),
            "paper": calibrate.sperm_number(L, calibrate.PAPER["xi_perp"], w, 7938.6),
        }
        for w in (0.6, 0.8, 1.0, 1.2)
    }
    bulk = gait_table.run_dir(gait_table.Args(preset=args.preset)) / "gait_table.json"
    table = Path(args.gait_table or bulk)
    if table.exists():
        rows = mrio.read_json(table)["rows"]
        out["Re"] = {
            f"{r['omega']:g}": {
                "V": r["v"],
                "rho_30": calibrate.reynolds_number(30.0, L, r["v"], 100.0),
                "rho_12_table_iv": calibrate.reynolds_number(12.0, L, r["v"], 100.0),
            }
            for r in rows
        }
        out["Re_table"] = str(table)
    out["args"] = asdict(args)
    out["git"] = provenance.commit_record()
    return out


def plot(run: Path) -> Path:
    plt = plotting.setup_matplotlib()
    d = mrio.read_json(run / "calibration.json")
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    b = d["beam"]
    xp, dz = np.array(b["x_prime"]), np.array(b["deflection"])
    L, q, kf = b["L"], b["q"], b["kappa_f"]
    xs = np.linspace(0, L, 200)
    model = q * xs**2 * (6 * L**2 - 4 * L * xs + xs**2) / 24
    ax = axes[0]
    ax.plot(xp, dz, "o", ms=3, label="beads (fluid-free)")
    ax.plot(xs, model / kf, "-", label=f"Eq. A5, kappa_f = {kf:.0f}")
    ax.plot(xs, model / 7938.6, "--", label="paper kappa_f = 7938.6")
    ax.set(xlabel="x' (from the head surface)", ylabel="deflection dz", title="beam, q = 0.1")
    ax.legend(fontsize=7)
    ax = axes[1]
    if "drag" in d:
        t, v = np.array(d["drag"]["t"]), np.array(d["drag"]["v_t"])
        ax.plot(t, v, "-", lw=1)
        ax.axhline(
            d["drag"]["v"],
            ls="--",
            c="k",
            lw=0.8,
            label=f"v = {d['drag']['v']:.3f} +- {d['drag']['v_err']:.3f}",
        )
        ax.axhline(0.366, ls=":", c="r", lw=0.8, label="paper v = 0.366")
        ax.legend(fontsize=7)
    ax.set(
        xlabel="t",
        ylabel="v (flagellum - fluid)",
        title=f"normal drag, F_r = {d['args']['force']:g}",
    )
    fig.tight_layout()
    path = run / "calibration.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def main(args: Args) -> Path:
    if args.smoke:
        args.preset, args.t_run, args.force = "smoke", 0.4, 552.0
        args.name = args.name + "_smoke"
    run = Path(args.runs_dir) / args.name
    if not args.plot_only:
        mrio.write_json(run / "calibration.json", compute(args))
    return plot(run)


if __name__ == "__main__":
    print(main(cli.parse_args(Args, description=__doc__)))
