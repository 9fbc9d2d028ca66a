# mirrors envs/hunt/scenarios.py (a test keeps them equal)
id: AmphibianHuntEasy-v1
max_episode_steps: 500
params:
  n_insects:
  - 1
  - 1
  speed:
  - 0.0
  - 0.0
  arena_half_width: 0.2
  pixel_noise: 0.0
  quantize: false
