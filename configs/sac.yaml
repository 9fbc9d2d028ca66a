# SAC hyperparameters keyed by env id (RL Zoo style). Plain values only.
AmphibianHuntEasy-v1: &sac
  n_envs: 8
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: true
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 2
  gamma: 0.99
  tau: 0.005
  ent_coef: auto
  policy_kwargs:
    net_arch: [256, 256]
    activation_fn: relu
AmphibianHunt-v1: *sac
AmphibianHuntHard-v1: *sac
