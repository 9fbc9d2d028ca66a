# The benchmark's PPO from the eye images: obs_mode="pixels" (two 64 x 64 eye images and the proprioception; SB3's
# MultiInputPolicy puts a NatureCNN on the images) on easy and standard x 3 training seeds, on Ray Tune.
#   python train.py --sweep configs/sweeps/benchmark-pixels.yaml  # -> runs/sweeps/benchmark-pixels/ (resumable)
#   python evaluate.py --benchmark runs/sweeps/benchmark-ppo runs/sweeps/benchmark-pixels --out results
# Budget: 1M env steps per run. The images render in 5.5 us per env (docs/performance.md); the CNN's updates
# dominate on CPU: ~200 steps/s in a 4k-step trial on easy with both cores busy (2026-12-17), so ~1.4 h per
# trial, 6 trials, ~4-5 h of wall-clock two at a time.
name: benchmark-pixels
seeds: [0, 1, 2]
envs: [AmphibianHuntEasy-v1, AmphibianHunt-v1]
configurations:
  ppo-pixels: {algo: ppo, config: configs/ppo.yaml, timesteps: 1000000, env_kwargs: {obs_mode: pixels},
               params: {policy: MultiInputPolicy, normalize: false}}  # the images stay uint8: NatureCNN
trial: {checkpoint_every: 100000, eval_every: 250000, eval_episodes: 16}
resources: {cpus_per_trial: 1}
max_failures: 2
evaluation: {episodes: 200, seed: 10000}
