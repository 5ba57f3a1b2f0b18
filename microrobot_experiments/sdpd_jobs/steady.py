"""Is a swimming run steady? Its gait and its beat, window by window.

    microrobot-sdpd steady --runs runs/sdpd_gaits_cpu_bulk_rho10_beats20/omega_1.2
    microrobot-sdpd steady --runs RUN [RUN ...] --window 3 --out steady.csv

Each run is a folder with ``result.npz`` (an SDPD run of ``microrobot-sdpd gait-table`` or
``swim``, or a bead-model run of ``stokes-table`` / ``gait-xcheck``) or the file itself. Per
window of ``--window`` whole beats from t = 0 (:func:`sdpd.analysis.beat_windows`): the helix
(v, kappa, tau) of the window's mean body-frame twist and the first-harmonic amplitude of the
flagellum's beat, normal to its axis, at a quarter, half, three quarters of its length and at
its tip. A run past its start-up transient repeats the same row up to the beat-to-beat scatter;
a drifting speed or amplitude says that its gait table measured a transient (run it longer:
``--measure-beats``). ``--out`` writes every row as CSV, atomically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio

__all__ = ["COLUMNS", "FRACTIONS", "Args", "main", "rows_of"]

FRACTIONS = (0.25, 0.5, 0.75, 1.0)
"""Where along the flagellum (arc-length fraction from the junction) the amplitude is given."""
COLUMNS = ("run", "omega", "beats", "t0", "t1", "v", "kappa", "tau",
           *(f"amp_{f:g}" for f in FRACTIONS))  # fmt: skip


@dataclass
class Args:
    """Gait and beat amplitude of swimming runs, window by window: are they steady?"""

    runs: list[str] = field(default_factory=list)
    """run folders (with result.npz) or result.npz files"""
    window: int = 3
    """beats per window"""
    out: str = ""
    """also write the rows as CSV here (empty: print only)"""


def _result_file(run: str) -> Path:
    path = Path(run)
    path = path / "result.npz" if path.is_dir() else path
    if not path.is_file():
        raise FileNotFoundError(
            f"runs: {run!r} has no result.npz: give a run folder of microrobot-sdpd gait-table, "
            "swim, stokes-table or gait-xcheck (e.g. runs/sdpd_gaits_cpu_bulk/omega_1.2)"
        )
    return path


def rows_of(run: str, window: int) -> list[dict[str, Any]]:
    """The rows of one run: one per window of ``window`` beats."""
    from sdpd.swim import load_result

    res = load_result(_result_file(run))
    w = res.windows(window)
    m = w["amplitude"].shape[1]
    at = [min(m - 1, round(f * (m - 1))) for f in FRACTIONS]
    rows = []
    for k in range(w["v"].size):
        row: dict[str, Any] = {"run": run, "omega": res.meta["omega"],
                               "beats": f"{k * window}-{(k + 1) * window}"}  # fmt: skip
        row.update({c: float(w[c][k]) for c in ("t0", "t1", "v", "kappa", "tau")})
        row.update({f"amp_{f:g}": float(w["amplitude"][k, i])
                    for f, i in zip(FRACTIONS, at, strict=True)})  # fmt: skip
        rows.append(row)
    return rows


def main(args: Args) -> list[dict[str, Any]]:
    if not args.runs:
        raise ValueError("runs=[] is not allowed: give one or more run folders with --runs")
    if isinstance(args.window, bool) or args.window < 1:
        raise ValueError(f"window={args.window!r} is not allowed: give a whole number >= 1")
    files = [_result_file(r) for r in args.runs]  # every run checked before any work
    rows = []
    for run, _ in zip(args.runs, files, strict=True):
        mine = rows_of(run, args.window)
        print(f"{run} (omega {mine[0]['omega']:g}, {args.window} beats per window)")
        print(f"  {'beats':>7} {'v':>8} {'kappa':>7} {'tau':>7}  amplitude at "
              + " ".join(f"{f:g}" for f in FRACTIONS) + " of the flagellum")  # fmt: skip
        for r in mine:
            amps = " ".join(f"{r[f'amp_{f:g}']:5.3f}" for f in FRACTIONS)
            print(f"  {r['beats']:>7} {r['v']:8.5f} {r['kappa']:7.3f} {r['tau']:+7.3f}  {amps}")
        rows += mine
    if args.out:
        mrio.write_csv(args.out, [[r[c] for c in COLUMNS] for r in rows], COLUMNS)
        print(f"wrote {args.out}")
    return rows
