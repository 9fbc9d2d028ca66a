# The benchmark's PPO on the observation that carries none of the report's assumptions: obs_mode="measurements"
# (each eye's detections in image order, 3 frames; docs/env.md) on every ladder tier at severity 1 x 3
# training seeds (the fewest that give a verdict, `pipeline.benchmark.MIN_SEEDS_FOR_VERDICT`: a comparison of
# observations against the features grid's 5, not the headline), on Ray Tune.
#   python train.py --sweep configs/sweeps/benchmark-measurements.yaml   # -> runs/sweeps/benchmark-measurements/
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo runs/sweeps/benchmark-measurements --out results
# Budget: 3M env steps per run, as the features grid: ~17 min per trial two at a time, 30 trials, ~4.3 h.
name: benchmark-measurements
seeds: [0, 1, 2]
envs: [AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1, AmphibianHuntWaves-v1, AmphibianHuntDusk-v1,
       AmphibianHuntLatency-v1, AmphibianHuntForage-v1, AmphibianHuntErratic-v1, AmphibianHuntEvasive-v1,
       AmphibianHuntCurrent-v1, AmphibianHuntDebris-v1]
configurations:
  ppo-measurements: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000, env_kwargs: {obs_mode: measurements}}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
