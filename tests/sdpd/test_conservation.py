"""Conservation laws of the integrated SDPD system: linear momentum with noise on, and total
(orbital + spin) angular momentum of an isolated droplet, which settles the sign of the spin
equation (with the conserving sign: I dpsi_i/dt = -1/2 sum_j r_ij x F_ij)."""

from __future__ import annotations

import numpy as np

from sdpd import TABLE_IV, Simulation, systems

P1 = TABLE_IV.replace(kbt=1.0)


def test_linear_momentum_conserved_with_noise_in_periodic_box():
    st = systems.periodic_box((3.0, 3.0, 3.0), P1, kbt=1.0, jitter=0.3, seed=1)
    st.vel += np.array([0.3, -0.2, 0.1])  # a non-zero total momentum to keep
    p0 = st.momentum()
    scale = np.sqrt((st.mass[:, None] * st.vel**2).sum())
    sim = Simulation(st, P1, seed=5)
    drift = []
    sim.run(100, callbacks=[(10, lambda s: drift.append(s.state.momentum() - p0))],
            progress=False)  # fmt: skip
    assert np.abs(np.array(drift)).max() < 1e-11 * scale
    assert np.abs(st.vel).max() > 0.5  # the noise did act


def test_angular_momentum_of_droplet_conserved_over_1e4_steps():
    """Orbital + spin angular momentum to 1e-10 relative, with noise and spin on."""
    st = systems.droplet(1.0, P1, kbt=1.0, seed=3)
    st.pos += np.array([2.0, -1.0, 0.5])  # away from the origin: orbital and spin parts mix
    omega = np.array([0.5, 0.2, -0.8])
    st.vel += np.cross(omega, st.pos - st.pos.mean(axis=0))
    sim = Simulation(st, P1, seed=9)
    L0 = st.angular_momentum()
    spin0 = (st.inertia[:, None] * st.spin).sum(axis=0)
    worst = [0.0]

    def rec(s):
        worst[0] = max(worst[0], float(np.abs(s.state.angular_momentum() - L0).max()))

    sim.run(10_000, callbacks=[(100, rec)], progress=False)
    assert st.step == 10_000
    assert worst[0] / np.abs(L0).max() < 1e-10
    # spin and orbital parts did exchange angular momentum (the spin sign matters)
    spin1 = (st.inertia[:, None] * st.spin).sum(axis=0)
    assert np.abs(spin1 - spin0).max() > 1e3 * worst[0]


def test_momentum_exchange_with_frozen_walls_only():
    """With walls, fluid momentum changes only by the force the walls exert."""
    st, _ = systems.channel((3.0, 3.0), 3.0, TABLE_IV, kbt=0.0, jitter=0.3, seed=2)
    st.vel[st.ptype == 0, 0] = 0.2
    sim = Simulation(st, TABLE_IV, seed=1)
    sim.run(1, progress=False)
    fluid = st.ptype == 0
    # pair forces are antisymmetric: the force on the fluid is minus the force on the walls
    np.testing.assert_allclose(
        st.force[fluid].sum(axis=0), -st.force[~fluid].sum(axis=0),
        atol=1e-10 * np.abs(st.force).max(),
    )  # fmt: skip
