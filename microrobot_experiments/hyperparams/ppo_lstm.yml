# RL Zoo hyperparameters of RecurrentPPO (sb3-contrib, the zoo's algo name ppo_lstm) on
# MicroRobotChemotaxis-v0 (rl_zoo3 train --conf-file this file).
#
#   rl_zoo3 train --algo ppo_lstm --env MicroRobotChemotaxis-v0 --gym-packages microrobot_env \
#       --conf-file microrobot_experiments/hyperparams/ppo_lstm.yml
#
# A starting point, not tuned: ppo.yml's settings (16 environments, rollouts of 256 decisions,
# minibatches of 1024, 10 epochs, gamma 0.9) with a 32-unit LSTM in front of 2 x 32 tanh layers,
# separate LSTMs for actor and critic. The LSTM carries memory past the N_T observed samples;
# predict() takes and returns its state (SB3's recurrent contract). The benchmark trains this
# file's MlpLstmPolicy as microrobot_env.agents.recurrent.SequenceLstmPolicy, the same policy
# (equal to float32 rounding) with one LSTM call per update minibatch where sb3-contrib loops over
# time steps; rl_zoo3 trains sb3-contrib's own.
MicroRobotChemotaxis-v0:
  n_timesteps: !!float 1516800  # 1600 episodes x 948 decisions
  policy: 'MlpLstmPolicy'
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
  policy_kwargs: "dict(net_arch=[32, 32], activation_fn=nn.Tanh, lstm_hidden_size=32, enable_critic_lstm=True)"
