"""Gait map: v, kappa and tau of the Stokesian bead robot against omega, for variants of the
robot's open choices (or for your own robot parameters).

    NUMBA_NUM_THREADS=1 microrobot-sdpd gait-map                          # the built-in map
    microrobot-sdpd gait-map --variants baseline mirror --omegas 0.6 1.2  # a part of it
    microrobot-sdpd gait-map --robot b1=0.03 b2=0.06 --name my_robot      # your own robot
    microrobot-sdpd gait-map --smoke                                      # seconds
    microrobot-sdpd gait-map --plot-only                                  # redraw the figure

Each (variant, omega) is one run of `sdpd.stokesian.swim.run_stokes_swim` in
``runs/<name>/<variant>/omega_<w>/result.npz``, checkpointed every few beats, so an interrupted
map resumes where it stopped. The map is written to ``runs/<name>/gait_map.csv`` (one row per
variant and omega) and drawn in ``gait_map.png``; each variant also gets a gait table
``runs/<name>/<variant>/gait_table.json`` that the environment loads:

    from microrobot_env.gait_table import gaits_from_table
    gaits = gaits_from_table("runs/gait_map/mirror/gait_table.json", omegas=(0.6, 1.2))
    env = gymnasium.make("MicroRobotChemotaxis-v0", gaits=gaits)

Columns: the gait (v, kappa, tau and their jackknife standard errors over the measured beats),
``ux`` the beat-averaged body-frame velocity along the body axis (> 0: towards the flagellum,
tail first; < 0: head first), ``swim_angle_deg`` the angle between the velocity and the body
axis, the drift of kappa and tau over the measured beats, and the variant's changes.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from microrobot_env import checks
from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from microrobot_experiments.figures.plotting import save_figure
from sdpd.analysis import beat_twists
from sdpd.gait_table import GaitRow, GaitTable, git_commit, write_gait_table
from sdpd.robot import RobotParams
from sdpd.stokesian import swim

__all__ = ["VARIANTS", "Args", "Variant", "main", "map_rows", "run_map", "variant_preset"]

REPO = Path(__file__).resolve().parents[2]
OMEGAS = (0.6, 0.8, 1.0, 1.2)
HIGH = (0.6, 0.8, 1.0, 1.2, 1.6, 2.0, 2.4)


@dataclass(frozen=True)
class Variant:
    """One choice of the robot: changes of the Stokesian preset and of RobotParams."""

    description: str
    preset: dict[str, Any] = field(default_factory=dict)
    robot: dict[str, float] = field(default_factory=dict)
    omegas: tuple[float, ...] = OMEGAS


_B1, _B2, _K = RobotParams.b1, RobotParams.b2, RobotParams.wave_number
VARIANTS: dict[str, Variant] = {
    "baseline": Variant(
        "the shipped robot (preset paper: Eq. 1 as printed, b1 = 0.05, b2 = 0.015)", omegas=HIGH
    ),
    "mirror": Variant(
        "filaments numbered the other way round the bundle (2 and 4 swapped): "
        "the mirror image, b2 -> -b2",
        robot={"b2": -_B2},
        omegas=HIGH,
    ),
    "wave_reversed": Variant(
        "actuation wave towards the head (k -> -k in Eq. 1)",
        robot={"wave_number": -_K},
        omegas=HIGH,
    ),
    "wave_reversed_mirror": Variant(
        "k -> -k and b2 -> -b2", robot={"wave_number": -_K, "b2": -_B2}
    ),
    "b1_only": Variant("in-plane intrinsic curvature only (b2 = 0)", robot={"b2": 0.0}),
    "b2_only": Variant("out-of-plane offset only (b1 = 0)", robot={"b1": 0.0}),
    "b2_eq_2b1": Variant("b2 = 2 b1 (0.05, 0.10)", robot={"b2": 2 * _B1}),
    "b1_half": Variant("b1 halved (0.025)", robot={"b1": 0.5 * _B1}),
    "wave_reversed_b2_eq_2b1": Variant(
        "k -> -k with b2 = 2 b1", robot={"wave_number": -_K, "b2": 2 * _B1}
    ),
    "straight_diagonals": Variant(
        "face-diagonal rest lengths fixed at sqrt(s^2 + l_b^2)", preset={"diagonals": "straight"}
    ),
    "junction_soft": Variant(
        "junction cutoff 0.6 (fewer head particles tied to section 0)",
        robot={"junction_cutoff": 0.6},
    ),
    "junction_stiff": Variant(
        "junction cutoff 1.5 (more head particles tied)", robot={"junction_cutoff": 1.5}
    ),
    "radius_0.8": Variant("bead radius 0.8 x (0.249)", preset={"radius": 0.8 * swim.PAPER_RADIUS}),
    "radius_1.2": Variant("bead radius 1.2 x (0.374)", preset={"radius": 1.2 * swim.PAPER_RADIUS}),
    "eta_2x": Variant("viscosity 200 (Sp x 2^(1/4) = 1.19)", preset={"eta": 200.0}),
    "eta_3x": Variant("viscosity 300 (Sp x 1.32)", preset={"eta": 300.0}),
}
"""The built-in map: the robot's choices that the paper leaves open (docs/stokesian.md)."""


