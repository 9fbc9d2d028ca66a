# TQC (sb3-contrib: `python train.py --algo tqc`) hyperparameters keyed by env id, in RL Baselines3 Zoo's
# format (see ppo.yaml: the same rules). SAC's settings (sac.yaml) plus TQC's quantile critics: 2 critics x 25
# quantiles, the top 2 per critic dropped (the sb3-contrib defaults). The activation is nn.ReLU.
AmphibianHuntEasy-v1: &tqc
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [256, 256]
    n_quantiles: 25
    n_critics: 2
AmphibianHunt-v1: *tqc
AmphibianHuntHard-v1: *tqc
# v2 (the error-controlled physics) trains with v1's settings
AmphibianHuntEasy-v2: *tqc
AmphibianHunt-v2: *tqc
AmphibianHuntHard-v2: *tqc
