"""SDPD runs of the solver cross-check (docs/stokesian.md, "Cross-check"): the normal drag of
the straight flagellum (the Appendix's test, `sdpd.drag.normal_drag`) in the `cpu` box, in a box
1.5 times as large and at a finer fluid spacing, for comparison with the periodic Stokesian
mobility of the same beads in the same box.

    NUMBA_NUM_THREADS=1 nohup python -m microrobot_experiments.sdpd_jobs.gait_xcheck_sdpd \
        > sdpd.log 2>&1 &

One JSON per case in ``runs/gait_xcheck/sdpd_drag_<case>.json``, written atomically when the
case ends; a rerun skips the cases that are done (resumable per case). ``--smoke`` runs the
`smoke` preset for seconds.
"""

from __future__ import annotations

import json
import os
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path

from microrobot_env import io as mrio
from microrobot_experiments.core import cli
from sdpd.cost import estimate
from sdpd.drag import normal_drag
from sdpd.swim_presets import PRESETS, SwimPreset, with_

__all__ = ["DRAG_CASES", "drag_preset", "main"]

DRAG_CASES: dict[str, dict[str, object]] = {
    "cpu": {},
    "cpu_box1.5": {"box_scale": 1.5},
    "cpu_d0_24": {"d0": 24.0},
    "cpu_force0.25": {"force_scale": 0.25},
}
"""Cases of the SDPD drag test: the `cpu` preset, its box scaled by box_scale, its resolution
d0 changed, or the pulling force scaled by force_scale (linearity: inertia)."""


def drag_preset(case: str, smoke: bool = False) -> SwimPreset:
    """The swimming preset whose fluid a drag case uses."""
    if case not in DRAG_CASES:
        raise ValueError(f"case={case!r}: choose one of {sorted(DRAG_CASES)}")
    base = PRESETS["smoke" if smoke else "cpu"]
    spec = DRAG_CASES[case]
    s = float(spec.get("box_scale", 1.0))  # type: ignore[arg-type]
    box = tuple(s * b for b in base.box)
    return with_(base, box=box, d0=float(spec.get("d0", base.d0)))  # type: ignore[arg-type]


@dataclass
class Args:
    """SDPD normal-drag runs of the solver cross-check (one at a time, resumable per case)."""

    out: str = "runs/gait_xcheck"
    """output folder"""
    cases: list[str] = field(default_factory=lambda: list(DRAG_CASES))
    """drag cases to run, in order"""
    t_run: float = 6.0
    """simulated time per drag run (mean over its second half)"""
    force: float = 1840.0
    """total pulling force F_r (Appendix: 1840)"""
    smoke: bool = False
    """seconds-long check on the smoke preset"""
    progress: bool = True
    """show progress bars"""


def main(args: Args) -> int:
    for case in args.cases:
        if case not in DRAG_CASES:
            raise ValueError(f"--cases: {case!r} is not one of {sorted(DRAG_CASES)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_run, force = (0.2, 552.0) if args.smoke else (args.t_run, args.force)
    for case in args.cases:
        path = out / f"sdpd_drag_{case}{'_smoke' if args.smoke else ''}.json"
        if path.exists():
            print(f"{case}: done ({path})", flush=True)
            continue
        preset = drag_preset(case, args.smoke)
        f_case = force * float(DRAG_CASES[case].get("force_scale", 1.0))  # type: ignore[arg-type]
        cost = estimate(preset.n_particles(), round(t_run / preset.dt_pref))
        print(f"{case}: box {preset.box}, d0 {preset.d0}: {cost}", flush=True)
        wall0, cpu0 = time.time(), resource.getrusage(resource.RUSAGE_SELF).ru_utime
        res = normal_drag(preset, force_total=f_case, t_run=t_run, progress=args.progress)
        res.update(case=case, wall_seconds=time.time() - wall0,
                   cpu_seconds=resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu0,
                   numba_threads=os.environ.get("NUMBA_NUM_THREADS", ""))  # fmt: skip
        mrio.write_json(path, res)
        keys = ("case", "v", "v_err", "xi_perp", "xi_perp_err", "wall_seconds", "cpu_seconds")
        print(json.dumps({k: res[k] for k in keys}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, Args))
