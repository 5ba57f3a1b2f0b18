"""The paper protocol's Keras start of the Q-networks (Glorot-uniform weights, zero biases, target
drawn independently) against PyTorch's default start."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from torch import nn

import microrobot_env  # noqa: F401
from microrobot_env.agents import DoubleDQN, TableIII, paper_protocol
from microrobot_env.agents.initialisation import glorot_uniform_


def _linears(net: nn.Module) -> list[nn.Linear]:
    return [m for m in net.modules() if isinstance(m, nn.Linear)]


def _model(init: str, seed: int = 3, **kw) -> DoubleDQN:
    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
    return DoubleDQN(env=env, seed=seed, **paper_protocol("R1", init=init, **kw))


def test_paper_protocol_starts_as_keras():
    assert TableIII().init == "keras"
    assert paper_protocol("R1")["init"] == "keras"
    assert paper_protocol("R2", init="torch")["init"] == "torch"


def test_glorot_uniform_weight_statistics():
    # A wide layer, so that the sample moments are sharp: U(-l, l) has mean 0, variance l^2 / 3.
    layer = nn.Linear(400, 300)
    glorot_uniform_(layer, th.Generator().manual_seed(0))
    w = layer.weight.detach().double().numpy()
    limit = math.sqrt(6.0 / (400 + 300))
    assert np.all(np.abs(w) <= limit)
    assert abs(w.max() - limit) < 1e-3 * limit and abs(w.min() + limit) < 1e-3 * limit
    assert abs(w.mean()) < 0.01 * limit
    assert w.var() == pytest.approx(limit**2 / 3.0, rel=0.01)
    assert np.all(layer.bias.detach().numpy() == 0.0)


def test_keras_start_of_both_q_networks():
    model = _model("keras")
    online, target = _linears(model.q_net), _linears(model.q_net_target)
    shapes = [tuple(m.weight.shape) for m in online]
    assert shapes == [(32, 8), (32, 32), (32, 32), (32, 32), (2, 32)]
    for a, b in zip(online, target, strict=True):
        fan_out, fan_in = a.weight.shape
        limit = math.sqrt(6.0 / (fan_in + fan_out))
        for m in (a, b):
            assert float(m.weight.detach().abs().max()) <= limit
            assert float(m.bias.detach().abs().max()) == 0.0
        # drawn independently: the target is not a copy of the online network before a sync
        assert not th.equal(a.weight, b.weight)
    pooled = th.cat(
        [m.weight.detach().flatten() / math.sqrt(6.0 / sum(m.weight.shape)) for m in online]
    )
    assert float(pooled.var()) == pytest.approx(1.0 / 3.0, rel=0.1)  # U(-1, 1) after scaling


def test_keras_start_is_seeded_and_synced_at_the_first_copy():
    a, b, c = _model("keras", seed=3), _model("keras", seed=3), _model("keras", seed=4)
    wa, wb, wc = (_linears(m.q_net)[0].weight for m in (a, b, c))
    assert th.equal(wa, wb) and not th.equal(wa, wc)
    a.target_update_episodes = 1
    a.learn_episodes(1)  # one episode, one gradient step, then the first target copy
    for x, y in zip(_linears(a.q_net), _linears(a.q_net_target), strict=True):
        assert th.equal(x.weight, y.weight) and th.equal(x.bias, y.bias)


def test_torch_start_keeps_sb3s_copy_and_its_biases():
    model = _model("torch")
    online, target = _linears(model.q_net), _linears(model.q_net_target)
    assert all(th.equal(a.weight, b.weight) for a, b in zip(online, target, strict=True))
    assert any(float(m.bias.detach().abs().max()) > 0.0 for m in online)


def test_unknown_init_is_refused():
    with pytest.raises(ValueError, match=r"init='glorot' is not allowed: use one of"):
        paper_protocol("R1", init="glorot")
