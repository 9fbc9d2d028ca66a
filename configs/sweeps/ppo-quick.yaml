# A sweep that fits a 2-core machine in about 17 minutes: PPO on the easy and standard tiers, 5 seeds,
# 1M steps each (where PPO first matched the servo on standard, docs/benchmark.md). Results: docs/benchmark.md.
#   python train.py --sweep configs/sweeps/ppo-quick.yaml && python evaluate.py --sweep runs/sweeps/ppo-quick
name: ppo-quick
seeds: [0, 1, 2, 3, 4]
envs: [AmphibianHuntEasy-v2, AmphibianHunt-v2]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 1000000}
trial: {checkpoint_every: 100000, eval_every: 250000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
