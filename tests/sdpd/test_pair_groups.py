"""Pair groups (`ParticleState.group`): two particles of the same nonzero group exert no pair
force on each other, every other pair acts as before, densities count every neighbour; the
robot's option `SwimPreset.robot_pairs=False` puts its particles in one group."""

from __future__ import annotations

import numpy as np
import pytest
from test_forces import reference, system

from sdpd import TABLE_IV, ParticleState, Simulation, cells, forces, noise, swim, systems
from sdpd.kernel import grad_factor

P1 = TABLE_IV.replace(kbt=1.0)


def groups(n: int) -> np.ndarray:
    """Two bodies (groups 1 and 2) among ungrouped particles."""
    g = np.zeros(n, dtype=np.int64)
    g[:60] = 1
    g[60:110] = 2
    return g


def reference_grouped(pos, vel, spin, box, per, params, group, seed, step):
    """The all-pairs numpy reference with the pairs of one nonzero group removed from the
    forces (not from the densities): the sum over the remaining pairs of each particle."""
    n = len(pos)
    same = (group[:, None] == group[None, :]) & (group[:, None] > 0)
    f_all, t_all, dens = reference(pos, vel, spin, box, per, params, seed=seed, step=step)
    # the forces of the same-group pairs alone: the reference on each body's particles, with
    # the densities of the whole system (its pressures and frictions depend on them)
    f, t = f_all.copy(), t_all.copy()
    for g in np.unique(group[group > 0]):
        idx = np.flatnonzero(group == g)
        fg, tg = _pair_sums(pos, vel, spin, box, per, params, dens, idx, seed, step)
        f[idx] -= fg
        t[idx] -= tg
    assert same.sum() > 2 * n  # the groups do hold interacting pairs
    return f, t, dens


def _pair_sums(pos, vel, spin, box, per, params, dens, idx, seed, step):
    """sum_j F_ij and -1/2 sum_j r_ij x F_ij over j in idx, for i in idx (densities given)."""
    L = np.where(per, box, 0.0)
    p = pos[idx]
    d = p[:, None, :] - p[None, :, :]
    d -= L * np.rint(np.divide(d, L, out=np.zeros_like(d), where=L > 0))
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    near = r < params.rc
    de = dens[idx]
    Pr = params.p0 * (de / params.d0) ** params.nu - params.pb
    F = np.where(near, grad_factor(np.where(near, r, 1.0), params.rc), 0.0)
    e = np.divide(d, r[..., None], out=np.zeros_like(d), where=near[..., None])
    fc = ((Pr / de**2)[:, None] + (Pr / de**2)[None, :]) * F
    gam = 20 * params.eta / 7 * F / (de[:, None] * de[None, :])
    v = vel[idx][:, None, :] - vel[idx][None, :, :]
    ev = (e * v).sum(-1)
    w = spin[idx][:, None, :] + spin[idx][None, :, :]
    f = fc[..., None] * d - gam[..., None] * (v + ev[..., None] * e)
    f -= 0.5 * gam[..., None] * np.cross(d, w)
    if params.kbt > 0:
        ii, jj = np.nonzero(near)
        S = noise.pair_noise_matrix(seed, step, idx[ii], idx[jj])
        sig = 2 * np.sqrt(params.kbt * gam[ii, jj] / params.dt)
        f[ii, jj] += sig[:, None] * np.einsum("kab,kb->ka", S, e[ii, jj])
    f = np.where(near[..., None], f, 0.0)
    return f.sum(axis=1), -0.5 * np.cross(d, f).sum(axis=1)


@pytest.mark.parametrize("periodic", [(True, True, True), (False,) * 3])
def test_grouped_forces_equal_all_pairs_without_the_same_group_pairs(periodic):
    pos, vel, spin, box, per = system(periodic=periodic)
    g = groups(len(pos))
    nl = cells.build(pos, box, per, P1.rc + 0.3)
    f, t, d = forces.compute(pos, vel, spin, box, per, nl, P1, seed=7, step=11, group=g)
    fr, tr, dr = reference_grouped(pos, vel, spin, box, per, P1, g, seed=7, step=11)
    np.testing.assert_allclose(d, dr, rtol=1e-12)
    np.testing.assert_allclose(f, fr, rtol=0, atol=1e-11 * np.abs(fr).max())
    np.testing.assert_allclose(t, tr, rtol=0, atol=1e-11 * np.abs(tr).max())
    # densities count every neighbour: the same bits as without groups; forces do change
    f0, _, d0 = forces.compute(pos, vel, spin, box, per, nl, P1, seed=7, step=11)
    np.testing.assert_array_equal(d, d0)
    assert np.abs(f - f0)[:110].max() > 0.1 * np.abs(f0).max()
    # an ungrouped particle keeps all its pairs, summed in the same order: the same bits
    np.testing.assert_array_equal(f[110:], f0[110:])


