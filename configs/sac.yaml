# SAC hyperparameters keyed by env id, in RL Baselines3 Zoo's format (see ppo.yaml: the same rules). The
# activation is SB3's MlpPolicy default for SAC, nn.ReLU; `normalize` is observations only, as in train.py.
AmphibianHuntEasy-v1: &sac
  n_envs: 8
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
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
AmphibianHunt-v1: *sac
AmphibianHuntHard-v1: *sac