@dataclass
class Args:
    """Map the Stokesian gaits of variants of the robot against omega."""

    variants: list[str] = field(default_factory=lambda: list(VARIANTS))
    """built-in variants to run (ignored with --robot/--preset-changes: then one variant 'user')"""
    robot: list[str] = field(default_factory=list)
    """your robot: RobotParams overrides as key=value (e.g. b1=0.03 b2=0.06 wave_number=-0.942)"""
    preset_changes: list[str] = field(default_factory=list)
    """your bead model: StokesPreset overrides as key=value (eta=145 diagonals=straight ...)"""
    omegas: tuple[float, ...] = ()
    """frequencies (default: each variant's own)"""
    preset: str = "paper"
    """base preset of sdpd.stokesian.swim.PRESETS"""
    transient_time: float = 60.0
    """time skipped before measuring (the shape relaxes with an e-folding time of ~8-10)"""
    measure_beats: int = 6
    """beats measured after the transient"""
    name: str = "gait_map"
    """run folder under runs_dir"""
    runs_dir: str = "runs"
    """parent folder of the run folders"""
    copy_to: str = ""
    """also write the CSV here (e.g. results/gait_map.csv)"""
    plot_only: bool = False
    """only redraw gait_map.png from gait_map.csv"""
    assemble_only: bool = False
    """no new runs: the CSV, tables and figure from the finished runs present"""
    smoke: bool = False
    """seconds-long check: smoke preset, two variants, two frequencies, into runs/<name>_smoke"""
    progress: bool = True
    """show a progress bar over the runs"""


