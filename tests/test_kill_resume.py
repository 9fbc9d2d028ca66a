"""The kill-and-resume soak's short form (`benchmarks/kill_resume.py`): a short PPO run SIGKILLed 3 times, once
inside a checkpoint write, and resumed each time: every checkpoint stays readable, the run finishes with its
steps, and its TensorBoard curve has no gap and no repeats beyond a checkpoint interval per kill."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from kill_resume import kill_and_resume  # noqa: E402

pytestmark = pytest.mark.xdist_group("train_eval")  # trains: beside the other training tests, not the soak


def test_a_run_killed_three_times_finishes_with_nothing_lost(tmp_path):
    r = kill_and_resume(tmp_path / "run", kills=3, seed=1)
    assert r["survived"] and r["kills"] == 3 and r["inside_a_write"] >= 1
    assert r["final_steps"] >= 5000 and r["widest_gap"] < 2 * r["rollout"]
