"""The gait map (`microrobot-sdpd gait-map`) and the SDPD robot pair forces of the bead model."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import microrobot_env  # noqa: F401  (registers the env)
from microrobot_env import io as mrio
from microrobot_env.gait_table import gaits_from_table
from microrobot_experiments import commands
from microrobot_experiments.core import cli
from microrobot_experiments.sdpd_jobs import gait_map
from sdpd.stokesian import swim
from sdpd.stokesian.pair_forces import RobotPairForces, initial_densities
from sdpd.swim_presets import PRESETS


def test_gait_map_smoke_resumes_and_its_rows_build_an_env(tmp_path) -> None:
    argv = ["--smoke", "--runs-dir", str(tmp_path), "--no-progress"]
    assert commands.sdpd(["gait-map", *argv]) == 0
    folder = tmp_path / "gait_map_smoke"
    rows = mrio.read_csv(folder / "gait_map.csv")
    assert {r["variant"] for r in rows} == {"baseline", "mirror"}
    assert (folder / "gait_map.png").stat().st_size > 0
    # the mirror image: same speed and curvature, opposite torsion (to round-off)
    by = {(r["variant"], float(r["omega"])): r for r in rows}
    for w in (3.0, 4.0):
        b, m = by[("baseline", w)], by[("mirror", w)]
        assert float(m["v"]) == pytest.approx(float(b["v"]), rel=1e-9)
        assert float(m["kappa"]) == pytest.approx(float(b["kappa"]), rel=1e-8)
        assert float(m["tau"]) == pytest.approx(-float(b["tau"]), rel=1e-8)
    # a rerun finds every run finished (resumable) and reproduces the rows
    assert commands.sdpd(["gait-map", *argv, "--assemble-only"]) == 0
    assert mrio.read_csv(folder / "gait_map.csv") == rows
    gaits = gaits_from_table(folder / "mirror" / "gait_table.json", omegas=(3.0, 4.0))
    env = gym.make("MicroRobotChemotaxis-v0", gaits=gaits)
    env.reset(seed=0)
    env.close()


def test_gait_map_user_robot_and_bad_input(tmp_path) -> None:
    args = cli.parse_args(gait_map.Args, ["--robot", "b1=0.03", "b2=0.06"])
    v = gait_map._variants(args)
    assert list(v) == ["user"] and v["user"].robot == {"b1": 0.03, "b2": 0.06}
    code = cli.run(gait_map.main, gait_map.Args, ["--robot", "b9=1", "--runs-dir", str(tmp_path)])
    assert code == 2
    code = cli.run(gait_map.main, gait_map.Args, ["--variants", "nope"])
    assert code == 2


def test_robot_pair_forces_match_the_sdpd_densities_and_conserve_momentum() -> None:
    sp = PRESETS["smoke"]
    p = swim.PRESETS["smoke"].with_(head_spacing=sp.d0 ** (-1 / 3), filament_spacing=1.2)
    robot = swim.build_bead_robot(p, 3.0)
    d_fluid, d_total, fluid = initial_densities(sp, 3.0)
    pf = RobotPairForces(robot.positions, d_fluid, fluid)
    f = np.zeros_like(robot.positions)
    pf.compute(robot.positions, f)
    # at the start the densities are the SDPD system's (fluid part + the robot's own part)
    assert np.abs(pf.density - d_total).max() < 1e-9 * d_total.max()
    assert np.abs(f.sum(axis=0)).max() < 1e-9 * np.abs(f).max()  # pair forces: Newton's third law
    assert np.abs(f).max() > 10.0  # and not small: the SDPD robot is under internal pressure


def test_xcheck_sdpd_rows_are_the_shipped_cpu_table() -> None:
    from microrobot_experiments.sdpd_jobs import gait_xcheck

    rows = [r for r in gait_xcheck.sdpd_rows() if r["case"] == "sdpd_cpu"]
    assert [r["omega"] for r in rows] == [0.6, 0.8, 1.0, 1.2]
    assert {r["model"] for r in rows} == {"sdpd"} and {r["box"] for r in rows} == {"17x12x10"}
    code = cli.run(gait_xcheck.main, gait_xcheck.Args, ["--cases", "nope"])
    assert code == 2


def test_xcheck_keeps_the_rows_of_cases_not_run_now(tmp_path) -> None:
    """Running one Stokesian case (or assembling without the run folders) keeps the table's
    other rows; a fresh row replaces the old one of its (case, omega)."""
    from microrobot_env import io as mrio
    from microrobot_experiments.sdpd_jobs import gait_xcheck

    path = tmp_path / "xcheck.csv"
    old = [{"model": "sdpd", "case": "sdpd_cpu", "omega": 1.2, "v": 9.0},
           {"model": "stokes_periodic", "case": "periodic", "omega": 1.2, "v": 1.0},
           {"model": "stokes_free", "case": "free", "omega": 0.6, "v": 2.0},
           {"model": "stokes_free", "case": "free", "omega": 1.2, "v": 3.0},
           {"model": "stokes_free", "case": "gone_case", "omega": 1.2, "v": 4.0}]  # fmt: skip
    mrio.write_csv(path, old)
    fresh = [{"model": "stokes_free", "case": "free", "omega": 1.2, "v": 5.0}]
    rows = gait_xcheck.with_kept_rows(str(path), fresh)
    assert [(r["case"], float(r["omega"]), float(r["v"])) for r in rows] == [
        ("free", 0.6, 2.0), ("free", 1.2, 5.0), ("periodic", 1.2, 1.0)]  # fmt: skip
    assert gait_xcheck.with_kept_rows(str(tmp_path / "none.csv"), fresh) == fresh


def test_drag_table_records_each_runs_length_and_keeps_rows_of_runs_gone(tmp_path) -> None:
    """A drag run's row carries its simulated time (t_run), its felt viscosity and matched
    radius from its own box; a case whose run folder is gone keeps the table's row, with the
    default 6 time units where the table predates the column."""
    from microrobot_experiments.sdpd_jobs import gait_xcheck
    from sdpd.stokesian import bodies

    old = tmp_path / "drag.csv"
    mrio.write_csv(old, [{"model": "sdpd", "case": "cpu", "pull": "normal", "box": "17x12x10",
                          "d0": 12.0, "force": 1840.0, "xi": 822.5, "xi_se": 17.5,
                          "eta_felt": 84.7, "radius_matched": 0.1665}])  # fmt: skip
    box = [25.5, 18.0, 15.0]
    (tmp_path / "x").mkdir()
    mrio.write_json(tmp_path / "x" / "sdpd_drag_cpu_box1.5_t20.json",
                    {"box": box, "d0": 12.0, "F_r": 1840.0, "t": [0.05, 10.0, 20.0],
                     "xi": 600.0, "xi_err": 5.0})  # fmt: skip
    args = gait_xcheck.Args(runs_dir=str(tmp_path), name="x", drag_out=str(old))
    rows = {(r["model"], r["case"]): r for r in gait_xcheck.drag_rows(args)}
    kept, fresh = rows[("sdpd", "cpu")], rows[("sdpd", "cpu_box1.5_t20")]
    assert float(kept["xi"]) == 822.5 and kept["t_run"] == 6.0
    assert fresh["t_run"] == 20.0 and fresh["box"] == "25.5x18x15"
    xi_p = float(rows[("stokes_periodic", "cpu_box1.5_t20")]["xi"])
    p = swim.PRESETS["sdpd_cpu"]
    xi = bodies.flagellum_drag(p.robot_params(1.0), p.radius, box=tuple(box))["xi_y_free"]
    assert xi_p == pytest.approx(xi) and xi_p == float(f"{xi:.10g}")  # no BLAS churn
    assert fresh["eta_felt"] == pytest.approx(100.0 * 600.0 / xi_p)
    assert ("sdpd", "cpu_t20") not in rows  # neither run nor in the table: no row


def test_drag_matched_radii_are_those_of_the_committed_sdpd_drags() -> None:
    """The bead radii of the cases periodic_a_sdpd_* are the radii at which the periodic bead
    model has the SDPD drags of results/gait_xcheck_drag.csv (normal and axial, `cpu` box; the
    normal one also from the 20-unit pull), and radius_for_drag inverts flagellum_drag."""
    from microrobot_experiments.sdpd_jobs import gait_xcheck
    from sdpd.stokesian import bodies

    rows = {(r["model"], r["case"]): r for r in mrio.read_csv(
        gait_xcheck.REPO / "results" / "gait_xcheck_drag.csv")}  # fmt: skip
    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)
    matched = [("normal", "cpu", gait_xcheck.SDPD_DRAG_RADIUS),
               ("axial", "cpu_axial", gait_xcheck.SDPD_DRAG_RADIUS),
               ("normal", "cpu_t20", gait_xcheck.SDPD_STEADY_DRAG_RADIUS)]  # fmt: skip
    for pull, case, radii in matched:
        row = rows[("sdpd", case)]
        assert row["pull"] == pull
        a = bodies.radius_for_drag(params, float(row["xi"]), pull, gait_xcheck.CPU_BOX)
        assert a == pytest.approx(float(row["radius_matched"]), abs=1e-6)
        assert radii[pull] == pytest.approx(a, abs=5e-5)
        xi = bodies.flagellum_drag(params, 0.2, box=gait_xcheck.CPU_BOX)
        xi = xi["xi_y_free" if pull == "normal" else "xi_par"]
        assert bodies.radius_for_drag(params, xi, pull, gait_xcheck.CPU_BOX) == pytest.approx(
            0.2, abs=1e-5
        )
    row = rows[("sdpd", "cpu_box1.5_t20")]
    a = bodies.radius_for_drag(params, float(row["xi"]), "normal", (25.5, 18.0, 15.0))
    assert a == pytest.approx(float(row["radius_matched"]), abs=1e-6)
    assert gait_xcheck.SDPD_STEADY_DRAG_RADIUS["normal_box1.5"] == pytest.approx(a, abs=5e-5)
    with pytest.raises(ValueError, match="xi=50.0"):
        bodies.radius_for_drag(params, 50.0, "axial", gait_xcheck.CPU_BOX)
    with pytest.raises(ValueError, match="pull='sideways'"):
        bodies.radius_for_drag(params, 500.0, "sideways")


def test_pulled_drag_refuses_an_unknown_pull_before_building_the_fluid() -> None:
    from sdpd.drag import pulled_drag

    with pytest.raises(ValueError, match="pull='up'"):
        pulled_drag("smoke", "up")
    with pytest.raises(ValueError, match="preset='huge'"):  # not a KeyError
        pulled_drag("huge")


def test_pulled_drag_shells_show_the_fluid_dragged_along_near_the_body() -> None:
    """shells: the fluid next to the pulled flagellum moves with it, the fluid farther out with
    the bulk (smoke preset, both pulls); bad shells are refused before any work."""
    from sdpd.drag import pulled_drag

    edges = (0.0, 0.3, 0.6, 1.0, 2.0, 4.0)
    for pull in ("normal", "axial"):
        r = pulled_drag("smoke", pull, force_total=552.0, t_run=0.4, progress=False,
                        shells=edges)  # fmt: skip
        frac, count = r["shell_fraction"], r["shell_count"]
        assert r["shells"] == list(edges) and len(frac) == len(count) == len(edges) - 1
        assert count[1] > 50 and count[3] > 500  # fluid starts about 0.3 from the body
        assert frac[1] > 0.5 and frac[1] > frac[3] + 0.4  # measured 0.90 / 0.65 vs -0.08 / -0.02
    with pytest.raises(ValueError, match=r"shells=\[1.0, 0.5\]"):
        pulled_drag("smoke", shells=(1.0, 0.5))


def test_radius_and_eta_recover_the_bead_model_that_made_both_drags() -> None:
    """radius_and_eta_for_drags inverts flagellum_drag's (xi_y_free, xi_par) pair: beads of 0.3
    at eta = 150 in the `cpu` box come back as (0.3, 150); a ratio that no bead radius gives
    (the lattice SDPD fluid's 2.14) is refused with the range the model spans."""
    from microrobot_experiments.sdpd_jobs import gait_xcheck
    from sdpd.stokesian import bodies

    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)
    d = bodies.flagellum_drag(params, 0.3, 150.0, box=gait_xcheck.CPU_BOX)
    a, eta = bodies.radius_and_eta_for_drags(params, d["xi_y_free"], d["xi_par"],
                                             gait_xcheck.CPU_BOX)  # fmt: skip
    assert a == pytest.approx(0.3, abs=1e-5) and eta == pytest.approx(150.0, rel=1e-5)
    refused = r"xi_perp / xi_par = 2\.139 lies outside 1\.071\.\.1\.945"
    with pytest.raises(ValueError, match=refused):
        bodies.radius_and_eta_for_drags(params, 909.2, 425.1, gait_xcheck.CPU_BOX)
    with pytest.raises(ValueError, match="xi_par=-1"):
        bodies.radius_and_eta_for_drags(params, 909.2, -1.0)


