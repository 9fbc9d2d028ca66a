"""The env, unmodified, inside other RL libraries (optional extras that `make test` installs)."""

import numpy as np
import pytest
import torchrl

import envs  # noqa: F401
from envs.hunt.layout import N_DOF, obs_size

ROW = obs_size("features", 8)  # the default max_insects


def test_torchrl_gymenv_rollout_and_collector():
    from torchrl.collectors import Collector
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv("AmphibianHuntEasy-v2")
    check_env_specs(env)  # TorchRL's own conformance check of specs against real rollouts
    env.set_seed(0)
    td = env.rollout(40)
    assert td["observation"].shape == (40, ROW) and td["action"].shape == (40, N_DOF)
    assert np.isfinite(td["next", "reward"].numpy()).all()
    collector = Collector(env, policy=None, frames_per_batch=64, total_frames=128)
    batches = [b for b in collector]
    collector.shutdown()
    assert len(batches) == 2 and all(b["next", "observation"].shape == (64, ROW) for b in batches)
    assert torchrl.__version__


@pytest.mark.xdist_group("sweep")  # with the sweep tests, whose kill timing a second Ray would crowd
def test_rllib_ppo_trains_a_few_iterations_on_a_local_ray():
    import ray
    import torch
    from ray.rllib.algorithms.ppo import PPOConfig

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)  # never a running cluster
    try:
        # the "module:id" form makes RLlib's remote env runner import envs (which registers the ids) itself
        config = (PPOConfig().environment("envs:AmphibianHuntEasy-v2")
                  # a cold numba cache makes the runner's first sample compile the env's kernels (a minute or
                  # more beside the other test worker's compiles): past RLlib's 60 s sample timeout that
                  # iteration would come back empty, not slow
                  .env_runners(num_env_runners=1, num_envs_per_env_runner=2, sample_timeout_s=900)
                  .training(train_batch_size_per_learner=1000, minibatch_size=250, num_epochs=2)
                  .debugging(seed=0))
        algo = config.build_algo()
        module = algo.get_module()
        before = [p.detach().clone() for p in module.parameters()]
        results = [algo.train() for _ in range(2)]
        after = list(module.parameters())
        last = results[-1]
        assert last["num_env_steps_sampled_lifetime"] == 2000
        # 2 envs x 500 steps per iteration: the registered time limit ends 2 episodes each iteration
        assert last["env_runners"]["num_episodes_lifetime"] == 4
        assert last["env_runners"]["episode_len_mean"] == 500
        assert np.isfinite(last["env_runners"]["episode_return_mean"])
        losses = last["learners"]["default_policy"]
        assert np.isfinite(losses["total_loss"]) and np.isfinite(losses["vf_loss"])
        assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True)), "PPO changed no weight"
        import gymnasium as gym

        env = gym.make("AmphibianHuntEasy-v2")
        obs, _ = env.reset(seed=0)
        out = module.forward_inference({"obs": torch.as_tensor(obs[None])})
        dist = module.get_inference_action_dist_cls().from_logits(out["action_dist_inputs"])
        action = dist.to_deterministic().sample()[0].numpy()
        assert action.shape == env.action_space.shape and np.isfinite(action).all()
        algo.stop()
    finally:
        ray.shutdown()
