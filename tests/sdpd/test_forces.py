"""SDPD pair forces (Eqs. A1-A2) against an independent all-pairs numpy implementation, plus the
contracts: antisymmetry, rigid rotation, counter-based noise, thread-count independence."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from sdpd_reference import compute_full

from sdpd import TABLE_IV, cells, forces, noise
from sdpd.kernel import grad_factor, weight

P = TABLE_IV


def reference(pos, vel, spin, box, periodic, params, seed=0, step=0):
    """Eqs. A1-A2 summed over all pairs with numpy (minimum image), (force, torque, density)."""
    L = np.where(periodic, box, 0.0)
    d = pos[:, None, :] - pos[None, :, :]
    d -= L * np.rint(np.divide(d, L, out=np.zeros_like(d), where=L > 0))
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    near = r < params.rc
    W = np.where(near, weight(np.where(near, r, 0.0), params.rc), 0.0)
    dens = W.sum(axis=1) + weight(0.0, params.rc)
    Pr = params.p0 * (dens / params.d0) ** params.nu - params.pb
    F = np.where(near, grad_factor(np.where(near, r, 1.0), params.rc), 0.0)
    e = np.divide(d, r[..., None], out=np.zeros_like(d), where=near[..., None])
    fc = ((Pr / dens**2)[:, None] + (Pr / dens**2)[None, :]) * F
    gam = 20 * params.eta / 7 * F / (dens[:, None] * dens[None, :])
    v = vel[:, None, :] - vel[None, :, :]
    ev = (e * v).sum(-1)
    w = spin[:, None, :] + spin[None, :, :]
    f = fc[..., None] * d - gam[..., None] * (v + ev[..., None] * e)
    f -= 0.5 * gam[..., None] * np.cross(d, w)
    if params.kbt > 0:
        ii, jj = np.nonzero(near)
        S = noise.pair_noise_matrix(seed, step, ii, jj)
        sig = 2 * np.sqrt(params.kbt * gam[ii, jj] / params.dt)
        f[ii, jj] += sig[:, None] * np.einsum("kab,kb->ka", S, e[ii, jj])
    f = np.where(near[..., None], f, 0.0)
    return f.sum(axis=1), -0.5 * np.cross(d, f).sum(axis=1), dens


def system(n=400, box=(3.0, 3.2, 3.4), periodic=(True, True, True), seed=0, images=True):
    rng = np.random.default_rng(seed)
    box = np.array(box)
    per = np.array(periodic)
    pos = rng.random((n, 3)) * box
    if images:  # unwrapped positions several boxes away must not matter
        pos += rng.integers(-2, 3, (n, 3)) * box * per
    vel = rng.normal(size=(n, 3))
    spin = rng.normal(size=(n, 3))
    return pos, vel, spin, box, per


@pytest.mark.parametrize("periodic", [(True, True, True), (True, False, True), (False,) * 3])
@pytest.mark.parametrize("kbt", [0.0, 1.0])
def test_cell_list_forces_equal_all_pairs(periodic, kbt):
    pos, vel, spin, box, per = system(periodic=periodic)
    p = P.replace(kbt=kbt)
    nl = cells.build(pos, box, per, p.rc + 0.3)
    f, t, d = forces.compute(pos, vel, spin, box, per, nl, p, seed=7, step=11)
    fr, tr, dr = reference(pos, vel, spin, box, per, p, seed=7, step=11)
    np.testing.assert_allclose(d, dr, rtol=1e-12)
    scale = np.abs(fr).max()
    np.testing.assert_allclose(f, fr, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(t, tr, rtol=0, atol=1e-11 * np.abs(tr).max())


@pytest.mark.parametrize("periodic", [(True, True, True), (False, True, False)])
def test_half_list_equals_full_list_reference(periodic):
    """Each pair once with scatter (default) vs. each pair from both sides (reference)."""
    pos, vel, spin, box, per = system(n=1500, box=(4.0, 4.0, 4.5), periodic=periodic)
    p = P.replace(kbt=1.0)
    nl = cells.build(pos, box, per, p.rc + 0.2)
    half = forces.compute(pos, vel, spin, box, per, nl, p, seed=2, step=3)
    full = compute_full(pos, vel, spin, box, per, nl, p, seed=2, step=3)
    for a, b in zip(half, full, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())


def test_pair_forces_antisymmetric_with_noise():
    """Total force vanishes to round-off and orbital + spin torque cancels (the conserving minus
    sign of the spin equation)."""
    pos, vel, spin, box, per = system(periodic=(False,) * 3, images=False)
    p = P.replace(kbt=1.0)
    nl = cells.build(pos, box, per, p.rc + 0.2)
    f, t, _ = forces.compute(pos, vel, spin, box, per, nl, p, seed=3, step=5)
    scale = np.abs(f).max()
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * scale * len(pos)
    orbital = np.cross(pos, f).sum(axis=0)
    assert np.abs(orbital + t.sum(axis=0)).max() < 1e-11 * np.abs(orbital).max()
    # with the paper's printed plus sign the spin would add, not cancel, the orbital torque
    assert np.abs(orbital - t.sum(axis=0)).max() > 0.5 * np.abs(orbital).max()


def test_rigid_rotation_feels_no_dissipative_force():
    """v = Omega x r and psi = Omega: forces equal those at rest (conservative only)."""
    pos, _, _, box, per = system(n=500, box=(4.0, 4.0, 4.0), periodic=(False,) * 3, images=False)
    pos -= pos.mean(axis=0)
    omega = np.array([0.3, -1.1, 0.7])
    vel = np.cross(omega, pos)
    spin = np.tile(omega, (len(pos), 1))
    p = P.replace(kbt=0.0)
    nl = cells.build(pos, box, per, p.rc + 0.2)
    f, t, _ = forces.compute(pos, vel, spin, box, per, nl, p)
    f0, t0, _ = forces.compute(pos, 0 * vel, 0 * spin, box, per, nl, p)
    scale = np.abs(f0).max()
    assert np.abs(f - f0).max() < 1e-11 * scale
    assert np.abs(t - t0).max() < 1e-11 * scale * P.rc  # central forces: t0 is round-off
    # a shear flow is not rigid: it does feel friction (the test above is not vacuous)
    fs, _, _ = forces.compute(pos, np.c_[pos[:, 2], 0 * pos[:, :2]], 0 * spin, box, per, nl, p)
    assert np.abs(fs - f0).max() > 1.0


def test_noise_is_symmetric_reproducible_and_unit_variance():
    i = np.arange(100_000)
    j = (i * 7919 + 13) % 1_000_003
    S = noise.pair_noise_matrix(5, 9, i, j)
    np.testing.assert_array_equal(S, noise.pair_noise_matrix(5, 9, j, i))
    np.testing.assert_array_equal(S, np.swapaxes(S, 1, 2))
    np.testing.assert_array_equal(S, noise.pair_noise_matrix(5, 9, i, j))
    assert not np.array_equal(S, noise.pair_noise_matrix(5, 10, i, j))
    assert not np.array_equal(S, noise.pair_noise_matrix(6, 9, i, j))
    flat = S.reshape(-1, 9)[:, [0, 4, 8, 1, 2, 5]]
    assert np.abs(flat.mean(axis=0)).max() < 0.01
    np.testing.assert_allclose(flat.var(axis=0), [1, 1, 1, 0.5, 0.5, 0.5], rtol=0.02)
    c = np.corrcoef(flat.T) - np.eye(6)
    assert np.abs(c).max() < 0.015


def test_no_noise_path_equals_zero_temperature_limit():
    """kbt = 0 skips the noise; a tiny kbt differs from it only by sqrt(kbt)."""
    pos, vel, spin, box, per = system()
    nl = cells.build(pos, box, per, 1.3)
    f0, _, _ = forces.compute(pos, vel, spin, box, per, nl, P.replace(kbt=0.0))
    f1, _, _ = forces.compute(pos, vel, spin, box, per, nl, P.replace(kbt=1e-12))
    f2, _, _ = forces.compute(pos, vel, spin, box, per, nl, P.replace(kbt=4e-12))
    assert np.abs(f1 - f0).max() > 0
    np.testing.assert_allclose(f2 - f0, 2 * (f1 - f0), rtol=1e-6, atol=1e-9)


_THREADS_SCRIPT = """
import numpy as np, numba, sys
from sdpd import TABLE_IV, Simulation, systems
st = systems.periodic_box((3.0, 3.0, 3.0), TABLE_IV.replace(kbt=1.0), kbt=1.0, jitter=0.3, seed=1)
Simulation(st, TABLE_IV.replace(kbt=1.0), seed=4).run(5, progress=False)
sys.stdout.write(str(numba.get_num_threads()) + " " + st.pos.tobytes().hex()[:0] +
                 str(hash(st.pos.tobytes() + st.vel.tobytes() + st.spin.tobytes())))
"""


def test_result_does_not_depend_on_thread_count():
    out = {}
    for nt in ("1", "2"):
        env = dict(os.environ, NUMBA_NUM_THREADS=nt, PYTHONHASHSEED="0")
        r = subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, capture_output=True,
                           text=True, check=True)  # fmt: skip
        threads, h = r.stdout.split()
        assert threads == nt
        out[nt] = h
    assert out["1"] == out["2"]
