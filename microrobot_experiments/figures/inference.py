"""Inference error ``I_err``: how well a network infers theta_h from the observation (Sec. V).

The agent of R2 must infer, from its ``2 N_T`` observations alone, the angle theta_h between its
helix vector and the gradient. Fig. 17 and Fig. 21 measure how well that can be done at all: a
regression network with the Q-network's body (4 hidden layers of 32 tanh units) and one tanh output
(``theta_h`` normalised to ``theta_h / 90 deg - 1`` in [-1, 1]) is trained on swimmers taking random
actions and tested on held-out swimmers. ``I_err`` is the mean absolute test error in degrees
(Sec. V).

Data (:func:`collect_samples`): each swimmer starts at a random position and orientation (Haar),
takes ``N_T`` uniformly random actions (the ``N_T - 1`` of the random warm-up, then one more) and
contributes one sample: its observation and the theta_h of the gait it swims, on its frame at that
moment. ``per_swimmer > 1`` lets a swimmer go on and give a sample after every further ``N_T``
random actions (disjoint memories; much cheaper, since resets dominate the cost); the test set is
then split by swimmer. Swimmers are seeded by :func:`~microrobot_env.evaluation.test_seeds`, so
the data of a given ``seed`` are reproducible.

Two regression protocols (:data:`PRESETS`): ``"converged"`` (the default: Adam with a plateau
schedule, early stopping on a validation split) estimates the information limit of the observation;
``"paper"`` is the regression behind the paper's Fig. 17 (Keras start, Adam 0.01 with inverse-time
decay 0.1 per gradient step, so the learning rate is about 8e-5 after one epoch, batch 32, 100
epochs, no validation split), which is still far from converged at N_T = 4: its 13.3 and 3.5 deg
there are set by that optimiser, not by the information in the observation. Its 125,000 steps of
batch 32 run on the numba backend (:mod:`~microrobot_env.agents.mlp_fit`, about 0.13 ms a step
against torch's 0.9 ms of per-call overhead); the converged fit, at batch 512, stays on torch.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch as th
from numpy.typing import NDArray
from torch import nn

from microrobot_env.agents.initialisation import INITS, initialise_
from microrobot_env.agents.mlp_fit import AdamState, unpack
from microrobot_env.agents.schedules import InverseTimeDecay
from microrobot_env.settings import make_config
from microrobot_experiments.core import stats

__all__ = [
    "BACKENDS",
    "PRESETS",
    "RegressionConfig",
    "collect_samples",
    "fit_theta_regressor",
    "inference_error",
    "regression_preset",
    "uninformed_error",
]


class _RecordingRandom:
    """Uniformly random gaits (own generator) that keeps every batch of observations it is shown."""

    def __init__(self, n_gaits: int, seed: int) -> None:
        self.n_gaits = n_gaits
        self.rng = np.random.default_rng(seed)
        self.seen: list[NDArray[np.float32]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        self.seen.append(obs.copy())
        return self.rng.integers(self.n_gaits, size=obs.shape[0]).astype(np.int64), state


def collect_samples(
    env_kwargs: Mapping[str, Any], n_samples: int = 50_000, seed: int = 0, per_swimmer: int = 1
) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.int64]]:
    """Observations (n, 2 N_T), theta_h (n,) in degrees and swimmer ids (n,).

    Each of ``ceil(n_samples / per_swimmer)`` swimmers gives ``per_swimmer`` samples, the ``j``-th
    after ``j N_T`` random actions, so no two samples of a swimmer share a memory entry.
    ``per_swimmer=1`` is the paper's protocol (one sample per swimmer, after ``N_T`` random
    actions).
    """
    from microrobot_env.evaluation import evaluate

    for name, v, low in (("n_samples", n_samples, 2), ("per_swimmer", per_swimmer, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            raise ValueError(f"{name}={v!r} is not allowed: it must be an integer >= {low}")
    kw = {k: v for k, v in env_kwargs.items() if k != "t_life"}
    kw["warmup"] = "random"
    cfg = make_config(**kw)
    n_t, k = cfg.n_memory, int(per_swimmer)
    n_swim = -(-int(n_samples) // k)
    # N_T - 1 warm-up intervals, then random actions; the policy call c sees the state after
    # N_T - 1 + c decisions, so the j-th sample (j = 1..k) is call N_T (j - 1) + 1.
    kw["t_life"] = (n_t * k + 1) * cfg.decision_interval
    policy = _RecordingRandom(cfg.n_gaits, seed + 1)
    res = evaluate(policy, kw, n_tests=n_swim, seed=seed, record=True)
    calls = [n_t * (j - 1) + 1 for j in range(1, k + 1)]
    obs = np.stack([policy.seen[c] for c in calls], axis=1).reshape(-1, 2 * n_t)
    theta = res.trajectories["theta_h"][:, [n_t * j for j in range(1, k + 1)]].reshape(-1)
    ids = np.repeat(np.arange(n_swim), k)
    n = int(n_samples)
    return obs[:n], np.asarray(theta[:n], dtype=np.float64), ids[:n]


def uninformed_error(theta: NDArray[np.float64]) -> float:
    """Mean |theta - median(theta)|: the error of a constant guess, the no-information baseline."""
    theta = np.asarray(theta, dtype=float)
    return float(np.mean(np.abs(theta - np.median(theta))))


@dataclass(frozen=True)
class RegressionConfig:
    """Training of the theta_h regressor."""

    hidden: tuple[int, ...] = (32, 32, 32, 32)
    """Hidden layer widths (the Q-network's body, Table III)."""
    epochs: int = 60
    """Maximum passes over the training data."""
    batch_size: int = 512
    """Minibatch size."""
    learning_rate: float = 3e-3
    """Adam learning rate at the start; halved when the validation loss stalls for 4 epochs."""
    patience: int | None = 10
    """Stop after this many epochs without a better validation loss (None: run every epoch)."""
    val_fraction: float = 0.1
    """Share of the training data held out to pick the best epoch (0: none, keep the last)."""
    seed: int = 0
    """Seed of the initial weights and the minibatch order."""
    plateau: bool = True
    """Halve the learning rate when the validation loss stalls for 4 epochs."""
    lr_decay: float = 0.0
    """Inverse-time decay per gradient step, ``lr_k = learning_rate / (1 + lr_decay k)``."""
    init: str = "torch"
    """Initial weights: 'torch' (PyTorch's default) or 'keras' (Glorot-uniform, zero biases)."""
    backend: str = "torch"
    """Who runs the gradient steps: 'torch' (torch.optim.Adam, float32) or 'numba' (the same
    Adam in float64, one compiled call per epoch: :mod:`~microrobot_env.agents.mlp_fit`). The
    same start, data and minibatch order either way; numba is the fast one at small batches."""

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "patience"):
            v = getattr(self, name)
            if name == "patience" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}={v!r} is not allowed: it must be an integer >= 1")
        if not (0.0 <= self.val_fraction < 0.5):
            raise ValueError(f"val_fraction={self.val_fraction!r} is not allowed: use [0, 0.5)")
        if self.val_fraction == 0.0 and (self.patience is not None or self.plateau):
            raise ValueError(
                "val_fraction=0 is not allowed with early stopping or the plateau schedule: "
                "set patience=None and plateau=False"
            )
        if not (self.lr_decay >= 0.0 and math.isfinite(self.lr_decay)):
            raise ValueError(f"lr_decay={self.lr_decay!r} is not allowed: it must be >= 0")
        if self.backend not in BACKENDS:
            raise ValueError(
                f"backend={self.backend!r} is not allowed: use one of {', '.join(BACKENDS)}"
            )
        if self.init not in INITS:
            raise ValueError(f"init={self.init!r} is not allowed: use one of {', '.join(INITS)}")
        if not (self.learning_rate > 0 and math.isfinite(self.learning_rate)):
            raise ValueError(f"learning_rate={self.learning_rate!r} is not allowed: must be > 0")


