algo: ppo
env: AmphibianHunt-v2
seed: 1
timesteps: 1000000
config_file: configs/ppo.yaml
hyperparams:
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.0003
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
      pi:
      - 256
      - 256
      vf:
      - 256
      - 256
    log_std_init: -0.5
checkpoint_every: 250000
eval_every: 250000
eval_episodes: 32
sweep:
  name: benchmark-ppo-base-v2
  configuration: ppo
