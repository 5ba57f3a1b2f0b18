"""Gait-table writer (sdpd.gait_table): round trip, provenance, atomic output, validation."""

import json
import math

import pytest

from sdpd.gait_table import FORMAT, GaitRow, GaitTable, read_gait_table, write_gait_table


def _table():
    rows = [
        GaitRow(1.2, 0.02, 0.1, 0.05, 1e-3, 2e-3, 3e-3, n_beats=4, t_start=10, t_end=40),
        GaitRow(0.6, 0.01, 0.2, -0.05, 1e-3, math.nan, 3e-3, extra={"fit_kappa": 0.19}),
    ]
    return GaitTable(rows, environment="bulk", meta={"preset": "tiny", "resolution": {"d0": 30}})


def test_round_trip_and_provenance(tmp_path):
    path = write_gait_table(tmp_path / "g.json", _table())
    d = json.loads(path.read_text())
    assert d["format"] == FORMAT and d["preset"] == "tiny"
    assert d["commit"] and d["created"] and "length" in d["units"]
    assert [r["omega"] for r in d["rows"]] == [0.6, 1.2]  # sorted by frequency
    assert d["rows"][0]["kappa_err"] is None  # nan -> null
    back = read_gait_table(path)
    assert back.environment == "bulk" and back.meta["resolution"] == {"d0": 30}
    r = {row.omega: row for row in back.rows}
    assert r[1.2].tau == 0.05 and r[0.6].extra == {"fit_kappa": 0.19}
    assert math.isnan(r[0.6].kappa_err)
    csv = (tmp_path / "g.csv").read_text().splitlines()
    assert csv[0].startswith("omega,v,v_err") and len(csv) == 3


def test_atomic_write_leaves_no_temp_files(tmp_path):
    write_gait_table(tmp_path / "g.json", _table())
    write_gait_table(tmp_path / "g.json", _table())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.csv", "g.json"]
    # the permissions of a plain open() under the umask, not mkstemp's private 0600
    with open(tmp_path / "plain", "w") as fh:
        fh.write("x")
    want = (tmp_path / "plain").stat().st_mode & 0o777
    for name in ("g.csv", "g.json"):
        assert (tmp_path / name).stat().st_mode & 0o777 == want


def test_bad_rows_rejected(tmp_path):
    with pytest.raises(ValueError, match="speed must be > 0"):
        GaitRow(1.0, 0.0, 0.1, 0.0, 0, 0, 0)
    with pytest.raises(ValueError, match="curvature must be >= 0"):
        GaitRow(1.0, 0.1, -0.1, 0.0, 0, 0, 0)
    with pytest.raises(ValueError, match="no rows"):
        write_gait_table(tmp_path / "x.json", GaitTable([]))
    with pytest.raises(ValueError, match="environment"):
        GaitTable([], environment="pipe")
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="format"):
        read_gait_table(tmp_path / "bad.json")


# ---- swimming runs (sdpd.swim) -------------------------------------------------------------------

import numpy as np  # noqa: E402

from sdpd import swim  # noqa: E402
from sdpd.state import BODY, FLUID, WALL  # noqa: E402


def test_presets_document_their_cost():
    paper = swim.PRESETS["paper"]
    c = paper.cost(omegas=(1.0,))
    assert abs(c["particles"] - 375_000) < 1 and c["particle_steps"] == pytest.approx(
        3e11, rel=0.01
    )
    assert paper.fluid(0.002).rho0 == pytest.approx(30.0)
    tiny = swim.PRESETS["tiny"]
    assert tiny.fluid(0.002).rho0 == pytest.approx(30.0)  # rho = m d0 kept at every resolution
    assert tiny.fluid(0.002).sound_speed == pytest.approx(paper.fluid(0.002).sound_speed)


def test_transient_time_rounds_up_to_whole_beats_and_is_checked():
    p = swim.with_(swim.PRESETS["tiny"], transient_time=40.0, transient_beats=0, measure_beats=2)
    for omega in (0.6, 0.8, 1.0, 1.2):
        skip, total = p.beats(omega)
        T = 2 * np.pi / omega
        assert (skip - 1) * T < 40.0 <= skip * T and total == skip + 2
    # the ramp rule still applies when it asks for more
    q = swim.with_(p, transient_time=1.0, transient_beats=2)
    assert q.beats(1.0)[0] == int(np.ceil(3 * q.tau_r / (2 * np.pi))) + 2
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="transient_time"):
            swim.with_(p, transient_time=bad)


@pytest.mark.parametrize("omega", [0.6, 0.8, 1.0, 1.2])
def test_beats_are_whole_numbers_of_steps(omega):
    n = swim.steps_per_beat(omega, 32, 0.002)
    assert n % 32 == 0
    dt = 2 * np.pi / omega / n
    assert abs(dt - 0.002) < 0.002 * 32 / n