BACKENDS = ("torch", "numba")
"""Implementations of the regression's gradient steps (:attr:`RegressionConfig.backend`)."""

PRESETS: dict[str, dict[str, Any]] = {
    "converged": {},
    "paper": dict(
        epochs=100,
        batch_size=32,
        learning_rate=0.01,
        lr_decay=0.1,
        plateau=False,
        patience=None,
        val_fraction=0.0,
        init="keras",
        # 125,000 steps of batch 32: torch's per-step overhead made each fit 2-4 min
        backend="numba",
    ),
}
"""Regression protocols: ``converged`` (the information limit) and ``paper`` (Fig. 17's)."""


def regression_preset(name: str, seed: int = 0) -> RegressionConfig:
    """The :class:`RegressionConfig` of the preset ``name`` (one of :data:`PRESETS`)."""
    if name not in PRESETS:
        raise ValueError(
            f"regression={name!r} is not allowed: use one of {', '.join(map(repr, PRESETS))}"
        )
    return RegressionConfig(seed=seed, **PRESETS[name])


def _network(n_in: int, hidden: tuple[int, ...]):
    layers: list[Any] = []
    width = n_in
    for h in hidden:
        layers += [nn.Linear(width, h), nn.Tanh()]
        width = h
    layers += [nn.Linear(width, 1), nn.Tanh()]  # tanh output: normalised theta_h in [-1, 1]
    return nn.Sequential(*layers)


