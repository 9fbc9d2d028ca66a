import subprocess
import sys
from pathlib import Path

import numpy as np

from envs.creature.demo import aim, strike

ROOT = Path(__file__).resolve().parents[1]


def test_aim_puts_the_tip_on_the_target(model):
    target = np.array([0.05, -0.03, 0.04])
    q = aim(model, target, depth=-0.15)
    np.testing.assert_allclose(model.tip_position(q), target, atol=1e-12)
    assert (q >= model.q_lower).all() and (q <= model.q_upper).all()


def test_scripted_strike_catches_the_insect(model):
    log = strike(model, np.array([0.05, -0.03, 0.04]))
    assert log["miss_distance"] < 0.01
    assert np.all(np.isfinite(np.array(log["q"])))


def test_demo_runs_and_reports_a_catch():
    out = subprocess.run([sys.executable, "-m", "envs.creature.demo"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert "caught" in out.stdout and "tongue_length" in out.stdout


def test_cli_bad_input_exits_2_with_one_line():
    out = subprocess.run([sys.executable, "-m", "envs.creature.demo", "--insect", "0", "0", "-0.1"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and "--insect" in out.stderr
