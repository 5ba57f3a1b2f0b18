"""The virial stress split of sdpd.stress: it sums exactly the solver's own pair forces, equals a
brute-force numpy sum, and vanishes where Eq. A1 says it must."""

from __future__ import annotations

import numpy as np
import pytest

from sdpd import TABLE_IV, cells, forces, profiles, stress, systems, validation
from sdpd.kernel import grad_factor
from sdpd.pairdata import pair_constants
from sdpd.state import FLUID, ParticleState
from sdpd.walls import FROZEN, MirrorWalls, NoSlipPlanes

P = TABLE_IV.replace(kbt=0.0)


def state_of(pos, vel, spin, box, periodic):
    st = ParticleState.from_positions(pos, np.asarray(box, float), periodic)
    st.vel[:] = vel
    st.spin[:] = spin
    nl = cells.build(st.pos, st.box, st.periodic, P.rc)
    forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, P, force=st.force,
                   torque=st.torque, density=st.density)  # fmt: skip
    return st, nl


def raw_virial(st, nl, lo=-np.inf, hi=np.inf, axis=2):
    buf = forces.prepare(st.pos, st.vel, st.spin, nl, P)
    out = np.zeros((3, 3, 3))
    stress.pair_virial(
        buf.xpos, nl.arrays, buf.pd, buf.ccount, buf.cindex, np.ones(st.n, bool),
        pair_constants(P), axis, lo, hi, 0.0, out,
    )  # fmt: skip
    return out


def test_pair_virial_of_a_droplet_equals_sum_of_positions_times_solver_forces():
    # non-periodic: sum_pairs r_ij (x) F_ij = sum_i r_i (x) F_i, with F_i from forces.compute
    rng = np.random.default_rng(3)
    pos = rng.random((500, 3)) * 2.5
    st, nl = state_of(pos, rng.normal(size=(500, 3)), rng.normal(size=(500, 3)), (3, 3, 3),
                      (False,) * 3)  # fmt: skip
    parts = raw_virial(st, nl)
    expect = np.einsum("ia,ib->ab", st.pos, st.force)
    np.testing.assert_allclose(
        parts.sum(axis=0), expect, rtol=1e-10, atol=1e-8 * np.abs(expect).max()
    )


def test_dissipative_and_rotational_parts_vanish_for_a_rigid_rotation():
    rng = np.random.default_rng(4)
    pos = rng.random((400, 3)) * 2.5
    omega = np.array([0.3, -0.7, 0.5])
    vel = np.cross(omega, pos) + np.array([1.0, 2.0, 3.0])
    st, nl = state_of(pos, vel, np.tile(omega, (400, 1)), (3, 3, 3), (False,) * 3)
    parts = raw_virial(st, nl)
    scale = np.abs(raw_virial(*state_of(pos, rng.normal(size=(400, 3)), 0 * pos, (3, 3, 3),
                                        (False,) * 3))[1]).max()  # fmt: skip
    assert np.abs(parts[1] + parts[2]).max() < 1e-11 * scale
    assert np.abs(parts[0]).max() > 0  # the pressure part does not care


def brute_slab(st, lo, hi, axis=2):
    L = np.where(st.periodic, st.box, 0.0)
    x = st.pos - st.box * np.floor(st.pos / st.box) * st.periodic
    d = x[:, None] - x[None, :]
    d -= L * np.rint(np.divide(d, L, out=np.zeros_like(d), where=L > 0))
    r = np.linalg.norm(d, axis=-1)
    iu = np.triu_indices(st.n, 1)
    d, r = d[iu], r[iu]
    mid = x[iu[0], axis] - 0.5 * d[:, axis]  # midpoint on the minimum-image segment
    mid -= L[axis] * np.floor(mid / L[axis]) if L[axis] > 0 else 0.0
    keep = (r < P.rc) & (mid >= lo) & (mid < hi)
    i, j, d, r = iu[0][keep], iu[1][keep], d[keep], r[keep]
    e = d / r[:, None]
    F = grad_factor(r, P.rc)
    dens = st.density
    aP = (P.p0 * (dens / P.d0) ** P.nu - P.pb) / dens**2
    g = P.gamma_prefactor * F / (dens[i] * dens[j])
    v = st.vel[i] - st.vel[j]
    f = [
        ((aP[i] + aP[j]) * F)[:, None] * d,
        -g[:, None] * (v + np.sum(e * v, 1)[:, None] * e),
        -0.5 * g[:, None] * np.cross(d, st.spin[i] + st.spin[j]),
    ]
    vol = np.prod(np.delete(st.box, axis)) * (hi - lo)
    return [-np.einsum("ka,kb->ab", d, fk) / vol for fk in f]


