# RL Zoo hyperparameters of A2C on MicroRobotChemotaxis-v0 (rl_zoo3 train --conf-file this file).
#
#   rl_zoo3 train --algo a2c --env MicroRobotChemotaxis-v0 --gym-packages microrobot_env \
#       --conf-file microrobot_experiments/hyperparams/a2c.yml
#
# A starting point, not tuned: 16 environments, updates every 32 decisions of each (512
# transitions), SB3's A2C defaults otherwise (RMSprop, lr 7e-4, value coefficient 0.5), the paper's
# 4 x 32 tanh network for policy and value, gamma 0.9 as for R1 DQN. n_timesteps is the paper's
# budget: 1600 episodes x 948 decisions (case IV, N_T = 4).
MicroRobotChemotaxis-v0:
  n_timesteps: !!float 1516800
  policy: 'MlpPolicy'
  n_envs: 16
  env_kwargs:
    case: IV
    n_memory: 4
    reward: R1
  n_steps: 32
  gamma: 0.9
  gae_lambda: 1.0
  learning_rate: !!float 7e-4
  ent_coef: 0.0
  vf_coef: 0.5
  policy_kwargs: "dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh)"
