"""Inputs that used to pass validation and then gave NaN, inf, a hang or an unclear error: each is
now a ValueError naming the parameter, raised at construction; and a property-based fuzz of the
constructor, the gait tables, the reset options and the actions: a valid run keeps its
invariants, and every kind of fault injected into it is a ValueError naming what was passed.

At least half of the examples must reach reset and step (asserted); every example has a time
limit. ``python tests/fuzz_mutation_check.py`` removes validation checks one at a time and runs
the fuzz alone against each (docs/reliability.md lists what it catches)."""

from __future__ import annotations

import json
import math
import os
import signal
from collections import Counter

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
    from microrobot_env.noise import MotilityNoise, SensingNoise

    with pytest.raises(ValueError, match=r"motility_noise=1e\+300 is not allowed"):
        MotilityNoise(gym.make(ENV_ID), 1e300)
    with pytest.raises(ValueError, match=r"integrator='exact' with motility_noise=0.1"):
        MotilityNoise(gym.make(ENV_ID, integrator="exact"), 0.1)
    env = SensingNoise(gym.make(ENV_ID), 0.05)
    assert env.unwrapped.settings == EnvSettings(sensing_noise=0.05)
    assert env.unwrapped.config.sensing_noise == 0.05


# ---- property-based fuzz ----------------------------------------------------------------------
# An example is a valid environment (keywords, gait table, reset options, actions) that must
# construct, reset and step with every state's invariants kept, and, injected into it one at a
# time, one drawn value of every kind of fault in FAULTS, each of which must be refused where it
# is (construction, reset or step) with a ValueError naming what was passed. Every value of a kind
# breaks the check it is there for, so removing a validation check makes the fuzz fail; drawing
# one fault per example instead leaves most kinds undrawn in 100 examples (hypothesis repeats and
# mutates earlier examples rather than spreading its choices evenly).
EXAMPLE_SECONDS = 20.0
"""Per-example time limit (a hang or a runaway cost fails the example, with its input)."""

_V_VALUES = [0.5, 1.0, 1.6, 1.9, 2.5]
_TAU_VALUES = [-5.7, -1.0, 0.0, 1.0, 5.7]
_V = st.sampled_from(_V_VALUES)
_KAPPA = st.sampled_from([2.0, 3.0, 5.5, 7.5])
_TAU = st.sampled_from(_TAU_VALUES)
_FORMS = ("tuples", "lists", "dicts", "arrays", "array", "json", "Gait")


def _gait_form(rows: list, form: str) -> object:
    """Gait rows in one of the accepted forms."""
    if form == "lists":
        return [list(r) for r in rows]
    if form == "dicts":
        return [dict(zip(("v", "kappa", "tau"), r, strict=False)) for r in rows]
    if form == "arrays":
        return [np.array(r, dtype=float) for r in rows]
    if form == "array" and len({len(r) for r in rows}) == 1:
        return np.array(rows, dtype=float)
    if form == "json":
        return json.dumps([list(r) for r in rows])
    if form == "Gait":
        try:
            return [microrobot_env.Gait(*r) for r in rows]
        except (ValueError, TypeError):
            return rows
    return rows


@st.composite
def _valid_kwargs(draw) -> dict:
    kw: dict = {}
    source = draw(st.sampled_from(["case", "gaits", None]))
    if source == "case":
        kw["case"] = draw(st.sampled_from(["I", "II", "III", "IV", "iv", "ii"]))
    elif source == "gaits":
        n = draw(st.integers(2, 3))
        kappas = draw(st.lists(_KAPPA, min_size=n, max_size=n, unique=True))
        rows = [(draw(_V), k, draw(_TAU)) for k in kappas]
        kw["gaits"] = _gait_form(rows, draw(st.sampled_from(_FORMS)))
    optional = {
        "n_memory": st.sampled_from([1, 2, 3, 4, 6]),
        "reward": st.just("R1"),
        "omega_convention": st.sampled_from(["midpoint", "eq5"]),
        "t_life": st.floats(1.0, 20.0),
        "dt": st.sampled_from([0.002, 0.001, 0.005, 0.01, 1e-4]),
        "sensing_noise": st.sampled_from([0.0, 0.05, 0.5, 2.0]),
        "motility_noise": st.sampled_from([0.0, 0.05, 0.3]),
        "warmup": st.sampled_from(["random", "none"]),
        "start_box": st.sampled_from([None, 10.0, 1.0, ([0, 0, 0], [5, 5, 5])]),
        "integrator": st.just("euler"),
        "field": st.sampled_from([None, "linear", {"kind": "radial", "source": [5, 30, 0]}]),
    }
    for name in draw(st.sets(st.sampled_from(sorted(optional)), max_size=4)):
        kw[name] = draw(optional[name])
    return kw


