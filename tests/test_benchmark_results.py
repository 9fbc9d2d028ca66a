"""The benchmark's robustness curves (`pipeline.benchmark.robustness`): references and runs evaluated over a
ladder tier's severities, a base tier's runs zero-shot; severity 0 is the base tier's world, so a zero-shot run
scores there what it scores on its own tier."""

from __future__ import annotations

import numpy as np

from pipeline.benchmark import markdown, robustness, write_results
from pipeline.evaluation import evaluate_agent, parse_agents

MODEL = "models/ppo-standard.zip"  # trained on AmphibianHunt-v1, the erratic tier's base


def test_a_base_tiers_run_is_evaluated_zero_shot_over_the_ladder_tiers_severities(tmp_path):
    runs = [{"env": "AmphibianHunt-v1", "configuration": "ppo", "severity": None, "algo": "ppo", "model": MODEL,
             "seed": s} for s in (1, 0)]
    curves = robustness(runs, [0.0, 1.0], episodes=3, seed=10000, reps=200, max_runs=1)  # seed 0's run only
    erratic = [c for c in curves if c["tier"] == "erratic"]
    assert [c["agent"] for c in erratic] == ["oracle", "classical", "ppo"]
    assert {c["tier"] for c in curves} == {"erratic", "evasive"}  # the standard-based tiers only
    ppo = erratic[2]
    assert ppo["trained"] == "standard (zero-shot)" and ppo["measure"] == "normalized score"
    (spec,) = parse_agents(f"ppo={MODEL}")
    own = evaluate_agent(spec, "AmphibianHunt-v1", 3, 10000)
    assert ppo["per_run"][0] == [round(own["normalized_capture_rate"], 4)]
    for c in erratic:
        assert len(c["iqm"]) == 2 and all(lo <= v <= hi for v, (lo, hi) in zip(c["iqm"], c["ci95"], strict=True))
    evasive = next(c for c in curves if c["tier"] == "evasive" and c["agent"] == "ppo")
    assert evasive["measure"] == "score"  # evasion has no bound
    results = {"episodes": 3, "eval_seed": 10000, "bootstrap_reps": 200, "sweeps": ["x"], "rows": [],
               "verdicts": [], "runs": [], "robustness": curves, "robustness_episodes": 3, "total_env_steps": 0,
               "total_wall_clock_s": 0.0}
    md = markdown(results)
    assert "## Robustness curves" in md and "| erratic | ppo | standard (zero-shot) |" in md
    write_results(results, tmp_path)
    assert (tmp_path / "robustness.png").stat().st_size > 1000
    assert np.isfinite(ppo["iqm"]).all()
