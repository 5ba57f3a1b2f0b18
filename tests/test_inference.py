"""Inference error of theta_h (Sec. V, Figs. 17 and 21): data, regressor, script at smoke size."""

import json
import math
import pkgutil
import subprocess
import sys

import numpy as np
import pytest

import microrobot_env
from microrobot_experiments.figures.inference import (
    RegressionConfig,
    collect_samples,
    inference_error,
    uninformed_error,
)


def test_samples_shapes_and_isotropy():
    obs, theta, ids = collect_samples({"case": "IV", "n_memory": 4}, 6000, seed=1, per_swimmer=3)
    assert obs.shape == (6000, 8) and obs.dtype == np.float32
    assert theta.shape == (6000,) and ids.shape == (6000,)
    assert np.all((theta >= 0) & (theta <= 180))
    assert np.all(np.bincount(ids) == 3)
    # Haar-random starts: theta_h has density sin(theta) / 2, so E|theta - 90| = 90 - 180/pi deg
    assert uninformed_error(theta) == pytest.approx(90 - 180 / math.pi, abs=1.5)
    assert np.mean(np.cos(np.radians(theta))) == pytest.approx(0.0, abs=0.05)
    # kappa* entries are +-1 (two gaits, Eq. 14)
    np.testing.assert_allclose(np.abs(obs[:, 1::2]), 1.0, atol=1e-6)


def test_first_sample_of_each_swimmer_does_not_depend_on_per_swimmer():
    kw = {"case": "II", "n_memory": 2}
    o1, t1, _ = collect_samples(kw, 50, seed=4, per_swimmer=1)
    o3, t3, ids = collect_samples(kw, 150, seed=4, per_swimmer=3)
    first = np.flatnonzero(np.r_[True, np.diff(ids) != 0])
    np.testing.assert_array_equal(o3[first], o1)
    np.testing.assert_array_equal(t3[first], t1)


