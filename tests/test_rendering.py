"""Rendering: frames, the recorded path, Gymnasium's render checks, evaluation plots, video."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import microrobot_env
from microrobot_env.evaluation import evaluate
from microrobot_env.trajectory_plots import plot_trajectories

ENV_ID = "MicroRobotChemotaxis-v0"


def test_import_loads_no_matplotlib_torch_or_sb3():
    code = (
        "import sys, gymnasium as gym, microrobot_env; "
        "env = gym.make('MicroRobotChemotaxis-v0'); env.reset(seed=0); env.step(0); "
        "print(sorted(m for m in ('matplotlib', 'torch', 'stable_baselines3') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_no_path_is_kept_without_a_render_mode():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.step(0)
    assert env.unwrapped._path is None and env.render_mode is None


def rollout(render_mode, **kw):
    env = gym.make(ENV_ID, render_mode=render_mode, t_life=3.0, **kw)
    obs, info = env.reset(seed=11)
    out = [obs]
    rng = np.random.default_rng(0)
    done = False
    while not done:
        obs, r, _, done, info = env.step(int(rng.integers(2)))
        out.append(np.append(obs, [r, *info["position"], *info["tangent"]]))
    return np.concatenate(out), env


@pytest.mark.parametrize("kw", [dict(case="I"), dict(case="IV", motility_noise=0.1)])
def test_rendering_changes_no_bit_of_the_dynamics(kw):
    plain, _ = rollout(None, **kw)
    drawn, env = rollout("rgb_array", **kw)
    assert np.array_equal(plain, drawn)
    # the recorded path ends exactly at the robot, and holds every interval of the episode
    rec, st = env.unwrapped._path, env.unwrapped._state
    assert np.array_equal(rec.path()[-1], st.frame[0])
    cfg = env.unwrapped.config
    n_points = (cfg.n_decisions - cfg.n_warmup) * (cfg.n_substeps // rec.stride)
    assert len(rec.path()) == n_points + 1 and cfg.n_substeps % rec.stride == 0
    assert len(rec.warmup()) == cfg.n_warmup + 1
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] >= 400 and frame.shape[1] >= 400
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 50  # a picture, not a blank


def test_frame_before_reset_and_bad_render_mode():
    env = gym.make(ENV_ID, case="II", render_mode="rgb_array")
    frame = env.unwrapped.render()  # gym.make's wrapper refuses before reset; the env does not
    assert frame.shape[2] == 3 and frame.dtype == np.uint8
    with pytest.raises(ValueError, match="render_mode='video' is not allowed"):
        microrobot_env.MicroRobotChemotaxisEnv(render_mode="video")


@pytest.mark.parametrize("case", ["I", "IV"])
@pytest.mark.filterwarnings("ignore:render_mode='human'.*no display")
def test_gymnasium_checker_with_render_check(case):
    env = gym.make(ENV_ID, case=case, t_life=2.0, render_mode="rgb_array")
    gym_check_env(env.unwrapped, skip_render_check=False)
    env.close()


def _shortsighted_episode(env, n_steps):
    from microrobot_env.policies import Shortsighted

    policy = Shortsighted(env.unwrapped.config)
    obs, _ = env.reset(seed=3)
    for _ in range(n_steps):
        obs, *_ = env.step(int(policy.predict(obs)[0]))
    return env


@pytest.mark.parametrize("case", ["I", "IV"])
def test_blitted_frames_match_a_full_draw_and_redraw_rarely(case):
    """A frame blitted onto the saved picture shows what a full draw within the same limits
    shows (up to anti-aliasing where two intervals of the path meet), and a whole episode
    needs few full draws (the point of keeping the figure)."""
    env = gym.make(ENV_ID, case=case, render_mode="rgb_array")
    obs, _ = env.reset(seed=3)
    from microrobot_env.policies import Shortsighted

    policy = Shortsighted(env.unwrapped.config)
    for k in range(1, 121):
        obs, *_ = env.step(int(policy.predict(obs)[0]))
        blitted = env.render()
        if k in (37, 120):
            view = env.unwrapped._path.view
            n = view.full_draws
            view.draw_full(env.unwrapped)
            full = np.asarray(view.canvas.buffer_rgba())[:, :, :3]
            assert view.full_draws == n + 1
            differ = np.any(blitted != full, axis=2)
            assert differ.mean() < 0.002, differ.mean()
    assert view.full_draws <= 9  # two of them the test's own


def test_a_new_episode_starts_a_new_picture():
    env = _shortsighted_episode(gym.make(ENV_ID, case="IV", render_mode="rgb_array"), 30)
    late = env.render()
    env.reset(seed=3)
    first = env.render()
    again = _shortsighted_episode(gym.make(ENV_ID, case="IV", render_mode="rgb_array"), 0)
    assert np.array_equal(first, again.render()) and not np.array_equal(first, late)


def test_human_mode_draws_on_every_step_and_warns_once_without_a_display():
    pytest.importorskip("matplotlib")
    import warnings

    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.use("Agg", force=True)  # no display: the window stays off screen
    human = gym.make(ENV_ID, case="IV", t_life=3.0, render_mode="human")
    shown = gym.make(ENV_ID, case="IV", t_life=3.0, render_mode="rgb_array")
    with pytest.warns(UserWarning, match="no display"):
        human.reset(seed=0)  # reset draws too, and warns
    shown.reset(seed=0)
    shown.render()
    view = human.unwrapped._path.view
    assert plt.fignum_exists(view.window.number)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once: no second warning
        for action in (1, 0, 1):
            before = view.image.get_array().copy()
            human.step(action)  # no render() call: step draws
            shown.step(action)
            assert np.array_equal(view.image.get_array(), shown.render())
            assert not np.array_equal(view.image.get_array(), before)
    assert human.render() is None
    human.close()
    assert human.unwrapped._path.view is None and not plt.fignum_exists(view.window or 0)


def test_a_render_mode_without_matplotlib_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as in a core install
    for mode in ("rgb_array", "human"):
        with pytest.raises(
            gym.error.DependencyNotInstalled, match=r"microrobot-chemotaxis\[figures\]"
        ):
            gym.make(ENV_ID, render_mode=mode)
    env = gym.make(ENV_ID)  # no render mode: no matplotlib needed
    env.reset(seed=0)


@pytest.mark.parametrize("case, planar", [("I", True), ("III", False)])
def test_plot_trajectories_draws_every_test(case, planar):
    kw = dict(case=case, n_memory=4, t_life=6.0)
    res = evaluate("alternating", kw, n_tests=4, seed=1, record=True, substep_stride=7)
    fig = plot_trajectories(res, tests=[0, 2, 3], env_kwargs=kw)
    ax = fig.axes[0]
    assert (ax.name == "3d") != planar
    labels = [line.get_label() for line in ax.get_lines()]
    for i in (0, 2, 3):
        assert f"test {i}: gain {res.gains[i]:+.1f}" in labels
    path_line = next(ln for ln in ax.get_lines() if ln.get_label().startswith("test 2"))
    assert np.allclose(path_line.get_xdata(), res.trajectories["path"][2][:, 0])
    with pytest.raises(ValueError, match="tests="):
        plot_trajectories(res, tests=[4])
    with pytest.raises(ValueError, match="record=True"):
        plot_trajectories(evaluate("alternating", kw, n_tests=2))


def test_record_video_writes_a_video(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(
        gym.make(ENV_ID, case="IV", t_life=1.0, render_mode="rgb_array"),
        str(tmp_path / "video"),
        episode_trigger=lambda e: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, _, done, _ = env.step(0)
    env.close()
    videos = list((tmp_path / "video").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
