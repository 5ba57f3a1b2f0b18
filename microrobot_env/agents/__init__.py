"""The learning agents: double DQN on Stable-Baselines3 with the paper's protocol, and SB3's
other algorithms made fast on this environment.

This subpackage is the only part of :mod:`microrobot_env` that imports torch and SB3. By concept:

- the paper's algorithm, :mod:`~microrobot_env.agents.dqn` (a package): :class:`DoubleDQN` and
  the double-Q target (Eq. 10) in :mod:`~microrobot_env.agents.dqn.agent`, its episode loop in
  :mod:`~microrobot_env.agents.dqn.rollout` and the loop's compiled decisions in
  :mod:`~microrobot_env.agents.dqn.episode_kernel`;
- what that algorithm is configured and started with: :mod:`~microrobot_env.agents.protocol`
  (Table III, declared once: :func:`paper_protocol`), :mod:`~microrobot_env.agents.schedules`
  (epsilon per episode, learning rate per gradient step) and
  :mod:`~microrobot_env.agents.initialisation` (PyTorch's or Keras' initial weights);
- a trained model: :mod:`~microrobot_env.agents.greedy` (the numba forward pass and the frozen
  :class:`GreedyPolicy`) and :mod:`~microrobot_env.agents.model_file` (the environment a saved
  model records, and damaged model files);
- the SB3 adapter: :mod:`~microrobot_env.agents.vec_env`, the native vector env as an SB3
  ``VecEnv`` (PPO, A2C);
- the lean policies, SB3's and sb3-contrib's own computed with less overhead, bit for bit:
  :mod:`~microrobot_env.agents.lean` (DQN's and QR-DQN's Q-network policies) and
  :mod:`~microrobot_env.agents.recurrent` (RecurrentPPO's LSTM policy, one LSTM call per update
  minibatch); both need sb3-contrib and are not imported here;
- the minibatch Adam fit in numba, :mod:`~microrobot_env.agents.mlp_fit`, that the inference-error
  regression (:mod:`microrobot_experiments.figures.inference`) runs on.

Its names are imported on first use (PEP 562), so that ``microrobot_env.agents.protocol`` (Table
III, which a command line parses) loads without torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from microrobot_env.agents.dqn import (
        DoubleDQN,
        EpisodeRecord,
        UncheckedSettingWarning,
        double_q_target,
    )
    from microrobot_env.agents.greedy import GreedyPolicy
    from microrobot_env.agents.protocol import PAPER_EPISODES, TableIII, paper_protocol
    from microrobot_env.agents.schedules import ExponentialEpsilon, InverseTimeDecay

_HOMES = {
    "DoubleDQN": "dqn",
    "double_q_target": "dqn",
    "UncheckedSettingWarning": "dqn",
    "GreedyPolicy": "greedy",
    "PAPER_EPISODES": "protocol",
    "TableIII": "protocol",
    "paper_protocol": "protocol",
    "EpisodeRecord": "dqn",
    "ExponentialEpsilon": "schedules",
    "InverseTimeDecay": "schedules",
}

__all__ = [
    "PAPER_EPISODES",
    "DoubleDQN",
    "EpisodeRecord",
    "ExponentialEpsilon",
    "GreedyPolicy",
    "InverseTimeDecay",
    "TableIII",
    "UncheckedSettingWarning",
    "double_q_target",
    "paper_protocol",
]


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
