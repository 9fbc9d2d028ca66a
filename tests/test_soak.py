"""The soak's short form (`benchmarks/soak.py`): 10^5 env steps of a native vector env of 64 on the standard
tier under random torques and on a ladder tier (moving water) under bang-bang torques, episodes ending and
resetting: every observation, reward and physics value finite at every step, the memory after warm-up flat."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from soak import soak  # noqa: E402


@pytest.mark.parametrize("tier, policy", [("standard", "random"), ("current", "bang")])
def test_a_short_soak_stays_finite_and_holds_its_memory(tier, policy):
    c = soak(tier, policy, steps=100_000, n_envs=64)
    assert c["finite"] and c["env_steps"] >= 100_000
    assert c["episodes"] >= 64  # every env ended an episode and went on
    assert c["rss_growth"] < 0.01, c  # under 1 % after the warm-up