def test_two_particles_of_one_group_exert_exactly_no_force_on_each_other():
    pos = np.array([[1.0, 1.0, 1.0], [1.3, 1.1, 0.9]])
    vel = np.array([[0.5, -0.2, 0.1], [-0.3, 0.4, 0.0]])
    spin = np.array([[0.1, 0.2, 0.3], [-0.2, 0.0, 0.5]])
    box, per = np.array([5.0, 5.0, 5.0]), np.array([False] * 3)
    nl = cells.build(pos, box, per, P1.rc + 0.2)
    for g, zero in (([1, 1], True), ([1, 2], False), ([0, 0], False), ([3, 0], False)):
        f, t, d = forces.compute(pos, vel, spin, box, per, nl, P1, seed=1, step=2,
                                 group=np.array(g))  # fmt: skip
        assert bool(np.all(f == 0.0) and np.all(t == 0.0)) is zero, g
    f11, _, d11 = forces.compute(pos, vel, spin, box, per, nl, P1, group=np.array([1, 1]))
    f00, _, d00 = forces.compute(pos, vel, spin, box, per, nl, P1)
    np.testing.assert_array_equal(d11, d00)
    assert np.abs(f00).max() > 1.0


def test_groups_that_pair_nothing_give_the_ungrouped_bits():
    """Every particle in a group of its own runs the grouped loop yet drops no pair: the same
    bits as no groups (the loop keeps every other pair exactly as the plain one does)."""
    pos, vel, spin, box, per = system(n=800, box=(4.0, 3.5, 3.5))
    nl = cells.build(pos, box, per, P1.rc + 0.3)
    own = np.arange(1, len(pos) + 1, dtype=np.int64)
    a = forces.compute(pos, vel, spin, box, per, nl, P1, seed=4, step=9, group=own)
    b = forces.compute(pos, vel, spin, box, per, nl, P1, seed=4, step=9)
    c = forces.compute(pos, vel, spin, box, per, nl, P1, seed=4, step=9,
                       group=np.zeros(len(pos), dtype=np.int64))  # fmt: skip
    for x, y, z in zip(a, b, c, strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(z, y)


def test_momentum_and_angular_momentum_conserved_with_groups():
    st = systems.droplet(1.0, P1, kbt=1.0, seed=3)
    st.group[: st.n // 3] = 1
    st.group[st.n // 3 : st.n // 2] = 2
    omega = np.array([0.5, 0.2, -0.8])
    st.vel += np.cross(omega, st.pos - st.pos.mean(axis=0)) + np.array([0.2, 0.0, -0.1])
    p0, L0 = st.momentum(), st.angular_momentum()
    sim = Simulation(st, P1, seed=9)
    worst = np.zeros(2)

    def rec(s):
        worst[0] = max(worst[0], float(np.abs(s.state.momentum() - p0).max()))
        worst[1] = max(worst[1], float(np.abs(s.state.angular_momentum() - L0).max()))

    sim.run(500, callbacks=[(50, rec)], progress=False)
    assert worst[0] < 1e-11 * np.abs(st.mass[:, None] * st.vel).sum()
    assert worst[1] < 1e-10 * np.abs(L0).max()


def test_group_is_checkpointed_and_a_restart_is_bit_for_bit(tmp_path):
    st = systems.periodic_box((2.8, 2.8, 2.8), P1, kbt=1.0, jitter=0.3, seed=1)
    st.group[::3] = 1
    sim = Simulation(st, P1, seed=11)
    sim.run(10, progress=False)
    ck = sim.save_checkpoint(tmp_path / "ck.npz")
    sim.run(15, progress=False)
    sim2 = Simulation.from_checkpoint(ck)
    np.testing.assert_array_equal(sim2.state.group, st.group)
    sim2.run(15, progress=False)
    for name in ("pos", "vel", "spin", "force", "density"):
        np.testing.assert_array_equal(getattr(sim2.state, name), getattr(st, name), err_msg=name)


def test_bad_groups_are_refused_naming_the_parameter():
    st = ParticleState.from_positions(np.zeros((3, 3)), (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match=r"group must have shape \(3,\) and values >= 0.*-1"):
        ParticleState(st.pos, st.vel, st.spin, st.mass, st.inertia, st.ptype, st.box,
                      st.periodic, group=np.array([0, -1, 0]))  # fmt: skip
    pos, vel, spin, box, per = system(n=50)
    nl = cells.build(pos, box, per, P1.rc)
    with pytest.raises(ValueError, match=r"group must have shape \(50,\)"):
        forces.compute(pos, vel, spin, box, per, nl, P1, group=np.zeros(49, dtype=np.int64))
    with pytest.raises(ValueError, match="robot_pairs"):
        swim.with_(swim.PRESETS["smoke"], robot_pairs="no")


def test_robot_pairs_off_groups_the_robot_alone():
    preset = swim.with_(swim.PRESETS["smoke"], robot_pairs=False)
    s = swim.build_system(preset, preset.schedule(3.0))
    r = s.robot
    robot = r.offset + np.arange(r.n_particles)
    np.testing.assert_array_equal(np.flatnonzero(s.state.group), robot)
    assert (s.state.group[r.offset :] == 1).all()
    on = swim.build_system(swim.PRESETS["smoke"], preset.schedule(3.0))
    assert not on.state.group.any()
    np.testing.assert_array_equal(on.state.pos, s.state.pos)  # same system, only the pairs differ
