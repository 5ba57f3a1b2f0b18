# RL Zoo hyperparameters of QR-DQN (sb3-contrib) on MicroRobotChemotaxis-v0
# (rl_zoo3 train --conf-file this file).
#
#   rl_zoo3 train --algo qrdqn --env MicroRobotChemotaxis-v0 --gym-packages microrobot_env \
#       --conf-file microrobot_experiments/hyperparams/qrdqn.yml
#
# dqn.yml's settings (the paper's protocol as far as stock DQN can express it: 4 x 32 tanh
# network, batch 128 from a 10,000-transition buffer, one gradient step per episode, target copy
# every 25 episodes of case IV N_T = 4, lifespan end terminal, gamma 0.9, linear epsilon and
# learning-rate schedules) with a distributional head of 25 quantiles (quantile Huber loss).
# The benchmark trains this file's MlpPolicy as microrobot_env.agents.lean.LeanQRDQNPolicy, bit for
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
  policy_kwargs: "dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh, n_quantiles=25)"
