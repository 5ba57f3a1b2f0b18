"""Command-line aids of the SDPD runs (issue 22): the cost estimate printed before a run, the
guard on overwriting a shipped gait table, and extended-XYZ snapshots that OVITO and ASE read."""

from __future__ import annotations

import numpy as np
import pytest

from sdpd import TABLE_IV, Simulation, cost, io, swim, systems
from sdpd.state import BODY, FLUID, WALL


def test_cost_is_particle_steps_over_the_measured_rate(monkeypatch):
    c = cost.estimate(30_000, 1_000)
    assert c.particle_steps == 3e7 and c.rate == cost.MEASURED_RATE
    assert c.minutes == pytest.approx(3e7 / cost.MEASURED_RATE / 60)
    assert "3e+07 particle-steps" in str(c) and "min" in str(c)
    assert (c + cost.estimate(10, 10)).particle_steps == 3e7 + 100
    monkeypatch.setenv("SDPD_RATE", "1e6")
    assert cost.estimate(1e6, 60).minutes == pytest.approx(1.0)
    monkeypatch.setenv("SDPD_RATE", "fast")
    with pytest.raises(ValueError, match="SDPD_RATE must be a number > 0"):
        cost.estimate(1, 1)
    with pytest.raises(ValueError, match="must be >= 0"):
        cost.estimate(-1, 1, speed=1.0)


def test_gait_table_prints_its_cost_and_refuses_to_overwrite_a_shipped_table(
    tmp_path, monkeypatch, capsys
):
    from microrobot_experiments.sdpd_jobs import gait_table as g

    shipped = tmp_path / "shipped.json"
    shipped.write_text("{}")
    monkeypatch.setattr(g, "shipped_path", lambda env: shipped)
    ran = []
    monkeypatch.setattr(g, "simulate", lambda args: ran.append(args))
    args = g.Args(preset="tiny", ship=True, runs_dir=str(tmp_path), progress=False)
    with pytest.raises(SystemExit, match="add --force"):
        g.main(args)
    assert not ran and "would overwrite" in capsys.readouterr().err  # refused before any run
    args.force, args.assemble_only = True, True
    g.main(args)  # allowed with --force (no finished runs here: no table, nothing shipped)
    assert shipped.read_text() == "{}"
    monkeypatch.undo()

    class Stop(Exception):
        pass

    def stop(*a, **k):  # type: ignore[no-untyped-def]
        raise Stop

    monkeypatch.setattr(g.swim, "run_swim", stop)
    capsys.readouterr()
    with pytest.raises(Stop):
        g.simulate(g.Args(preset="tiny", runs_dir=str(tmp_path)))
    c = swim.PRESETS["tiny"].cost()
    printed = capsys.readouterr().out
    assert f"{c['particle_steps']:.3g} particle-steps" in printed and "min at" in printed


def test_validation_cost_counts_the_particles_and_steps_of_each_flow():
    from microrobot_experiments.sdpd_jobs import validate as v

    # the shipped wall_poiseuille_d30_melted run: 3,840 particles, 2,000 melt + 3,500 steps
    c = v.job_cost("wall_poiseuille", v.Args(melt_steps=2000))
    assert c.particle_steps == 3840 * 5500
    assert v.job_cost("shear_rate", v.Args()).particle_steps == 30 * 192 * 4 * 4000
    assert v.job_cost("sound", v.Args(smoke=True)).particle_steps == 0


