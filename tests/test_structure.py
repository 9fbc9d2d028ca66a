"""The package layout keeps its promises: hunters (agents/) never reach into the pipeline, and a servo-only
evaluation loads neither torch nor SB3 nor mujoco."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_hunters_do_not_import_the_pipeline():
    for path in (ROOT / "agents").glob("*.py"):
        text = path.read_text()
        assert not re.search(r"^\s*(from|import)\s+pipeline", text, re.M), path.name


def test_a_servo_only_evaluation_imports_no_torch():
    code = ("import sys\nfrom pipeline.evaluation import AgentSpec, evaluate_agent\n"
            "r = evaluate_agent(AgentSpec('servo', 'servo'), 'AmphibianHuntEasy-v1', 2, 0)\n"
            "assert r['capture_rate'] > 0\n"
            "print(sorted(m for m in ('torch', 'stable_baselines3', 'mujoco') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"
