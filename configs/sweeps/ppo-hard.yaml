# PPO on the hard tier over 5 seeds, 2M steps each (about 20 minutes on 2 cores, two trials at a time):
# whether PPO beats the visual servo on hard, across seeds rather than for one. Results: docs/benchmark.md.
#   python train.py --sweep configs/sweeps/ppo-hard.yaml && python evaluate.py --sweep runs/sweeps/ppo-hard
name: ppo-hard
seeds: [0, 1, 2, 3, 4]
envs: [AmphibianHuntHard-v2]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 2000000}
trial: {checkpoint_every: 100000, eval_every: 250000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
