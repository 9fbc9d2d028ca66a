# PPO hyperparameters keyed by env id, in RL Baselines3 Zoo's format: `python -m rl_zoo3.train --algo ppo
# --env AmphibianHunt-v2 --gym-packages envs -conf configs/ppo.yaml` trains on it unchanged, as does train.py
# (docs/integrations.md; tests/test_third_party.py runs both). Plain values only, never Python expressions,
# and only keys both loaders read: n_envs, n_timesteps, policy, normalize, env_kwargs (the env's keywords:
# `--env-kwargs` given to train.py win name by name, and a given severity replaces the levels), then SB3's PPO
# arguments.
# `normalize` is VecNormalize's keywords: observations only (train.py never normalizes rewards; the Zoo's
# `normalize: true` would). The activation is SB3's MlpPolicy default for PPO, nn.Tanh (policy_kwargs holds no
# activation_fn: a name like `tanh` is not callable in the Zoo).
AmphibianHuntEasy-v1: &ppo
  # 64 envs x 64 steps: the same 4096-step rollout as 32 x 128, but the native vector env steps 64 envs in
  # two parallel chunks (>= 64 envs), so PPO reaches the servo's standard rate in under 3 minutes
  # (docs/performance.md, "Where training time goes")
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 0.0003
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [256, 256], vf: [256, 256]}
    log_std_init: -0.5
AmphibianHunt-v1: *ppo
AmphibianHuntHard-v1: &ppo_hard
  # hard keeps the setting its committed model was trained with (32 x 128, 3M steps; not yet rerun at 64 x 64)
  <<: *ppo
  n_envs: 32
  n_steps: 128
  n_timesteps: 3000000
# v2 (the error-controlled physics): hard keeps v1's settings; easy and standard train 128 x 128 networks,
# which reach the servo's standard rate in 600k steps as the 256 x 256 ones do, at 2x the env steps/s of
# `make run` (docs/benchmark.md, "Commands"; results/make_run.json)
AmphibianHuntEasy-v2: &ppo_v2
  <<: *ppo
  n_timesteps: 800000
  n_epochs: 10
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    log_std_init: -0.5
AmphibianHunt-v2: *ppo_v2
AmphibianHuntHard-v2: *ppo_hard
# v2's ladder tiers (the hard-based ones; erratic and evasive train with standard's entry): each with the recipe
# that scored best on its v1 tier (results/benchmark.md, PPO rows across seeds, normalized): every episode at
# a severity drawn from 0-1 (`severity_levels`, envs/hunt/levels.py) on leaves (0.586 against 0.491 trained at
# severity 1), canopy (0.530 / 0.412), dusk (0.621 / 0.000), forage (0.782 / 0.766), current (0.844 / 0.839) and
# debris (0.643 / 0.034); severity 1, hard's entry, on waves (0.821 / 0.814 drawn) and latency (0.694 / 0.626)
AmphibianHuntLeaves-v2: &ppo_levels
  <<: *ppo_hard
  env_kwargs:
    severity_levels: [0.0, 0.25, 0.5, 0.75, 1.0]
AmphibianHuntCanopy-v2: *ppo_levels
AmphibianHuntDusk-v2: *ppo_levels
AmphibianHuntForage-v2: *ppo_levels
AmphibianHuntCurrent-v2: *ppo_levels
AmphibianHuntDebris-v2: *ppo_levels
AmphibianHuntWaves-v2: *ppo_hard
AmphibianHuntLatency-v2: *ppo_hard
