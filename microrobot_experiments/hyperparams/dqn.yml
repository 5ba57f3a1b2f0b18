# RL Zoo hyperparameters of DQN on MicroRobotChemotaxis-v0 (rl_zoo3 train --conf-file this file).
#
#   rl_zoo3 train --algo dqn --env MicroRobotChemotaxis-v0 --gym-packages microrobot_env \
#       --conf-file microrobot_experiments/hyperparams/dqn.yml
#
# The paper's protocol (microrobot_env.agents.paper_protocol, 1600 episodes) as far as stock SB3
# DQN can express it: 4 x 32 tanh Q-network, batch 128 from a 10,000-transition buffer, one
# gradient step at each episode's end, a target copy every 25 episodes (25 x 948 decisions, case
# IV, N_T = 4), the end of the lifespan treated as terminal, gamma 0.9 for R1. Stock DQN has no
# per-episode epsilon 0.998^episode nor the inverse-time learning-rate decay: epsilon falls
# linearly from 1 to 0.1 over the first 72 % of training (where 0.998^episode reaches 0.1) and the
# learning rate decays linearly from 0.01. Use microrobot_env.agents.DoubleDQN for the exact
# protocol.
# The benchmark trains this file's MlpPolicy as microrobot_env.agents.lean.LeanDQNPolicy, bit for
# bit the same policy without the per-decision walk of its module tree; rl_zoo3 trains the stock
# one.
MicroRobotChemotaxis-v0:
  n_timesteps: !!float 1516800  # 1600 episodes x 948 decisions
  policy: 'MlpPolicy'
  env_kwargs:
    case: IV
    n_memory: 4
    reward: R1
  learning_rate: lin_0.01
  buffer_size: 10000
  batch_size: 128
  gamma: 0.9
  learning_starts: 0
  train_freq: [1, "episode"]
  gradient_steps: 1
  target_update_interval: 23700
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.1
  exploration_fraction: 0.72
  max_grad_norm: !!float 1e10
  replay_buffer_kwargs: "dict(handle_timeout_termination=False)"
  policy_kwargs: "dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh)"
