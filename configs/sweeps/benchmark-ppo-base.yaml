# The benchmark's PPO on the base tiers where the classical servo already catches nearly everything (easy and
# standard) x 10 training seeds, 1M env steps each, on Ray Tune. 1M, not hard's 3M: `make run`'s 600k steps
# already come within 0.02 of the servo on standard, and the grid's time goes to the tiers that discriminate.
#   python train.py --sweep configs/sweeps/benchmark-ppo-base.yaml   # -> runs/sweeps/benchmark-ppo-base/
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo-base runs/sweeps/benchmark-ppo --out results
# Cost on the 2-core reference machine, two trials at a time: 331-352 s per trial (about 2.9k steps/s each,
# 2026-12-17), 20 trials: ~1 h. (22-23 min before the trials' numba threads were held to their one CPU,
# pipeline/sweep.py: their 64 envs take the parallel kernel, whose spare thread spun on the other trial's core.)
name: benchmark-ppo-base
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
envs: [AmphibianHuntEasy-v1, AmphibianHunt-v1]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 1000000}
trial: {checkpoint_every: 250000, eval_every: 250000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
