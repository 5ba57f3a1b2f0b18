"""The held robot (`sdpd.hold.Hold`, `StokesPreset(held=True)`): its centre of mass stays put,
momentum is conserved, the recorded impulse is the time integral of the fluid's force on it, a
held run resumes to the same numbers, and in the bead model the stall thrust over the drag gives
the free speed."""

from __future__ import annotations

import numpy as np
import pytest

from microrobot_experiments.core import cli
from microrobot_experiments.sdpd_jobs import thrust
from sdpd import Simulation, swim
from sdpd.stokesian import bodies, rpy
from sdpd.stokesian import swim as stokes_swim
from sdpd.swim_presets import with_

HELD = with_(swim.PRESETS["smoke"], held=True)


def test_hold_keeps_the_centre_fixed_conserves_momentum_and_sums_the_fluid_force() -> None:
    system = swim.build_system(HELD, HELD.schedule(3.0), seed=2)
    st, r, hold = system.state, system.robot, system.hold
    assert hold is not None and not np.any(hold.impulse)
    rows = slice(r.offset, r.offset + r.n_particles)
    sim = Simulation(st, system.fluid, seed=2, extra_forces=[r], constraints=system.constraints)
    sim.run(0, progress=False)
    p0 = st.momentum()
    forces = [st.force[rows].sum(axis=0)]  # springs and robot pairs cancel: the fluid's force
    sim.run(60, [(1, lambda s: forces.append(s.state.force[rows].sum(axis=0)))], progress=False)
    com = st.mass[rows] @ st.pos[rows] / st.mass[rows].sum()
    assert np.allclose(com, hold.anchor, atol=1e-12)
    assert np.allclose(st.momentum(), p0, atol=1e-9 * np.abs(st.vel).sum())
    # velocity Verlet: the impulse taken plus what the robot carries now is the trapezoid sum
    f = np.asarray(forces)
    trapezoid = system.fluid.dt * (0.5 * f[0] + f[1:-1].sum(axis=0) + 0.5 * f[-1])
    carried = st.mass[rows] @ st.vel[rows]
    assert np.allclose(hold.impulse + carried, trapezoid, rtol=1e-10, atol=1e-12)
    assert np.linalg.norm(hold.impulse) > 0


def test_a_held_run_resumes_to_the_same_impulse_and_refuses_a_wall(tmp_path) -> None:
    whole = swim.run_swim(HELD, 3.0, out_dir=tmp_path / "whole", progress=False)
    swim.run_swim(HELD, 3.0, out_dir=tmp_path / "split", progress=False, max_beats=1)
    split = swim.run_swim(HELD, 3.0, out_dir=tmp_path / "split", progress=False)
    assert split.meta["hold_impulse"] == whole.meta["hold_impulse"]
    assert np.ptp(whole.com, axis=0).max() < 1e-12
    th = whole.thrust()
    assert th["along"].shape == (1,) and np.isfinite(th["mean"])
    with pytest.raises(ValueError, match="held=True is for bulk"):
        swim.build_system(HELD, HELD.schedule(3.0), wall=True)
    with pytest.raises(ValueError, match="did not hold"):
        swim.run_swim(swim.PRESETS["smoke"], 3.0, progress=False, max_beats=1).thrust()


def test_held_bead_velocities_are_the_dense_constrained_solution() -> None:
    preset = stokes_swim.PRESETS["smoke"].with_(held=True)
    robot = stokes_swim.build_bead_robot(preset, 3.0)
    dyn = stokes_swim._Dynamics(robot, preset, wall=False)
    rng = np.random.default_rng(0)
    x = robot.positions + 0.05 * rng.standard_normal(robot.positions.shape)
    u = dyn.velocity(x, 1.3).copy()
    # brute force: the dense mobility and the even force g that zeroes the mean velocity
    n = x.shape[0]
    M = rpy.mobility(x, preset.radius, preset.eta)
    f = np.zeros_like(x)
    robot.compute(x, 1.3, f)
    E = np.tile(np.eye(3), (n, 1))  # (3n, 3): unit even forces
    g = np.linalg.solve(E.T @ M @ E, -E.T @ M @ f.ravel())
    dense = (M @ (f.ravel() + E @ g)).reshape(n, 3)
    assert np.allclose(u, dense, rtol=1e-10, atol=1e-13)
    assert np.allclose(u.sum(axis=0), 0.0, atol=1e-12)
    assert np.allclose(dyn.thrust, -n * g, rtol=1e-10)


