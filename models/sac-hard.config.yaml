algo: sac
env: AmphibianHuntHard-v1
seed: 1
timesteps: 400000
config_file: configs/sac.yaml
hyperparams:
  n_envs: 4
  n_timesteps: 1000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.00073
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 2
  n_steps: 5
  gamma: 0.98
  tau: 0.02
  ent_coef: auto
  use_sde: true
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -3
checkpoint_every: 50000
eval_every: 100000
eval_episodes: 32
sweep:
  name: benchmark-sac
  configuration: sac