def test_a_melted_pull_records_the_fluids_lattice_order_and_refuses_a_bad_melt() -> None:
    """pulled_drag(melt_steps=N): the fluid melts first (layer order from the lattice's ~1 down),
    the flagellum held by its bonds, then the pull; a bad melt is refused before any work."""
    from sdpd.drag import pulled_drag

    res = pulled_drag("smoke", force_total=552.0, t_run=0.4, progress=False, melt_steps=600)
    order = res["layer_order"]
    assert order["start"] > 0.9 and order["melted"] < 0.5 * order["start"]
    assert res["melt_steps"] == 600 and res["melt_kbt"] == 1.0 and math.isfinite(res["v"])
    assert pulled_drag("smoke", t_run=0.4, progress=False)["melt_kbt"] is None
    with pytest.raises(ValueError, match=r"t_run=0.02 gives 0 samples"):
        pulled_drag("smoke", t_run=0.02)
    with pytest.raises(ValueError, match="melt_steps must be an int >= 0, got -3"):
        pulled_drag("smoke", melt_steps=-3)


def test_the_melted_fluids_bead_fit_is_that_of_the_committed_drags() -> None:
    """SDPD_MELTED_DRAG_FIT is radius_and_eta_for_drags of the melted fluid's two steady drags in
    results/gait_xcheck_drag.csv, and the cases periodic_*melt_fit run with it."""
    from microrobot_experiments.sdpd_jobs import gait_xcheck
    from sdpd.stokesian import bodies

    rows = {(r["model"], r["case"]): r for r in mrio.read_csv(
        gait_xcheck.REPO / "results" / "gait_xcheck_drag.csv")}  # fmt: skip
    normal, axial = rows[("sdpd", "cpu_melt5000_t20")], rows[("sdpd", "cpu_axial_melt5000_t20")]
    assert (normal["pull"], axial["pull"]) == ("normal", "axial")
    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)
    a, eta = bodies.radius_and_eta_for_drags(params, float(normal["xi"]), float(axial["xi"]),
                                             gait_xcheck.CPU_BOX)  # fmt: skip
    fit = gait_xcheck.SDPD_MELTED_DRAG_FIT
    assert fit["radius"] == pytest.approx(a, abs=5e-5) and fit["eta"] == pytest.approx(
        eta, abs=5e-3
    )
    for case in ("periodic_melt_fit", "periodic_box1.5_melt_fit"):
        changes = gait_xcheck.CASES[case][1]
        assert changes["radius"] == fit["radius"] and changes["eta"] == fit["eta"]


