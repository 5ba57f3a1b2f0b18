"""Bad input is refused before any work, with a message naming parameter, value and allowed."""

import json
import re

import gymnasium as gym
import numpy as np
import pytest

from microrobot_env import EnvSettings, Gait
from microrobot_env.io import atomic_open, write_json

ENV_ID = "MicroRobotChemotaxis-v0"

BAD = [
    (dict(case="V"), r"case='V' is not allowed: use one of I, II, III, IV"),
    (dict(reward="R3"), r"reward='R3' is not allowed: use one of 'R1', 'R2'"),
    (dict(n_memory=0), r"n_memory=0 is not allowed: N_T must be an integer >= 1"),
    (dict(n_memory=2.5), r"n_memory=2.5 is not allowed"),
    (dict(gaits=[(0.0, 5.5, 1.0), (1.9, 7.5, -1.0)]), r"gaits\[0\].*Gait.v=0.0 is not allowed"),
    (dict(gaits=[(float("nan"), 5.5, 1.0), (1.9, 7.5, 1)]), r"Gait.v=nan is not allowed"),
    (dict(gaits=[(-1.0, 5.5, 1.0), (1.9, 7.5, 1)]), r"the speed must be > 0"),
    (dict(gaits=[(2.0, 5.5, 1.0)]), r"gaits has 1 gait\(s\): at least two gaits"),
    (
        dict(dt=0.0),
        r"dt=0.0 is not allowed: it must be a finite number|dt=0.0 is not allowed: it must be > 0",
    ),
    (dict(dt=float("inf")), r"dt=inf is not allowed: it must be a finite number"),
    (dict(dt=0.5), r"dt=0.5 is not allowed: it must not exceed the decision interval"),
    (dict(case="I", reward="R2"), r"reward='R2' is not allowed for a planar \(2D\) case"),
    (dict(omega_convention="eq6"), r"omega_convention='eq6' is not allowed"),
    (dict(warmup="some"), r"warmup='some' is not allowed"),
    (dict(t_life=-1.0), r"t_life=-1.0 is not allowed: it must be > 0"),
    (dict(sensing_noise=-0.1), r"sensing_noise=-0.1 is not allowed: it must be >= 0"),
    (dict(motility_noise=0.1, integrator="exact"), r"integrator='exact' with motility_noise"),
    (dict(field={"kind": "vortex"}), r"field kind='vortex' is not allowed"),
    (dict(start_box="big"), r"start_box='big' is not allowed"),
    (dict(case="IV", gaits=[(1, 2, 3), (1, 3, 3)]), r"give one of them, not both"),
]


@pytest.mark.parametrize("kwargs, message", BAD, ids=[m for _, m in BAD])
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, **kwargs)


def test_bad_reset_options_and_actions():
    env = gym.make(ENV_ID, case="IV")
    with pytest.raises(ValueError, match=r"options\['tangent'\].*must be a unit vector"):
        env.reset(seed=0, options={"tangent": [2, 0, 0], "normal": [0, 1, 0]})
    with pytest.raises(ValueError, match="they must be orthogonal"):
        env.reset(seed=0, options={"tangent": [1, 0, 0], "normal": [0.6, 0.8, 0]})
    with pytest.raises(ValueError, match=r"reset options \['speed'\] are not allowed"):
        env.reset(seed=0, options={"speed": 1})
    with pytest.raises(ValueError, match=r"options\['gait'\]=5 is not allowed"):
        env.reset(seed=0, options={"gait": 5})
    planar = gym.make(ENV_ID, case="I")
    with pytest.raises(ValueError, match="must lie in z = 0"):
        planar.reset(seed=0, options={"tangent": [0, 0, 1], "normal": [1, 0, 0]})
    env.reset(seed=0)
    for bad in (2, -1, 0.5, "0", np.array([0, 1])):
        with pytest.raises(
            ValueError, match=r"is not allowed: use an integer gait index in \[0, 2\)"
        ):
            env.step(bad)


@pytest.mark.parametrize("mode", [1, 1.5, b"human", ["human"], "rgb"])
def test_a_bad_render_mode_is_the_envs_one_line_error(mode):
    with pytest.raises(
        ValueError, match=re.escape(f"render_mode={mode!r} is not allowed: use None")
    ):
        gym.make(ENV_ID, render_mode=mode)