@pytest.mark.parametrize("periodic", [(True, True, True), (True, True, False)])
def test_slab_stress_equals_brute_force(periodic):
    rng = np.random.default_rng(5)
    box = np.array([3.0, 3.2, 3.4])
    pos = rng.random((450, 3)) * box + rng.integers(-1, 2, (450, 3)) * box * periodic
    st, nl = state_of(pos, rng.normal(size=(450, 3)), rng.normal(size=(450, 3)), box, periodic)
    lo, hi = (2.9, 3.4) if periodic[2] else (1.0, 2.3)  # across the periodic face, or inside
    got = stress.shear_stress(st, P, axis=2, lo=lo, hi=hi)
    for part, ref in zip(stress.PARTS[:3], brute_slab(st, lo, hi), strict=True):
        np.testing.assert_allclose(got[part], ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


def test_kinetic_part_removes_the_mean_shear_flow():
    rng = np.random.default_rng(6)
    box = np.array([3.0, 3.0, 3.0])
    pos = rng.random((300, 3)) * box
    vel = np.zeros((300, 3))
    vel[:, 0] = 0.4 * pos[:, 2] - 0.2  # a pure linear shear flow: no velocity fluctuations
    st, _ = state_of(pos, vel, 0 * vel, box, (True, True, True))
    got = stress.shear_stress(st, P, axis=2, lo=0.5, hi=2.5)
    assert np.abs(got["kinetic"]).max() < 1e-12
    vel[:, 1] = rng.normal(size=300)  # fluctuations across the flow: -m <dv_y dv_y> / V
    st.vel[:] = vel
    got = stress.shear_stress(st, P, axis=2, lo=0.5, hi=2.5)
    assert got["kinetic"][1, 1] < 0 and abs(got["kinetic"][2, 0]) < 1e-12


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(axis=3, lo=0.0, hi=1.0), "axis"),
        (dict(axis=0, lo=0.0, hi=1.0), "two different axes"),
        (dict(axis=2, lo=1.0, hi=1.0), "empty"),
        (dict(axis=2, lo=0.0, hi=9.0), "exceeds the box"),
    ],
)
def test_bad_slab_is_refused(kw, match):
    rng = np.random.default_rng(0)
    st, _ = state_of(rng.random((50, 3)) * 3, 0, 0, (3, 3, 3), (True, True, True))
    with pytest.raises(ValueError, match=match):
        stress.shear_stress(st, P, types=(FLUID,), **kw)


def test_plane_stress_is_the_force_across_the_plane_walls_and_ghost_velocities_included():
    # sigma(c) A = -(x-force on the particles above c): pairs with both ends above cancel
    st, (z0, z1) = systems.channel((4.0, 4.0), 3.0, P, jitter=0.5, seed=1)
    rng = np.random.default_rng(0)
    st.vel[:] = rng.normal(size=st.vel.shape)
    st.spin[:] = rng.normal(size=st.spin.shape)
    st.vel[st.ptype != FLUID] = 0.0
    planes = [-0.3, 0.0, 0.4, 1.5, 2.9, 3.2]
    for rule in (FROZEN, MirrorWalls(), NoSlipPlanes(2, z0, z1)):
        res = stress.plane_stress(st, P, axis=2, planes=planes, boundary=rule)
        nl = cells.build(st.pos, st.box, st.periodic, P.rc)
        f, _, _ = forces.compute(st.pos, st.vel, st.spin, st.box, st.periodic, nl, P,
                                 ptype=st.ptype, boundary=rule)  # fmt: skip
        expect = [-f[st.pos[:, 2] > c, 0].sum() / 16.0 for c in planes]
        atol = 1e-9 * np.abs(expect).max()
        np.testing.assert_allclose(res["total"], expect, rtol=1e-10, atol=atol)
        parts = res["conservative"] + res["dissipative"] + res["rotational"]
        np.testing.assert_array_equal(parts, res["total"])
    # the ghost velocities matter: without them the wall pairs give another dissipative stress
    mirror = stress.plane_stress(st, P, axis=2, planes=[0.0], boundary=MirrorWalls())
    frozen = stress.plane_stress(st, P, axis=2, planes=[0.0])
    assert abs(mirror["dissipative"][0] - frozen["dissipative"][0]) > 1.0