def _set_gaits(kw: dict, gaits: object) -> None:
    kw.pop("case", None)  # the fault is the gaits, not giving both
    kw["gaits"] = gaits


def _straight_rows(d) -> list:
    """A valid gait and an invalid one (of another curvature, so that only the gait is wrong)."""
    return [(1.6, 2.0, 1.0), d([(0.0, 5.5, 1.0), (-1.0, 5.5, 1.0), (math.nan, 5.5, 1.0),
                                (1.0, -2.0, 1.0), (1.0, 0.0, 0.0)])]  # fmt: skip


FAULTS = {
    # construction: each kind names the check it is there for
    "equal curvatures": lambda d, kw: _set_gaits(
        kw, _gait_form([(1.6, 5.5, 1.0), (d(_V_VALUES), 5.5, d(_TAU_VALUES))], d(_FORMS))
    ),
    "invalid gait": lambda d, kw: _set_gaits(kw, _gait_form(_straight_rows(d), d(_FORMS))),
    "gait of another shape": lambda d, kw: _set_gaits(
        kw,
        d(
            st.sampled_from(
                [
                    [(1.6, 5.5), (1.9, 7.5, 1.0)],
                    np.zeros((2, 2)),
                    np.zeros(3),
                    [np.zeros(4), np.ones(3)],
                    "abc",
                    5,
                ]
            )
        ),  # fmt: skip
    ),
    "dt above the decision interval": lambda d, kw: kw.update(dt=d(st.floats(50.0, 1000.0))),
    "not a finite number": lambda d, kw: kw.update(
        {d(["t_life", "dt"]): d([math.nan, None, "1", [1.0]])}
    ),
    "out of range": lambda d, kw: kw.update(
        d(
            st.sampled_from(
                [
                    {"t_life": 0.0},
                    {"dt": -1.0},
                    {"sensing_noise": -0.1},
                    {"motility_noise": -1.0},
                    {"t_life": 1e-3},
                ]
            )
        )  # fmt: skip
    ),
    "overflowing magnitude": lambda d, kw: kw.update(
        d(
            st.sampled_from(
                [
                    {"sensing_noise": 1e122},
                    {"motility_noise": 1e300},
                    {"field": {"kind": "linear", "gradient": 1e308}},
                ]
            )
        )  # fmt: skip
    ),
    "unknown choice": lambda d, kw: kw.update(
        d(
            st.sampled_from(
                [
                    {"case": "V"},
                    {"reward": "R3"},
                    {"warmup": "x"},
                    {"integrator": "rk4"},
                    {"omega_convention": "eq6"},
                    {"case": ["IV"]},
                ]
            )
        )
    ),  # fmt: skip
    "not an integer N_T": lambda d, kw: kw.update(n_memory=d([0, -1, 2.5, True, "4", 10**400])),
    "inconsistent keywords": lambda d, kw: kw.update(
        d(
            st.sampled_from(
                [
                    {"case": "I", "reward": "R2"},
                    {"case": "IV", "dim": 2},
                    {"integrator": "exact", "motility_noise": 0.1},
                    {"dim": 4},
                    {"case": "II", "gaits": [(1.6, 5.5, 1.0), (1.9, 7.5, 1.0)]},
                ]
            )
        )
    ),  # fmt: skip
    "bad start box": lambda d, kw: kw.update(
        start_box=d(
            st.sampled_from([-1.0, math.nan, "x", ([1, 1, 1], [0, 0, 0]), ([0, 0], [1, 1])])
        )
    ),
    # reset and step
    "non-unit frame": lambda d, opts: opts.update(
        tangent=d([[2.0, 0.0, 0.0], [0.5, 0.0, 0.0]]), normal=[0.0, 1.0, 0.0]
    ),
    "bad position": lambda d, opts: opts.update(
        position=d([[math.nan, 0.0, 0.0], [1.0, 0.0], "abc", [math.inf] * 3])
    ),
    "gait index out of range": lambda d, opts: opts.update(gait=d([5, -1, 3, True, 1.0])),
    "unknown reset option": lambda d, opts: opts.update(speed=1.0),
    "invalid action": None,  # drawn into the actions
}
_RESET_FAULTS = (
    "non-unit frame",
    "bad position",
    "gait index out of range",
    "unknown reset option",
)