def test_bead_stall_thrust_over_drag_gives_the_free_speed() -> None:
    """For a slightly deformed swimmer the free speed is the stall force over the rigid drag
    (the smoke robot: within a few per cent)."""
    free = stokes_swim.PRESETS["smoke"]
    res = stokes_swim.run_stokes_swim(free, 3.0, progress=False)
    held = stokes_swim.run_stokes_swim(free.with_(held=True), 3.0, progress=False)
    assert np.ptp(held.com, axis=0).max() < 1e-12
    drag = bodies.flagellum_drag(free.robot_params(3.0), free.radius, free.eta, head=True)
    row = thrust.thrust_row(held, drag["xi_par"], drag["L"])
    g = res.gait()
    v_head_first = -g.v * res.heading()
    assert abs(row["v_pred"]) > 0.01
    assert v_head_first / row["v_pred"] == pytest.approx(1.0, abs=0.08)


def test_axial_slip_turns_the_beads_push_from_tail_first_to_head_first() -> None:
    """The smoke robot's beads push tail first (F < 0); letting the fluid slip along the
    filaments lowers their axial drag, and the same beat then pushes, and swims, head first
    (measured F = -68.6, -10.5, +20.7 at slip 0, 1, 2)."""
    pushes, headings = [], []
    for slip in (0.0, 1.0, 2.0):
        free = stokes_swim.PRESETS["smoke"].with_(axial_slip=slip)
        held = stokes_swim.run_stokes_swim(free.with_(held=True), 3.0, progress=False)
        pushes.append(held.thrust()["mean"])
        headings.append(stokes_swim.run_stokes_swim(free, 3.0, progress=False).heading())
    assert pushes[0] < pushes[1] < 0 < pushes[2]
    assert headings[0] > 0.9 and headings[2] < -0.9  # tail first, then head first


def test_the_thrust_command_runs_bead_points_and_names_a_bad_point(tmp_path) -> None:
    runs = ["--runs-dir", str(tmp_path), "--no-progress"]
    assert cli.run(thrust.main, thrust.Args, ["--smoke", "--no-sdpd", *runs]) == 0
    text = (tmp_path / "thrust_smoke" / "thrust.csv").read_text()
    assert "stokes_free" in text and (tmp_path / "thrust_smoke" / "thrust.png").exists()
    smoke_csv = tmp_path / "thrust_smoke" / "thrust.csv"
    first = [r["thrust"] for r in thrust.read_rows(smoke_csv)]
    joined = ["--smoke", "--no-sdpd", "--assemble-only", "--include", str(smoke_csv), *runs]
    assert cli.run(thrust.main, thrust.Args, joined) == 0
    assert [r["thrust"] for r in thrust.read_rows(smoke_csv)] == first + first
    assert cli.run(thrust.main, thrust.Args, ["--include", str(tmp_path / "no.csv"), *runs]) == 2
    assert cli.run(thrust.main, thrust.Args, ["--points", "0.1", *runs]) == 2
    assert cli.run(thrust.main, thrust.Args, ["--points", "0:10", *runs]) == 2
    assert cli.run(thrust.main, thrust.Args, ["--points", "0.1:10:-1", *runs]) == 2
    assert thrust.parse_point("0.48:100:1") == (0.48, 100.0, 1.0)
    assert thrust.point_label(*thrust.parse_point("0.14:14")) == "0.14:14"
    assert cli.run(thrust.main, thrust.Args, ["--rho", "0", *runs]) == 2
    missing = ["--drag-csv", str(tmp_path / "none.csv"), *runs]
    assert cli.run(thrust.main, thrust.Args, missing) == 2
