"""The paper's algorithm: double DQN on Stable-Baselines3, with its own episode loop.

- :mod:`~microrobot_env.agents.dqn.agent`: :class:`DoubleDQN` (the double-Q target of Eq. 10,
  the episode-based schedules and counters, saving and loading with the environment record);
- :mod:`~microrobot_env.agents.dqn.rollout`: its episode loop, the step path and the compiled
  path, which train bit for bit the same; it reaches the agent through the agent's public
  methods only;
- :mod:`~microrobot_env.agents.dqn.episode_kernel`: the compiled path's decisions, one numba
  call per episode.

What the algorithm shares with the rest of :mod:`microrobot_env.agents` stays there: the
schedules, the initial weights, Table III (which a command line reads without torch) and the
numba greedy policy.
"""

from microrobot_env.agents.dqn.agent import DoubleDQN, UncheckedSettingWarning, double_q_target
from microrobot_env.agents.dqn.rollout import EpisodeRecord

__all__ = ["DoubleDQN", "EpisodeRecord", "UncheckedSettingWarning", "double_q_target"]
