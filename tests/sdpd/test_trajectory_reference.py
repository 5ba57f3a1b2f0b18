"""Trajectories of a few hundred steps against the ones the solver gave before its speed work.

`tests/sdpd/data/trajectory_reference.npz` holds, for three small systems, the state after
`STEPS` velocity-Verlet steps as the solver computed them at commit 5c7e445 (the last commit
before the speed work of docs/benchmarks.md). Regenerate it, with the code of that commit, by

    python tests/sdpd/test_trajectory_reference.py tests/sdpd/data/trajectory_reference.npz

The speed work reorders sums (rows in scan order, fused passes, fastmath), so the
trajectories may differ from the reference by float64 round-off amplified by the dynamics, never
more: the test bounds the largest difference of positions, velocities and spins relative to
their largest value (REL_BOUND). Measured 2026-12-24 with the vectorised passes, the unsorted
scan-order rows and the compacted density pass: at most 1.02e-13 (the box's velocities),
8.2e-15 for spins, 4.6e-16 for positions; the bound is about 100 times that. A change of the
physics, the random numbers or the pair list gives differences of order one.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from sdpd import TABLE_IV, Simulation, systems
from sdpd.walls import MirrorWalls, ReflectingWalls

STEPS = 300
REFERENCE = Path(__file__).parent / "data" / "trajectory_reference.npz"
REL_BOUND = 1e-11
"""Largest allowed max |x - x_ref| / max |x_ref| for positions, velocities and spins."""


def run_reference() -> dict[str, np.ndarray]:
    """The three runs: a periodic box with noise (Table IV), and a Couette channel with frozen
    and with mirror no-slip walls (k_B T = 0.01 at d0 = 12)."""
    out = {}
    L = (810 / TABLE_IV.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    st.vel[:, 0] += 0.05 * np.sin(2 * np.pi * st.pos[:, 2] / L)
    Simulation(st, TABLE_IV, seed=1).run(STEPS, progress=False)
    out.update(box_pos=st.pos, box_vel=st.vel, box_spin=st.spin)
    p = TABLE_IV.at_density(12.0).replace(kbt=0.01)
    for name, boundary in (("frozen", None), ("mirror", MirrorWalls())):
        st, (z0, z1) = systems.channel((2.5, 2.5), 3.0, p, wall_velocity=(-0.3, 0.3), kbt=p.kbt,
                                       jitter=0.3, seed=2)  # fmt: skip
        walls = ReflectingWalls(2, z0, z1, (-0.3, 0.0, 0.0), (0.3, 0.0, 0.0))
        kw = {} if boundary is None else {"boundary": boundary}
        Simulation(st, p, seed=3, constraints=[walls], **kw).run(STEPS, progress=False)
        out.update({f"{name}_pos": st.pos, f"{name}_vel": st.vel, f"{name}_spin": st.spin})
    return out


def test_trajectories_equal_the_reference_to_round_off():
    ref = np.load(REFERENCE)
    now = run_reference()
    assert sorted(now) == sorted(ref.files)
    for key in ref.files:
        x, x_ref = now[key], ref[key]
        assert x.shape == x_ref.shape, key
        rel = np.max(np.abs(x - x_ref)) / (np.max(np.abs(x_ref)) + 1e-300)
        assert rel <= REL_BOUND, f"{key}: relative difference {rel:.3g} > {REL_BOUND:g}"


if __name__ == "__main__":
    np.savez(sys.argv[1], **run_reference())