def fit_theta_regressor(
    obs: NDArray[np.float32], theta: NDArray[np.float64], config: RegressionConfig | None = None
):
    """Train the regressor on (obs, theta_h degrees); return (network, history dict)."""
    cfg = config or RegressionConfig()
    obs = np.asarray(obs, dtype=np.float32)
    theta = np.asarray(theta, dtype=np.float64)
    if obs.ndim != 2 or theta.shape != (obs.shape[0],):
        raise ValueError(
            f"obs of shape {obs.shape} and theta of shape {theta.shape} are not allowed: "
            "need (n, d) and (n,)"
        )
    gen = th.Generator().manual_seed(cfg.seed)
    th.manual_seed(cfg.seed)
    x = th.from_numpy(obs)
    y = th.from_numpy((theta / 90.0 - 1.0).astype(np.float32)).unsqueeze(1)
    n_val = int(round(cfg.val_fraction * len(x)))
    if cfg.val_fraction > 0:
        n_val = max(1, n_val)
    perm = th.randperm(len(x), generator=gen)
    xv, yv = x[perm[:n_val]], y[perm[:n_val]]
    xt, yt = x[perm[n_val:]], y[perm[n_val:]]
    net = initialise_(_network(x.shape[1], tuple(cfg.hidden)), cfg.init, gen)
    # foreach: the same arithmetic as the default per-tensor loop (bit for bit), 11 % faster per
    # step for this small network (benchmarks/bench_regression.py). The numba backend keeps its
    # own weights and moments but takes its learning rates from this optimiser's param group,
    # so the plateau schedule drives both backends alike.
    opt = th.optim.Adam(net.parameters(), lr=cfg.learning_rate, foreach=True)
    plateau = th.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.5, patience=4)
    decay = InverseTimeDecay(cfg.learning_rate, cfg.lr_decay)
    fast = AdamState(net) if cfg.backend == "numba" else None
    if fast is not None:
        xt64, yt64 = xt.double().numpy(), yt.double().numpy()
    best, best_state, stale, history, step = math.inf, None, 0, [], 0
    for _epoch in range(cfg.epochs):
        net.train()
        order = th.randperm(len(xt), generator=gen)
        n_batches = -(-len(xt) // cfg.batch_size)
        if cfg.lr_decay > 0:  # Keras' InverseTimeDecay(decay_steps=1), per gradient step
            rates = [decay(step + k) for k in range(n_batches)]
        else:
            rates = [opt.param_groups[0]["lr"]] * n_batches
        if fast is not None:
            fast.epoch(xt64, yt64, order.numpy(), cfg.batch_size, np.asarray(rates))
            unpack(fast.params, fast.layout, net)
            step += n_batches
        else:
            for k, i in enumerate(range(0, len(xt), cfg.batch_size)):
                for group in opt.param_groups:
                    group["lr"] = rates[k]
                idx = order[i : i + cfg.batch_size]
                loss = th.nn.functional.mse_loss(net(xt[idx]), yt[idx])
                opt.zero_grad()
                loss.backward()
                opt.step()
                step += 1
        if n_val == 0:
            continue
        net.eval()
        with th.no_grad():
            val = float(th.nn.functional.mse_loss(net(xv), yv))
        history.append(val)
        if cfg.plateau:
            plateau.step(val)
        if val < best - 1e-7:
            best, stale = val, 0
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        else:
            stale += 1
            if cfg.patience is not None and stale >= cfg.patience:
                break
    if best_state is not None:
        net.load_state_dict(best_state)
    epochs_run = len(history) if n_val else cfg.epochs
    return net, {
        "val_mse": history,
        "epochs_run": epochs_run,
        "best_val_mse": best if n_val else math.nan,
        "gradient_steps": step,
    }


def predict_theta(net, obs: NDArray[np.float32]) -> NDArray[np.float64]:
    """theta_h (degrees) predicted by a trained regressor."""

    with th.no_grad():
        y = net(th.from_numpy(np.asarray(obs, dtype=np.float32))).numpy()[:, 0]
    return 90.0 * (y.astype(np.float64) + 1.0)


def inference_error(
    env_kwargs: Mapping[str, Any],
    n_samples: int = 50_000,
    test_fraction: float = 0.2,
    seed: int = 0,
    config: RegressionConfig | None = None,
    torch_threads: int | None = 1,
    per_swimmer: int = 1,
) -> dict[str, Any]:
    """``I_err`` (degrees) of a regressor trained on random-action data of ``env_kwargs``.

    Returns ``I_err`` (mean |error| on the held-out ``test_fraction``), the train error, the
    no-information baseline of the test set (:func:`uninformed_error`), sample counts and timings.
    """
    if not (0.0 < test_fraction < 1.0):
        raise ValueError(f"test_fraction={test_fraction!r} is not allowed: use (0, 1)")
    if torch_threads:
        th.set_num_threads(int(torch_threads))
    cfg = config or RegressionConfig(seed=seed)
    t0 = time.perf_counter()
    obs, theta, ids = collect_samples(env_kwargs, n_samples, seed, per_swimmer)
    t_data = time.perf_counter() - t0
    # Swimmers are independent and identically distributed: the last test_fraction of the
    # swimmers (all their samples) are the test set, so no test swimmer is seen in training.
    cut = ids.max() + 1 - max(1, int(round(test_fraction * (ids.max() + 1))))
    test = ids >= cut
    xtr, ytr, xte, yte = obs[~test], theta[~test], obs[test], theta[test]
    net, hist = fit_theta_regressor(xtr, ytr, cfg)
    err_te = np.abs(predict_theta(net, xte) - yte)
    err_tr = np.abs(predict_theta(net, xtr) - ytr)
    return {
        "I_err": float(err_te.mean()),
        "I_err_sem": stats.sem(err_te),
        "I_err_median": float(np.median(err_te)),
        "train_err": float(err_tr.mean()),
        "uninformed_err": uninformed_error(yte),
        "n_train": int(len(xtr)),
        "n_test": int(len(xte)),
        "per_swimmer": int(per_swimmer),
        "epochs_run": hist["epochs_run"],
        "best_val_mse": hist["best_val_mse"],
        "data_s": round(t_data, 3),
        "fit_s": round(time.perf_counter() - t0 - t_data, 3),
        "regression": asdict(cfg),
    }
