"""SB3's and sb3-contrib's Q-network policies without the per-decision walk of the module tree.

DQN and QR-DQN collect experience one decision at a time, and SB3's ``BasePolicy.predict``
starts every call with ``set_training_mode(False)``: ``nn.Module.train`` visits each of the
policy's modules and sets an attribute on each, although the mode only changes twice per
episode (the gradient step sets it to training, the next decision back to evaluation). On this
environment's one-swimmer runs, skipping it made collecting experience up to 14 % cheaper
(``benchmarks/bench_benchmark_methods.py --methods qrdqn dqn --stock``; numbers in the docs'
benchmark page).

:class:`LeanDQNPolicy` and :class:`LeanQRDQNPolicy` are those policies with
``set_training_mode`` skipped when the policy is already in the requested mode. They compute
exactly what SB3's do, since the skipped call would set the mode the modules already have: a run
trains bit for bit as with ``policy="MlpPolicy"`` (the test compares all weights after training
and the mode at every forward pass). The policy's own ``training`` flag tells the
mode, so a module's mode set by hand (``policy.q_net.train()``) is not seen; SB3 never does that.
"""

from __future__ import annotations

from sb3_contrib.qrdqn.policies import QRDQNPolicy
from stable_baselines3.dqn.policies import DQNPolicy

__all__ = ["LeanDQNPolicy", "LeanQRDQNPolicy"]


class _SkipUnchangedMode:
    """``set_training_mode`` that does nothing when the policy already has the mode."""

    training: bool

    def set_training_mode(self, mode: bool) -> None:
        if mode != self.training:
            super().set_training_mode(mode)  # type: ignore[misc]


class LeanDQNPolicy(_SkipUnchangedMode, DQNPolicy):
    """SB3's ``DQNPolicy`` (``"MlpPolicy"`` of DQN), the mode set only when it changes."""


class LeanQRDQNPolicy(_SkipUnchangedMode, QRDQNPolicy):
    """sb3-contrib's ``QRDQNPolicy`` (``"MlpPolicy"`` of QR-DQN), the mode set only when it
    changes."""
