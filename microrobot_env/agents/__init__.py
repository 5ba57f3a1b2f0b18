"""The learning agents: double DQN on Stable-Baselines3 with the paper's protocol.

This subpackage is the only part of :mod:`microrobot_env` that imports torch and SB3. Its
modules, as SB3 lays out an algorithm:

- :mod:`~microrobot_env.agents.dqn`: :class:`DoubleDQN`, the double-Q target (Eq. 10);
- :mod:`~microrobot_env.agents.schedules`: epsilon per episode, learning rate per gradient step;
- :mod:`~microrobot_env.agents.rollout`: the fast numba episode loop;
- :mod:`~microrobot_env.agents.greedy`: the numba forward pass and :class:`GreedyPolicy`;
- :mod:`~microrobot_env.agents.model_file`: the environment a saved model records, and damaged
  model files;
- :mod:`~microrobot_env.agents.initialisation`: PyTorch's or Keras' initial weights;
- :mod:`~microrobot_env.agents.protocol`: Table III, declared once (:func:`paper_protocol`);
- :mod:`~microrobot_env.agents.vec_env`: the native vector env as an SB3 ``VecEnv`` (PPO, A2C);
- :mod:`~microrobot_env.agents.recurrent`: sb3-contrib's LSTM policy with one LSTM call per
  update minibatch (RecurrentPPO; needs sb3-contrib, not imported here);
- :mod:`~microrobot_env.agents.lean`: SB3's DQN and sb3-contrib's QR-DQN policies without the
  per-decision walk of the module tree, bit for bit the same (needs sb3-contrib, not imported
  here).

Its names are imported on first use (PEP 562), so that ``microrobot_env.agents.protocol`` (Table
III, which a command line parses) loads without torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from microrobot_env.agents.dqn import DoubleDQN, UncheckedSettingWarning, double_q_target
    from microrobot_env.agents.greedy import GreedyPolicy
    from microrobot_env.agents.protocol import PAPER_EPISODES, TableIII, paper_protocol
    from microrobot_env.agents.rollout import EpisodeRecord
    from microrobot_env.agents.schedules import ExponentialEpsilon, InverseTimeDecay

_HOMES = {
    "DoubleDQN": "dqn",
    "double_q_target": "dqn",
    "UncheckedSettingWarning": "dqn",
    "GreedyPolicy": "greedy",
    "PAPER_EPISODES": "protocol",
    "TableIII": "protocol",
    "paper_protocol": "protocol",
    "EpisodeRecord": "rollout",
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
