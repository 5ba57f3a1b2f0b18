"""Inputs that used to pass validation and then gave NaN, inf, a hang or an unclear error: each is
now a ValueError naming the parameter, raised at construction; and a property-based fuzz of the
constructor, the reset options and the step (every outcome is a working env or a ValueError)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import microrobot_env  # noqa: F401
from microrobot_env import EnvSettings

ENV_ID = "MicroRobotChemotaxis-v0"

REFUSED = [
    (dict(motility_noise=1e300), r"motility_noise=1e\+300 is not allowed: it gives a rotation"),
    (dict(sensing_noise=1e122), r"sensing_noise=1e\+122 is not allowed: the observation bound"),
    (dict(field={"kind": "linear", "gradient": 1e308}), r"field=.*the concentration reaches"),
    (dict(start_box=1e300), r"with start_box=.* is not allowed: the concentration reaches"),
    (dict(field={"kind": "gaussian", "width": 1e-200}), r"field.width=1e-200 is not allowed"),
    (dict(dt=1e-9), r"dt=1e-09 is not allowed: .* gives 8.41e\+07 substeps per decision"),
    (dict(dt=1e-12, motility_noise=0.1), r"dt=1e-12 is not allowed: .* substeps per decision"),
    (dict(n_memory=200), r"n_memory=200 is not allowed with dt=0.002: it makes the decision"),
    (dict(dt=5e-324), r"dt=5e-324 is not allowed"),
    (dict(t_life=1e308), r"t_life=1e\+308 is not allowed: it holds .* decision intervals"),
    (dict(n_memory=10**400), r"n_memory=1000.* is not allowed: N_T must be an integer >= 1"),
    (dict(case=["IV"]), r"case=\['IV'\] is not allowed: use one of I, II, III, IV"),
    (dict(reward=np.array(["R1"])), r"reward=array\(\['R1'\].* is not allowed: use one of"),
    (dict(dim=2.0), r"dim=2.0 is not allowed: use 2 \(planar\) or 3"),
    (dict(speed=3), r"unknown environment argument\(s\) speed: the valid ones are case, gaits"),
    (dict(gaits="[[1, 2, 3], [1, 3"), r"gaits='\[\[1, 2, 3\], \[1, 3' is not allowed: .*JSON"),
]


@pytest.mark.parametrize("kwargs, message", REFUSED, ids=[m[:40] for _, m in REFUSED])
def test_refused_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, **kwargs)


def test_accepted_spellings():
    lower = gym.make(ENV_ID, case="iv").unwrapped.config
    assert lower == gym.make(ENV_ID, case="IV").unwrapped.config
    rows = np.array([[2.1, 5.5, 7.7], [1.9, 7.5, 5.7]])
    as_array = gym.make(ENV_ID, gaits=rows).unwrapped.config
    assert as_array.gait_array.tolist() == rows.tolist()
    as_json = gym.make(ENV_ID, gaits="[[2.1, 5.5, 7.7], [1.9, 7.5, 5.7]]").unwrapped.config
    assert as_json.gaits == as_array.gaits


def test_bad_reset_options_are_named():
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match=r"reset options=5 is not allowed: it must be a dict"):
        env.reset(seed=0, options=5)
    with pytest.raises(ValueError, match=r"options\['position'\]='abc' is not allowed: it must"):
        env.reset(seed=0, options={"position": "abc"})


def test_noise_wrappers_validate_like_the_constructor():
    from microrobot_env.wrappers import MotilityNoise, SensingNoise

    with pytest.raises(ValueError, match=r"motility_noise=1e\+300 is not allowed"):
        MotilityNoise(gym.make(ENV_ID), 1e300)
    with pytest.raises(ValueError, match=r"integrator='exact' with motility_noise=0.1"):
        MotilityNoise(gym.make(ENV_ID, integrator="exact"), 0.1)
    env = SensingNoise(gym.make(ENV_ID), 0.05)
    assert env.unwrapped.settings == EnvSettings(sensing_noise=0.05)
    assert env.unwrapped.config.sensing_noise == 0.05


# ---- property-based fuzz ----------------------------------------------------------------------
_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, 1, 2, 4, 1e-300, 1e300, -1.0, 0.5, 2.0, 80.0, 0.002, True]),
)
_VALUES = st.one_of(
    _NUMBERS,
    st.text(max_size=6),
    st.sampled_from(["I", "ii", "IV", "R1", "R2", "eq5", "midpoint", "exact", "none", "random"]),
    st.lists(_NUMBERS, max_size=4),
    st.none(),
)
_KWARGS = st.dictionaries(
    st.sampled_from(
        [
            "case",
            "n_memory",
            "reward",
            "omega_convention",
            "t_life",
            "dt",
            "sensing_noise",
            "motility_noise",
            "warmup",
            "start_box",
            "integrator",
            "dim",
            "field",
            "gaits",
        ]
    ),
    _VALUES,
    max_size=5,
)


def _fuzz_one(kwargs: dict) -> str:
    try:
        env = gym.make(ENV_ID, disable_env_checker=True, **kwargs)
    except ValueError as err:
        # a clear error names a parameter the caller passed (or the Gait field inside gaits)
        assert any(name in str(err) for name in [*kwargs, "Gait."]), str(err)
        return "clear error"
    obs, info = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
    for a in (0, 1, 0):
        obs, reward, _, truncated, info = env.step(a)
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        assert np.all(np.isfinite(info["position"]))
        if truncated:
            break
    return "ok"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_KWARGS)
def test_fuzz_constructor_reset_step(kwargs):
    _fuzz_one(kwargs)


@pytest.mark.slow
@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_KWARGS)
def test_fuzz_constructor_reset_step_long(kwargs):
    _fuzz_one(kwargs)
