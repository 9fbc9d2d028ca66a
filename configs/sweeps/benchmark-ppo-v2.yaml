# PPO retrained on the v2 physics (error-controlled ROS34PW2) on hard, 5 training seeds, with the v1 grid's
# settings (configs/ppo.yaml, 3M env steps: benchmark-ppo.yaml's), so its row reads against the v1 row on the
# same 200 held-out episodes. Standard is benchmark-ppo-base-v2.yaml's (1M steps, as on v1).
#   python train.py --sweep configs/sweeps/benchmark-ppo-v2.yaml        # -> runs/sweeps/benchmark-ppo-v2/
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo-base-v2 runs/sweeps/benchmark-ppo-v2 --out results/v2
# Cost on the 2-core reference machine, one CPU per trial, two trials at a time: docs/benchmark.md ("PPO on v2").
name: benchmark-ppo-v2
seeds: [0, 1, 2, 3, 4]
envs: [AmphibianHuntHard-v2]
configurations:
  ppo: {algo: ppo, config: configs/ppo.yaml, timesteps: 3000000}
trial: {checkpoint_every: 250000, eval_every: 500000, eval_episodes: 32}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