_BAD_ACTIONS = [-1, 5, 3, 0.5, "0", None, True, np.array([0, 1]), np.float64(1.0)]


@st.composite
def examples(draw) -> tuple[dict, object, list, dict]:
    """(keyword arguments, reset options, actions) of a valid run, and each kind of fault
    injected into them: ``{kind: faulty kwargs, options or action}``."""
    kwargs = draw(_valid_kwargs())
    options: dict | None = None
    if draw(st.booleans()):
        options = {}
        if draw(st.booleans()):
            options["position"] = [*draw(st.lists(st.floats(-20, 20), min_size=2, max_size=2)),
                                   0.0]  # fmt: skip
        if draw(st.booleans()):
            a = draw(st.floats(0.0, 2 * math.pi))
            options["tangent"] = [math.cos(a), math.sin(a), 0.0]
            options["normal"] = [-math.sin(a), math.cos(a), 0.0]
        if draw(st.booleans()):
            options["gait"] = draw(st.sampled_from([0, 1, np.int64(1)]))
    actions = draw(st.lists(st.sampled_from([0, 1, np.int64(0), np.array(1)]), min_size=1,
                            max_size=5))  # fmt: skip

    def d(values):
        if isinstance(values, list | tuple):
            return draw(st.sampled_from(values))
        return draw(values)

    faults: dict = {}
    for kind in sorted(FAULTS):
        if kind == "invalid action":
            faults[kind] = d(_BAD_ACTIONS)
        else:
            target = dict(options or {}) if kind in _RESET_FAULTS else dict(kwargs)
            FAULTS[kind](d, target)
            faults[kind] = target
    return kwargs, options, actions, faults


def _action_ok(a: object, n: int) -> bool:
    """The documented action contract: an integer gait index in [0, n) (a size-1 integer array
    counts; bools and floats do not)."""
    if isinstance(a, np.ndarray):
        if a.size != 1 or not np.issubdtype(a.dtype, np.integer):
            return False
        a = int(a.reshape(()))
    return isinstance(a, (int, np.integer)) and not isinstance(a, bool) and 0 <= a < n


