# RL Zoo hyperparameters of PPO on MicroRobotChemotaxis-v0 (rl_zoo3 train --conf-file this file).
#
#   rl_zoo3 train --algo ppo --env MicroRobotChemotaxis-v0 --gym-packages microrobot_env \
#       --conf-file microrobot_experiments/hyperparams/ppo.yml
#
# A starting point, not tuned: 16 environments, rollouts of 256 decisions (a quarter of an
# episode), the paper's 4 x 32 tanh network for policy and value, gamma 0.9 as for R1 DQN.
# RL Zoo vectorises with SB3's DummyVecEnv; in your own scripts,
# microrobot_env.agents.vec_env.MicroRobotChemotaxisSB3VecEnv steps all environments in one call.
MicroRobotChemotaxis-v0:
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_envs: 16
  env_kwargs:
    case: IV
    n_memory: 4
    reward: R1
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[32, 32, 32, 32], activation_fn=nn.Tanh)"