def test_the_whole_robot_pull_pulls_head_and_straight_flagellum() -> None:
    """head=True: the SDPD drag test pulls every particle of the robot, head and unactuated
    flagellum, which moves along the pull, and the bead model's rigid drag of the same straight
    robot is that of all its beads, more than the flagellum's alone; radius_for_drag inverts it."""
    from microrobot_experiments.sdpd_jobs import gait_xcheck
    from sdpd import swim as sdpd_swim
    from sdpd.drag import pulled_drag
    from sdpd.robot import build_robot
    from sdpd.stokesian import bodies

    pre = PRESETS["smoke"]
    whole = sdpd_swim.build_system(pre, pre.schedule(1.0), straight=True).robot
    flagellum = sdpd_swim.build_system(pre, pre.schedule(1.0), head=False).robot
    res = pulled_drag("smoke", "axial", force_total=552.0, t_run=0.4, progress=False, head=True)
    assert res["head"] and res["n_pulled"] == whole.n_particles > flagellum.n_particles
    assert math.isfinite(res["v"]) and res["v"] > 0  # moves along the pull
    assert whole.params.amplitude == whole.params.b1 == whole.params.b2 == 0.0

    params = swim.PRESETS["sdpd_cpu"].robot_params(1.0)
    straight = build_robot(params.with_(amplitude=0.0, b1=0.0, b2=0.0))
    L = params.n_segments * params.l_b
    R = bodies.rigid_resistance(straight.positions, 0.2, 100.0, box=gait_xcheck.CPU_BOX)
    d = bodies.flagellum_drag(params, 0.2, box=gait_xcheck.CPU_BOX, head=True)
    alone = bodies.flagellum_drag(params, 0.2, box=gait_xcheck.CPU_BOX)
    assert d["xi_par"] == pytest.approx(R[0, 0] / L, rel=1e-12)
    assert d["xi_par"] > 1.2 * alone["xi_par"] and d["xi_y_free"] > 1.1 * alone["xi_y_free"]
    a = bodies.radius_for_drag(params, d["xi_par"], "axial", gait_xcheck.CPU_BOX, head=True)
    assert a == pytest.approx(0.2, abs=1e-5)