def test_named_snapshots_carry_type_names_and_columns_for_ovito_and_ase(tmp_path):
    st = systems.periodic_box((2.8, 2.8, 2.8), TABLE_IV, jitter=0.3, seed=1)
    st.ptype[:3] = BODY
    st.ptype[3:5] = WALL
    sim = Simulation(st, TABLE_IV, out_dir=tmp_path, snapshot_every=2, named_species=True)
    sim.run(2, progress=False)
    (frame,) = io.read_xyz(tmp_path / "traj.xyz")
    assert list(frame["species"][:6]) == ["Body"] * 3 + ["Wall"] * 2 + ["Fluid"]
    np.testing.assert_array_equal(frame["ptype"], st.ptype)
    assert np.all(frame["Z"] == 0)
    np.testing.assert_allclose(frame["pos"], st.wrapped_positions(), rtol=1e-7, atol=1e-7)
    header = (tmp_path / "traj.xyz").read_text().splitlines()[1]
    assert "Properties=species:S:1:Z:I:1:ptype:I:1:pos:R:3:velo:R:3" in header
    ase_io = pytest.importorskip("ase.io")  # optional: the reader the names are made for
    atoms = ase_io.read(tmp_path / "traj.xyz", index=-1, format="extxyz")
    assert set(atoms.get_chemical_symbols()) == {"X"}
    np.testing.assert_array_equal(atoms.arrays["ptype"], st.ptype)
    np.testing.assert_allclose(atoms.positions, st.wrapped_positions(), rtol=1e-7, atol=1e-7)


def test_swim_snapshots_hold_robot_and_fluid_and_resume_without_duplicates(tmp_path):
    out = tmp_path / "run"
    fast = swim.with_(swim.PRESETS["smoke"], dt_pref=0.004)  # 392 steps a beat at omega = 4
    res = swim.run_swim(fast, 4.0, out_dir=out, progress=False, max_beats=1,
                        snapshot_every=8)  # fmt: skip
    frames = io.read_xyz(out / "traj.xyz")
    steps = [f["step"] for f in frames]
    assert steps == list(range(8, 8 * len(steps) + 1, 8)) and len(steps) >= 2
    kinds = set(frames[-1]["species"])
    assert kinds == {"Fluid", "Body"} and (frames[-1]["ptype"] == FLUID).sum() > 0
    assert res.meta["n_robot"] == (frames[-1]["ptype"] == BODY).sum()
    swim.run_swim(fast, 4.0, out_dir=out, progress=False, max_beats=1, snapshot_every=8)
    steps2 = [f["step"] for f in io.read_xyz(out / "traj.xyz")]
    assert steps2 == sorted(set(steps2)) and steps2[: len(steps)] == steps
    assert len(steps2) == 2 * len(steps)  # the second beat, resumed: no frame twice
    with pytest.raises(ValueError, match="snapshot_every"):
        swim.run_swim("smoke", 3.0, snapshot_every=-1)
    with pytest.raises(ValueError, match="needs out_dir"):
        swim.run_swim("smoke", 3.0, snapshot_every=8)


@pytest.mark.parametrize(
    "option, value, bad, folder",
    [
        ("box_scale", 1.5, (0.9, float("nan"), float("inf")), "cpu_bulk_box1.5_melt5000"),
        ("d0", 24.0, (0.0, -3.0, float("nan")), "cpu_bulk_d0-24_melt5000"),
        ("rho", 10.0, (0.0, -1.0, float("inf")), "cpu_bulk_rho10_melt5000"),
        ("dt_pref", 0.0004, (0.0, -1e-3, float("nan")), "cpu_bulk_dt0.0004_melt5000"),
        ("melt_steps", 2000, (-1, 2.5), "cpu_bulk_melt2000"),
        ("melt_steps", 0, (-1, 2.5), "cpu_bulk"),
    ],
)
def test_gait_table_fluid_options_name_the_folder_and_are_checked_first(
    tmp_path, option, value, bad, folder
):
    """--box-scale, --d0, --rho, --dt-pref, --melt-steps: each run gets its own folder (the cpu
    preset melts its fluid: _melt5000, the lattice start none); a bad value, or the option with
    --ship, is refused before any run folder is made."""
    from microrobot_experiments.sdpd_jobs import gait_table as g

    assert g.run_dir(g.Args(preset="cpu", **{option: value})).name == "sdpd_gaits_" + folder
    assert g.run_dir(g.Args(preset="cpu")).name == "sdpd_gaits_cpu_bulk_melt5000"
    for b in bad:
        with pytest.raises(ValueError, match=f"{option}="):
            g.main(g.Args(preset="cpu", runs_dir=str(tmp_path), **{option: b}))
    with pytest.raises(ValueError, match="with --ship"):
        g.main(g.Args(preset="cpu", ship=True, runs_dir=str(tmp_path), **{option: value}))
    assert not any(tmp_path.iterdir())


