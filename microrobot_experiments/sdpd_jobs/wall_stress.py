"""Where a wall flow carries its shear stress: the stress across planes parallel to the walls,
split by force, and the layering of the fluid, from the checkpoint of a channel run.

Reads a `sdpd.validation.run_channel` checkpoint
(`microrobot-sdpd validate --checkpoint-every N`
writes `OUT/wall_poiseuille.checkpoint.npz`; a finished run's checkpoint holds its last state),
evaluates `sdpd.stress.plane_stress` with the run's own no-slip rule at heights z above each
wall (both walls folded together, signs made to match), and writes `<stem>.wall_stress.json`
and `.png` next to it: per height the conservative (pressure) share of the stress, the
dissipative and rotational parts, their sum over the force-balance stress rho g (H/2 - z)
(Poiseuille), the fluid's number density per 0.05 slab, and `systems.layer_order`, how much of the
starting lattice the middle half still holds.

    microrobot-sdpd wall-stress runs/sdpd_validate_d60/wall_poiseuille.checkpoint.npz
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sdpd import io, stress, systems, walls
from sdpd.files import write_json
from sdpd.state import FLUID

HEIGHTS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5)
"""Heights above the wall surfaces (length units, r_c = 1) of the planes."""


def analyse(path: Path, heights: tuple[float, ...] = HEIGHTS) -> dict[str, object]:
    st, params, meta = io.load_checkpoint(path)
    run = meta.get("metadata", {}).get("run_channel")
    if run is None:
        raise ValueError(f"{path} is not a checkpoint of sdpd.validation.run_channel")
    call = run["call"]
    gap, g = float(call["gap"]), float(call["g"])
    if min(heights) < 0:
        raise ValueError(f"heights must be >= 0, got {heights}")
    heights = tuple(h for h in heights if h < 0.5 * gap)  # planes in the lower half only
    rule = walls.no_slip_rule(call["no_slip"], call["wall_rule"], 0.0, gap, call["wall_ratio_max"])
    z = np.asarray(heights, dtype=np.float64)
    lo = stress.plane_stress(st, params, axis=2, planes=z, boundary=rule)
    hi = stress.plane_stress(st, params, axis=2, planes=gap - z, boundary=rule)
    # Poiseuille: sigma(z) = rho g (H/2 - z) at the lower wall, -sigma at the mirrored plane;
    # Couette: the same sigma at both walls
    sign = -1.0 if g else 1.0
    part = {k: 0.5 * (lo[k] + sign * hi[k]) for k in ("conservative", "dissipative", "rotational")}
    total = part["conservative"] + part["dissipative"] + part["rotational"]
    fluid = st.ptype == FLUID
    zf = np.minimum(st.pos[fluid, 2], gap - st.pos[fluid, 2])
    edges = np.arange(0.0, 1.0001, 0.05)
    counts, _ = np.histogram(zf, bins=edges)
    area = float(st.box[0] * st.box[1])
    out: dict[str, object] = {
        "checkpoint": str(path),
        "step": st.step,
        "call": call,
        "z": z.tolist(),
        **{k: v.tolist() for k, v in part.items()},
        "total": total.tolist(),
        "conservative_share": (part["conservative"] / total).tolist(),
        "density_z": (0.5 * (edges[1:] + edges[:-1])).tolist(),
        "density": (counts / (2 * area * 0.05 * params.d0)).tolist(),
        "layer_order": systems.layer_order(
            st, spacing=systems.lattice_spacing(gap, params.d0), lo=0.25 * gap, hi=0.75 * gap
        ),
    }
    if g:
        expect = params.rho0 * g * (0.5 * gap - z)
        out["force_balance"] = expect.tolist()
        out["total_over_balance"] = (total / expect).tolist()
    return out


def plot(res: dict[str, object], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    a.plot(res["z"], 100 * np.asarray(res["conservative_share"]), "o-", ms=4)
    a.set_xlabel("height above the wall")
    a.set_ylabel("conservative share of the shear stress (%)")
    a.set_title(f"layer order {res['layer_order']:.3f}", fontsize=8)
    b.step(res["density_z"], res["density"], where="mid")
    b.set_xlabel("height above the wall")
    b.set_ylabel("fluid number density / d0")
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("checkpoint", type=Path)
    a = ap.parse_args(argv)
    if not a.checkpoint.exists():
        ap.error(f"checkpoint {a.checkpoint} does not exist")
    res = analyse(a.checkpoint)
    stem = a.checkpoint.with_suffix("")
    stem = stem.with_suffix("") if stem.suffix == ".checkpoint" else stem
    js = stem.with_name(stem.name + ".wall_stress.json")
    write_json(js, res, indent=1)
    plot(res, js.with_suffix(".png"))
    for k, zk in enumerate(res["z"]):
        row = f"z {zk:5.2f}  conservative {100 * res['conservative_share'][k]:6.2f} %"
        if "total_over_balance" in res:
            row += f"  total / force balance {res['total_over_balance'][k]:.3f}"
        print(row)
    print(f"layer order (middle half): {res['layer_order']:.4f}; wrote {js}")


if __name__ == "__main__":
    main(sys.argv[1:])
