"""The greedy gait of a Q-network's MLP in numba, on flat weights, without torch.

The weights are those of :func:`microrobot_env.agents.greedy.pack_mlp` (per layer W (n_out, n_in)
row-major then b, with a layout (L, 3) of ``(n_in, n_out, offset)`` and activations (L,): 0 tanh,
1 relu, 2 linear), transposed once (:func:`kernel_mlp`) so that :func:`greedy_gait` advances all
sums of a layer together. The training's episode kernel and the batched tests of a trained model
(:mod:`microrobot_env.evaluation`) use it; the environment core stays free of torch.

The greedy gait is certified, not approximated. :func:`greedy_gait` first runs the network with
:func:`tanh_block`, a tanh that the compiler vectorises (the whole pass about half the exact
one's time, ``benchmarks/bench_training_parts.py``; within :data:`TANH_ERROR` of libm's), and
carries a bound on how far each layer's outputs can then be from those of the exact pass
(:func:`greedy_gait_exact`, libm ``tanh``): the input error times the layer's largest absolute
row sum of W, the two passes' rounding of the sums (gamma_{n+2} of Higham's bound on each) and
the tanh error. Where the best Q-value leads every other by more than twice the final bound,
both passes pick the same gait; elsewhere (a near tie, a non-finite value) the exact pass
decides. So the gait equals the exact pass's bit for bit, only cheaper.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "TANH_ERROR",
    "activation",
    "check_input",
    "greedy_gait",
    "greedy_gait_exact",
    "fast_pass",
    "first_max",
    "kernel_mlp",
    "layer_norms",
    "layer_sums",
    "tanh_block",
    "transposed",
]

TANH_ERROR = 1e-14
"""Bound on ``|tanh_block - math.tanh|`` used by :func:`greedy_gait`, libm's rounding included:
about 45 times the largest difference measured (2.2e-16 over the 650,016 arguments of the test,
which asserts 1e-15); the
analysis (an exp with relative error of a few ulp, then ``1 - 2 / (e + 1)``) gives below 1e-15."""

_U = 2.0**-53  # unit roundoff of float64
_LN2_HI = 6.93147180369123816490e-01  # ln 2 in two parts (Cody and Waite)
_LN2_LO = 1.90821492927058770002e-10
_LOG2E = 1.4426950408889634


def kernel_mlp(params: NDArray, layout: NDArray, acts: NDArray) -> tuple:
    """``(params_t, layout, acts, h, s, k, norms)`` for :func:`greedy_gait`: the weights
    transposed per layer, two float scratch vectors and an int64 one of the widest layer, and
    :func:`layer_norms`."""
    width = int(max(layout[:, 0].max(), layout[:, 1].max()))
    return (transposed(params, layout), layout, acts, np.empty(width), np.empty(width),
            np.empty(width, dtype=np.int64), layer_norms(params, layout))  # fmt: skip


@njit(cache=True)
def layer_norms(params, layout):  # pragma: no cover - compiled
    """(L, 2): per layer the largest absolute row sum of W, max_j sum_i |W_ji| (how much an
    error in the layer's inputs can grow), and the largest |b_j| (for the rounding bound)."""
    out = np.zeros((layout.shape[0], 2))
    for layer in range(layout.shape[0]):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        for j in range(n_out):
            row = 0.0
            for i in range(n_in):
                row += abs(params[off + j * n_in + i])
            out[layer, 0] = max(out[layer, 0], row)
            out[layer, 1] = max(out[layer, 1], abs(params[off + n_in * n_out + j]))
    return out


@njit(cache=True, inline="always")
def activation(v, a):  # pragma: no cover - compiled
    """Activation code ``a`` of a layout (0 tanh, 1 relu, 2 linear) applied to ``v``."""
    if a == 0:
        return math.tanh(v)
    if a == 1:
        return max(v, 0.0)
    return v


@njit(cache=True)
def check_input(x, layout):  # pragma: no cover - compiled
    """Refuse (ValueError) an observation ``x`` whose length is not the first layer's input."""
    if x.shape[0] != layout[0, 0]:
        raise ValueError(
            "observation of length "
            + str(x.shape[0])
            + ": this network takes "
            + str(layout[0, 0])
            + " inputs (a model trained with another n_memory?)"
        )


@njit(cache=True)
def transposed(params, layout):  # pragma: no cover - compiled
    """``params`` of :func:`~microrobot_env.agents.greedy.pack_mlp` with each layer's W stored
    column by column, (n_in, n_out) row-major, for :func:`greedy_gait`; biases unchanged."""
    out = params.copy()
    for layer in range(layout.shape[0]):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        for j in range(n_out):
            for i in range(n_in):
                out[off + i * n_out + j] = params[off + j * n_in + i]
    return out


@njit(cache=True, inline="always")
def layer_sums(params_t, n_in, n_out, off, h, s):  # pragma: no cover - compiled
    """``s[j] = b_j + W_j0 h_0 + W_j1 h_1 + ...`` for j < n_out, the layer at ``off`` of the
    transposed weights (:func:`transposed`): each sum in that order, but all advancing
    together, one input ``h_i`` at a time, so the compiler vectorises across outputs."""
    boff = off + n_in * n_out
    b = params_t[boff : boff + n_out]
    w = params_t[off:boff].reshape((n_in, n_out))
    for j in range(n_out):
        s[j] = b[j]
    for i in range(n_in):
        hi = h[i]
        wi = w[i]  # a view with indices from 0: no wrap-around checks, so it vectorises
        for j in range(n_out):
            s[j] += wi[j] * hi


@njit(cache=True, inline="always")
def first_max(h, n):  # pragma: no cover - compiled
    """Index of the first maximum of ``h[:n]`` (as torch.argmax)."""
    best = 0
    for j in range(1, n):
        if h[j] > h[best]:
            best = j
    return best


@njit(cache=True, inline="always")
def tanh_block(s, h, k, n):  # pragma: no cover - compiled
    """``h[j] = tanh(s[j])`` for j < n, within :data:`TANH_ERROR` of ``math.tanh``, in loops
    the compiler vectorises: ``exp(2 |s|)`` by Cody and Waite's reduction, a degree-13 Taylor
    polynomial on |r| <= ln(2) / 2 and 2^m added to the exponent bits (k: int64 scratch),
    then ``1 - 2 / (e + 1)`` with the sign of s. |s| >= 20 gives +-1 (tanh(20) = 1 - 8e-18).
    A NaN gives a meaningless value (the caller's bound then fails and the exact pass runs)."""
    for j in range(n):
        y = 2.0 * min(abs(s[j]), 20.0)
        m = math.floor(y * _LOG2E + 0.5)
        r = (y - m * _LN2_HI) - m * _LN2_LO
        p = 1.0 / 6227020800.0
        p = p * r + 1.0 / 479001600.0
        p = p * r + 1.0 / 39916800.0
        p = p * r + 1.0 / 3628800.0
        p = p * r + 1.0 / 362880.0
        p = p * r + 1.0 / 40320.0
        p = p * r + 1.0 / 5040.0
        p = p * r + 1.0 / 720.0
        p = p * r + 1.0 / 120.0
        p = p * r + 1.0 / 24.0
        p = p * r + 1.0 / 6.0
        p = p * r + 0.5
        p = p * r + 1.0
        h[j] = p * r + 1.0
        k[j] = np.int64(m) << 52
    bits = h.view(np.int64)
    for j in range(n):
        bits[j] += k[j]  # times 2^m: e^y = e^r 2^m, 1 <= e^y <= e^40, no overflow
    for j in range(n):
        h[j] = math.copysign(1.0 - 2.0 / (h[j] + 1.0), s[j])


@njit(cache=True)
def fast_pass(x, params_t, layout, acts, h, s, k, norms):  # pragma: no cover - compiled
    """The network's outputs on ``x`` with :func:`tanh_block`, left in ``h[:n_out]``, and a
    bound ``err`` on their distance from the exact pass's (:func:`greedy_gait_exact`), each
    output: returns ``err`` (0.0 where no layer is tanh: then they are the exact pass's).
    Arguments as :func:`greedy_gait`."""
    check_input(x, layout)
    for i in range(x.shape[0]):
        h[i] = x[i]
    err = 0.0  # bound on |h - h of the exact pass|, componentwise
    for layer in range(layout.shape[0]):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        if err > 0.0:  # equal inputs give equal sums; else the error grows and both round
            h_max = 0.0
            for i in range(n_in):
                h_max = max(h_max, abs(h[i]))
            gamma = (n_in + 2) * _U / (1.0 - (n_in + 2) * _U)
            w_norm, b_max = norms[layer, 0], norms[layer, 1]
            err = w_norm * err + 2.0 * gamma * (b_max + w_norm * (h_max + err))
        layer_sums(params_t, n_in, n_out, off, h, s)
        a = acts[layer]
        if a == 0:
            tanh_block(s, h, k, n_out)
            err += TANH_ERROR
        else:
            for j in range(n_out):
                h[j] = activation(s[j], a)
    return err


@njit(cache=True)
def greedy_gait(x, params_t, layout, acts, h, s, k, norms):  # pragma: no cover - compiled
    """The greedy gait of ``x`` (n_in,), equal bit for bit to :func:`greedy_gait_exact` and so
    to :func:`~microrobot_env.agents.greedy.mlp_argmax`: :func:`fast_pass`, then the exact pass
    where its bound cannot decide (module docstring). h, s: float scratch, k: int64 scratch
    (widest layer,); norms: :func:`layer_norms`. An observation of another length than the
    first layer's input is refused (ValueError, :func:`check_input`)."""
    err = fast_pass(x, params_t, layout, acts, h, s, k, norms)
    n = layout[layout.shape[0] - 1, 1]
    best = first_max(h, n)
    if err == 0.0:  # no tanh layer: this was the exact pass
        return best
    for j in range(n):  # the lead over each other gait (False for a NaN: the exact pass decides)
        if j != best and not h[best] - h[j] > 2.000001 * err:
            return greedy_gait_exact(x, params_t, layout, acts, h, s)
    return best


@njit(cache=True)
def greedy_gait_exact(x, params_t, layout, acts, h, s):  # pragma: no cover - compiled
    """The greedy gait of ``x`` (n_in,), equal bit for bit to
    :func:`~microrobot_env.agents.greedy.mlp_argmax`: every pre-activation is the same sum
    ``b_j + W_j0 h_0 + W_j1 h_1 + ...`` in the same order, but the sums of a layer advance
    together, one input ``h_i`` at a time, over the transposed weights ``params_t``
    (:func:`transposed`), so the compiler vectorises across outputs instead of waiting on one
    sum's chain of additions. h, s: scratch (widest layer,). An observation of another length
    than the first layer's input is refused (ValueError, :func:`check_input`), whoever calls this.
    """
    check_input(x, layout)
    n = x.shape[0]
    for i in range(n):
        h[i] = x[i]
    for layer in range(layout.shape[0]):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        layer_sums(params_t, n_in, n_out, off, h, s)
        a = acts[layer]
        for j in range(n_out):
            h[j] = activation(s[j], a)
        n = n_out
    return first_max(h, n)