def test_the_production_presets_melt_and_ship_their_own_start(tmp_path):
    """cpu and paper start from a melted fluid (the shipped tables' start), tiny and smoke from
    the lattice; --ship accepts the preset's own melt and refuses the lattice start of cpu."""
    from microrobot_experiments.sdpd_jobs import gait_table as g

    assert swim.PRESETS["cpu"].melt_steps == swim.PRESETS["paper"].melt_steps == swim.MELT_STEPS
    assert swim.PRESETS["tiny"].melt_steps == swim.PRESETS["smoke"].melt_steps == 0
    with pytest.raises(ValueError, match="melt_steps=0 with --ship"):
        g.main(g.Args(preset="cpu", ship=True, melt_steps=0, runs_dir=str(tmp_path)))
    with pytest.raises(SystemExit, match="refusing to overwrite"):  # past the melt check
        g.main(g.Args(preset="cpu", ship=True, melt_steps=5000, runs_dir=str(tmp_path)))
    assert not any(tmp_path.iterdir())


def test_gait_table_fluid_options_change_only_their_quantity():
    """--box-scale scales the box (robot and resolution kept, --no-robot-pairs composes), --d0
    refines the fluid and the head lattice, --rho lightens every particle at the same viscosity
    and pressure (the sound speed grows as rho^-1/2)."""
    from microrobot_experiments.sdpd_jobs import gait_table as g

    base = swim.PRESETS["cpu"]
    args = g.Args(preset="cpu", box_scale=1.5, robot_pairs=False)
    p = g.preset_of(args)
    assert p.box == (25.5, 18.0, 15.0) and p.d0 == base.d0 and not p.robot_pairs
    assert p.robot_params(1.0) == base.robot_params(1.0)
    assert g.run_dir(args).name == "sdpd_gaits_cpu_bulk_no_robot_pairs_box1.5_melt5000"
    p = g.preset_of(g.Args(preset="cpu", d0=24.0))
    assert p.d0 == 24.0 and p.box == base.box and p.n_particles() == 2 * base.n_particles()
    assert p.robot_params(1.0).head_spacing == pytest.approx(24.0 ** (-1 / 3))
    p = g.preset_of(g.Args(preset="cpu", rho=10.0))
    f, f0 = p.fluid(0.002), base.fluid(0.002)
    assert f.rho0 == pytest.approx(10.0) and f.eta == f0.eta and f.p0 == f0.p0
    assert f.sound_speed == pytest.approx(f0.sound_speed * 3.0**0.5)
    assert f.inertia == pytest.approx(f0.inertia / 3.0)
    assert p.robot_params(1.0).mass == pytest.approx(base.robot_params(1.0).mass / 3.0)
    p = g.preset_of(g.Args(preset="cpu", rho=3.0, dt_pref=0.0004))
    assert p.schedule(1.2).dt == pytest.approx(0.0004, rel=0.01) and p.rho == 3.0


