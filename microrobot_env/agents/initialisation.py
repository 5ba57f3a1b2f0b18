"""Initial weights of the networks: PyTorch's default or Keras' default.

The published agents and regressions of the paper are Keras models with Keras' default start:
Glorot-uniform weights (uniform in ``[-l, l]`` with ``l = sqrt(6 / (fan_in + fan_out))``, Glorot &
Bengio 2010) and zero biases. PyTorch's ``nn.Linear`` starts from Kaiming-uniform weights and
uniform biases instead. With the paper's short training (1,600 gradient steps at a learning rate
that decays to 6e-5) the start sets much of the final policy, so the paper protocol uses the Keras
start and the PyTorch one stays an explicit option.
"""

from __future__ import annotations

import math

import torch as th
from torch import nn

from microrobot_env.agents.protocol import INITS

__all__ = ["INITS", "glorot_uniform_", "initialise_"]


def glorot_uniform_(module: nn.Module, generator: th.Generator) -> nn.Module:
    """Redraw every ``nn.Linear`` of ``module`` in place as Keras does; returns ``module``.

    Weights ``W (fan_out, fan_in)`` are uniform in ``[-l, l]``, ``l = sqrt(6 / (fan_in +
    fan_out))``; biases are zero. The draws come from ``generator`` only, so the result does not
    depend on torch's global random state.
    """
    with th.no_grad():
        for layer in module.modules():
            if isinstance(layer, nn.Linear):
                fan_out, fan_in = layer.weight.shape
                limit = math.sqrt(6.0 / (fan_in + fan_out))
                u = th.rand(layer.weight.shape, generator=generator, dtype=layer.weight.dtype)
                layer.weight.copy_((2.0 * u - 1.0) * limit)
                if layer.bias is not None:
                    layer.bias.zero_()
    return module


def initialise_(module: nn.Module, init: str, generator: th.Generator) -> nn.Module:
    """Apply the initialisation named ``init`` (one of :data:`INITS`) to ``module`` in place."""
    if init not in INITS:
        raise ValueError(f"init={init!r} is not allowed: use one of {', '.join(map(repr, INITS))}")
    if init == "keras":
        glorot_uniform_(module, generator)
    return module
