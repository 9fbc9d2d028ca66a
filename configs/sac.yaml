# SAC hyperparameters keyed by env id, in RL Baselines3 Zoo's format (see ppo.yaml: the same rules). The
# activation is SB3's MlpPolicy default for SAC, nn.ReLU; `normalize` is observations only, as in train.py.
# What makes SAC hunt here (docs/benchmark.md, "SAC"): 5-step returns (`n_steps`), which carry a catch's reward
# back through the strike, and the RL Zoo's settings for torque-driven robots (the PyBullet envs): gSDE
# exploration, lr 7.3e-4, gamma 0.98, tau 0.02. 128 x 128 networks halve the cost of a gradient step against
# 256 x 256 on one core (docs/performance.md); 4 envs with 2 gradient steps per vector step is one gradient step
# per two transitions.
AmphibianHuntEasy-v1: &sac
  n_envs: 4
  n_timesteps: 1000000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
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
    net_arch: [128, 128]
    log_std_init: -3
AmphibianHunt-v1: *sac
AmphibianHuntHard-v1: *sac
# v2 (the error-controlled physics) trains with v1's settings
AmphibianHuntEasy-v2: *sac
AmphibianHunt-v2: *sac
AmphibianHuntHard-v2: *sac
