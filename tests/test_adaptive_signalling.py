"""The adaptive signalling controller: its filter against the analytic solution, adaptation, the
recurrent predict contract, bad parameters, and that it climbs."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from microrobot_env import make_config
from microrobot_env.evaluation import evaluate
from microrobot_env.policies import AdaptiveSignalling, _expm


def obs_from_history(u, gaits, cfg):
    """Observations (k, 2 N_T) of a stimulus history u (oldest first), the memory newest first,
    c* relative to the memory mean (as the environment builds them)."""
    n = cfg.n_memory
    out = []
    for k in range(n - 1, len(u)):
        c = np.asarray(u[k - n + 1 : k + 1][::-1], float)
        o = np.empty(2 * n, dtype=np.float32)
        o[0::2] = c - c.mean()
        o[1::2] = cfg.kappa_star[np.asarray(gaits[k - n + 1 : k + 1][::-1])]
        out.append(o)
    return np.array(out)


def run_filter(pol, obs):
    state, alphas = None, []
    for k, o in enumerate(obs):
        _, state = pol.predict(o, state, np.array([k == 0]))
        alphas.append(state[0, 0])
    return np.array(alphas)


def step_alpha(t, sigma, mu):
    """Analytic alpha(t) after a unit step at t = 0 from rest (complex roots allowed)."""
    r = np.roots([sigma, 1.0, 1.0 / mu]).astype(complex)
    return np.real((np.exp(r[0] * t) - np.exp(r[1] * t)) / (sigma * (r[0] - r[1])))


def ramp_integral(t, sigma, mu):
    """Integral of step_alpha from 0 to t (zero for t < 0): the response to a unit ramp."""
    t = np.maximum(t, 0.0)
    r = np.roots([sigma, 1.0, 1.0 / mu]).astype(complex)
    f = ((np.exp(r[0] * t) - 1) / r[0] - (np.exp(r[1] * t) - 1) / r[1]) / (sigma * (r[0] - r[1]))
    return np.real(f)


def test_expm_matches_scipy():
    rng = np.random.default_rng(0)
    for scale in (0.01, 1.0, 30.0):
        m = rng.normal(size=(4, 4)) * scale
        np.testing.assert_allclose(
            _expm(m), expm(m), rtol=1e-12, atol=1e-12 * np.abs(expm(m)).max()
        )


@pytest.mark.parametrize(("relaxation", "adaptation"), [(0.25, 2.0), (0.5, 0.5)])
def test_step_response_is_analytic(relaxation, adaptation):
    """A unit step between two samples: the stimulus ramps over one interval (linear between
    samples), so alpha = (R(t) - R(t - DeltaT)) / DeltaT with R the ramp response; over- and
    under-damped."""
    cfg = make_config(case="IV", n_memory=4)
    pol = AdaptiveSignalling(cfg, relaxation=relaxation, adaptation=adaptation)
    n, k_step, n_dec = cfg.n_memory, 10, 200
    u = np.where(np.arange(n_dec) >= k_step, 1.0, 0.0)
    alphas = run_filter(pol, obs_from_history(u, [0] * n_dec, cfg))
    dt = cfg.decision_interval
    t = (np.arange(n - 1, n_dec) - (k_step - 1)) * dt  # time since the ramp began
    exact = (ramp_integral(t, pol.sigma, pol.mu) - ramp_integral(t - dt, pol.sigma, pol.mu)) / dt
    np.testing.assert_allclose(alphas, exact, atol=1e-12)
    assert np.max(np.abs(alphas)) > 0.1  # the step is seen


def test_adapts_back_to_baseline_and_matches_an_ode_solver():
    cfg = make_config(case="I", n_memory=2)
    pol = AdaptiveSignalling(cfg, relaxation=0.5, adaptation=1.0)
    n_dec = 300
    u = np.where(np.arange(n_dec) >= 5, 2.0, 0.0) + np.where(np.arange(n_dec) >= 150, -0.5, 0.0)
    obs = obs_from_history(u, [1] * n_dec, cfg)
    state = None
    states = []
    for k, o in enumerate(obs):
        _, state = pol.predict(o, state, [k == 0])
        states.append(state[0].copy())
    states = np.array(states)
    # perfect adaptation: after each step alpha returns to 0 and pi to minus the stimulus
    assert abs(states[140, 0]) < 1e-6 and abs(states[140, 1] + 2.0) < 1e-6
    assert abs(states[-1, 0]) < 1e-6 and abs(states[-1, 1] + 1.5) < 1e-6
    # against an adaptive ODE solver on the piecewise-linear stimulus
    dt = cfg.decision_interval
    times = np.arange(n_dec) * dt

    def rhs(t, x):
        ui = np.interp(t, times, u)
        return [(ui - x[0] + x[1]) / pol.sigma, -x[0] / pol.mu]

    sol = solve_ivp(
        rhs,
        (times[0], times[-1]),
        [0.0, 0.0],
        t_eval=times[1:],
        rtol=1e-10,
        atol=1e-12,
        max_step=dt / 4,
    )
    np.testing.assert_allclose(states[:, 0], sol.y[0], atol=1e-7)


def test_episode_start_resets_and_batch_equals_loop():
    cfg = make_config(case="IV", n_memory=4)
    pol = AdaptiveSignalling(cfg, relaxation=0.3, adaptation=1.5, threshold=0.05)
    rng = np.random.default_rng(1)
    m, n_dec = 5, 40
    u = np.cumsum(rng.normal(size=(m, n_dec)), axis=1)
    gaits = rng.integers(2, size=(m, n_dec))
    obs = np.stack([obs_from_history(u[i], gaits[i], cfg) for i in range(m)], axis=1)
    starts = np.zeros((len(obs), m), dtype=bool)
    starts[0] = True
    starts[17, 2] = starts[25, 0] = True  # two rows restart mid-way
    state, acts = None, []
    for k in range(len(obs)):
        a, state = pol.predict(obs[k], state, starts[k])
        acts.append(a)
        assert state.shape == (m, 3)
    acts = np.array(acts)
    for i in range(m):
        s_i = None
        for k in range(len(obs)):
            a_i, s_i = pol.predict(obs[k, i], s_i, [starts[k, i]])
            assert a_i.shape == () and a_i == acts[k, i]
    # a restart forgets everything: same as a fresh policy (state None) on that observation
    _, s_restart = pol.predict(obs[17, 2], np.ones((1, 3)) * 99.0, [True])
    _, s_fresh = pol.predict(obs[17, 2])
    np.testing.assert_array_equal(s_restart, s_fresh)
    # without a restart the old state matters
    _, s_kept = pol.predict(obs[17, 2], np.ones((1, 3)) * 99.0, [False])
    assert not np.allclose(s_kept, s_fresh)


def test_gait_choice_and_hysteresis():
    cfg = make_config(case="IV", n_memory=2)
    pol = AdaptiveSignalling(cfg, threshold=0.1)
    pos = AdaptiveSignalling(cfg, threshold=0.0)
    neg = AdaptiveSignalling(cfg, threshold=0.0, polarity=-1)
    o = np.array([0.5, cfg.kappa_star[1], -0.5, cfg.kappa_star[1]], np.float32)  # rising
    assert pos.predict(o)[0] == pos.small_radius == 0
    assert neg.predict(o)[0] == neg.large_radius == 1
    tiny = np.array([0.001, cfg.kappa_star[1], -0.001, cfg.kappa_star[1]], np.float32)
    assert pol.predict(tiny)[0] == 1  # below threshold: keep the current gait


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"relaxation": 0.0}, "relaxation=0.0 is not allowed"),
        ({"adaptation": -1.0}, "adaptation=-1.0 is not allowed"),
        ({"adaptation": float("nan")}, "adaptation=nan is not allowed"),
        ({"threshold": -0.1}, "threshold=-0.1 is not allowed"),
        ({"relaxation": True}, "relaxation=True is not allowed"),
        ({"polarity": 0}, "polarity=0 is not allowed"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AdaptiveSignalling(make_config(case="IV", n_memory=4), **kwargs)


def test_bad_state_and_episode_start():
    pol = AdaptiveSignalling(make_config(case="IV", n_memory=2))
    obs = np.zeros((3, 4), np.float32)
    with pytest.raises(ValueError, match=r"state of shape \(2, 3\) is not allowed"):
        pol.predict(obs, np.zeros((2, 3)), np.zeros(3, bool))
    with pytest.raises(ValueError, match=r"episode_start of shape \(2,\) is not allowed"):
        pol.predict(obs, np.zeros((3, 3)), np.zeros(2, bool))


def test_climbs_in_case_I_and_beats_constant_gait():
    kw = {"case": "I", "n_memory": 4}
    adaptive = evaluate(AdaptiveSignalling(make_config(**kw)), kw, n_tests=30, seed=7)
    constant = evaluate("constant", kw, n_tests=30, seed=7)
    assert adaptive.mean > 0
    assert adaptive.mean > constant.mean
    assert np.mean(adaptive.gains - constant.gains) > 3 * np.std(
        adaptive.gains - constant.gains, ddof=1
    ) / np.sqrt(30)


def test_gym_and_batch_backends_agree_for_the_recurrent_policy():
    kw = {"case": "IV", "n_memory": 4, "t_life": 8.0}
    pol = AdaptiveSignalling(make_config(**kw), relaxation=0.3, adaptation=1.0)
    a = evaluate(pol, kw, n_tests=4, seed=3, backend="batch")
    b = evaluate(pol, kw, n_tests=4, seed=3, backend="gym")
    np.testing.assert_array_equal(a.gains, b.gains)


class StateSpy:
    """Shortsighted with a fresh state object per call, recording what evaluate passes back."""

    def __init__(self, cfg):
        from microrobot_env.policies import Shortsighted

        self.inner = Shortsighted(cfg)
        self.calls = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        actions, _ = self.inner.predict(observation)
        new = object()
        self.calls.append((state, np.asarray(episode_start).copy(), new))
        return actions, new


@pytest.mark.parametrize("backend", ["batch", "gym"])
def test_evaluate_carries_state_and_flags_episode_starts(backend):
    kw = {"case": "IV", "n_memory": 4, "t_life": 2.0}
    cfg = make_config(**kw)
    spy = StateSpy(cfg)
    res = evaluate(spy, kw, n_tests=3, seed=5, backend=backend)
    np.testing.assert_array_equal(res.gains, evaluate("shortsighted", kw, n_tests=3, seed=5).gains)
    per_test = cfg.n_decisions - cfg.n_warmup
    n_episodes = 1 if backend == "batch" else 3
    assert len(spy.calls) == per_test * n_episodes
    for k, (state, start, _) in enumerate(spy.calls):
        first = k % per_test == 0
        assert start.all() == first and start.any() == first
        assert (state is None) if first else (state is spy.calls[k - 1][2])


def test_scan_runs_on_training_starts_only(tmp_path):
    from microrobot_experiments.sweeps import adaptive_scan

    rows = adaptive_scan.main(adaptive_scan.Args(smoke=True, out=str(tmp_path / "scan.csv")))
    assert [r["score"] for r in rows] == sorted((r["score"] for r in rows), reverse=True)
    assert (tmp_path / "scan.csv").is_file()
    with pytest.raises(ValueError, match="seed=1000 is not allowed"):
        adaptive_scan.main(adaptive_scan.Args(smoke=True, seed=1000, out=str(tmp_path / "x.csv")))


def test_class_defaults_are_the_committed_scans_best():
    import csv
    from pathlib import Path

    with open(Path(__file__).resolve().parents[1] / "results" / "adaptive_scan.csv") as fh:
        best = next(csv.DictReader(fh))
    pol = AdaptiveSignalling(make_config(case="IV", n_memory=4))
    assert pol.relaxation == float(best["relaxation"])
    assert pol.adaptation == float(best["adaptation"])
    assert pol.threshold == float(best["threshold"]) and pol.polarity == int(best["polarity"])
