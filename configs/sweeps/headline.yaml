# The benchmark's headline: PPO and SAC on every tier over 5 seeds (30 trials), on Ray Tune.
#   python train.py --sweep configs/sweeps/headline.yaml [--address auto]   # -> runs/sweeps/headline/
#   python evaluate.py --sweep runs/sweeps/headline                         # -> reports/sweep-headline/
# Cost on the 2-core reference machine, one CPU per trial: a PPO trial ~9 min (3M steps at the ~5.6k steps/s
# measured for ppo-hard's trials), a SAC trial 2 h or more (2M steps; ~270 steps/s with both cores, slower on
# one): about 32 trial-hours, ~16 h of wall-clock two trials at a time. A cluster runs the grid in parallel.
name: headline
seeds: [0, 1, 2, 3, 4]
envs: [AmphibianHuntEasy-v2, AmphibianHunt-v2, AmphibianHuntHard-v2]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000}
  sac: {algo: sac, config: configs/sac.yaml, timesteps: 2000000}
trial: {checkpoint_every: 100000, eval_every: 100000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
