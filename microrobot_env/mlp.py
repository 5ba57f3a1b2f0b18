"""The greedy gait of a Q-network's MLP in numba, on flat weights, without torch.

The weights are those of :func:`microrobot_env.agents.greedy.pack_mlp` (per layer W (n_out, n_in)
row-major then b, with a layout (L, 3) of ``(n_in, n_out, offset)`` and activations (L,): 0 tanh,
1 relu, 2 linear), transposed once (:func:`kernel_mlp`) so that :func:`greedy_gait` advances all
sums of a layer together. The training's episode kernel and the batched tests of a trained model
(:mod:`microrobot_env.evaluation`) use it; the environment core stays free of torch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["activation", "check_input", "greedy_gait", "kernel_mlp", "transposed"]


def kernel_mlp(params: NDArray, layout: NDArray, acts: NDArray) -> tuple:
    """``(params_t, layout, acts, h, s)`` for :func:`greedy_gait`: the weights transposed per
    layer and two scratch vectors of the widest layer."""
    width = int(max(layout[:, 0].max(), layout[:, 1].max()))
    return transposed(params, layout), layout, acts, np.empty(width), np.empty(width)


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


@njit(cache=True)
def greedy_gait(x, params_t, layout, acts, h, s):  # pragma: no cover - compiled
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
        a = acts[layer]
        for j in range(n_out):
            h[j] = activation(s[j], a)
        n = n_out
    best = 0
    for j in range(1, n):
        if h[j] > h[best]:
            best = j
    return best
