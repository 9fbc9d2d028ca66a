# CrossQ (sb3-contrib: `python train.py --algo crossq`) hyperparameters keyed by env id, in RL Baselines3
# Zoo's format (see ppo.yaml: the same rules). CrossQ drops the target networks and batch-normalizes the
# critics, so one gradient step per transition pays; its paper's 2048-wide critics cost 120 ms per gradient
# step on one core here (docs/performance.md), so the critics are 256 wide. The activation is nn.ReLU.
AmphibianHuntEasy-v1: &crossq
  n_envs: 8
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 2
  gamma: 0.99
  ent_coef: auto
  policy_delay: 3
  policy_kwargs:
    net_arch: {pi: [256, 256], qf: [256, 256]}
AmphibianHunt-v1: *crossq
AmphibianHuntHard-v1: *crossq
# v2 (the error-controlled physics) trains with v1's settings
AmphibianHuntEasy-v2: *crossq
AmphibianHunt-v2: *crossq
AmphibianHuntHard-v2: *crossq
