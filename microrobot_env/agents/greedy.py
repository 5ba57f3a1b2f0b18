"""A numba forward pass of an MLP Q-network, and the frozen greedy policy built on it.

The fast episode loop and the tests of trained models pick actions with :func:`mlp_argmax` on a
flat float64 copy of the torch weights (:func:`pack_mlp`) instead of a torch forward pass: for a
4 x 32 network on one observation that is two orders of magnitude cheaper.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from microrobot_env.mlp import activation, check_input

__all__ = [
    "GreedyPolicy", "mlp_argmax", "mlp_argmax_batch", "mlp_forward", "mlp_sequential", "pack_mlp",
]  # fmt: skip

_ACTIVATIONS: dict[type[nn.Module], int] = {nn.Tanh: 0, nn.ReLU: 1, nn.Identity: 2}


@njit(cache=True)
def mlp_forward(x, params, layout, acts):  # pragma: no cover - compiled
    """Q-values of one observation.

    x (n_in,) observation; params flat float64 holding, per layer, W (n_out, n_in) row-major then
    b (n_out,); layout (L, 3) int64 rows (n_in, n_out, offset); acts (L,) 0 tanh, 1 relu, 2 linear.
    Returns (n_actions,) float64. An observation of another length than the first layer's input
    is refused (ValueError), whoever calls this.
    """
    check_input(x, layout)
    h = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        h[i] = x[i]
    for layer in range(layout.shape[0]):
        n_in = layout[layer, 0]
        n_out = layout[layer, 1]
        off = layout[layer, 2]
        boff = off + n_in * n_out
        out = np.empty(n_out)
        for j in range(n_out):
            s = params[boff + j]
            row = off + j * n_in
            for i in range(n_in):
                s += params[row + i] * h[i]
            out[j] = activation(s, acts[layer])
        h = out
    return h


@njit(cache=True)
def mlp_argmax(x, params, layout, acts):  # pragma: no cover - compiled
    """Greedy action (first maximum, as torch.argmax) of one observation x (n_in,)."""
    q = mlp_forward(x, params, layout, acts)
    best = 0
    for j in range(1, q.shape[0]):
        if q[j] > q[best]:
            best = j
    return best


@njit(cache=True)
def mlp_argmax_batch(x, params, layout, acts):  # pragma: no cover - compiled
    """Greedy actions (m,) of a batch of observations x (m, n_in)."""
    out = np.empty(x.shape[0], dtype=np.int64)
    for i in range(x.shape[0]):
        out[i] = mlp_argmax(x[i], params, layout, acts)
    return out


def mlp_sequential(q_net: Any) -> nn.Sequential | None:
    """The Sequential of an SB3 QNetwork on a flattened observation whose layers are all Linear
    or tanh/relu/identity activations, else None (what :func:`pack_mlp` and the gradient step's
    plain forward, ``agents.dqn.agent.q_values``, both need)."""
    if not isinstance(getattr(q_net, "features_extractor", None), FlattenExtractor):
        return None
    seq = getattr(q_net, "q_net", None)
    if not isinstance(seq, nn.Sequential):
        return None
    if not all(isinstance(m, nn.Linear) or type(m) in _ACTIVATIONS for m in seq):
        return None
    return seq


def pack_mlp(q_net: nn.Module) -> tuple[NDArray, NDArray, NDArray] | None:
    """Flat float64 copy of an SB3 QNetwork's MLP for the numba forward pass, or None if the
    network is not a plain Sequential of Linear layers and tanh/relu/identity activations on a
    flattened observation (each activation after a Linear)."""
    seq = mlp_sequential(q_net)
    if seq is None:
        return None
    chunks, layout, acts = [], [], []
    offset = 0
    for module in seq:
        if isinstance(module, nn.Linear):
            w = module.weight.detach().cpu().double().numpy()
            b = (
                module.bias.detach().cpu().double().numpy()
                if module.bias is not None
                else np.zeros(w.shape[0])
            )
            chunks += [w.ravel(), b]
            layout.append((w.shape[1], w.shape[0], offset))
            acts.append(2)
            offset += w.size + b.size
        elif type(module) in _ACTIVATIONS and acts:
            if acts[-1] != 2:
                return None
            acts[-1] = _ACTIVATIONS[type(module)]
        else:
            return None
    if not layout:
        return None
    return (
        np.concatenate(chunks),
        np.asarray(layout, dtype=np.int64),
        np.asarray(acts, dtype=np.int64),
    )


class GreedyPolicy:
    """A frozen greedy copy of a `DoubleDQN`'s Q-network, with SB3's `predict` signature.

    For fast testing of a trained model (numba forward pass instead of torch); `model.predict`
    gives the same actions up to float rounding at exact ties.
    """

    def __init__(self, model: Any) -> None:
        packed = pack_mlp(model.q_net)
        if packed is None:
            raise ValueError("GreedyPolicy: the Q-network is not a plain MLP on a flat observation")
        self._params, self._layout, self._acts = packed
        self.observation_space = model.observation_space
        self.action_space = model.action_space

    @property
    def flat_mlp(self) -> tuple[NDArray, NDArray, NDArray]:
        """``(params, layout, acts)`` of :func:`pack_mlp`: what lets
        :func:`microrobot_env.evaluation.evaluate` test this policy in one compiled call."""
        return self._params, self._layout, self._acts

    def q_values(self, observation: NDArray) -> NDArray[np.float64]:
        """Q-values (n_actions,) of one observation."""
        obs = np.asarray(observation, dtype=np.float64).reshape(-1)
        return mlp_forward(obs, self._params, self._layout, self._acts)

    def predict(
        self,
        observation: NDArray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray, None]:
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim == 1:
            return np.asarray(mlp_argmax(obs, self._params, self._layout, self._acts)), None
        obs = np.ascontiguousarray(obs.reshape(-1, obs.shape[-1]))
        return mlp_argmax_batch(obs, self._params, self._layout, self._acts), None
