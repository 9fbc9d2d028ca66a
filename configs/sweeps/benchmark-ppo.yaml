# The benchmark's PPO grid: hard and each assumption-ladder tier at its default severity 1, 3M env steps each (the
# committed PPO models' budget on hard), on Ray Tune. Hard has 10 training seeds; the ladder tiers 5, the
# issue's floor where throughput does not allow 10 (leaves has 6: its sixth ran before the grid was cut).
# Easy and standard, where every agent saturates, are benchmark-ppo-base.yaml's (1M steps, 10 seeds).
#   python train.py --sweep configs/sweeps/benchmark-ppo.yaml     # -> runs/sweeps/benchmark-ppo/ (resumable:
#                                                                 #    the same command finishes the grid)
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo --out results   # -> results/benchmark.json, .md
# Cost on the 2-core reference machine, one CPU per trial, two trials at a time: ~17 min per trial (3M steps at
# ~2.9k steps/s each, both cores busy; measured on the hard tier's runs), 61 trials: ~8.6 h of wall-clock, run
# across sessions (trials start seed by seed, so a grid stopped early stays even across tiers).
name: benchmark-ppo
seeds: [0, 1, 2, 3, 4]
seeds_per_env: {AmphibianHuntHard-v1: 10, AmphibianHuntLeaves-v1: 6}
envs: [AmphibianHuntHard-v1, AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1, AmphibianHuntWaves-v1,
       AmphibianHuntDusk-v1, AmphibianHuntLatency-v1, AmphibianHuntErratic-v1, AmphibianHuntEvasive-v1,
       AmphibianHuntForage-v1, AmphibianHuntCurrent-v1, AmphibianHuntDebris-v1]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
