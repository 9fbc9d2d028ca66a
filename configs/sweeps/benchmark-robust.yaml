# The benchmark's third robustness regime: PPO trained with each episode's severity drawn from 0, 0.25, 0.5, 0.75
# and 1 (`severity_levels`, envs/hunt/levels.py) on every hard-based ladder tier x 3 training seeds (the
# fewest that give a verdict, `pipeline.benchmark.MIN_SEEDS_FOR_VERDICT`: a comparison of training regimes, not
# the headline; 5 would add 5 h of this machine), on Ray
# Tune. With benchmark-ppo's runs trained at severity 1 and on hard (severity 0's world, zero-shot), the
# robustness curves compare the three.
#   python train.py --sweep configs/sweeps/benchmark-robust.yaml    # -> runs/sweeps/benchmark-robust/
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo runs/sweeps/benchmark-robust --robustness 0,0.5,1
# Budget: 3M env steps per run as the PPO grid (17-23 min per trial two at a time, measured on benchmark-ppo's
# hard runs): 24 trials, ~3.5-4.5 h.
name: benchmark-robust
seeds: [0, 1, 2]
envs: [AmphibianHuntLeaves-v1, AmphibianHuntCanopy-v1, AmphibianHuntWaves-v1, AmphibianHuntDusk-v1,
       AmphibianHuntLatency-v1, AmphibianHuntForage-v1, AmphibianHuntCurrent-v1, AmphibianHuntDebris-v1]
configurations:
  ppo-randomized: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000,
                   env_kwargs: {severity_levels: [0.0, 0.25, 0.5, 0.75, 1.0]}}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
