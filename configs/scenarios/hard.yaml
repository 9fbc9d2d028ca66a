# mirrors envs/hunt/scenarios.py (a test keeps them equal)
id: AmphibianHuntHard-v1
max_episode_steps: 1500
params:
  n_insects:
  - 2
  - 5
  speed:
  - 0.03
  - 0.1
  climb_speed: 0.02
  arena_half_width: 0.5
  boundary: leave
  pixel_noise: 1.0
  quantize: true
  creature:
    m2: 0.003
    tip_radius: 0.0087
