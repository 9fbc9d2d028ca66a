"""The env, unmodified, inside other RL libraries (optional extras that `make test` installs)."""

import numpy as np
import torchrl

import envs  # noqa: F401


def test_torchrl_gymenv_rollout_and_collector():
    from torchrl.collectors import Collector
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv("AmphibianHuntEasy-v0")
    check_env_specs(env)  # TorchRL's own conformance check of specs against real rollouts
    env.set_seed(0)
    td = env.rollout(40)
    assert td["observation"].shape == (40, 88) and td["action"].shape == (40, 7)
    assert np.isfinite(td["next", "reward"].numpy()).all()
    collector = Collector(env, policy=None, frames_per_batch=64, total_frames=128)
    batches = [b for b in collector]
    collector.shutdown()
    assert len(batches) == 2 and all(b["next", "observation"].shape == (64, 88) for b in batches)
    assert torchrl.__version__