def _check_state(env, obs, info) -> None:
    """Invariants of every state an accepted env reaches."""
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs), obs
    t, n, b = info["tangent"], info["normal"], info["binormal"]
    np.testing.assert_allclose([t @ t, n @ n, t @ n], [1.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.cross(t, n), b, atol=1e-9)
    assert np.all(np.isfinite(info["position"])) and math.isfinite(info["concentration"])
    assert 0 <= info["gait"] < env.action_space.n
    if env.unwrapped.config.dim == 2:
        assert info["position"][2] == 0.0 and abs(t[2]) < 1e-12


def _run_valid(env, options: object, actions: list) -> None:
    """Reset with ``options`` and step ``actions``: every state keeps its invariants, the
    options are the start, an action outside the contract is a ValueError naming it."""
    cfg = env.unwrapped.config
    assert all(g.v > 0 and g.kappa >= 0 for g in cfg.gaits) and 1 <= cfg.n_substeps
    assert cfg.dt <= cfg.decision_interval and cfg.n_memory <= cfg.n_decisions
    try:
        obs, info = env.reset(seed=0, options=options)
    except ValueError as err:  # valid-looking options the case refuses (out of its plane)
        assert "options" in str(err), str(err)
        options = None
        obs, info = env.reset(seed=0)
    _check_state(env, obs, info)
    if options and cfg.warmup == "none":  # the options are the start, exactly
        if "position" in options:
            np.testing.assert_array_equal(info["position"], options["position"])
        if "tangent" in options:
            np.testing.assert_allclose(info["tangent"], options["tangent"], atol=1e-12)
    for a in actions:
        if not _action_ok(a, cfg.n_gaits):
            with pytest.raises(ValueError, match="action="):
                env.step(a)
            continue
        obs, reward, terminated, truncated, info = env.step(a)
        assert math.isfinite(reward) and not terminated
        _check_state(env, obs, info)
        assert info["gait"] == int(np.asarray(a))
        if truncated:
            break


def _make(kwargs: dict):
    """The env of ``kwargs``, or None when it is refused with a ValueError naming a parameter
    that was passed (or the Gait field inside gaits)."""
    try:
        return gym.make(ENV_ID, disable_env_checker=True, **kwargs)
    except ValueError as err:
        assert any(name in str(err) for name in [*kwargs, "Gait."]), str(err)
        return None


def _fuzz_one(kwargs: dict, options: object, actions: list, faults: dict) -> str:
    """One example: the valid run, then every injected fault, each of which must be refused
    where it is (construction, reset or step). Returns "stepped" when the valid run reached
    reset and step, "refused" when its keywords were refused together (a valid value of each
    that do not go together, e.g. a short t_life with a long decision interval)."""
    env = _make(kwargs)
    if env is not None:
        _run_valid(env, options, actions)
    for kind, faulty in faults.items():
        if kind == "invalid action":
            if env is not None:
                env.reset(seed=1)
                with pytest.raises(ValueError, match="action="):
                    env.step(faulty)
        elif kind in _RESET_FAULTS:
            if env is not None:
                with pytest.raises(ValueError, match="options"):
                    env.reset(seed=1, options=faulty)
        else:
            assert _make(faulty) is None, f"fault {kind!r} accepted: {faulty!r}"
    return "refused" if env is None else "stepped"


class _TimeLimit:
    """A per-example wall-clock limit (SIGALRM; the main thread of a POSIX process only)."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.active = hasattr(signal, "setitimer") and os.name == "posix"

    def _expired(self, signum, frame):  # type: ignore[no-untyped-def]
        raise TimeoutError(f"the example took longer than {self.seconds:g} s")

    def __enter__(self) -> None:
        if self.active:
            self._old = signal.signal(signal.SIGALRM, self._expired)
            signal.setitimer(signal.ITIMER_REAL, self.seconds)

    def __exit__(self, *exc) -> None:  # type: ignore[no-untyped-def]
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, self._old)


def _run_fuzz(n: int) -> Counter:
    outcomes: Counter = Counter()

    @settings(max_examples=n, deadline=None, suppress_health_check=list(HealthCheck))
    @given(examples())
    def one(example):
        with _TimeLimit(EXAMPLE_SECONDS):
            outcomes[_fuzz_one(*example)] += 1

    one()
    return outcomes


@pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="POSIX timers")
def test_the_per_example_time_limit_stops_a_hang():
    import time

    with pytest.raises(TimeoutError, match="longer than 0.2 s"):
        with _TimeLimit(0.2):
            time.sleep(5)
    with _TimeLimit(0.2):  # a quick example is left alone, and the timer is off afterwards
        pass
    time.sleep(0.3)


def test_fuzz_constructor_reset_step():
    outcomes = _run_fuzz(100)
    assert outcomes["stepped"] >= sum(outcomes.values()) / 2, outcomes


@pytest.mark.slow
def test_fuzz_constructor_reset_step_long():
    outcomes = _run_fuzz(1000)
    assert outcomes["stepped"] >= sum(outcomes.values()) / 2, outcomes
