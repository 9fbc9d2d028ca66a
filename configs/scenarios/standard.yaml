# mirrors envs/hunt/scenarios.py (a test keeps them equal)
id: AmphibianHunt-v1
max_episode_steps: 1000
params:
  n_insects:
  - 1
  - 3
  speed:
  - 0.0
  - 0.03
  arena_half_width: 0.4
  pixel_noise: 0.5
  quantize: true
