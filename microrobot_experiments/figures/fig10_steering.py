"""Fig. 10: steering step DeltaA (Eq. 19) over (tau_1/kappa_1, tau_2/kappa_2), cases II-IV marked.

    microrobot-figure fig10_steering              # writes runs/fig10/
    microrobot-figure fig10_steering --plot-only  # redraws from runs/fig10/

Compute: ``DeltaA = acos(h(tau_1/kappa_1) . h(tau_2/kappa_2))`` on a grid (``deltaA.csv``: ratio_1,
ratio_2, DeltaA in degrees) and at the paper's cases (``cases.json``). Plot: ``fig10.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from microrobot_env import CASES, Gait, steering_step
from microrobot_env import io as mrio
from microrobot_env.io import write_csv, write_json
from microrobot_experiments.core import cli
from microrobot_experiments.figures import plotting


@dataclass
class Args:
    """Fig. 10: steering step contour."""

    out: str = "runs/fig10"
    """output folder"""
    ratio_max: float = 2.0
    """the grid spans tau/kappa in [-ratio_max, ratio_max] for both gaits"""
    n_grid: int = 201
    """grid points per axis"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny grid for tests"""


def delta_a_grid(ratios: np.ndarray) -> np.ndarray:
    """DeltaA (degrees) for every pair of helix angles atan(ratio): (n, n), index [i2, i1]."""
    # h(theta0) in the (t, b) plane: theta0 >= 0: (sin, cos); theta0 < 0: -(sin, cos) (Eq. 18)
    th = np.arctan(ratios)
    sgn = np.where(th >= 0, 1.0, -1.0)
    h = sgn[:, None] * np.stack([np.sin(th), np.cos(th)], axis=1)
    cos = np.clip(h @ h.T, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def compute(args: Args) -> None:
    out = Path(args.out)
    ratios = np.linspace(-args.ratio_max, args.ratio_max, args.n_grid)
    grid = delta_a_grid(ratios)
    rows = ((r1, r2, grid[j, i]) for j, r2 in enumerate(ratios) for i, r1 in enumerate(ratios))
    write_csv(out / "deltaA.csv", rows, ["tau1_over_kappa1", "tau2_over_kappa2", "deltaA_deg"])
    cases = {
        name: {
            "ratio_1": g1.tau / g1.kappa,
            "ratio_2": g2.tau / g2.kappa,
            "deltaA_deg": steering_step(g1, g2),
        }
        for name, (g1, g2) in CASES.items()
        if name != "I"
    }
    # the grid formula and the env's helper agree
    assert math.isclose(
        delta_a_grid(np.array([cases["IV"]["ratio_1"], cases["IV"]["ratio_2"]]))[0, 1],
        steering_step(Gait(1, 1, cases["IV"]["ratio_1"]), Gait(1, 1, cases["IV"]["ratio_2"])),
        abs_tol=1e-9,
    )
    write_json(out / "cases.json", cases)


def plot(args: Args) -> Path:
    plt = plotting.setup_matplotlib()
    out = Path(args.out)
    table = out / "deltaA.csv"
    try:
        data = np.loadtxt(table, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as err:
        raise mrio.unreadable(table, f"not a table of numbers: {err}", mrio.REMEDY) from None
    data = mrio.finite(data, table, "its values")
    n = int(round(math.sqrt(len(data))))
    r1 = data[:, 0].reshape(n, n)
    r2 = data[:, 1].reshape(n, n)
    da = data[:, 2].reshape(n, n)
    cases = mrio.read_json(out / "cases.json")
    fig, ax = plt.subplots(figsize=(4.6, 3.8))
    cs = ax.contourf(r1, r2, da, levels=np.linspace(0, 180, 19), cmap="viridis")
    fig.colorbar(cs, ax=ax, label=r"$\Delta A$ (deg)")
    for name, c in cases.items():
        ax.plot(c["ratio_1"], c["ratio_2"], "o", color="w", mec="k")
        ax.annotate(
            f"{name}: {c['deltaA_deg']:.2f}°",
            (c["ratio_1"], c["ratio_2"]),
            textcoords="offset points",
            color="w",
            fontsize=8,
            xytext=(-70 if c["ratio_1"] > 0.5 * args.ratio_max else 5, 6),
        )
    ax.set_xlabel(r"$\tau_1/\kappa_1$")
    ax.set_ylabel(r"$\tau_2/\kappa_2$")
    ax.set_title("Steering step (Eq. 19)")
    path = out / "fig10.png"
    fig.tight_layout()
    plotting.save_figure(fig, path)
    plt.close(fig)
    return path


def main(args: Args) -> Path:
    if args.smoke:
        args.n_grid = 21
    if not args.plot_only:
        compute(args)
    path = plot(args)
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
