"""The certified greedy gait (microrobot_env.mlp): the vectorised tanh stays within its stated
error of libm's, the fast pass's bound holds, and the gait equals the exact pass's bit for bit,
the exact pass deciding near ties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from microrobot_env.agents.greedy import mlp_argmax, mlp_forward
from microrobot_env.mlp import (
    TANH_ERROR,
    fast_pass,
    greedy_gait,
    kernel_mlp,
    tanh_block,
)


@njit(cache=True)
def _tanh_all(x):
    out = np.empty_like(x)
    k = np.empty(x.shape[0], dtype=np.int64)
    tanh_block(x, out, k, x.shape[0])
    return out


def test_tanh_block_is_within_a_few_ulp_of_libm():
    rng = np.random.default_rng(0)
    edges = [0.0, -0.0, 5e-324, -1e-300, 1e-9, 0.3465, 0.3466, 19.999, 20.0, 20.001, -20.0, 710.0,
             -1e308, math.inf, -math.inf]  # fmt: skip
    x = np.concatenate([rng.normal(0, 3, 400_000), np.linspace(-25, 25, 200_001),
                        rng.normal(0, 1e-3, 50_000), edges])  # fmt: skip
    exact = np.array([math.tanh(v) for v in x])
    got = _tanh_all(x)
    assert np.abs(got - exact).max() <= 1e-15  # TANH_ERROR (1e-14) leaves a factor of 10
    assert TANH_ERROR >= 10 * np.abs(got - exact).max()
    assert np.all(np.abs(got) <= 1.0) and np.array_equal(np.signbit(got), np.signbit(exact))


def _random_mlp(rng, widths, scale, acts):
    chunks, layout, off = [], [], 0
    for n_in, n_out in zip(widths[:-1], widths[1:], strict=True):
        w = rng.normal(0, scale / math.sqrt(n_in), (n_out, n_in))
        b = rng.normal(0, 0.3 * scale, n_out)
        chunks += [w.ravel(), b]
        layout.append((n_in, n_out, off))
        off += w.size + b.size
    return np.concatenate(chunks), np.asarray(layout, dtype=np.int64), np.asarray(acts)


@pytest.mark.parametrize(
    ("widths", "scale", "acts"),
    [
        ((8, 32, 32, 32, 32, 2), 1.0, (0, 0, 0, 0, 2)),  # the paper's network
        ((8, 32, 32, 32, 32, 2), 4.0, (0, 0, 0, 0, 2)),  # saturated units, large row sums
        ((4, 17, 3), 0.5, (0, 1, 2)),  # tanh then relu: the bound crosses a relu layer
        ((6, 20, 20, 5), 2.0, (1, 0, 0, 2)),  # relu first, tanh later, five gaits
    ],
)
def test_fast_pass_bound_holds_and_the_gait_is_the_exact_one(widths, scale, acts):
    rng = np.random.default_rng(len(widths) + int(scale))
    params, layout, act = _random_mlp(rng, widths, scale, acts)
    net = kernel_mlp(params, layout, act)
    params_t, layout_t, acts_t, h, s, k, norms = net
    n_out = widths[-1]
    differs = 0
    for x in rng.normal(0, 2.0, (3000, widths[0])):
        exact = mlp_forward(x, params, layout, act)
        err = fast_pass(x, params_t, layout_t, acts_t, h, s, k, norms)
        assert 0.0 < err < 1e-6  # far below any margin a trained network has (1e-4 and up)
        assert np.all(np.abs(h[:n_out] - exact) <= err)
        differs += not np.array_equal(h[:n_out], exact)
        assert greedy_gait(x, params_t, layout_t, acts_t, h, s, k, norms) == mlp_argmax(
            x, params, layout, act
        )
    assert differs > 0  # the fast pass is not the exact one in disguise


def test_a_near_tie_is_decided_by_the_exact_pass():
    rng = np.random.default_rng(5)
    params, layout, act = _random_mlp(rng, (8, 32, 32, 2), 1.0, (0, 0, 2))
    n_in, n_out, off = layout[-1]
    w = params[off : off + n_in * n_out].reshape(n_out, n_in)
    w[1] = w[0]  # the two Q-values differ by their biases alone
    b = params[off + n_in * n_out : off + n_in * n_out + n_out]
    for gap, want in ((0.0, 0), (1e-13, 1), (-1e-13, 0), (1e-3, 1)):
        b[1] = b[0] + gap
        params_t, layout_t, acts_t, h, s, k, norms = kernel_mlp(params, layout, act)
        x = rng.normal(0, 1.0, 8)
        assert mlp_argmax(x, params, layout, act) == want
        assert greedy_gait(x, params_t, layout_t, acts_t, h, s, k, norms) == want
        # near a tie the exact pass ran: its Q-values are what the scratch holds
        tie = abs(gap) < 1e-9
        assert np.array_equal(h[:2], mlp_forward(x, params, layout, act)) or not tie


def test_a_non_finite_observation_gives_the_exact_pass_gait():
    rng = np.random.default_rng(6)
    params, layout, act = _random_mlp(rng, (8, 32, 32, 2), 1.0, (0, 0, 2))
    params_t, layout_t, acts_t, h, s, k, norms = kernel_mlp(params, layout, act)
    for bad in (math.nan, math.inf, -math.inf):
        x = rng.normal(0, 1.0, 8)
        x[3] = bad
        assert greedy_gait(x, params_t, layout_t, acts_t, h, s, k, norms) == mlp_argmax(
            x, params, layout, act
        )
