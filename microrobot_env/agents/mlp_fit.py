"""Minibatch Adam on a small MLP in numba: the theta_h regression at the paper's batch size.

The paper's regression (Fig. 17) runs 125,000 Adam steps of batch 32 on a 4 x 32 tanh network.
At that size a PyTorch step is its per-call overhead (about 1 ms, ``benchmarks/bench_regression``),
while the arithmetic is about 0.3 M multiply-adds. :func:`adam_epoch` does one epoch of those steps
in one compiled call: forward pass, mean-squared-error gradient by backpropagation, and
``torch.optim.Adam``'s update, in float64.

Weights live in one flat float64 vector (:func:`pack`): per layer ``W^T (n_in, n_out)`` row-major,
then ``b (n_out,)``, so the inner loops of the forward pass and of the weight gradient run over
contiguous output units. :func:`unpack` writes them back into the ``nn.Sequential`` (float32),
which then predicts as any torch network does. With the same start, data and minibatch order the
weights agree with a torch run to float32 rounding (``tests/test_inference.py``).
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from numba import njit
from numpy.typing import NDArray
from torch import nn

__all__ = ["AdamState", "adam_epoch", "pack", "unpack"]

_ACTIVATIONS: dict[type[nn.Module], int] = {nn.Tanh: 0, nn.ReLU: 1, nn.Identity: 2}


def _layers(net: nn.Sequential) -> list[tuple[nn.Linear, int]]:
    """(Linear, activation code) pairs of a Sequential of Linear layers, each followed by one
    tanh/relu activation or none."""
    mods = list(net)
    out: list[tuple[nn.Linear, int]] = []
    i = 0
    while i < len(mods):
        lin = mods[i]
        if not isinstance(lin, nn.Linear):
            raise ValueError(
                f"layer {i} is {type(lin).__name__}: the numba fit takes Linear layers"
            )
        act = 2
        if i + 1 < len(mods) and type(mods[i + 1]) in _ACTIVATIONS:
            act = _ACTIVATIONS[type(mods[i + 1])]
            i += 1
        out.append((lin, act))
        i += 1
    return out


def pack(net: nn.Sequential) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Flat float64 weights, layout (L, 3) rows (n_in, n_out, offset) and activations (L,)."""
    layers = _layers(net)
    layout = np.zeros((len(layers), 3), dtype=np.int64)
    chunks, off = [], 0
    for k, (lin, _) in enumerate(layers):
        w = lin.weight.detach().double().numpy()  # (n_out, n_in)
        b = lin.bias.detach().double().numpy()
        layout[k] = (w.shape[1], w.shape[0], off)
        chunks += [w.T.ravel(), b]
        off += w.size + b.size
    acts = np.array([a for _, a in layers], dtype=np.int64)
    return np.concatenate(chunks), layout, acts


def unpack(params: NDArray[np.float64], layout: NDArray[np.int64], net: nn.Sequential) -> None:
    """Write flat weights (the layout of :func:`pack`) back into ``net``'s Linear layers."""
    with th.no_grad():
        for (lin, _), (n_in, n_out, off) in zip(_layers(net), layout, strict=True):
            wt = params[off : off + n_in * n_out].reshape(n_in, n_out)
            lin.weight.copy_(th.from_numpy(np.ascontiguousarray(wt.T)))
            lin.bias.copy_(th.from_numpy(params[off + n_in * n_out : off + (n_in + 1) * n_out]))


