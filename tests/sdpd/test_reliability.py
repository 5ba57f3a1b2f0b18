"""Reliability of SDPD runs (issue 20): restarts cut the trajectory back to the checkpoint, the
previous checkpoint is kept and used when the newest is corrupt, a blow-up always ends in a
StabilityError, and result files are written atomically and durably with one NaN policy."""

from __future__ import annotations

import json
import os
import threading

import numpy as np
import pytest

from microrobot_env import io as mrio
from sdpd import TABLE_IV, Simulation, StabilityError, StabilityLimits, files, io, systems

P1 = TABLE_IV.replace(kbt=1.0)


class Crash(Exception):
    pass


def _crash_at(step):  # type: ignore[no-untyped-def]
    def fn(sim):  # type: ignore[no-untyped-def]
        if sim.state.step == step:
            raise Crash

    return fn


def _interrupted_run(tmp_path, steps=7, snapshot_every=2, checkpoint_every=4):  # type: ignore[no-untyped-def]
    st = systems.periodic_box((2.8, 2.8, 2.8), P1, kbt=1.0, jitter=0.3, seed=1)
    kw = dict(out_dir=tmp_path, snapshot_every=snapshot_every, checkpoint_every=checkpoint_every)
    sim = Simulation(st, P1, seed=2, **kw)
    with pytest.raises(Crash):  # killed after step 7, its last checkpoint at step 4
        sim.run(20, callbacks=[(steps, _crash_at(steps))], progress=False)
    return kw


def test_restart_cuts_the_trajectory_back_to_the_checkpoint_step(tmp_path):
    kw = _interrupted_run(tmp_path)
    assert [f["step"] for f in io.read_xyz(tmp_path / "traj.xyz")] == [2, 4, 6]
    sim = Simulation.from_checkpoint(tmp_path / "checkpoint.npz", **kw)
    assert sim.state.step == 4
    sim.run(6, progress=False)
    frames = io.read_xyz(tmp_path / "traj.xyz")
    assert [f["step"] for f in frames] == [2, 4, 6, 8, 10]  # not 2, 4, 6, 6, 8, 10
    # the frames of the resumed run are those of an uninterrupted one
    ref_dir = tmp_path / "ref"
    st = systems.periodic_box((2.8, 2.8, 2.8), P1, kbt=1.0, jitter=0.3, seed=1)
    Simulation(st, P1, seed=2, out_dir=ref_dir, snapshot_every=2).run(10, progress=False)
    ref = io.read_xyz(ref_dir / "traj.xyz")
    for a, b in zip(frames, ref, strict=True):
        np.testing.assert_array_equal(a["pos"], b["pos"])


def test_truncate_xyz_drops_a_torn_last_frame(tmp_path):
    kw = _interrupted_run(tmp_path)
    path = tmp_path / "traj.xyz"
    text = path.read_bytes()
    path.write_bytes(text[: len(text) - 40])  # frame 6 half written
    assert io.truncate_xyz(path, 100) == 2
    assert [f["step"] for f in io.read_xyz(path)] == [2, 4]
    assert kw["snapshot_every"] == 2


def test_previous_checkpoint_is_kept_and_used_when_the_newest_is_corrupt(tmp_path):
    kw = _interrupted_run(tmp_path, steps=9, checkpoint_every=4)  # checkpoints at 4 and 8
    newest, prev = tmp_path / "checkpoint.npz", tmp_path / "checkpoint.prev.npz"
    assert io.previous_checkpoint(newest) == prev
    assert io.load_checkpoint(newest)[0].step == 8 and io.load_checkpoint(prev)[0].step == 4
    newest.write_bytes(newest.read_bytes()[:200])  # torn: a crash of the disk, not of the writer
    with pytest.raises(io.CheckpointError, match=r"checkpoint\.npz.*cannot be read.*BadZipFile"):
        io.load_checkpoint(newest)
    with pytest.warns(RuntimeWarning, match=r"checkpoint\.npz.*BadZipFile.*checkpoint\.prev\.npz"):
        sim = Simulation.from_checkpoint(newest, **kw)
    assert sim.state.step == 4 and sim.last_checkpoint == str(prev)
    # both unreadable: one error naming both files
    prev.write_bytes(b"")
    with pytest.raises(io.CheckpointError, match=r"checkpoint\.npz.*previous one.*prev\.npz"):
        with pytest.warns(RuntimeWarning, match="falling back"):
            Simulation.from_checkpoint(newest, **kw)
    with pytest.raises(io.CheckpointError, match="does not exist"):
        io.load_checkpoint(tmp_path / "missing.npz")