def test_plane_stress_in_a_periodic_box_balances_the_force_on_each_slab():
    # periodic axis: the force on the slab c1 < z <= c2 is A (sigma(c2) - sigma(c1)), for slabs
    # that wrap around the box too
    rng = np.random.default_rng(5)
    pos = rng.random((1500, 3)) * 3.0
    st, nl = state_of(pos, rng.normal(size=(1500, 3)), rng.normal(size=(1500, 3)), (3, 3, 3),
                      (True,) * 3)  # fmt: skip
    c = np.array([0.2, 1.1, 2.0, 2.95])
    sig = stress.plane_stress(st, P, axis=2, planes=c)["total"]
    z = st.pos[:, 2] % 3.0
    for a, b in [(0, 1), (1, 2), (2, 3)]:
        inside = (z > c[a]) & (z <= c[b])
        np.testing.assert_allclose(st.force[inside, 0].sum(), 9.0 * (sig[b] - sig[a]), rtol=1e-9)
    wrap = (z > c[3]) | (z <= c[0])
    np.testing.assert_allclose(st.force[wrap, 0].sum(), 9.0 * (sig[0] - sig[3]), rtol=1e-9)
    # a plane and its periodic image are the same plane
    np.testing.assert_allclose(stress.plane_stress(st, P, axis=2, planes=c + 3.0)["total"], sig,
                               rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize(
    ("kw", "match"),
    [({"axis": 2, "planes": []}, "planes"), ({"axis": 2, "planes": [np.nan]}, "planes"),
     ({"axis": 0, "planes": [1.0]}, "flow_axis")],
)  # fmt: skip
def test_bad_planes_are_refused(kw, match):
    st, _ = systems.channel((4.0, 4.0), 3.0, P)
    with pytest.raises(ValueError, match=match):
        stress.plane_stress(st, P, **kw)


def test_validation_script_resolution_scan_smoke(tmp_path):
    import json

    from microrobot_experiments.sdpd_jobs import validate as sdpd_validate

    sdpd_validate.main(
        sdpd_validate.parse(["--smoke", "--only", "resolution", "--out", str(tmp_path)])
    )
    scan = json.loads((tmp_path / "resolution.json").read_text())["scan"]
    parts = scan[0]["eta_parts"]
    assert set(parts) == set(stress.PARTS) | {"total"}
    assert abs(sum(parts[p] for p in stress.PARTS) - parts["total"]) < 1e-9 * abs(parts["total"])
    assert (tmp_path / "resolution.png").stat().st_size > 0


def test_validation_script_shear_rate_scan_smoke(tmp_path):
    import json

    from microrobot_experiments.sdpd_jobs import validate as sdpd_validate

    sdpd_validate.main(
        sdpd_validate.parse(["--smoke", "--only", "shear_rate", "--out", str(tmp_path)])
    )
    res = json.loads((tmp_path / "shear_rate.json").read_text())
    (row,) = res["scan"]
    # max_shear_rate is the slope of the fitted profile at z = 0 (finite difference)
    L, g, eta = row["box"][2], row["g"], row["eta_measured"]
    rho = res["params"]["mass"] * res["params"]["d0"]
    eps = 1e-6
    slope = profiles.reverse_poiseuille_profile(np.array([eps]), g, L, rho, eta)[0] / eps
    assert row["max_shear_rate"] == pytest.approx(slope, rel=1e-5)
    assert (tmp_path / "shear_rate.png").stat().st_size > 0


def test_validation_script_flows_at_a_chosen_temperature_carry_errors_and_history(tmp_path):
    import json

    from microrobot_experiments.sdpd_jobs import validate as sdpd_validate

    args = ["--smoke", "--kbt", "1", "--only", "reverse_poiseuille", "couette", "wall_poiseuille"]
    sdpd_validate.main(sdpd_validate.parse(args + ["--out", str(tmp_path)]))
    for name in ("reverse_poiseuille", "couette", "wall_poiseuille"):
        r = json.loads((tmp_path / f"{name}.json").read_text())
        assert r["kbt"] == 1.0 and r["params"]["kbt"] == 1.0  # the flow ran at the chosen k_B T
        assert len(r["u_err"]) == len(r["u"]) and min(r["u_err"]) >= 0.0
        assert (tmp_path / f"{name}.png").stat().st_size > 0
    # the centre velocity is recorded every 5 samples over the whole run, not only the average
    wall = validation.run_channel(TABLE_IV.replace(kbt=1.0), length=(3.0, 3.0), gap=3.0, g=0.3,
                             n_steps=100, n_avg=20)  # fmt: skip
    assert [round(t, 9) for t, _ in wall["centre_history"]] == [0.1, 0.2]
    assert wall["max_rel_err"] > 0.0 and wall["wall_ratio_max"] is None  # mirror walls: no cap
    with pytest.raises(SystemExit):
        sdpd_validate.parse(["--kbt", "-1"])


def test_validation_script_wall_flows_checkpoint_and_resume(tmp_path):
    import json

    from microrobot_experiments.sdpd_jobs import validate as sdpd_validate

    args = ["--smoke", "--only", "wall_poiseuille", "--checkpoint-every", "20", "--seed", "3"]
    args += ["--out", str(tmp_path)]
    sdpd_validate.main(sdpd_validate.parse(args))
    first = json.loads((tmp_path / "wall_poiseuille.json").read_text())
    assert first["seed"] == 3  # the result file records the seed that made it
    assert (tmp_path / "wall_poiseuille.checkpoint.npz").stat().st_size > 0
    sdpd_validate.main(sdpd_validate.parse(args))  # resumes from the finished checkpoint
    again = json.loads((tmp_path / "wall_poiseuille.json").read_text())
    assert {k: v for k, v in again.items() if k != "wall_seconds"} == \
        {k: v for k, v in first.items() if k != "wall_seconds"}  # fmt: skip
    with pytest.raises(SystemExit):
        sdpd_validate.parse(["--checkpoint-every", "-1"])
    # the stress across planes from that checkpoint balances the driving force
    from microrobot_experiments.sdpd_jobs import wall_stress as sdpd_wall_stress

    sdpd_wall_stress.main([str(tmp_path / "wall_poiseuille.checkpoint.npz")])
    ws = json.loads((tmp_path / "wall_poiseuille.wall_stress.json").read_text())
    assert (tmp_path / "wall_poiseuille.wall_stress.png").stat().st_size > 0
    assert max(ws["z"]) < 1.5 and len(ws["z"]) == len(ws["total"]) == len(ws["force_balance"])
    assert 0.0 <= ws["layer_order"] <= 1.0 and all(d >= 0 for d in ws["density"])
    # a melted, specularly reflected start is passed through and recorded
    out = tmp_path / "melted"
    melt = ["--smoke", "--only", "wall_poiseuille", "--melt-steps", "5", "--reflection", "specular"]
    sdpd_validate.main(sdpd_validate.parse(melt + ["--out", str(out)]))
    melted = json.loads((out / "wall_poiseuille.json").read_text())
    assert melted["melt_steps"] == 5 and melted["reflection"] == "specular"
    assert first["melt_steps"] == 0 and first["reflection"] == "bounce-back"
    for bad in (["--melt-steps", "-1"], ["--reflection", "diffuse"]):
        with pytest.raises(SystemExit):
            sdpd_validate.parse(bad)


def test_at_density_keeps_the_fluid_and_refuses_bad_densities():
    assert TABLE_IV.at_density(30.0) == TABLE_IV
    fine = TABLE_IV.at_density(60.0)
    for prop in ("rho0", "sound_speed", "kinematic_viscosity", "pressure0"):
        assert getattr(fine, prop) == pytest.approx(getattr(TABLE_IV, prop), rel=1e-14)
    assert fine.mass == 0.5 and fine.inertia == pytest.approx(0.5 * 0.5 ** (2 / 3))
    for bad in (0.0, -1.0, float("nan"), float("inf"), "30"):
        with pytest.raises(ValueError, match="d0 must be a finite number > 0"):
            TABLE_IV.at_density(bad)  # type: ignore[arg-type]
