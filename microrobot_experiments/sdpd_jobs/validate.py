"""Statistical validation of the SDPD fluid solver (issue 5): viscosity, sound speed,
equipartition, wall flows and the acoustic time-step limit.

Runs each validation flow of `sdpd.validation` on a small system at Table IV parameters (k_B T = 1
for equipartition), writes `runs/sdpd_validate/<name>.json` with the measured numbers and draws
PNG profiles from those files (`--plot-only` redraws without recomputing).

    NUMBA_NUM_THREADS=2 microrobot-sdpd validate              # all (~1 h on 2 cores)
    microrobot-sdpd validate --only sound equipartition
    microrobot-sdpd validate --only resolution      # Couette at d0 = 12, 30, 60, with
                                                               # the stress split by force (~10 min)
    microrobot-sdpd validate --only shear_rate --melt-steps 2000   # reverse Poiseuille
                                                               # driven 1/2, 1, 2, 4 times as hard
    microrobot-sdpd validate --d0 60 --out runs/sdpd_validate_d60   # finer fluid
    microrobot-sdpd validate --smoke                                # seconds, for tests

Before it starts it prints the estimated cost of each validation (particle-steps and minutes at
the solver's measured one-thread speed, sdpd.cost).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from microrobot_env import io as mrio
from sdpd import TABLE_IV, validation
from sdpd.cost import Cost, estimate
from sdpd.files import atomic_write_bytes, write_json
from sdpd.walls import ReflectingWalls

ALL = (
    "sound", "equipartition", "reverse_poiseuille", "couette", "wall_poiseuille", "stability",
    "resolution", "shear_rate",
)  # fmt: skip
START = 2500
"""Start-up steps of the three flows before their profiles are averaged (t = 5)."""
RESOLUTIONS = (12.0, 30.0, 60.0)
"""Number densities of the resolution scan (Table IV is 30; the robot presets use 12)."""
SHEAR_G = (0.175, 0.35, 0.7, 1.4)
"""Driving accelerations of the shear-rate scan (reverse Poiseuille; 0.35 is the default flow's)."""


@dataclass
class Args:
    out: str = "runs/sdpd_validate"
    """Output folder."""
    only: list[str] = field(default_factory=lambda: list(ALL))
    """Which validations to run."""
    smoke: bool = False
    """Tiny sizes and step counts (a test runs this in seconds; numbers are meaningless)."""
    plot_only: bool = False
    """Redraw the figures from existing JSON files."""
    seed: int = 0
    """Seed of the lattice jitter and the random pair forces."""
    d0: float = 30.0
    """Number density resolving the Table IV fluid (same mass density, viscosity and sound
    speed; FluidParams.at_density). Table IV: 30."""
    kbt: float | None = None
    """k_B T of the three flows (reverse Poiseuille, Couette, wall Poiseuille) and the
    resolution scan; None keeps Table IV's 1e-6 (athermal)."""
    wall_rule: str = "mirror"
    """No-slip rule of the wall flows: "mirror" (Adami et al.) or "extrapolated" (planar walls,
    sdpd.walls.NoSlipPlanes)."""
    n_avg: int | None = None
    """Averaging steps of the three flows after their start-up (2,500 steps); None: 1,500
    (reverse Poiseuille) and 1,000 (walls). Thermal fluids need many more (k_B T = 1: 36,000)."""
    checkpoint_every: int = 0
    """Steps between checkpoints of the wall flows (Couette, wall Poiseuille) in
    OUT/<flow>.checkpoint.npz; the same command run again resumes from them. 0: none."""
    melt_steps: int = 0
    """Steps at k_B T = 1 that melt the starting lattice of the three flows and the resolution
    scan before they are driven (sdpd.systems.melt; 2,000 do it at d0 = 60). 0: start from the
    jittered lattice (whose planes the athermal fluid keeps: a sliding crystal)."""
    drive: float = 1.0
    """Factor on the driving of the three flows and both scans (reverse Poiseuille
    g = 0.35, Couette wall speeds +-0.5, wall Poiseuille g = 0.3): thermal fluids (--kbt 1) need
    a stronger signal over their velocity noise."""
    reflection: str = "bounce-back"
    """How the wall planes turn back fluid particles in the wall flows: "bounce-back" (adds a
    friction of its own) or "specular" (sdpd.walls.ReflectingWalls)."""


def _write_json(path: Path, obj: object) -> None:
    write_json(path, obj, indent=1)


def job_cost(name: str, args: Args) -> Cost:
    """Particle-steps of one validation at full size (sdpd.cost; the smoke sizes are tiny):
    particles at density d0 in the job's box (walls included) times its steps and melt."""
    if args.smoke:
        return estimate(0, 0)
    d0, melt = args.d0, args.melt_steps
    n_rp = 1500 if args.n_avg is None else args.n_avg
    n_ch = 1000 if args.n_avg is None else args.n_avg
    channel = 4.0 * 4.0 * (6.0 + 2.0)  # gap 6 between walls of r_c = 1
    sizes = {  # (particles, steps)
        "reverse_poiseuille": (d0 * 4 * 4 * 12, START + n_rp + melt),
        "shear_rate": (d0 * 4 * 4 * 12, len(SHEAR_G) * (START + n_rp + melt)),
        "couette": (d0 * channel, START + n_ch + melt),
        "wall_poiseuille": (d0 * channel, START + n_ch + melt),
        "sound": (d0 * 12 * 3 * 3, 1000 + 300),
        "equipartition": (d0 * 4 * 4 * 4, 3000),
        "resolution": (sum(RESOLUTIONS) * channel, START + n_ch + melt),
        "stability": (d0 * 4 * 4 * 4, 5 * 1000),
    }
    return estimate(*sizes[name])


def compute(args: Args) -> None:
    out = Path(args.out)
    s = args.smoke
    p = TABLE_IV.at_density(args.d0)
    flow_p = p if args.kbt is None else p.replace(kbt=args.kbt)
    n_rp = 1500 if args.n_avg is None else args.n_avg
    n_ch = 1000 if args.n_avg is None else args.n_avg

    melt = {"melt_steps": args.melt_steps if not s else min(args.melt_steps, 10)}

    def _checkpoints(name: str) -> dict[str, object]:
        walls = {**melt, "reflection": args.reflection}
        if not args.checkpoint_every:
            return walls
        ck = out / f"{name}.checkpoint.npz"
        return {"checkpoint": ck, "checkpoint_every": args.checkpoint_every, **walls}

    def reverse_poiseuille(g: float) -> dict[str, object]:
        return validation.run_reverse_poiseuille(
            flow_p,
            box=(4.0, 4.0, 12.0) if not s else (3.0, 3.0, 6.0),
            g=g * args.drive,
            n_steps=START + n_rp if not s else 40,
            n_avg=n_rp if not s else 30,
            seed=args.seed,
            progress=not s,
            **melt,
        )

    jobs = {
        "reverse_poiseuille": lambda: reverse_poiseuille(0.35),
        # the same flow driven 1/2, 1, 2 and 4 times as hard: is the viscosity rate-independent?
        "shear_rate": lambda: {
            "scan": [reverse_poiseuille(g) for g in (SHEAR_G if not s else (0.35,))]
        },
        "couette": lambda: validation.run_channel(
            flow_p, length=(4.0, 4.0) if not s else (3.0, 3.0), gap=6.0 if not s else 3.0,
            wall_speed=0.5 * args.drive, n_steps=START + n_ch if not s else 40,
            n_avg=n_ch if not s else 30, seed=args.seed, progress=not s,
            wall_rule=args.wall_rule, **_checkpoints("couette"),
        ),
        "wall_poiseuille": lambda: validation.run_channel(
            flow_p, length=(4.0, 4.0) if not s else (3.0, 3.0), gap=6.0 if not s else 3.0,
            g=0.3 * args.drive,
            n_steps=START + n_ch if not s else 40, n_avg=n_ch if not s else 30, seed=args.seed,
            progress=not s, wall_rule=args.wall_rule, **_checkpoints("wall_poiseuille"),
        ),
        "sound": lambda: validation.run_sound_wave(
            p, box=(12.0, 3.0, 3.0) if not s else (6.0, 3.0, 3.0),
            n_steps=1000 if not s else 60, relax_steps=300 if not s else 10, seed=args.seed,
            progress=not s,
        ),
        "equipartition": lambda: validation.run_equipartition(
            p.replace(kbt=1.0), box=(4.0, 4.0, 4.0) if not s else (3.0, 3.0, 3.0),
            n_steps=3000 if not s else 20, n_avg=2000 if not s else 10, seed=args.seed,
            progress=not s,
        ),
        # Couette flow (same set-up as "couette") at the same fluid resolved by 12, 30 and 60
        # particles per unit volume, with the shear stress split by force (sdpd.stress)
        "resolution": lambda: {"scan": [
            {"d0": d0, **validation.run_channel(
                flow_p.at_density(d0), length=(4.0, 4.0) if not s else (3.0, 3.0),
                gap=6.0 if not s else 3.0, wall_speed=0.5 * args.drive,
                n_steps=START + n_ch if not s else 40,
                n_avg=n_ch if not s else 30, seed=args.seed, progress=not s, **melt,
                reflection=args.reflection,
            )} for d0 in (RESOLUTIONS if not s else (12.0,))
        ]},
        "stability": lambda: {"scan": validation.run_stability_scan(
            p, (0.002, 0.004, 0.006, 0.008, 0.010) if not s else (0.002,),
            n_steps=1000 if not s else 100, seed=args.seed,
        )},
    }  # fmt: skip
    for name in args.only:
        if name not in jobs:
            raise ValueError(f"unknown validation {name!r}; choose from {ALL}")
    costs = {name: job_cost(name, args) for name in args.only}
    print(f"estimated cost: {sum(costs.values(), estimate(0, 0))}", flush=True)
    for name in args.only:
        print(f"{name}: {costs[name]}", flush=True)
        t0 = time.perf_counter()
        res = jobs[name]()
        res["wall_seconds"] = time.perf_counter() - t0
        res["numba_threads"] = int(os.environ.get("NUMBA_NUM_THREADS", "0") or 0)
        res["seed"] = args.seed
        used = {"equipartition": p.replace(kbt=1.0), "sound": p, "stability": p}.get(name, flow_p)
        res["params"] = used.to_dict()
        _write_json(out / f"{name}.json", res)
        rows = res["scan"] if name in ("resolution", "shear_rate") else [res]
        for r in rows:
            summary = {k: v for k, v in r.items() if not isinstance(v, (list, dict))}
            summary.update(r.get("eta_parts", {}))
            print(name, json.dumps(summary), flush=True)


def _save(fig, path: Path) -> None:  # type: ignore[no-untyped-def]
    """Write a figure as PNG atomically (an interrupted run leaves no half-written image)."""
    import io

    import matplotlib.pyplot as plt

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def plot(args: Args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    for name in ("reverse_poiseuille", "couette", "wall_poiseuille"):
        f = out / f"{name}.json"
        if not f.exists():
            continue
        r = mrio.finite_keys(mrio.read_json(f), f, ("z", "u", "u_theory"))
        hist = r.get("centre_history")
        fig, axes = plt.subplots(1, 2 if hist else 1, figsize=(8.0 if hist else 4.5, 3.2))
        ax = axes[0] if hist else axes
        ax.errorbar(r["z"], r["u"], yerr=r.get("u_err"), fmt="o", ms=4, label="SDPD")
        ax.plot(r["z"], r["u_theory"], "-", label=f"theory, eta = {r['params']['eta']:g}")
        ax.set_xlabel("z")
        ax.set_ylabel("u_x")
        if hist:  # is the flow steady? the middle quarter's mean velocity over the run
            t, uc = np.array(hist).T
            axes[1].plot(t, uc, "-", lw=1)
            axes[1].axhline(max(r["u_theory"]), color="k", ls="--", lw=0.8, label="theory, u_max")
            if "n_avg" in r:
                t0 = t[-1] * (1 - r["n_avg"] / r["n_steps"])
                axes[1].axvspan(t0, t[-1], alpha=0.15, label="averaged")
            axes[1].set_xlabel("t")
            axes[1].set_ylabel("mean u_x, middle quarter")
            axes[1].legend(fontsize=7)
        extra = f"eta ratio {r['ratio']:.3f}" if "ratio" in r else ""
        if "max_rel_dev" in r:
            extra = f"max dev {100 * r['max_rel_dev']:.1f}% of u_max"
        ax.set_title(f"{name} ({r['n_particles']} particles) {extra}", fontsize=8)
        ax.legend(fontsize=7)
        _save(fig, out / f"{name}.png")
    f = out / "resolution.json"
    if f.exists():
        scan = mrio.finite_rows(mrio.entry(mrio.read_json(f), f, "scan"), f, ("eta_measured",))
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        x = np.arange(len(scan))
        parts = [r["eta_parts"] for r in scan]
        visc = np.array([q["dissipative"] + q["rotational"] for q in parts])
        cons = np.array([q["conservative"] for q in parts])
        ax.bar(x, visc, 0.6, label="dissipative + rotational (Eq. A2)")
        ax.bar(x, cons, 0.6, bottom=visc, label="conservative (pressure)")
        ax.plot(x, [r["eta_measured"] for r in scan], "kD", ms=5, label="from the wall forces")
        ax.axhline(scan[0]["eta_input"], color="k", lw=0.8, ls="--", label="input eta")
        ax.set_xticks(x, [f"d0 = {r['d0']:g}" for r in scan])
        ax.set_ylabel("shear viscosity (Couette)")
        ax.legend(fontsize=7, loc="upper right")
        _save(fig, out / "resolution.png")
    f = out / "shear_rate.json"
    if f.exists():
        res = mrio.read_json(f)
        scan = mrio.entry(res, f, "scan")
        mrio.finite_rows(scan, f, ("max_shear_rate", "eta_measured"))
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        ax.errorbar([r["max_shear_rate"] for r in scan], [r["eta_measured"] for r in scan],
                    yerr=[r["eta_err"] for r in scan], fmt="o-", ms=4,
                    label="reverse Poiseuille")  # fmt: skip
        ax.axhline(scan[0]["eta_input"], color="k", lw=0.8, ls="--", label="input eta")
        ax.set_xscale("log")
        rates = [r["max_shear_rate"] for r in scan]
        ax.set_xticks(rates, [f"{x:.2f}" for x in rates])
        ax.minorticks_off()
        ax.set_xlabel("largest shear rate rho g L / (4 eta)")
        ax.set_ylabel("shear viscosity")
        ax.set_title(f"d0 = {res['params']['d0']:g}, k_B T = {res['params']['kbt']:g}", fontsize=8)
        ax.legend(fontsize=7)
        _save(fig, out / "shear_rate.png")
    f = out / "sound.json"
    if f.exists():
        r = mrio.finite_keys(mrio.read_json(f), f, ("t", "a", "fit", "c_measured", "ratio"))
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        ax.plot(r["t"], r["a"], ".", ms=3, label="mode amplitude")
        ax.plot(r["t"], r["fit"], "-", lw=1, label=f"fit: c = {r['c_measured']:.2f}")
        ax.set_xlabel("t")
        ax.set_title(f"sound: c/c_theory = {r['ratio']:.3f}", fontsize=8)
        ax.legend(fontsize=7)
        _save(fig, out / "sound.png")


def main(args: Args) -> None:
    if not args.plot_only:
        compute(args)
    plot(args)


def parse(argv: list[str] | None = None) -> Args:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=Args.out)
    ap.add_argument("--only", nargs="+", default=list(ALL), choices=ALL)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--d0", type=float, default=Args.d0)
    ap.add_argument(
        "--kbt",
        type=float,
        default=None,
        help="k_B T of the three flows and the resolution scan (default Table IV)",
    )
    ap.add_argument("--wall-rule", default=Args.wall_rule, choices=("mirror", "extrapolated"),
                    help="no-slip rule of the wall flows")  # fmt: skip
    ap.add_argument("--n-avg", type=int, default=None,
                    help="averaging steps of the three flows (default 1500 / 1000)")  # fmt: skip
    ap.add_argument("--checkpoint-every", type=int, default=0,
                    help="steps between wall-flow checkpoints; rerun to resume")  # fmt: skip
    ap.add_argument("--melt-steps", type=int, default=0,
                    help="steps at k_B T = 1 melting the flows' starting lattice")  # fmt: skip
    ap.add_argument("--drive", type=float, default=Args.drive,
                    help="factor on the flows' and scans' driving (thermal fluids)")  # fmt: skip
    ap.add_argument("--reflection", default=Args.reflection, choices=ReflectingWalls.MODES,
                    help="how the wall planes turn back fluid particles")  # fmt: skip
    a = ap.parse_args(argv)
    if not a.d0 > 0:
        ap.error(f"--d0 must be > 0, got {a.d0}")
    if a.kbt is not None and not a.kbt > 0:
        ap.error(f"--kbt must be > 0, got {a.kbt}")
    if a.n_avg is not None and a.n_avg < 20:
        ap.error(f"--n-avg must be >= 20 steps (two profile samples, one every 10), got {a.n_avg}")
    if a.checkpoint_every < 0:
        ap.error(f"--checkpoint-every must be >= 0 steps, got {a.checkpoint_every}")
    if not (np.isfinite(a.drive) and a.drive > 0):
        ap.error(f"--drive must be a finite number > 0, got {a.drive}")
    if a.melt_steps < 0:
        ap.error(f"--melt-steps must be >= 0 steps, got {a.melt_steps}")
    return Args(out=a.out, only=a.only, smoke=a.smoke, plot_only=a.plot_only, seed=a.seed, d0=a.d0,
                kbt=a.kbt, n_avg=a.n_avg, wall_rule=a.wall_rule,
                checkpoint_every=a.checkpoint_every, melt_steps=a.melt_steps,
                reflection=a.reflection, drive=a.drive)  # fmt: skip


if __name__ == "__main__":
    main(parse(sys.argv[1:]))