def test_regressor_beats_the_uninformed_guess_where_theta_is_inferable():
    cfg = RegressionConfig(epochs=12, batch_size=128, patience=5, seed=0)
    r = inference_error({"case": "IV", "n_memory": 4}, 2000, seed=0, config=cfg, per_swimmer=5)
    assert r["n_train"] + r["n_test"] == 2000 and r["n_test"] == 400
    assert math.isfinite(r["I_err"]) and r["I_err"] < 0.5 * r["uninformed_err"]


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: collect_samples({"case": "IV"}, 1), "n_samples=1"),
        (lambda: collect_samples({"case": "IV"}, 10, per_swimmer=0), "per_swimmer=0"),
        (lambda: RegressionConfig(epochs=0), "epochs=0"),
        (lambda: RegressionConfig(val_fraction=0.7), "val_fraction=0.7"),
        (lambda: inference_error({"case": "IV"}, 10, test_fraction=1.5), "test_fraction=1.5"),
    ],
)
def test_bad_input_is_refused(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_task_refuses_case_and_tau0_together():
    from microrobot_experiments.figures.fig17_21_inference import env_kwargs_of

    with pytest.raises(ValueError, match="exactly one of case"):
        env_kwargs_of({"case": "IV", "tau0": 2.7, "n_memory": 4})
    assert env_kwargs_of({"tau0": 6.7, "n_memory": 2})["gaits"] == [
        [2.1, 5.5, pytest.approx(7.7)],
        [1.9, 7.5, pytest.approx(5.7)],
    ]


def test_importing_the_package_does_not_import_torch():
    # Every module of the env core; only microrobot_env.agents (and the I_err regression in it)
    # may import torch or SB3.
    core = [m.name for m in pkgutil.iter_modules(microrobot_env.__path__) if m.name != "agents"]
    code = (
        "import sys, importlib\n"
        f"for m in {core!r}: importlib.import_module('microrobot_env.' + m)\n"
        "print('torch' in sys.modules, 'stable_baselines3' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False False"


def test_inference_script_smoke(tmp_path):
    from microrobot_experiments.figures import fig17_21_inference as fig

    args = fig.Args(
        smoke=True,
        workers=1,
        runs_dir=str(tmp_path / "runs"),
        out_dir=str(tmp_path / "results"),
        fig_dir=str(tmp_path / "fig"),
        progress=False,
    )
    f17, f21 = fig.main(args)
    # both regression protocols, each on the smoke grid
    assert [(d["regression"], d["case"]) for d in f17] == [("converged", "IV"), ("paper", "IV")]
    assert [(d["regression"], d["tau0"]) for d in f21] == [("converged", 2.7), ("paper", 2.7)]
    for d in f17 + f21:
        assert 0 < d["I_err"] < 180
    assert f17[0]["paper_I_err"] == 18.9
    saved = json.loads((tmp_path / "results" / "fig17_21smoke_inference.json").read_text())
    assert saved["fig17"] == f17
    assert (tmp_path / "fig" / "fig17smoke_inference.png").stat().st_size > 0
    assert (tmp_path / "fig" / "fig21smoke_inference.png").stat().st_size > 0
    # complete runs are skipped: a second call recomputes nothing and gives the same table
    again, _ = fig.main(args)
    assert again == f17


def test_paper_regression_preset_is_the_papers_protocol():
    from microrobot_experiments.figures.inference import (
        PRESETS,
        RegressionConfig,
        regression_preset,
    )

    assert set(PRESETS) == {"converged", "paper"}
    assert regression_preset("converged", seed=2) == RegressionConfig(seed=2)
    paper = regression_preset("paper")
    assert (paper.epochs, paper.batch_size, paper.learning_rate, paper.lr_decay) == (
        100,
        32,
        0.01,
        0.1,
    )
    assert (paper.init, paper.val_fraction, paper.patience, paper.plateau) == (
        "keras",
        0.0,
        None,
        False,
    )
    with pytest.raises(ValueError, match=r"regression='keras' is not allowed: use one of"):
        regression_preset("keras")
    with pytest.raises(ValueError, match=r"val_fraction=0 is not allowed with early stopping"):
        RegressionConfig(val_fraction=0.0)


@pytest.mark.parametrize("backend", ["torch", "numba"])
def test_paper_regression_decays_the_rate_per_gradient_step(backend, monkeypatch):
    # 100 samples, batch 32: 4 gradient steps per epoch; the rate of step k is 0.01 / (1 + 0.1 k).
    from dataclasses import replace

    import torch as th

    from microrobot_env.agents import mlp_fit
    from microrobot_experiments.figures.inference import fit_theta_regressor, regression_preset

    rng = np.random.default_rng(0)
    obs = rng.standard_normal((100, 4)).astype(np.float32)
    theta = rng.uniform(0, 180, 100)
    cfg = replace(regression_preset("paper", seed=1), epochs=3, backend=backend)
    seen = []
    torch_step, numba_epoch = th.optim.Adam.step, mlp_fit.AdamState.epoch

    def spy_torch(self, *a, **k):
        seen.append(self.param_groups[0]["lr"])
        return torch_step(self, *a, **k)

    def spy_numba(self, x, y, order, batch_size, rates):
        seen.extend(rates)
        return numba_epoch(self, x, y, order, batch_size, rates)

    monkeypatch.setattr(th.optim.Adam, "step", spy_torch)
    monkeypatch.setattr(mlp_fit.AdamState, "epoch", spy_numba)
    net, hist = fit_theta_regressor(obs, theta, cfg)
    assert hist["gradient_steps"] == 12 and hist["epochs_run"] == 3
    assert seen == pytest.approx([0.01 / (1 + 0.1 * k) for k in range(12)], rel=1e-12)
    first = next(m for m in net.modules() if isinstance(m, th.nn.Linear))
    assert first.weight.shape == (32, 4)


def test_the_paper_preset_runs_on_the_numba_backend():
    from microrobot_experiments.figures.inference import BACKENDS, regression_preset

    assert regression_preset("paper").backend == "numba"
    assert regression_preset("converged").backend == "torch"
    with pytest.raises(ValueError, match=r"backend='jax' is not allowed: use one of torch, numba"):
        RegressionConfig(backend="jax")
    assert BACKENDS == ("torch", "numba")


@pytest.mark.parametrize("preset", ["paper", "converged"])
def test_numba_and_torch_backends_train_the_same_network(preset):
    # Same start, data, minibatch order and rates (the plateau schedule included): the weights
    # differ only by float32 (torch) against float64 (numba) rounding.
    from dataclasses import replace

    import torch as th

    from microrobot_experiments.figures.inference import fit_theta_regressor, regression_preset

    rng = np.random.default_rng(3)
    obs = rng.standard_normal((1000, 8)).astype(np.float32)
    theta = 90 + 60 * np.tanh(obs[:, 0] - obs[:, 2] * obs[:, 5]) + rng.normal(0, 3, 1000)
    cfg = replace(regression_preset(preset, seed=2), epochs=4)
    if preset == "converged":
        cfg = replace(cfg, batch_size=100)
    nets, hists = {}, {}
    for backend in ("torch", "numba"):
        nets[backend], hists[backend] = fit_theta_regressor(
            obs, theta, replace(cfg, backend=backend)
        )
    w = {b: th.cat([p.detach().flatten() for p in n.parameters()]) for b, n in nets.items()}
    start = th.cat(
        [
            p.detach().flatten()
            for p in fit_theta_regressor(obs, theta, replace(cfg, epochs=1))[0].parameters()
        ]
    )
    assert float((w["torch"] - start).abs().max()) > 1e-2  # it did move
    np.testing.assert_allclose(w["numba"].numpy(), w["torch"].numpy(), rtol=0, atol=2e-5)
    assert hists["numba"]["gradient_steps"] == hists["torch"]["gradient_steps"]
    np.testing.assert_allclose(hists["numba"]["val_mse"], hists["torch"]["val_mse"], rtol=1e-4)


def test_the_plateau_schedule_drives_the_numba_backend(monkeypatch):
    # A learning rate far too large stalls the validation loss: the plateau schedule must halve
    # the rate the numba epochs are given, once per 5 stalled epochs.
    from microrobot_env.agents import mlp_fit
    from microrobot_experiments.figures.inference import fit_theta_regressor

    rng = np.random.default_rng(0)
    obs = rng.standard_normal((200, 4)).astype(np.float32)
    theta = rng.uniform(0, 180, 200)
    per_epoch = []
    epoch = mlp_fit.AdamState.epoch

    def spy(self, x, y, order, batch_size, rates):
        per_epoch.append(sorted(set(rates)))
        return epoch(self, x, y, order, batch_size, rates)

    monkeypatch.setattr(mlp_fit.AdamState, "epoch", spy)
    cfg = RegressionConfig(
        epochs=12, batch_size=50, learning_rate=1.0, patience=None, backend="numba"
    )
    fit_theta_regressor(obs, theta, cfg)
    assert all(len(r) == 1 for r in per_epoch)
    rates = [r[0] for r in per_epoch]
    assert rates[0] == 1.0 and 0.5 in rates and rates == sorted(rates, reverse=True)