class AdamState:
    """Flat weights with Adam's moments (torch's defaults: betas 0.9, 0.999, eps 1e-8)."""

    def __init__(self, net: nn.Sequential, betas=(0.9, 0.999), eps: float = 1e-8) -> None:
        self.params, self.layout, self.acts = pack(net)
        self.m = np.zeros_like(self.params)
        self.v = np.zeros_like(self.params)
        self.beta1, self.beta2 = float(betas[0]), float(betas[1])
        self.eps = float(eps)
        self.steps = 0
        """gradient steps taken (Adam's ``t`` of the next step is ``steps + 1``)"""
        self.n_units = int(self.layout[0, 0] + self.layout[:, 1].sum())
        """input and output units of every layer: a batch buffer holds batch_size times this"""

    def epoch(
        self,
        x: NDArray[np.float64],
        y: NDArray[np.float64],
        order: NDArray[np.int64],
        batch_size: int,
        rates: NDArray[np.float64],
    ) -> float:
        """One pass over ``order`` in minibatches; ``rates[k]`` is the learning rate of its k-th
        step. Returns the mean training loss of the epoch."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        y = np.ascontiguousarray(y, dtype=np.float64)
        order = np.ascontiguousarray(order, dtype=np.int64)
        rates = np.ascontiguousarray(rates, dtype=np.float64)
        n_batches = -(-len(order) // batch_size)
        if len(rates) != n_batches:
            raise ValueError(f"rates of length {len(rates)} for {n_batches} minibatches")
        h = np.empty(batch_size * self.n_units)
        d = np.empty(batch_size * self.n_units)
        grad = np.empty_like(self.params)
        loss = adam_epoch(
            self.params, self.m, self.v, self.layout, self.acts,
            x, y, order, batch_size, rates, self.steps, self.beta1, self.beta2, self.eps,
            h, d, grad,
        )  # fmt: skip
        self.steps += n_batches
        if not math.isfinite(loss):
            raise FloatingPointError(
                f"the training loss is {loss} after {self.steps} Adam steps: the fit diverged; "
                "lower the learning rate"
            )
        return loss


@njit(cache=True)
def _activate(z, act):  # pragma: no cover - compiled
    """z (n, m) in place: 0 tanh, 1 relu, 2 linear."""
    if act == 2:
        return
    for s in range(z.shape[0]):
        for j in range(z.shape[1]):
            if act == 0:
                z[s, j] = math.tanh(z[s, j])
            else:
                z[s, j] = max(z[s, j], 0.0)


@njit(cache=True)
def _view(buf, off, n, m):  # pragma: no cover - compiled
    """The contiguous (n, m) matrix at buf[off:]."""
    return buf[off : off + n * m].reshape(n, m)


@njit(cache=True)
def _forward(params, layout, acts, h, n):  # pragma: no cover - compiled
    """a_l = act(a_{l-1} W_l^T + b_l) for every layer, on the n rows of batch buffer h.

    h holds, per unit group g (the input, then every layer's output, of width w_g), a
    C-contiguous (n, w_g) block at offset n * (w_0 + ... + w_{g-1}); the input block must be
    filled.
    """
    off_h = 0
    for layer in range(layout.shape[0]):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        a_prev = _view(h, off_h, n, n_in)
        off_h += n * n_in
        z = _view(h, off_h, n, n_out)
        z[:, :] = a_prev @ _view(params, off, n_in, n_out)
        b = params[off + n_in * n_out : off + (n_in + 1) * n_out]
        for s in range(n):
            for j in range(n_out):
                z[s, j] += b[j]
        _activate(z, acts[layer])


@njit(cache=True)
def _backward(params, layout, acts, h, d, grad, n):  # pragma: no cover - compiled
    """Gradient of the loss into grad (the layout of params) by the chain rule.

    d has h's layout; on entry its output block holds dL/da of the network's output.
    """
    n_layers = layout.shape[0]
    off_h = 0
    for layer in range(n_layers):
        off_h += n * layout[layer, 0]
    for layer in range(n_layers - 1, -1, -1):
        n_in, n_out, off = layout[layer, 0], layout[layer, 1], layout[layer, 2]
        a = _view(h, off_h, n, n_out)
        dz = _view(d, off_h, n, n_out)
        act = acts[layer]
        for s in range(n):
            for j in range(n_out):  # dL/dz = dL/da * act'(z), from a = act(z)
                if act == 0:
                    dz[s, j] *= 1.0 - a[s, j] * a[s, j]
                elif act == 1 and a[s, j] <= 0.0:
                    dz[s, j] = 0.0
        off_h -= n * n_in
        a_prev = _view(h, off_h, n, n_in)
        _view(grad, off, n_in, n_out)[:, :] = a_prev.T @ dz
        gb = grad[off + n_in * n_out : off + (n_in + 1) * n_out]
        gb[:] = 0.0
        for s in range(n):
            for j in range(n_out):
                gb[j] += dz[s, j]
        if layer > 0:
            _view(d, off_h, n, n_in)[:, :] = dz @ _view(params, off, n_in, n_out).T


@njit(cache=True)
def adam_epoch(
    params, m, v, layout, acts, x, y, order, batch_size, rates, steps, beta1, beta2, eps,
    h, d, grad,
):  # fmt: skip  # pragma: no cover - compiled
    """One epoch of minibatch Adam on the mean-squared error; returns the mean batch loss.

    params, m, v (P,) float64, updated in place; layout (L, 3) (n_in, n_out, offset); acts (L,)
    0 tanh, 1 relu, 2 linear; x (N, n_in), y (N, n_out); order (M,) row indices, taken
    batch_size at a time (the last batch may be smaller); rates (ceil(M / batch_size),)
    learning rates; steps: Adam steps before this epoch; h, d (batch_size * units,) and grad
    (P,) work arrays.

    The loss of a batch of n rows is mean((a - y)^2) over its n * n_out entries (torch's
    mse_loss). Adam is torch.optim.Adam's: m = b1 m + (1 - b1) g, v = b2 v + (1 - b2) g^2,
    p -= (lr / (1 - b1^t)) m / (sqrt(v) / sqrt(1 - b2^t) + eps).
    """
    n_layers = layout.shape[0]
    n_in0 = layout[0, 0]
    n_last = layout[n_layers - 1, 1]
    total = 0.0
    n_batches = rates.shape[0]
    for k in range(n_batches):
        start = k * batch_size
        n = min(batch_size, order.shape[0] - start)
        x_b = _view(h, 0, n, n_in0)
        for s in range(n):
            row = order[start + s]
            for i in range(n_in0):
                x_b[s, i] = x[row, i]
        _forward(params, layout, acts, h, n)
        out = 0
        for layer in range(n_layers):
            out += n * layout[layer, 0]
        a_out = _view(h, out, n, n_last)
        d_out = _view(d, out, n, n_last)
        scale = 2.0 / (n * n_last)
        loss = 0.0
        for s in range(n):
            row = order[start + s]
            for j in range(n_last):
                r = a_out[s, j] - y[row, j]
                loss += r * r
                d_out[s, j] = scale * r
        total += loss / (n * n_last)
        _backward(params, layout, acts, h, d, grad, n)
        t = steps + k + 1
        step_size = rates[k] / (1.0 - beta1**t)
        root_bc2 = math.sqrt(1.0 - beta2**t)
        for p in range(params.shape[0]):
            g = grad[p]
            m[p] = beta1 * m[p] + (1.0 - beta1) * g
            v[p] = beta2 * v[p] + (1.0 - beta2) * g * g
            params[p] -= step_size * m[p] / (math.sqrt(v[p]) / root_bc2 + eps)
    return total / n_batches
