"""The bead-model fit to an SDPD gait table (`microrobot-sdpd gait-fit`)."""

from __future__ import annotations

import math

import pytest

from microrobot_env import io as mrio
from microrobot_experiments import commands
from microrobot_experiments.core import cli
from microrobot_experiments.sdpd_jobs import gait_fit
from sdpd.gait_table import GaitRow, read_gait_table


def test_the_smoke_fit_finds_the_point_that_made_its_target_and_resumes(tmp_path) -> None:
    argv = ["--smoke", "--runs-dir", str(tmp_path), "--no-progress"]
    assert commands.sdpd(["gait-fit", *argv]) == 0
    folder = tmp_path / "gait_fit_smoke"
    grid = mrio.read_csv(folder / "gait_fit_grid.csv")
    target = read_gait_table(folder / "target.json")
    assert "radius 0.08, eta 100" in target.meta["what"]
    assert len(grid) == 4  # 2 radii x 2 viscosities, each at both frequencies
    best = grid[0]
    # the same model, protocol and frequencies: the target point fits to round-off, the others not
    assert (float(best["radius"]), float(best["eta"])) == (0.08, 100.0)
    assert float(best["rms"]) < 1e-12 and best["agrees"] == "True"
    assert all(float(p["rms"]) > 0.05 for p in grid[1:])
    assert [float(p["rms"]) for p in grid] == sorted(float(p["rms"]) for p in grid)
    rows = mrio.read_csv(folder / "gait_fit.csv")
    assert len(rows) == 8 and {r["variant"] for r in rows} >= {"a0.08_eta100", "a0.12_eta50"}
    assert (folder / "gait_fit.png").stat().st_size > 0
    # every run finished: assembling again (no new runs) gives the same grid
    assert commands.sdpd(["gait-fit", *argv, "--assemble-only"]) == 0
    assert mrio.read_csv(folder / "gait_fit_grid.csv") == grid


def _row(tau: float, tau_err: float) -> GaitRow:
    return GaitRow(omega=1.0, v=0.01, kappa=0.5, tau=tau, v_err=1e-4, kappa_err=0.01,
                   tau_err=tau_err, n_beats=5, t_start=40.0)  # fmt: skip


def test_misfit_relative_errors_and_torsion_signs() -> None:
    stokes = {"v": 0.0125, "kappa": 0.4, "tau": -0.1}
    m = gait_fit.misfit(stokes, _row(tau=0.2, tau_err=0.01))
    assert m["e_v"] == pytest.approx(0.25) and m["e_kappa"] == pytest.approx(-0.2)
    assert m["tau_sign_match"] is False  # SDPD right-handed beyond its error, Stokes left
    assert m["tau_resolved"] is True
    inside = gait_fit.misfit(stokes, _row(tau=0.05, tau_err=0.03))  # SDPD says no sign
    assert inside["tau_sign_match"] is True and inside["tau_resolved"] is False
    assert gait_fit.misfit(stokes, _row(tau=-0.3, tau_err=0.01))["tau_sign_match"] is True
    assert gait_fit.misfit(stokes, _row(tau=-0.3, tau_err=math.nan))["tau_resolved"] is False


def test_fit_grid_keeps_only_complete_points_and_applies_the_goal() -> None:
    def run(a: float, eta: float, omega: float, ev: float, ek: float, sign: bool) -> dict:
        return {"radius": a, "eta": eta, "omega": omega, "e_v": ev, "e_kappa": ek,
                "tau_sign_match": sign, "tau_resolved": omega > 1.0, "ux": -1.0}  # fmt: skip

    rows = [run(0.1, 50, 0.6, 0.2, -0.1, True), run(0.1, 50, 1.2, -0.25, 0.1, True),
            run(0.2, 50, 0.6, 0.01, 0.01, True), run(0.2, 50, 1.2, 0.01, 0.01, False),
            run(0.3, 50, 0.6, 0.0, 0.0, True)]  # fmt: skip
    grid = gait_fit.fit_grid(rows, n_omegas=2)
    assert [(p["radius"], p["agrees"]) for p in grid] == [(0.2, False), (0.1, True)]
    assert grid[1]["rms"] == pytest.approx(math.sqrt((0.04 + 0.0625 + 0.01 + 0.01) / 4))
    assert grid[0]["tau_sign_matches"] == 1 and grid[1]["head_first"] == 2
    # of the resolved torsions (omega 1.2 here) radius 0.2 misses its one, 0.1 matches it
    assert (grid[0]["tau_resolved_matches"], grid[0]["tau_resolved"]) == (0, 1)
    assert (grid[1]["tau_resolved_matches"], grid[1]["tau_resolved"]) == (1, 1)


def test_bad_input_is_refused_before_any_run(tmp_path) -> None:
    runs = ["--runs-dir", str(tmp_path)]
    assert cli.run(gait_fit.main, gait_fit.Args, runs) == 2  # no table
    missing = str(tmp_path / "none.json")
    assert cli.run(gait_fit.main, gait_fit.Args, ["--table", missing, *runs]) == 2
    assert cli.run(gait_fit.main, gait_fit.Args, ["--smoke", "--etas", "-1", *runs]) == 2
    assert cli.run(gait_fit.main, gait_fit.Args, ["--smoke", "--omegas", "2.5", *runs]) == 2
    assert cli.run(gait_fit.main, gait_fit.Args, ["--smoke", "--slips", "-1", *runs]) == 2
    assert not any(tmp_path.iterdir())


def test_the_smoke_fit_with_an_axial_slip_finds_its_slipping_point(tmp_path) -> None:
    argv = ["--smoke", "--slips", "0.5", "0", "--runs-dir", str(tmp_path), "--no-progress"]
    assert commands.sdpd(["gait-fit", *argv]) == 0
    grid = mrio.read_csv(tmp_path / "gait_fit_smoke" / "gait_fit_grid.csv")
    best = grid[0]
    assert (float(best["radius"]), float(best["eta"]), float(best["slip"])) == (0.08, 100.0, 0.5)
    assert float(best["rms"]) < 1e-12 and len(grid) == 8  # 2 radii x 2 etas x 2 slips
    assert all(float(p["rms"]) > 1e-3 for p in grid[1:])
    rows = mrio.read_csv(tmp_path / "gait_fit_smoke" / "gait_fit.csv")
    assert {r["variant"] for r in rows} >= {"a0.08_eta100_slip0.5", "a0.08_eta100"}
    assert {float(r["slip"]) for r in rows} == {0.0, 0.5}
    assert (tmp_path / "gait_fit_smoke" / "gait_fit.png").stat().st_size > 0
