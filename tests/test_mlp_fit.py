"""The numba minibatch Adam (agents.mlp_fit) against torch, on networks other than the regressor."""

import numpy as np
import pytest
import torch as th
from torch import nn

from microrobot_env.agents.mlp_fit import AdamState, pack, unpack


def _net(seed: int) -> nn.Sequential:
    th.manual_seed(seed)
    return nn.Sequential(nn.Linear(5, 7), nn.ReLU(), nn.Linear(7, 6), nn.Tanh(), nn.Linear(6, 3))


def test_pack_and_unpack_round_trip_and_the_layout():
    net, other = _net(0), _net(1)
    params, layout, acts = pack(net)
    assert params.dtype == np.float64 and params.size == sum(p.numel() for p in net.parameters())
    np.testing.assert_array_equal(layout, [[5, 7, 0], [7, 6, 42], [6, 3, 90]])
    np.testing.assert_array_equal(acts, [1, 0, 2])
    unpack(params, layout, other)
    for a, b in zip(net.parameters(), other.parameters(), strict=True):
        assert th.equal(a, b)


def test_numba_adam_equals_torch_adam_with_a_partial_last_batch():
    # relu, tanh and a linear output; 3 outputs; 50 rows in batches of 16 (the last of 2 rows);
    # rates that change every step. Brute force: torch.optim.Adam on mse_loss, step by step.
    rng = np.random.default_rng(0)
    x = rng.standard_normal((50, 5))
    y = rng.standard_normal((50, 3))
    ref, net = _net(4), _net(4)
    state = AdamState(net)
    opt = th.optim.Adam(ref.parameters(), lr=1.0)
    losses = []
    step = 0
    for _epoch in range(3):
        order = rng.permutation(50)
        rates = 0.02 / (1.0 + 0.3 * (step + np.arange(4)))
        got = state.epoch(x, y, order, 16, rates)
        batch_losses = []
        for k in range(4):
            idx = th.from_numpy(order[16 * k : 16 * (k + 1)])
            opt.param_groups[0]["lr"] = float(rates[k])
            loss = nn.functional.mse_loss(
                ref(th.from_numpy(x).float()[idx]), th.from_numpy(y).float()[idx]
            )
            opt.zero_grad()
            loss.backward()
            opt.step()
            batch_losses.append(loss.item())
        step += 4
        losses.append((got, float(np.mean(batch_losses))))
    assert state.steps == 12
    unpack(state.params, state.layout, net)
    for a, b in zip(net.parameters(), ref.parameters(), strict=True):
        np.testing.assert_allclose(a.detach().numpy(), b.detach().numpy(), rtol=0, atol=1e-5)
    for got, want in losses:
        assert got == pytest.approx(want, rel=1e-5)
    assert losses[-1][0] < losses[0][0]


def test_a_wrong_number_of_rates_is_refused():
    state = AdamState(_net(0))
    x, y = np.zeros((10, 5)), np.zeros((10, 3))
    with pytest.raises(ValueError, match="rates of length 2 for 3 minibatches"):
        state.epoch(x, y, np.arange(10), 4, np.ones(2))


def test_a_network_it_cannot_run_is_refused():
    with pytest.raises(ValueError, match="layer 0 is Conv1d: the numba fit takes Linear layers"):
        pack(nn.Sequential(nn.Conv1d(1, 1, 1)))


def test_a_diverging_fit_is_an_error_not_a_nan():
    state = AdamState(_net(0))
    y = np.full((8, 3), 1e200)  # squared residuals overflow
    with pytest.raises(FloatingPointError, match="the fit diverged; lower the learning rate"):
        state.epoch(np.zeros((8, 5)), y, np.arange(8), 4, np.ones(2))
