# The benchmark's SAC runs: the off-policy learner (configs/sac.yaml: 5-step returns, the Zoo's settings for
# torque-driven robots) on standard, hard and two ladder tiers (leaves and canopy, the two where the classical
# hunter falls furthest) x 3 training seeds, on Ray Tune.
#   python train.py --sweep configs/sweeps/benchmark-sac.yaml     # -> runs/sweeps/benchmark-sac/ (resumable)
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo runs/sweeps/benchmark-sac --out results
# Budget: 400k env steps per run, what the committed SAC models reached in 30 minutes with both cores
# (docs/benchmark.md); with one CPU per trial, beside another run on the other core, 45-66 min per trial
# (100-250 steps/s, measured on the first 6): 12 trials, ~5.5 h two at a time.
name: benchmark-sac
seeds: [0, 1, 2]
envs: [AmphibianHunt-v1, AmphibianHuntHard-v1, AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1]
configurations:
  sac: {algo: sac, config: configs/sac.yaml, timesteps: 400000}
trial: {checkpoint_every: 50000, eval_every: 100000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
