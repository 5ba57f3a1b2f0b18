"""The paper's training protocol (Table III), declared once.

:class:`TableIII` holds every setting of the published double-DQN runs; :func:`paper_protocol`
turns it into the keyword arguments of :class:`~microrobot_env.agents.DoubleDQN`. The training
command line inherits its agent options (and their defaults) from :class:`TableIII`, so the
numbers below are the only place they are written.

Settings the paper leaves open, and what is used here: the "learning-rate decay 0.1" is Keras'
inverse-time decay applied per gradient step (``lr_k = 0.01 / (1 + 0.1 k)``); one gradient step is
taken at the end of every episode on ``min(buffer, 128)`` distinct transitions; the end of the
lifespan is terminal (no bootstrap); the networks start as Keras starts them (Glorot-uniform
weights, zero biases, target drawn independently; see :mod:`~microrobot_env.agents.initialisation`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from microrobot_env.agents.schedules import ExponentialEpsilon

__all__ = [
    "ACTIVATIONS",
    "FIG20_SWEEP",
    "GAMMAS",
    "INITS",
    "PAPER_EPISODES",
    "TableIII",
    "paper_protocol",
]

GAMMAS = {"R1": 0.9, "R2": 0.1}
"""Discount factor per reward (Table III)."""

ACTIVATIONS = ("tanh", "relu")
"""Hidden activations: ``torch.nn.Tanh``, ``torch.nn.ReLU`` (imported when a run is built, so
that parsing Table III needs no torch)."""

INITS = ("torch", "keras")
"""Initial Q-network weights (:mod:`microrobot_env.agents.initialisation`): ``"torch"``,
PyTorch's default, as built; ``"keras"``: Glorot-uniform weights, zero biases."""


@dataclass(frozen=True)
class TableIII:
    """The agent settings of Table III (paper protocol by default)."""

    episodes: int = 1600
    """training episodes (Table III: 1600)"""
    learning_rate: float = 0.01
    """Adam learning rate of the first gradient step"""
    lr_decay: float = 0.1
    """inverse-time decay per gradient step: lr_k = learning_rate / (1 + lr_decay k)"""
    gamma: float | None = None
    """discount; default 0.9 for R1, 0.1 for R2"""
    buffer_size: int = 10_000
    """replay buffer capacity (transitions)"""
    batch_size: int = 128
    """minibatch size (min(buffer, batch_size) transitions)"""
    gradient_steps: int = 1
    """gradient steps at the end of each episode"""
    epsilon_initial: float = 1.0
    """exploration rate of the first episode"""
    epsilon_decay: float = 0.998
    """exploration decay per episode"""
    epsilon_min: float = 0.1
    """exploration floor"""
    target_update_episodes: int = 25
    """copy the online network into the target network every this many episodes"""
    net_arch: tuple[int, ...] = (32, 32, 32, 32)
    """hidden layer widths of the Q-network"""
    activation: str = "tanh"
    """hidden activation: tanh (paper) or relu"""
    loss: str = "mse"
    """mse (paper, Eq. 11) or huber (SB3 default)"""
    max_grad_norm: float | None = None
    """gradient-norm clip; None: no clipping (paper)"""
    bootstrap_timeout: bool = False
    """bootstrap past the end of the lifespan (SB3 style); the paper treats it as terminal"""
    sample_with_replacement: bool = False
    """draw minibatches with replacement (SB3 style) instead of distinct transitions"""
    init: str = "keras"
    """initial Q-network weights: keras (the paper's models: Glorot-uniform, zero biases, target
    drawn independently) or torch (PyTorch's default, target a copy)"""
    fast_rollout: bool = True
    """numba episode loop (same computation as SB3's loop, about 20x faster)"""

    def agent_kwargs(self, reward: str) -> dict[str, Any]:
        """Keyword arguments of ``DoubleDQN`` for these settings and ``reward`` ('R1'/'R2')."""
        if reward not in GAMMAS:
            raise ValueError(f"reward={reward!r} is not allowed: use one of {', '.join(GAMMAS)}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"activation={self.activation!r} is not allowed: use one of "
                f"{', '.join(ACTIVATIONS)}"
            )
        if self.init not in INITS:
            raise ValueError(f"init={self.init!r} is not allowed: use one of {', '.join(INITS)}")
        from torch import nn

        activation_fn = {"tanh": nn.Tanh, "relu": nn.ReLU}[self.activation]
        return dict(
            policy="MlpPolicy",
            learning_rate=self.learning_rate,
            lr_decay=self.lr_decay,
            loss=self.loss,
            max_grad_norm=self.max_grad_norm,
            epsilon_schedule=ExponentialEpsilon(
                self.epsilon_initial, self.epsilon_decay, self.epsilon_min
            ),
            target_update_episodes=self.target_update_episodes,
            buffer_size=self.buffer_size,
            batch_size=self.batch_size,
            gamma=GAMMAS[reward] if self.gamma is None else self.gamma,
            tau=1.0,
            train_freq=(1, "episode"),
            gradient_steps=self.gradient_steps,
            learning_starts=0,
            timeout_as_terminal=not self.bootstrap_timeout,
            sample_without_replacement=not self.sample_with_replacement,
            fast_rollout=self.fast_rollout,
            init=self.init,
            policy_kwargs=dict(net_arch=list(self.net_arch), activation_fn=activation_fn),
        )


PAPER_EPISODES = TableIII.episodes
"""Training episodes of Table III."""

FIG20_SWEEP = {"episodes": 400, "epsilon_decay": 0.992, "target_update_episodes": 15}
"""What Fig. 20's tau_0 sweep changes in Table III."""


def paper_protocol(reward: str = "R1", **overrides: Any) -> dict[str, Any]:
    """Keyword arguments of ``DoubleDQN`` for the protocol of Table III.

    4 x 32 tanh Q-network, linear output, Keras start; Adam, lr 0.01 / (1 + 0.1 k) per gradient
    step k; one gradient step on min(buffer, 128) transitions at each episode's end;
    10,000-transition buffer; epsilon max(0.1, 0.998^episode); target copy every 25 episodes; MSE
    loss, no clipping; end of lifespan terminal; gamma 0.9 (R1) or 0.1 (R2). The number of
    episodes (1600) is :data:`PAPER_EPISODES`; pass it to ``learn_episodes``. ``overrides`` are
    fields of :class:`TableIII` (e.g. ``init="torch"``) or, failing that, ``DoubleDQN`` keyword
    arguments that replace an entry.
    """
    names = {f.name for f in dataclasses.fields(TableIII)}
    settings = TableIII(**{k: v for k, v in overrides.items() if k in names})
    kwargs = settings.agent_kwargs(reward)
    kwargs.update({k: v for k, v in overrides.items() if k not in names})
    return kwargs
