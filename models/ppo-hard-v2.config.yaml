algo: ppo
env: AmphibianHuntHard-v2
seed: 4
timesteps: 3000000
config_file: configs/ppo.yaml
hyperparams:
  n_envs: 32
  n_timesteps: 3000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.0003
  n_steps: 128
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
eval_every: 500000
eval_episodes: 32
sweep:
  name: benchmark-ppo-v2
  configuration: ppo