@pytest.mark.parametrize("wall", [False, True])
def test_build_system_places_robot_and_fluid(wall):
    p = swim.PRESETS["tiny"]
    s = swim.build_system(p, p.schedule(1.0), wall=wall)
    st, r = s.state, s.robot
    rob = st.pos[st.ptype == BODY]
    np.testing.assert_array_equal(rob, r.positions)  # robot block at its offset
    assert (st.ptype[r.offset : r.offset + r.n_particles] == BODY).all()
    fl = st.pos[st.ptype == FLUID]
    d = np.linalg.norm(fl[:, None, :] - rob[None, :, :], axis=-1).min(axis=1)
    assert d.min() > 0.5 * p.d0 ** (-1 / 3)
    n_moving = (st.ptype != WALL).sum()
    volume = p.box[0] * p.box[1] * (p.box[2] - s.wall_top)
    assert abs(n_moving - p.d0 * volume) < 0.1 * p.d0 * volume
    if wall:
        assert (st.ptype == WALL).any() and fl[:, 2].min() > s.wall_top
        axis_z = r.positions[r.sections].mean(axis=(0, 1))[2]
        assert axis_z - s.wall_top == pytest.approx(p.wall_distance)
    else:
        assert not (st.ptype == WALL).any()


@pytest.mark.slow
def test_smoke_run_resumes_bit_for_bit(tmp_path):
    """Two invocations of one beat each give the same samples as one uninterrupted run."""
    a = swim.run_swim("smoke", 3.0, out_dir=tmp_path / "a", progress=False)
    swim.run_swim("smoke", 3.0, out_dir=tmp_path / "b", progress=False, max_beats=1)
    b = swim.run_swim("smoke", 3.0, out_dir=tmp_path / "b", progress=False)
    assert a.meta["complete"] and b.meta["complete"]
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.com, b.com)
    row = swim.result_to_row(b)
    assert row.v > 0 and np.isfinite(row.kappa) and np.isfinite(row.tau)


def test_a_record_from_before_a_preset_field_existed_reads_as_its_default():
    """swim_presets.recorded_preset fills what an older checkpoint or table lacks with the
    field's default, so such a run resumes; a recorded non-default still refuses it."""
    from sdpd.swim import _config_key, _same_config
    from sdpd.swim_presets import recorded_preset

    p = swim.PRESETS["cpu"]
    meta = {"omega": 1.2, "wall": False, "seed": 0, "dt": 0.002, "robot": {},
            "preset": swim.with_(p, melt_steps=0).to_dict()}  # fmt: skip
    old = json.loads(_config_key(meta))
    for name in ("robot_pairs", "rho", "melt_steps", "held", "samples_per_beat"):
        del old["preset"][name]  # not recorded then
    assert _same_config(json.dumps(old), meta)
    assert recorded_preset(old["preset"])["held"] is False
    assert recorded_preset({"name": "x"})["robot"] == {} and "box" not in recorded_preset({})
    old["preset"]["held"] = True
    assert not _same_config(json.dumps(old), meta)


@pytest.mark.slow
def test_experiment_scripts_smoke(tmp_path):
    """The SDPD experiment scripts run end to end at their --smoke size: runs -> gait table ->
    figures -> calibration -> the closed loop on the measured gaits."""
    from microrobot_experiments.figures import fig02_03_sdpd
    from microrobot_experiments.sdpd_jobs import calibrate as sdpd_calibrate
    from microrobot_experiments.sdpd_jobs import closed_loop as sdpd_closed_loop
    from microrobot_experiments.sdpd_jobs import gait_table as sdpd_gait_table

    runs = str(tmp_path)
    table = sdpd_gait_table.main(sdpd_gait_table.Args(smoke=True, runs_dir=runs, progress=False))
    assert table is not None and table.exists()
    figs = fig02_03_sdpd.main(fig02_03_sdpd.Args(smoke=True, runs_dir=runs))
    assert figs and all(p.exists() for p in figs)
    png = sdpd_calibrate.main(sdpd_calibrate.Args(smoke=True, runs_dir=runs, progress=False))
    assert png.exists()
    out = sdpd_closed_loop.main(
        sdpd_closed_loop.Args(
            smoke=True, runs_dir=runs, table=str(table), omegas=(3.0, 4.0), rewards=("R1",)
        )
    )
    assert {"DRL", "shortsighted"} <= set(out["results"]["R1"])


def test_beat_schedule_is_resolved_once_from_omega():
    """SwimPreset.schedule gives the step, the sampling and the run length the run records."""
    import math

    from sdpd.robot import BeatSchedule

    p = swim.PRESETS["smoke"]
    s = p.schedule(1.3)
    skip, total = p.beats(1.3)
    n = swim.steps_per_beat(1.3, p.samples_per_beat, p.dt_pref)
    assert (s.omega, s.steps_per_beat, s.skip_beats, s.total_beats) == (1.3, n, skip, total)
    assert s.dt == 2 * math.pi / 1.3 / n and s.sample_every == n // p.samples_per_beat
    assert s.total_steps == total * n
    assert p.cost((1.3,))["steps"] == s.total_steps
    with pytest.raises(ValueError, match="multiple of samples_per_beat"):
        BeatSchedule(1.0, 100, 32, 0, 1)
    with pytest.raises(ValueError, match="skip_beats"):
        BeatSchedule(1.0, 64, 32, 2, 2)
    with pytest.raises(ValueError, match="omega"):
        p.schedule(float("nan"))
    with pytest.raises(ValueError, match="beat must be a BeatSchedule"):
        swim.build_system(p, 1.0)  # type: ignore[arg-type]