def _poison(path, name, index, value):  # type: ignore[no-untyped-def]
    """Rewrite a checkpoint with one value of one of its arrays replaced (meta kept)."""
    with np.load(path) as z:
        arrays = {k: z[k].copy() for k in z.files}
    arrays[name][index] = value
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize(("name", "value"), [("vel", np.nan), ("pos", np.inf), ("force", -np.inf)])
def test_a_checkpoint_holding_nan_or_inf_is_refused_and_the_previous_one_used(
    tmp_path, name, value
):
    kw = _interrupted_run(tmp_path, steps=9, checkpoint_every=4)  # checkpoints at 4 and 8
    newest, prev = tmp_path / "checkpoint.npz", tmp_path / "checkpoint.prev.npz"
    _poison(newest, name, (5, 1), value)
    with pytest.raises(
        io.CheckpointError,
        match=rf"checkpoint\.npz' holds 1 non-finite value\(s\) in '{name}' \(first at index "
        r"\[5, 1\].*restart from an earlier checkpoint",
    ):
        io.load_checkpoint(newest)
    with pytest.warns(RuntimeWarning, match=rf"non-finite value\(s\) in '{name}'.*falling back"):
        sim = Simulation.from_checkpoint(newest, **kw)
    assert sim.state.step == 4 and sim.last_checkpoint == str(prev)


def test_a_blow_up_with_the_acoustic_check_relaxed_ends_in_a_stability_error(tmp_path):
    """A droplet at ten times the time step flies apart within 3 steps; with the acoustic limit
    relaxed its cell grid would need ~10^8 cells (the old code's MemoryError)."""
    p = TABLE_IV.replace(dt=0.02)
    st = systems.droplet(1.5, p, jitter=0.5, seed=0)
    sim = Simulation(st, p, seed=0, limits=StabilityLimits(acoustic=1e12, viscous=1e12),
                     out_dir=tmp_path, checkpoint_every=1)  # fmt: skip
    with pytest.raises(StabilityError, match="step 3: .*runaway positions") as e:
        sim.run(50, progress=False)
    assert e.value.step == 3 and e.value.checkpoint == str(tmp_path / "checkpoint.npz")
    good, _, _ = io.load_checkpoint(tmp_path / "checkpoint.npz")  # the last good state
    assert good.step == 2 and np.all(np.isfinite(good.pos)) and np.all(np.isfinite(good.vel))


def test_atomic_writes_fsync_file_and_folder_and_never_collide(tmp_path, monkeypatch):
    synced = []
    real = os.fsync

    def spy(fd):  # type: ignore[no-untyped-def]
        synced.append(os.path.isdir(f"/proc/self/fd/{fd}") if os.path.exists("/proc") else None)
        return real(fd)

    monkeypatch.setattr(os, "fsync", spy)
    files.atomic_write_bytes(tmp_path / "a.bin", b"x")
    assert synced[:1] == [False] and True in synced  # the file, then its folder
    monkeypatch.setattr(os, "fsync", real)
    errors = []

    def writer(k):  # type: ignore[no-untyped-def]
        try:
            for _ in range(30):
                files.write_json(tmp_path / "r.json", {"writer": k})
        except Exception as exc:  # pragma: no cover - the failure this test looks for
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert json.loads((tmp_path / "r.json").read_text())["writer"] in range(4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin", "r.json"]  # no temp files


def test_trajectory_is_fsynced_before_each_checkpoint(tmp_path, monkeypatch):
    order = []
    monkeypatch.setattr(files, "fsync_file", lambda p: order.append(("xyz", os.path.basename(p))))
    save = io.save_checkpoint

    def spy(path, *a, **k):  # type: ignore[no-untyped-def]
        order.append(("checkpoint", os.path.basename(path)))
        return save(path, *a, **k)

    monkeypatch.setattr(io, "save_checkpoint", spy)
    st = systems.periodic_box((2.8, 2.8, 2.8), P1, kbt=1.0, jitter=0.3, seed=1)
    Simulation(st, P1, out_dir=tmp_path, snapshot_every=2, checkpoint_every=4).run(
        4, progress=False
    )
    assert order == [("xyz", "traj.xyz"), ("checkpoint", "checkpoint.npz")]


def test_one_nan_policy_for_json_and_csv(tmp_path):
    obj = {"a": float("nan"), "b": [1.0, float("inf"), np.float64(-np.inf)], "c": np.arange(2)}
    files.write_json(tmp_path / "x.json", obj)
    text = (tmp_path / "x.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    # The one rule of microrobot_files, the environment's too: NaN is no value, infinities signed.
    assert json.loads(text) == {"a": None, "b": [1.0, "inf", "-inf"], "c": [0, 1]}
    rows = [[1.5, float("nan")], [2, -np.inf], [None, 0.125]]
    files.write_csv(tmp_path / "x.csv", ["p", "q"], rows)
    assert (tmp_path / "x.csv").read_text() == "p,q\n1.5,nan\n2,-inf\n,0.125\n"
    mrio.write_csv(tmp_path / "env.csv", [dict(zip("pq", r, strict=True)) for r in rows])
    assert (tmp_path / "env.csv").read_text() == "p,q\n1.5,nan\n2,-inf\n,0.125\n"
    # Rows of mappings with different keys: every key a column, in the order first seen.
    mrio.write_csv(tmp_path / "mixed.csv", [{"p": 1}, {"q": 2.5, "p": 3}, {"r": "x"}])
    assert (tmp_path / "mixed.csv").read_text() == "p,q,r\n1,,\n3,2.5,\n,,x\n"
    mrio.write_json(tmp_path / "env.json", obj)
    assert json.loads((tmp_path / "env.json").read_text()) == json.loads(text)
