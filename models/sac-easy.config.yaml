algo: sac
env: AmphibianHuntEasy-v0
seed: 0
timesteps: 100000
config_file: configs/sac.yaml
hyperparams:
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
    net_arch:
    - 256
    - 256
    activation_fn: relu
checkpoint_every: 50000
eval_every: 50000
eval_episodes: 32