def _parse_pairs(items: list[str], what: str, allowed: set[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or key not in allowed:
            raise ValueError(f"{what}: {item!r} is not key=value with key one of {sorted(allowed)}")
        try:
            value: Any = float(text)
        except ValueError:
            value = text
        out[key] = value
    return out


def variant_preset(base: swim.StokesPreset, v: Variant, args: Args) -> swim.StokesPreset:
    """The preset of one variant: base + variant changes + the map's run length."""
    robot = {**base.robot, **v.robot}
    return base.with_(**v.preset, robot=robot, transient_time=args.transient_time,
                      measure_beats=args.measure_beats)  # fmt: skip


def _variants(args: Args) -> dict[str, Variant]:
    if args.robot or args.preset_changes:
        robot_keys = set(RobotParams.__dataclass_fields__) - {"omega"}
        preset_keys = set(swim.StokesPreset.__dataclass_fields__) - {"name", "robot"}
        r = _parse_pairs(args.robot, "--robot", robot_keys)
        p = _parse_pairs(args.preset_changes, "--preset-changes", preset_keys)
        return {"user": Variant(f"user: robot {r}, preset {p}", preset=p, robot=r)}
    unknown = [v for v in args.variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"--variants: {unknown} not among {sorted(VARIANTS)}")
    return {k: VARIANTS[k] for k in args.variants}


def out_dir(args: Args) -> Path:
    return Path(args.runs_dir) / (args.name + ("_smoke" if args.smoke else ""))


def map_rows(res: swim.StokesResult, variant: str, v: Variant) -> dict[str, Any]:
    """One CSV row of the map from a finished run."""
    g = res.gait()
    s = res.series()
    m = res.meta
    U, _ = beat_twists(res.t, res.com, res.rot, res.period, res.t_start)
    u = U.mean(axis=0)
    measured = slice(m["skip_beats"], None)
    return {
        "variant": variant, "omega": m["omega"], "v": g.v, "v_se": g.v_err,
        "kappa": g.kappa, "kappa_se": g.kappa_err, "tau": g.tau, "tau_se": g.tau_err,
        "n_beats": g.n_beats, "t_start": res.t_start, "t_end": float(res.t[-1]),
        "ux": float(u[0]),
        "swim_angle_deg": float(np.degrees(np.arccos(abs(u[0]) / np.linalg.norm(u)))),
        "drift_kappa": float(s["kappa"][measured][-3:].mean() - s["kappa"][measured][:3].mean()),
        "drift_tau": float(s["tau"][measured][-3:].mean() - s["tau"][measured][:3].mean()),
        "eta": m["preset"]["eta"], "radius": m["preset"]["radius"],
        "changes": json.dumps({**v.preset, **v.robot}, sort_keys=True),
        "description": v.description, "run_seconds": m.get("run_seconds"),
    }  # fmt: skip


def _gait_row(row: dict[str, Any]) -> GaitRow:
    return GaitRow(omega=row["omega"], v=row["v"], kappa=row["kappa"], tau=row["tau"],
                   v_err=row["v_se"], kappa_err=row["kappa_se"], tau_err=row["tau_se"],
                   n_beats=row["n_beats"], t_start=row["t_start"], t_end=row["t_end"],
                   extra={"ux": row["ux"], "swim_angle_deg": row["swim_angle_deg"]})  # fmt: skip


def run_map(args: Args) -> list[dict[str, Any]]:
    """Run (or resume) every (variant, omega) of the map; return the rows of the finished runs."""
    base = swim.PRESETS["smoke" if args.smoke else args.preset]
    variants = _variants(args)
    if args.smoke:
        variants = dict(list(variants.items())[:2])
    jobs = []
    for name, v in variants.items():
        omegas = args.omegas or v.omegas
        if args.assemble_only and not args.omegas:  # every frequency run so far
            found = [float(d.name[len("omega_") :]) for d in (out_dir(args) / name).glob("omega_*")]
            omegas = tuple(sorted(set(omegas) | set(found)))
        if args.smoke:
            omegas = (3.0, 4.0)
        if any(not (math.isfinite(w) and w > 0) for w in omegas):
            raise ValueError(f"omegas={omegas!r}: frequencies must be finite and > 0")
        preset = variant_preset(base, v, args)
        if args.smoke:
            preset = preset.with_(transient_time=0.0, measure_beats=2)
        jobs += [(name, v, preset, float(w)) for w in omegas]
    rows: list[dict[str, Any]] = []
    bar = tqdm(jobs, disable=not args.progress, desc="gait map", unit="run")
    for name, v, preset, w in bar:
        bar.set_postfix_str(f"{name} omega={w:g}")
        folder = out_dir(args) / name / f"omega_{w:g}"
        res = swim.run_or_finished(preset, w, folder, args.assemble_only)
        if res is None:
            continue
        rows.append(map_rows(res, name, v))
    if not rows:
        raise FileNotFoundError(f"{out_dir(args)}: no finished runs of the map to assemble")
    return rows


def write_outputs(args: Args, rows: list[dict[str, Any]]) -> Path:
    out = out_dir(args)
    path = out / "gait_map.csv"
    mrio.write_csv(path, rows)
    if args.copy_to and not args.smoke:
        mrio.write_csv(args.copy_to, rows)
    commit = git_commit(REPO, paths=("sdpd", "microrobot_experiments/sdpd_jobs/gait_map.py"))
    meta = {"preset": f"stokes_{args.preset}", "args": asdict(args), "commit": commit,
            "command": "microrobot-sdpd gait-map " + " ".join(sys.argv[1:])}  # fmt: skip
    for name in dict.fromkeys(r["variant"] for r in rows):
        mine = [_gait_row(r) for r in rows if r["variant"] == name]
        table = GaitTable(mine, environment="bulk", meta={**meta, "variant": name})
        write_gait_table(out / name / "gait_table.json", table)
    print(f"wrote {path} ({len(rows)} rows)")
    return path


def plot(args: Args) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = mrio.read_csv(out_dir(args) / "gait_map.csv")
    names = list(dict.fromkeys(r["variant"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    cmap = plt.get_cmap("tab20")
    for i, name in enumerate(names):
        mine = sorted((r for r in rows if r["variant"] == name), key=lambda r: float(r["omega"]))
        w = [float(r["omega"]) for r in mine]
        style = "-" if float(mine[0]["ux"]) > 0 else "--"
        for ax, key in zip(axes, ("v", "kappa", "tau"), strict=True):
            ax.plot(w, [float(r[key]) for r in mine], style, marker="o", ms=3, color=cmap(i % 20),
                    label=name)  # fmt: skip
    for ax, lab in zip(axes, ("speed v", "curvature kappa", "torsion tau (> 0 right-handed)"),
                       strict=True):  # fmt: skip
        ax.set_xlabel("omega")
        ax.set_title(lab)
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[2].legend(fontsize=6, ncol=2, loc="best")
    fig.suptitle("Stokesian gait map (solid: tail first, dashed: head first)")
    fig.tight_layout()
    dst = save_figure(fig, out_dir(args) / "gait_map.png", dpi=120)
    plt.close(fig)
    print(f"wrote {dst}")
    return dst


def main(args: Args) -> Path:
    if args.measure_beats < 2:
        raise ValueError(f"--measure-beats={args.measure_beats}: at least 2 (jackknife errors)")
    if not (math.isfinite(args.transient_time) and args.transient_time >= 0):
        raise ValueError(f"--transient-time={args.transient_time}: must be >= 0")
    checks.choice("--preset", args.preset, sorted(swim.PRESETS))
    if args.plot_only:
        if not (out_dir(args) / "gait_map.csv").exists():
            raise FileNotFoundError(f"{out_dir(args) / 'gait_map.csv'}: run the map first")
        return plot(args)
    rows = run_map(args)
    write_outputs(args, rows)
    return plot(args)


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
