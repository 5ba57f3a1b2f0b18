"""Integrator, run loop and I/O contracts: bit-for-bit restarts, snapshots, stability errors,
callbacks, extra forces, frozen walls, input validation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sdpd import (
    BODY,
    FLUID,
    TABLE_IV,
    WALL,
    FluidParams,
    ParticleState,
    Simulation,
    StabilityError,
    StabilityLimits,
    body_forces,
    io,
    profiles,
    systems,
    validation,
)
from sdpd.walls import FROZEN, MirrorWalls, NoSlipPlanes, ReflectingWalls

P1 = TABLE_IV.replace(kbt=1.0)


def small_box(seed=1):
    return systems.periodic_box((2.8, 2.8, 2.8), P1, kbt=1.0, jitter=0.3, seed=seed)


def test_restart_from_checkpoint_is_bit_for_bit(tmp_path):
    body = body_forces.ConstantBodyForce
    st = small_box()
    sim = Simulation(st, P1, seed=11, extra_forces=[body(st.mass, st.ptype, (0.5, 0, 0))])
    sim.run(20, progress=False)
    ck = sim.save_checkpoint(tmp_path / "ck.npz")
    acoustic_at_20 = sim.max_acoustic
    sim.run(25, progress=False)
    sim2 = Simulation.from_checkpoint(ck, extra_forces=[body(st.mass, st.ptype, (0.5, 0, 0))])
    assert sim2.state.step == 20 and sim2.seed == 11
    assert sim2.max_acoustic == acoustic_at_20 > 0  # the run's largest so far carries on
    sim2.run(25, progress=False)
    assert sim2.max_acoustic == sim.max_acoustic
    for name in ("pos", "vel", "spin", "force", "torque", "density"):
        np.testing.assert_array_equal(getattr(sim2.state, name), getattr(st, name), err_msg=name)
    assert sim2.state.time == st.time and sim2.state.step == st.step == 45


def test_same_seed_same_run_other_seed_differs():
    a, b, c = small_box(), small_box(), small_box()
    Simulation(a, P1, seed=3).run(5, progress=False)
    Simulation(b, P1, seed=3).run(5, progress=False)
    Simulation(c, P1, seed=4).run(5, progress=False)
    np.testing.assert_array_equal(a.vel, b.vel)
    assert not np.array_equal(a.vel, c.vel)


def test_snapshots_and_checkpoints_written_in_out_dir(tmp_path):
    st = small_box()
    st.ptype[:5] = BODY
    sim = Simulation(st, P1, seed=1, out_dir=tmp_path, snapshot_every=4, checkpoint_every=5)
    sim.run(8, progress=True)
    frames = io.read_xyz(tmp_path / "traj.xyz")
    assert [f["step"] for f in frames] == [4, 8]
    last = frames[-1]
    assert len(last["pos"]) == st.n and list(last["species"][:6]) == ["B"] * 5 + ["F"]
    np.testing.assert_allclose(last["pos"], st.wrapped_positions(), rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(last["velo"], st.vel, rtol=1e-7, atol=1e-7)
    header = (tmp_path / "traj.xyz").read_text().splitlines()[1]
    assert 'Lattice="2.8 0 0 0 2.8 0 0 0 2.8"' in header and 'pbc="T T T"' in header
    st2, params, meta = io.load_checkpoint(tmp_path / "checkpoint.npz")
    assert st2.step == 8 and params == P1 and meta["seed"] == 1  # written at the end of run


def test_non_finite_value_stops_with_step_particle_quantity(tmp_path):
    st = small_box()
    sim = Simulation(st, P1, seed=1, out_dir=tmp_path, checkpoint_every=3)
    sim.run(3, progress=False)
    st.vel[42, 1] = np.nan
    with pytest.raises(StabilityError, match=r"step 4: particle 42 \(fluid\): non-finite") as e:
        sim.run(5, progress=False)
    assert e.value.step == 4 and e.value.particle == 42
    assert "checkpoint.npz" in str(e.value)
    good, _, _ = io.load_checkpoint(tmp_path / "checkpoint.npz")
    assert good.step == 3 and np.all(np.isfinite(good.vel))  # last good checkpoint kept


def test_acoustic_and_viscous_limits():
    st = small_box()
    sim = Simulation(st, P1, seed=1, limits=StabilityLimits(acoustic=0.1))
    with pytest.raises(StabilityError, match=r"acoustic number .* > limit 0.1"):
        sim.run(2, progress=False)
    slow = P1.replace(dt=0.01)  # viscous number 0.3
    with pytest.raises(StabilityError, match="viscous number"):
        Simulation(small_box(), slow, limits=StabilityLimits(acoustic=100)).run(1, progress=False)


def test_callbacks_run_at_multiples_of_every():
    st = small_box()
    seen: list[tuple[str, int]] = []
    sim = Simulation(st, P1)
    sim.run(7, callbacks=[(2, lambda s: seen.append(("a", s.state.step))),
                          (3, lambda s: seen.append(("b", s.state.step)))],
            progress=False)  # fmt: skip
    assert seen == [("a", 2), ("b", 3), ("a", 4), ("a", 6), ("b", 6)]
    with pytest.raises(ValueError, match="callbacks must be"):
        sim.run(1, callbacks=[(0, print)], progress=False)


class _Pull:
    """An ExtraForce: a constant force on particle 0 only."""

    def __init__(self, f):
        self.f = np.asarray(f)
        self.calls = 0

    def compute(self, pos, t, forces_out):
        self.calls += 1
        forces_out[0] += self.f


def test_extra_force_is_integrated_with_the_pair_forces():
    st = systems.droplet(0.9, TABLE_IV, seed=1)
    pull = _Pull([3.0, 0.0, -1.0])
    sim = Simulation(st, TABLE_IV, extra_forces=[pull])
    p0 = st.momentum()
    sim.run(50, progress=False)
    assert pull.calls == 51  # initial evaluation + one per step
    # pair forces cancel: total momentum grows as F t
    np.testing.assert_allclose(st.momentum() - p0, pull.f * st.time, rtol=1e-9, atol=1e-9)


def test_walls_stay_frozen_and_keep_their_velocity():
    st, _ = systems.channel((3.0, 3.0), 3.0, TABLE_IV, wall_velocity=(0.0, 0.5), jitter=0.3)
    wall = st.ptype == WALL
    rest = wall & (st.vel[:, 0] == 0.0)
    moving = wall & ~rest
    pos0, vel0 = st.pos.copy(), st.vel[wall].copy()
    Simulation(st, TABLE_IV).run(20, progress=False)
    np.testing.assert_array_equal(st.pos[rest], pos0[rest])  # a wall at rest never moves
    np.testing.assert_array_equal(st.vel[wall], vel0)  # forces never change wall velocities
    shift = st.pos[moving] - pos0[moving]
    np.testing.assert_allclose(shift, np.tile([0.5 * st.time, 0, 0], (moving.sum(), 1)), atol=1e-12)
    assert np.abs(st.vel[st.ptype == FLUID, 0]).max() > 0.01  # the moving wall drags the fluid


def test_input_validation():
    with pytest.raises(ValueError, match="eta must be a finite number > 0"):
        FluidParams(eta=-1.0)
    with pytest.raises(ValueError, match="kbt must be a finite number >= 0"):
        FluidParams(kbt=-1.0)
    with pytest.raises(ValueError, match="unknown FluidParams keys"):
        FluidParams.from_dict({"viscosity": 1.0})
    assert FluidParams.from_dict(TABLE_IV.to_dict()) == TABLE_IV
    with pytest.raises(ValueError, match=r"pos must have shape \(n, 3\)"):
        ParticleState.from_positions(np.zeros((4, 2)), (3, 3, 3))
    with pytest.raises(ValueError, match="ptype must be FLUID=0, WALL=1 or BODY=2, got 7"):
        ParticleState.from_positions(np.zeros((2, 3)), (3, 3, 3), ptype=np.array([0, 7]))
    st = small_box()
    with pytest.raises(ValueError, match="n_steps must be an int >= 0"):
        Simulation(st, P1).run(-1)
    with pytest.raises(ValueError, match="out_dir is required"):
        Simulation(st, P1, checkpoint_every=10)
    with pytest.raises(ValueError, match="has no compute"):
        Simulation(st, P1, extra_forces=[object()])


def test_table_iv_preset_and_derived_quantities():
    p = TABLE_IV
    assert (p.rc, p.d0, p.mass, p.eta, p.p0, p.pb, p.nu, p.kbt, p.dt) == (
        1.0, 30.0, 1.0, 100.0, 6400.0, 6200.0, 7.0, 1e-6, 0.002,
    )  # fmt: skip
    assert p.rho0 == 30.0 and p.pressure0 == 200.0 and p.h == pytest.approx(1 / 3)
    assert p.sound_speed == pytest.approx(38.6437, rel=1e-5)
    assert p.acoustic_number == pytest.approx(0.2319, rel=1e-3)


def test_no_slip_walls_mirror_the_flow_velocity():
    """Fluid sliding at u over resting walls: with mirrored wall velocities (2*0 - u) the
    fluid-wall friction doubles exactly (kbt = 0, zero spins)."""
    from sdpd import cells, forces

    st, _ = systems.channel((3.0, 3.0), 3.0, TABLE_IV.replace(kbt=0.0), jitter=0.3)
    fluid = st.ptype == FLUID
    st.vel[fluid, 0] = 0.3
    p = TABLE_IV.replace(kbt=0.0)
    nl = cells.build(st.pos, st.box, st.periodic, 1.2)

    def fluid_force(vel, boundary):
        f, _, _ = forces.compute(st.pos, vel, st.spin, st.box, st.periodic, nl, p,
                                 ptype=st.ptype, boundary=boundary)  # fmt: skip
        return f[fluid].sum(axis=0)

    f_rest = fluid_force(0 * st.vel, FROZEN)  # conservative part only
    f_plain = fluid_force(st.vel, FROZEN)
    f_noslip = fluid_force(st.vel, MirrorWalls())
    assert f_plain[0] - f_rest[0] < -1.0  # the walls drag the fluid back
    np.testing.assert_allclose(f_noslip - f_rest, 2 * (f_plain - f_rest), rtol=1e-9, atol=1e-9)


def _check_reference(pos, vel, spin, force, torque, dens, mass, ptype, c2, d0, nu, dth, lim):
    """The checks as one plain loop over particles, in index order."""
    for i in range(len(pos)):
        for c in range(3):
            for code, arr in enumerate((pos, vel, spin, force, torque)):
                if not np.isfinite(arr[i, c]):
                    return code, i, arr[i, c]
        if not (np.isfinite(dens[i]) and dens[i] > 0):
            return 5, i, dens[i]
    a = np.where(ptype == 1, -np.inf, (np.sqrt(c2 * (dens / d0) ** (nu - 1) / mass)
                                       + np.linalg.norm(vel, axis=1)) * dth)  # fmt: skip
    worst = int(np.argmax(a))  # first of equal maxima
    return (6 if a[worst] > lim else -1), worst, a[worst]


@pytest.mark.parametrize("n", [1, 63, 64, 1000, 4097])
def test_parallel_checks_equal_the_plain_loop(n):
    from sdpd.checks import check_state as _check

    rng = np.random.default_rng(n)
    arrs = [rng.normal(size=(n, 3)) for _ in range(5)]
    dens = rng.uniform(25, 35, n)
    mass = np.ones(n)
    ptype = rng.integers(0, 3, n)
    args = (6400 * 7 / 30, 30.0, 7.0, 0.006, 1.0)
    cases = [()]
    cases += [(k, int(rng.integers(n)), c) for k in range(5) for c in (0, 2)]
    cases += [(5, int(rng.integers(n)), 0)]
    for case in cases:
        a = [x.copy() for x in arrs]
        d = dens.copy()
        v = a[1]
        v[:, 0] = np.round(v[:, 0])  # ties in the acoustic number
        if case:
            k, i, c = case
            j = min(n - 1, i + 1)
            if k < 5:
                a[k][i, c] = np.nan
                a[(k + 1) % 5][j, 0] = np.inf  # a later particle is bad too
            else:
                d[i] = -1.0
        for lim in (0.1, 1e9):
            got = _check(*a, d, mass, ptype, *args[:4], lim)
            want = _check_reference(*a, d, mass, ptype, *args[:4], lim)
            assert got[0] == want[0] and got[1] == want[1]
            assert got[2] == want[2] or (np.isnan(got[2]) and np.isnan(want[2]))


def test_block_profile_is_the_count_weighted_mean_with_blocked_errors():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(40, 5))
    c = rng.integers(1, 9, size=(40, 5)).astype(float)
    mean, sem = profiles.block_profile(u, c, nblocks=4)
    np.testing.assert_allclose(mean, (u * c).sum(0) / c.sum(0), rtol=1e-14)
    # brute force: the four blocks of ten samples, their weighted means, their spread / 2
    b = np.array([(u[k : k + 10] * c[k : k + 10]).sum(0) / c[k : k + 10].sum(0)
                  for k in range(0, 40, 10)])  # fmt: skip
    np.testing.assert_allclose(sem, b.std(axis=0, ddof=1) / 2.0, rtol=1e-14)
    # a steady profile has zero error; an empty bin has mean 0 and no NaN
    c[:, 2] = 0.0
    mean, sem = profiles.block_profile(np.ones((40, 5)), c, nblocks=4)
    assert np.all(sem == 0.0) and mean[2] == 0.0 and np.all(mean[[0, 1, 3, 4]] == 1.0)
    with pytest.raises(ValueError, match="nblocks"):
        profiles.block_profile(u, c, nblocks=41)
    with pytest.raises(ValueError, match="n_samples, nbins"):
        profiles.block_profile(u, c[:, :3])
    with pytest.raises(ValueError, match="n_avg"):
        validation.run_channel(TABLE_IV, g=0.3, n_steps=100, n_avg=10, sample_every=10)
    for bad in (0.5, float("nan"), "4", True):
        with pytest.raises(ValueError, match="wall_ratio_max must be a finite number >= 1"):
            validation.run_channel(TABLE_IV, g=0.3, wall_rule="extrapolated", wall_ratio_max=bad)
    for bad in (-0.1, 1.5, float("nan"), "0.5"):
        with pytest.raises(ValueError, match="jitter must be a number in"):
            validation.run_channel(TABLE_IV, g=0.3, jitter=bad)
    with pytest.raises(ValueError, match="reflection must be one of"):
        validation.run_channel(TABLE_IV, g=0.3, reflection="diffuse")
    for bad in (0.5, float("nan"), "2", True):
        with pytest.raises(ValueError, match="wall_thickness must be None or a finite number"):
            validation.run_channel(TABLE_IV, g=0.3, wall_thickness=bad)


@pytest.mark.parametrize("mode", ["bounce-back", "specular"])
def test_reflecting_walls_turn_back_crossing_particles_by_mode(mode):

    pos = np.array([[1.0, 1.0, -0.1], [1.0, 1.0, 2.3], [2.0, 2.0, 1.0], [1.5, 1.5, -0.2]])
    ptype = np.array([FLUID, FLUID, FLUID, WALL])
    st = ParticleState.from_positions(pos, np.array([3.0, 3.0, 3.0]), (True, True, False),
                                      ptype=ptype, mass=2.0)  # fmt: skip
    v0 = np.array([[0.3, -0.2, -1.0], [0.5, 0.1, 0.4], [0.7, 0.7, 0.7], [0.0, 0.0, 0.0]])
    st.vel[:] = v0
    walls = ReflectingWalls(2, 0.0, 2.0, (-0.5, 0.0, 0.0), (0.5, 0.0, 0.0), mode=mode)
    walls.apply(st)
    np.testing.assert_allclose(st.pos[:, 2], [0.1, 1.7, 1.0, -0.2])  # walls and insiders stay
    if mode == "bounce-back":  # v -> 2 u_wall - v
        np.testing.assert_allclose(st.vel[0], [-1.3, 0.2, 1.0])
        np.testing.assert_allclose(st.vel[1], [0.5, -0.1, -0.4])
    else:  # only the normal component, tangential velocity (and no friction) kept
        np.testing.assert_allclose(st.vel[0], [0.3, -0.2, 1.0])
        np.testing.assert_allclose(st.vel[1], [0.5, 0.1, -0.4])
    np.testing.assert_array_equal(st.vel[2:], v0[2:])
    np.testing.assert_allclose(walls.impulse_lo, 2.0 * (st.vel[0] - v0[0]))
    np.testing.assert_allclose(walls.impulse_hi, 2.0 * (st.vel[1] - v0[1]))
    with pytest.raises(ValueError, match="mode must be one of"):
        ReflectingWalls(2, 0.0, 2.0, mode="diffuse")


def test_planar_no_slip_walls_extrapolate_a_linear_shear_exactly():
    """u_x = gamma z above a resting wall at z = 0: the extrapolated ghost velocity of a wall
    particle at depth d is -gamma d (where d / <h> <= ratio_max); the mirror rule gives
    -gamma <h> instead, which differs from the mirror value except where d = <h>."""
    from sdpd import cells, forces

    p = TABLE_IV.replace(kbt=0.0)
    st, (lo, hi) = systems.channel((3.0, 3.0), 3.0, p, jitter=0.3)
    fluid = st.ptype == FLUID
    gamma = 0.7
    st.vel[:] = 0.0
    st.vel[fluid, 0] = gamma * st.pos[fluid, 2]
    nl = cells.build(st.pos, st.box, st.periodic, 1.2)
    lower = np.flatnonzero((st.ptype == WALL) & (st.pos[:, 2] < lo))
    # only wall particles with fluid within r_c get a ghost velocity (brute force, minimum image)
    dx = st.pos[lower, None, :] - st.pos[None, fluid, :]
    dx[..., :2] -= st.box[:2] * np.round(dx[..., :2] / st.box[:2])
    seen = (np.einsum("ijk,ijk->ij", dx, dx) < p.rc**2).any(axis=1)
    assert 0 < seen.sum() < len(lower)
    lower = lower[seen]
    depth = lo - st.pos[lower, 2]

    def ghosts(rule):
        buf = forces.ForceBuffers(st.n, nl.index.shape[0])
        forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, p, ptype=st.ptype,
                       boundary=rule, buffers=buf)  # fmt: skip
        return buf.pd[lower, 0].copy()

    planes = NoSlipPlanes(2, lo, hi, ratio_max=1e6)
    np.testing.assert_allclose(ghosts(planes), -gamma * depth, rtol=1e-12, atol=1e-13)
    mirror = ghosts(MirrorWalls())
    assert np.max(np.abs(mirror + gamma * depth)) > 0.05 * gamma  # the mirror rule is not exact
    # capped: deep particles get at most ratio_max times the mirror rule's correction
    capped = ghosts(NoSlipPlanes(2, lo, hi, ratio_max=2.0))
    np.testing.assert_allclose(capped, np.maximum(-gamma * depth, 2.0 * mirror), rtol=1e-12,
                               atol=1e-13)  # fmt: skip
    with pytest.raises(ValueError, match="wall particles lie between the planes"):
        ghosts(NoSlipPlanes(2, lo - 0.5, hi))  # the plane is not the wall surface
    for bad in [dict(axis=3, lo=0.0, hi=1.0), dict(axis=2, lo=1.0, hi=1.0),
                dict(axis=2, lo=0.0, hi=1.0, ratio_max=0.5)]:  # fmt: skip
        with pytest.raises(ValueError, match="NoSlipPlanes"):
            NoSlipPlanes(**bad)
    for cap in (True, "4", float("inf")):
        with pytest.raises(ValueError, match="NoSlipPlanes.ratio_max must be a finite number"):
            NoSlipPlanes(2, 0.0, 1.0, ratio_max=cap)  # type: ignore[arg-type]


@pytest.mark.parametrize("flow", [{"g": 0.3}, {"wall_speed": 0.5}], ids=["poiseuille", "couette"])
def test_channel_run_resumes_from_its_checkpoint_to_the_same_result(tmp_path, monkeypatch, flow):
    """A channel run stopped after its step-105 checkpoint and called again ends with exactly
    the result of the uninterrupted run (particles, running averages, wall impulses, and the
    wall forces of steps 101-105, summed but not yet sampled)."""
    from sdpd import simulation

    kw = dict(length=(3.0, 3.0), gap=3.0, n_steps=120, n_avg=60, seed=3, **flow)
    ref = validation.run_channel(TABLE_IV, **kw)
    ck = tmp_path / "channel.npz"
    save = simulation.Simulation.save_checkpoint

    class Interrupted(Exception):
        pass

    def save_then_stop(self, path=None):  # type: ignore[no-untyped-def]
        out = save(self, path)
        if self.state.step == 105:
            raise Interrupted
        return out

    monkeypatch.setattr(simulation.Simulation, "save_checkpoint", save_then_stop)
    with pytest.raises(Interrupted):
        validation.run_channel(TABLE_IV, checkpoint=ck, checkpoint_every=35, **kw)
    monkeypatch.setattr(simulation.Simulation, "save_checkpoint", save)
    res = validation.run_channel(TABLE_IV, checkpoint=ck, checkpoint_every=35, **kw)
    assert json.dumps(res, sort_keys=True) == json.dumps(ref, sort_keys=True)
    # the finished checkpoint returns the result again; other arguments are refused
    assert json.dumps(validation.run_channel(TABLE_IV, checkpoint=ck, **kw), sort_keys=True) == \
        json.dumps(ref, sort_keys=True)  # fmt: skip
    with pytest.raises(ValueError, match="other arguments"):
        validation.run_channel(TABLE_IV, checkpoint=ck, **{**kw, "seed": 4})
    with pytest.raises(ValueError, match="checkpoint_every must be an int >= 0"):
        validation.run_channel(TABLE_IV, checkpoint=ck, checkpoint_every=-1, **kw)
    with pytest.raises(ValueError, match="checkpoint .a file path. is required"):
        validation.run_channel(TABLE_IV, checkpoint_every=40, **kw)


def test_channel_wall_forces_are_averaged_over_every_step_of_the_window():
    """The wall pair force (and Couette's stress) is the mean over all steps of the averaging
    window, whatever the sampling interval: sampling every step gives the same mean to
    round-off. At k_B T = 1 a single step's force is dominated by the random pair forces."""
    p = TABLE_IV.at_density(12.0).replace(kbt=1.0)
    kw = dict(length=(3.0, 3.0), gap=3.0, wall_speed=0.5, n_steps=80, n_avg=40, seed=1)
    every = validation.run_channel(p, sample_every=1, **kw)
    tenth = validation.run_channel(p, sample_every=10, **kw)
    np.testing.assert_allclose(tenth["wall_pair_force"], every["wall_pair_force"], rtol=1e-12)
    assert 0 < tenth["eta_err"] < np.inf


def test_melt_erases_the_starting_lattice_planes_and_hands_over_a_fresh_state():
    p = TABLE_IV.replace(kbt=1e-6)
    st, (z0, z1) = systems.channel((3.0, 3.0), 3.0, p, jitter=0.5, seed=2)
    cold, _ = systems.channel((3.0, 3.0), 3.0, p, jitter=0.5, seed=2)
    spacing = 3.0 / np.ceil(3.0 * p.d0 ** (1 / 3) - 1e-9)
    before = systems.layer_order(st, spacing=spacing, lo=0.5, hi=2.5)
    walls = st.pos[st.ptype == WALL].copy()
    st.step, st.time = 5, 0.01
    out = systems.melt(st, p, n_steps=400, kbt=1.0, seed=3,
                     constraints_factory=lambda: [ReflectingWalls(2, z0, z1)])  # fmt: skip
    after = systems.layer_order(out, spacing=spacing, lo=0.5, hi=2.5)
    assert before > 0.5 and after < 0.15, (before, after)
    fluid = out.ptype == FLUID
    assert out.step == 0 and out.time == 0.0 and not out.forces_valid
    assert np.all((out.pos[fluid, 2] >= z0) & (out.pos[fluid, 2] <= z1))  # the walls held
    np.testing.assert_array_equal(out.pos[out.ptype == WALL], walls)
    # velocities redrawn at the fluid's own (athermal) temperature, zero momentum
    ke = 0.5 * (out.mass[fluid, None] * out.vel[fluid] ** 2).sum() / fluid.sum()
    assert ke < 1e-5 and np.abs((out.mass[:, None] * out.vel).sum(0)).max() < 1e-10
    # the same steps at the athermal temperature keep the planes: the melt is thermal
    cold = systems.melt(cold, p, n_steps=400, kbt=1e-6, seed=3,
                      constraints_factory=lambda: [ReflectingWalls(2, z0, z1)])  # fmt: skip
    kept = systems.layer_order(cold, spacing=spacing, lo=0.5, hi=2.5)
    assert kept > 0.35 and kept > 3 * after, (kept, after)
    for bad, match in (({"n_steps": -1}, "n_steps"), ({"n_steps": 10, "kbt": 0.0}, "kbt")):
        with pytest.raises(ValueError, match=match):
            systems.melt(st, p, **bad)
    with pytest.raises(ValueError, match="melt_steps"):
        validation.run_channel(p, g=0.3, melt_steps=1.5)
    with pytest.raises(ValueError, match="melt_kbt"):
        validation.run_reverse_poiseuille(p, melt_steps=10, melt_kbt=float("nan"))
    rp = validation.run_reverse_poiseuille(
        p, box=(3.0, 3.0, 6.0), n_steps=40, n_avg=30, melt_steps=5
    )
    assert rp["melt_steps"] == 5 and rp["melt_kbt"] == 1.0 and 0.0 <= rp["layer_order"] <= 1.0
    with pytest.raises(ValueError, match="layer_order|no fluid"):
        systems.layer_order(out, spacing=spacing, lo=10.0, hi=11.0)


def test_an_interrupted_melt_resumes_bit_for_bit_and_a_finished_one_is_not_run_again(
    tmp_path, monkeypatch, kill_after
):
    p = TABLE_IV.replace(kbt=1e-6)

    def fresh():
        return systems.channel((3.0, 3.0), 3.0, p, jitter=0.5, seed=2)[0]

    kw = dict(n_steps=40, kbt=1.0, seed=3, checkpoint_every=10, metadata={"run": "x"})
    whole = systems.melt(fresh(), p, checkpoint=tmp_path / "a.npz", **kw)
    plain = systems.melt(fresh(), p, n_steps=40, kbt=1.0, seed=3)  # checkpoints change nothing
    np.testing.assert_array_equal(plain.pos, whole.pos)
    kill_after(25)
    with pytest.raises(KeyboardInterrupt):
        systems.melt(fresh(), p, checkpoint=tmp_path / "b.npz", **kw)
    monkeypatch.undo()
    assert io.load_checkpoint(tmp_path / "b.npz")[0].step == 20
    resumed = fresh()
    out = systems.melt(resumed, p, checkpoint=tmp_path / "b.npz", **kw)
    assert out is resumed and out.step == 0 and out.time == 0.0  # handed over as a fresh run
    for name in ("pos", "vel", "spin", "ptype"):
        np.testing.assert_array_equal(getattr(out, name), getattr(whole, name))
    kill_after(0)  # a finished melt takes no step
    again = systems.melt(fresh(), p, checkpoint=tmp_path / "a.npz", **kw)
    monkeypatch.undo()
    np.testing.assert_array_equal(again.pos, whole.pos)
    for bad in ({"n_steps": 30}, {"seed": 4}, {"metadata": {"run": "y"}}):
        with pytest.raises(ValueError, match="a.npz: the melt checkpoint belongs to another"):
            systems.melt(fresh(), p, checkpoint=tmp_path / "a.npz", **{**kw, **bad})
    with pytest.raises(ValueError, match="checkpoint_every must be an int >= 1, got 0"):
        systems.melt(fresh(), p, checkpoint=tmp_path / "c.npz", **{**kw, "checkpoint_every": 0})


def test_the_wall_boundary_is_one_object_checked_before_any_work():
    from sdpd import cells, forces
    from sdpd.integrate import VelocityVerlet

    for bad in (True, False, "mirror"):
        with pytest.raises(ValueError, match=r"boundary must be a sdpd.walls boundary \(Frozen"):
            VelocityVerlet(TABLE_IV, boundary=bad)  # type: ignore[arg-type]
    st, (lo, hi) = systems.channel((3.0, 3.0), 3.0, TABLE_IV.replace(kbt=0.0), jitter=0.3)
    nl = cells.build(st.pos, st.box, st.periodic, 1.2)
    for rule in (MirrorWalls(), NoSlipPlanes(2, lo, hi)):
        with pytest.raises(ValueError, match="needs ptype"):
            forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, TABLE_IV,
                           boundary=rule)  # fmt: skip
    f0, _, _ = forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, TABLE_IV)
    f1, _, _ = forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, TABLE_IV,
                              ptype=st.ptype, boundary=FROZEN)  # fmt: skip
    np.testing.assert_array_equal(f0, f1)


def test_wrapped_positions_lie_in_the_half_open_box() -> None:
    """Periodic axes map into [0, L) strictly: a tiny negative coordinate, which floor-division
    rounds up to L, wraps to 0 (a periodic cKDTree refuses L); a non-periodic axis is kept."""
    pos = np.array([[-1e-17, 3.0, -0.5], [7.25, -3.5, 4.0], [2.999999999999999, 1.0, 1.0]])
    st = ParticleState.from_positions(pos, (3.0, 3.0, 3.0), (True, True, False))
    w = st.wrapped_positions()
    assert np.all(w[:, :2] >= 0.0) and np.all(w[:, :2] < 3.0)
    np.testing.assert_array_equal(w[:, 2], pos[:, 2])
    np.testing.assert_allclose(w[:, :2], [[0.0, 0.0], [1.25, 2.5], [2.999999999999999, 1.0]])
