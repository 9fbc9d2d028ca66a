# Issue 15's PPO on the observation that carries none of the report's assumptions: obs_mode="measurements"
# (each eye's detections in image order, 3 frames; docs/env.md) on every ladder tier at severity 1 x 5
# training seeds (5, not 10: the PPO grid on features takes the machine's first ~16 h), on Ray Tune.
#   python train.py --sweep configs/sweeps/benchmark-measurements.yaml   # -> runs/sweeps/benchmark-measurements/
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo runs/sweeps/benchmark-measurements --out results
# Budget: 3M env steps per run, as the features grid: ~17 min per trial two at a time, 50 trials, ~7 h.
name: benchmark-measurements
seeds: [0, 1, 2, 3, 4]
envs: [AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1, AmphibianHuntWaves-v1, AmphibianHuntDusk-v1,
       AmphibianHuntLatency-v1, AmphibianHuntForage-v1, AmphibianHuntErratic-v1, AmphibianHuntEvasive-v1,
       AmphibianHuntCurrent-v1, AmphibianHuntDebris-v1]
configurations:
  ppo-measurements: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000, env_kwargs: {obs_mode: measurements}}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