def test_gymnasiums_render_list_and_time_limit_keywords_still_work():
    env = gym.make(ENV_ID, case="II", t_life=2.0, render_mode="rgb_array_list")
    env.reset(seed=0)
    env.step(0)
    frames = env.render()
    assert len(frames) == 2 and frames[0].ndim == 3  # RenderCollection: reset and one step
    assert gym.make(env.spec).render_mode == "rgb_array_list"
    capped = gym.make(ENV_ID, case="II", t_life=2.0, max_episode_steps=2)
    capped.reset(seed=0)
    assert capped.step(0)[3] is False and capped.step(0)[3] is True
    for bad, error in ((0, ValueError), (-2, ValueError), (2.5, TypeError)):
        with pytest.raises(error, match="max_episode_steps"):
            gym.make(ENV_ID, max_episode_steps=bad)
    # -1 is gymnasium's "no TimeLimit" (the env never sees it): its own lifespan still ends it
    env = gym.make(ENV_ID, case="II", t_life=2.0, max_episode_steps=-1)
    env.reset(seed=0)
    n = env.unwrapped.config.n_decisions - env.unwrapped.config.n_memory + 1
    assert [env.step(0)[3] for _ in range(n)][-1] is True


def test_an_episode_of_too_many_substeps_is_refused_naming_dt_t_life_and_cost():
    from microrobot_env.settings import MAX_DECISIONS, MAX_EPISODE_SUBSTEPS, MAX_SUBSTEPS

    # Each within its own bound (DeltaT = 0.0841 in case IV), together 1e10 substeps.
    kw = dict(case="IV", t_life=1e5, dt=1e-5)
    cfg = EnvSettings(case="IV", t_life=80.0, dt=1e-5).resolve()
    assert cfg.n_substeps < MAX_SUBSTEPS and 1e5 / cfg.decision_interval < MAX_DECISIONS
    with pytest.raises(
        ValueError,
        match=r"t_life=100000.0 with dt=1e-05 is not allowed: one episode would take 1e\+10 "
        r"substeps \(at least 5 minutes of one core\); at most 1,000,000,000 "
        r"\(t_life <= 1e\+04 at this dt, or dt >= 0.0001\)",
    ):
        gym.make(ENV_ID, **kw)
    # the largest allowed episode is accepted, one substep-sized step beyond it refused
    cap = MAX_EPISODE_SUBSTEPS // cfg.n_substeps * cfg.decision_interval
    EnvSettings(case="IV", t_life=cap, dt=1e-5).resolve()
    with pytest.raises(ValueError, match="substeps"):
        EnvSettings(case="IV", t_life=cap + cfg.decision_interval, dt=1e-5).resolve()


def test_gaits_as_a_list_of_1d_arrays_are_the_rows_of_a_2d_array():
    rows = [[1.6, 5.5, 1.0], [1.9, 7.5, -1.0]]
    forms = [rows, np.array(rows), [np.array(r) for r in rows], tuple(np.array(r) for r in rows)]
    forms.append([np.array(rows[0]), rows[1]])  # mixed
    runs = []
    for gaits in forms:
        env = gym.make(ENV_ID, gaits=gaits, t_life=2.0)
        assert env.unwrapped.config.gaits == tuple(Gait(*r) for r in rows)
        obs, _ = env.reset(seed=3)
        runs.append(np.concatenate([obs] + [env.step(k % 2)[0] for k in range(5)]))
    for other in runs[1:]:
        np.testing.assert_array_equal(other, runs[0])
    allowed = r"give a sequence of Gait\(v, kappa, tau\), \(v, kappa, tau\) triples or 1-D arrays"
    for bad, where in (
        ([np.array([1.6, 5.5]), np.array(rows[1])], r"gaits\[0\] is an array of shape \(2,\)"),
        ([np.array([rows[0]]), np.array(rows[1])], r"gaits\[0\] is an array of shape \(1, 3\)"),
        (np.zeros((2, 2)), r"gaits is an array of shape \(2, 2\)"),
        (np.zeros(3), r"gaits is an array of shape \(3,\)"),
    ):
        with pytest.raises(ValueError, match=where + ".*" + allowed):
            gym.make(ENV_ID, gaits=bad)


def test_gait_validation():
    with pytest.raises(
        ValueError, match=r"Gait.kappa=-1.0 is not allowed: the curvature must be >= 0"
    ):
        Gait(1.0, -1.0, 0.0)
    with pytest.raises(ValueError, match="the curvatures must differ"):
        gym.make(ENV_ID, gaits=[(1.0, 5.0, 1.0), (2.0, 5.0, 2.0)])


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.json"
    write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write('{"half": ')
            raise RuntimeError("interrupted")
    assert target.read_text().strip().startswith('{\n  "a": 1')
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]
    # the permissions of a plain open() under the umask, not mkstemp's private 0600
    with open(tmp_path / "plain", "w") as fh:
        fh.write("x")
    assert target.stat().st_mode & 0o777 == (tmp_path / "plain").stat().st_mode & 0o777
    (tmp_path / "plain").unlink()
    # The one JSON policy of microrobot_env.io: NaN is written as null, infinities as strings.
    write_json(tmp_path / "nan.json", {"x": float("nan"), "y": [np.inf, -np.inf], "z": np.nan})
    assert json.loads((tmp_path / "nan.json").read_text()) == {
        "x": None,
        "y": ["inf", "-inf"],
        "z": None,
    }
