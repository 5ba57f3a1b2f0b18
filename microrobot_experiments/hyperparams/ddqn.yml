# RL Zoo hyperparameters of the package's double DQN (microrobot_env.agents.DoubleDQN) on
# MicroRobotChemotaxis-v0: the paper's protocol (Table III, microrobot_env.agents.paper_protocol),
# which DoubleDQN expresses exactly:
#
#   microrobot-zoo train --algo ddqn --env MicroRobotChemotaxis-v0
#
# 4 x 32 tanh Q-network with Keras' initial weights, Adam with lr 0.01 / (1 + 0.1 k) per gradient
# step k, one gradient step on min(buffer, 128) distinct transitions at each episode's end, a
# 10,000-transition buffer, epsilon max(0.1, 0.998^episode) per episode (DoubleDQN's default
# schedule), a target copy every 25 episodes, MSE loss without clipping, the end of the lifespan
# terminal, gamma 0.9 for R1; 1600 episodes of 948 decisions (case IV, N_T = 4).
MicroRobotChemotaxis-v0:
  n_timesteps: !!float 1516800  # 1600 episodes x 948 decisions
  policy: 'MlpPolicy'
  env_kwargs:
    case: IV
    n_memory: 4
    reward: R1
  # learning_rate not set: the zoo would turn it into a schedule, which DoubleDQN refuses (its rate
  # is set per gradient step by lr_decay); DoubleDQN's default, 0.01, is the paper's.
  lr_decay: 0.1
  loss: mse
  buffer_size: 10000
  batch_size: 128
  gamma: 0.9
  target_update_episodes: 25
  init: keras
  policy_kwargs: "dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh)"