def test_gait_table_blow_up_ends_in_two_lines_naming_the_checkpoint(tmp_path, monkeypatch, capsys):
    """A run that blows up (a time step too long for the fluid) ends the command with the
    solver's message naming the last good checkpoint and a line saying what to do, exit status
    1, not a traceback (`cli.run`, for every console script)."""
    from microrobot_experiments.core import cli
    from microrobot_experiments.sdpd_jobs import gait_table as g
    from sdpd.checks import StabilityError

    def blow_up(*a, **k):
        raise StabilityError(
            41012, 7, "acoustic number", 1.24, 1.0, str(tmp_path / "checkpoint.npz")
        )

    monkeypatch.setattr(g.swim, "run_swim", blow_up)
    argv = ["--preset", "smoke", "--omegas", "3", "--runs-dir", str(tmp_path)]
    assert cli.run(g.main, g.Args, argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "error: step 41012: particle 7: acoustic number" in err[0]
    assert "checkpoint.npz" in err[0] and "--dt-pref" in err[1]
    monkeypatch.setenv("MICROROBOT_TRACEBACK", "1")
    with pytest.raises(StabilityError):
        cli.run(g.main, g.Args, argv)


def test_a_melted_start_keeps_the_robot_and_melts_only_the_fluid():
    """swim.melt_start: the robot's particles stay where they were built, at rest, with their
    kind; the fluid leaves its lattice (layer order falls) and is handed over at the run's
    k_B T with the clock at 0; a melted run is resumed bit for bit like any other."""
    p = swim.with_(swim.PRESETS["smoke"], melt_steps=1000)
    system = swim.build_system(p, p.schedule(3.0))
    st, r = system.state, system.robot
    robot = slice(r.offset, r.offset + r.n_particles)
    pos0, fluid = st.pos[robot].copy(), st.ptype == FLUID

    before = swim.fluid_layer_order(system)
    swim.melt_start(system, p.melt_steps, seed=0)
    assert np.array_equal(st.pos[robot], pos0) and np.all(st.ptype[robot] == BODY)
    assert not st.vel[robot].any() and st.time == 0.0 and st.step == 0
    assert before > 0.9 and swim.fluid_layer_order(system) < 0.5 * before
    kbt = system.fluid.kbt
    assert np.mean(st.vel[fluid] ** 2) * system.fluid.mass < 10 * kbt  # redrawn cold
    with pytest.raises(ValueError, match="melt_steps=-1"):
        swim.with_(p, melt_steps=-1)


def test_the_sdpd_figure_finds_the_gait_table_runs_and_refuses_an_unknown_preset(tmp_path):
    from microrobot_experiments.figures import fig02_03_sdpd as f

    args = f.Args(preset="cpu", runs_dir=str(tmp_path))
    assert f.source(args, "wall").name == "sdpd_gaits_cpu_wall_melt5000"
    args.melt_steps = 0
    assert f.source(args, "bulk").name == "sdpd_gaits_cpu_bulk"
    with pytest.raises(ValueError, match="preset='huge'"):
        f.main(f.Args(preset="huge", runs_dir=str(tmp_path)))
    assert not any(tmp_path.iterdir())


def test_a_melted_run_resumes_bit_for_bit_and_differs_from_the_lattice_start(
    tmp_path, monkeypatch, kill_after
):
    """Killed inside its melt (after the melt's checkpoint at step 500), then stopped after a
    beat, the run resumed twice is bit for bit the one run at once."""
    p = swim.with_(swim.PRESETS["smoke"], melt_steps=560)
    a = swim.run_swim(p, 3.0, out_dir=tmp_path / "a", progress=False)
    kill_after(530)
    with pytest.raises(KeyboardInterrupt):
        swim.run_swim(p, 3.0, out_dir=tmp_path / "b", progress=False)
    monkeypatch.undo()
    assert not (tmp_path / "b" / "checkpoint.npz").exists()
    assert io.load_checkpoint(tmp_path / "b" / swim.MELT_CHECKPOINT)[0].step == 500
    swim.run_swim(p, 3.0, out_dir=tmp_path / "b", progress=False, max_beats=1)
    b = swim.run_swim(p, 3.0, out_dir=tmp_path / "b", progress=False)
    assert np.array_equal(a.com, b.com) and a.meta["preset"]["melt_steps"] == 560
    order = a.meta["layer_order"]  # recorded at the melt, and kept by the resumed run
    assert order["melted"] < order["start"] and b.meta["layer_order"] == order
    again = swim.run_swim(p, 3.0, out_dir=tmp_path / "b", progress=False)  # nothing left to run
    assert np.array_equal(again.com, b.com) and again.meta["layer_order"] == order
    assert again.meta["max_acoustic"] == b.meta["max_acoustic"] > 0  # not the idle call's 0
    lattice = swim.run_swim("smoke", 3.0, progress=False)
    assert not np.array_equal(a.com, lattice.com)
    with pytest.raises(ValueError, match="another configuration"):
        swim.run_swim("smoke", 3.0, out_dir=tmp_path / "a", progress=False)
