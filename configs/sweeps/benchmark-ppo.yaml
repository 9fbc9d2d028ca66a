# Issue 15's PPO grid: every tier (the base tiers and each assumption-ladder tier at its default severity 1)
# x 10 training seeds, 3M env steps each (the committed PPO models' budget on standard and hard), on Ray Tune.
#   python train.py --sweep configs/sweeps/benchmark-ppo.yaml     # -> runs/sweeps/benchmark-ppo/ (resumable:
#                                                                 #    the same command finishes the grid)
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo --out results   # -> results/benchmark.json, .md
# Cost on the 2-core reference machine, one CPU per trial, two trials at a time: ~17 min per trial (3M steps at
# ~2.9k steps/s each, both cores busy; measured on the hard tier's first runs), 110 trials: ~16 h of wall-clock;
# it is run across sessions.
name: benchmark-ppo
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
envs: [AmphibianHuntHard-v1, AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1, AmphibianHuntWaves-v1,
       AmphibianHuntDusk-v1, AmphibianHuntLatency-v1, AmphibianHunt-v1, AmphibianHuntEasy-v1,
       AmphibianHuntErratic-v1, AmphibianHuntEvasive-v1, AmphibianHuntForage-v1]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
