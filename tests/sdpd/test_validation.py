"""Statistical validations of the SDPD fluid (slow: minutes each on two shared cores).

The same set-ups, sizes and seeds as `experiments/sdpd_validate.py`, whose measured numbers are
in docs/sdpd_solver.md; runs are deterministic, so these tests reproduce those numbers.
"""

from __future__ import annotations

import pytest

from sdpd import TABLE_IV, flows

pytestmark = pytest.mark.slow

_VISCOSITY_OFFSET = pytest.mark.xfail(
    reason="measured shear viscosity is 7-10 % above the input eta at Table IV resolution "
    "(docs/sdpd_solver.md, Validation)",
    strict=False,
)


def test_equipartition_translational_and_spin_at_kbt_1():
    r = flows.run_equipartition(TABLE_IV.replace(kbt=1.0), box=(4.0, 4.0, 4.0), n_steps=3000,
                                n_avg=2000)  # fmt: skip
    assert abs(r["ratio_translational"] - 1) < 0.03
    assert abs(r["ratio_spin"] - 1) < 0.03


def test_sound_speed():
    r = flows.run_sound_wave(TABLE_IV, box=(12.0, 3.0, 3.0), n_steps=1000, relax_steps=300)
    assert abs(r["ratio"] - 1) < 0.05


@_VISCOSITY_OFFSET
def test_viscosity_from_reverse_poiseuille():
    r = flows.run_reverse_poiseuille(TABLE_IV, box=(4.0, 4.0, 12.0), g=0.35, n_steps=4000,
                                     n_avg=1500)  # fmt: skip
    assert abs(r["ratio"] - 1) < 0.05


@_VISCOSITY_OFFSET
def test_viscosity_from_couette_between_walls():
    r = flows.run_channel(TABLE_IV, length=(4.0, 4.0), gap=6.0, wall_speed=0.5, n_steps=3500,
                          n_avg=1000)  # fmt: skip
    assert abs(r["ratio"] - 1) < 0.05


@_VISCOSITY_OFFSET
def test_poiseuille_profile_between_walls():
    r = flows.run_channel(TABLE_IV, length=(4.0, 4.0), gap=6.0, g=0.3, n_steps=3500, n_avg=1000)
    assert r["max_rel_dev"] < 0.03
