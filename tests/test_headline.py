"""The headline table (`pipeline.headline`): made from results/benchmark.json alone, and the README's and
docs/benchmark.md's copies are that table."""

from __future__ import annotations

import pytest

from pipeline import headline


def _ref(env, agent, norm, spec=None, severity=None):
    return {"kind": "reference", "agent": agent, "agent_spec": spec or agent, "env": env, "severity": severity,
            "world_kwargs": {}, "normalized_score": norm, "normalized_score_ci95": [norm, norm],
            "score_value": norm if norm is not None else 0.9, "score_ci95": [0.85, 0.95]}


def _learned(env, algo, norm, seeds, severity=None, configuration=None):
    return {"kind": "learned", "agent": algo, "algo": algo, "configuration": configuration or algo, "env": env,
            "severity": severity, "world_kwargs": {}, "normalized_score": norm,
            "normalized_score_ci95": [norm - 0.01, norm + 0.01], "score_value": norm, "score_ci95": [0, 1],
            "seeds": list(range(seeds)), "env_steps": 3_000_000, "wall_clock_s": 1500.0}


def _results():
    hard, leaves, evasive = "AmphibianHuntHard-v1", "AmphibianHuntLeaves-v1", "AmphibianHuntEvasive-v1"
    rows = [_ref(hard, "oracle", 0.955), _ref(hard, "classical", 0.760, "servo"), _learned(hard, "ppo", 0.893, 10),
            _ref(leaves, "oracle", 0.955, severity=1.0), _ref(leaves, "classical", 0.346, "servo", 1.0),
            _learned(leaves, "ppo", 0.491, 3, 1.0), _learned(leaves, "ppo", 0.9, 3, 1.0, "ppo-measurements"),
            _learned(leaves, "ppo", 0.1, 3, 0.5),  # another severity: not the headline's
            _ref(evasive, "oracle", None, severity=1.0), _ref(evasive, "classical", None, severity=1.0)]
    robustness = [{"tier": "leaves", "agent": "ppo", "trained": "hard (zero-shot)", "severities": [0.0, 0.5, 1.0],
                   "iqm": [0.9, 0.7, 0.401]},
                  {"tier": "leaves", "agent": "ppo", "trained": "leaves at severity 1", "severities": [0.0, 1.0],
                   "iqm": [0.5, 0.99]}]
    verdicts = [{"env": hard, "agent": "ppo", "verdict": "ppo beats servo (+0.134 of the ceiling)"},
                {"env": leaves, "agent": "ppo", "verdict": "ppo beats servo (+0.145 of the ceiling)"},
                {"env": "AmphibianHuntEasy-v1", "agent": "ppo",
                 "verdict": "ppo loses to servo (-0.008 of the ceiling)"},
                {"env": "AmphibianHuntDusk-v1", "agent": "ppo", "verdict": "ppo has no verdict yet (1 seed) against servo"}]
    return {"rows": rows, "robustness": robustness, "verdicts": verdicts, "runs": [{}] * 13,
            "total_env_steps": 39_000_000, "total_wall_clock_s": 7200.0}


def test_the_table_takes_each_tiers_default_severity_and_bolds_the_best_learned_or_classical_figure():
    planned = {("ppo", "ppo", "AmphibianHuntLeaves-v1"): 5, ("sac", "sac", "AmphibianHuntHard-v1"): 3}
    table = {row[0].split(" ")[0]: row for row in headline.headline_rows(_results(), planned)}
    assert table["hard"] == ["hard", "0.955", "0.760 (`servo`)", "**0.893** [0.883, 0.903], 10 seeds, 3M steps "
                             "in 25 min", "-", "not yet"]  # SAC planned there, none yet
    leaves = table["leaves"]
    assert leaves[3] == "**0.491** [0.481, 0.501], 3 seeds of 5, 3M steps in 25 min"  # features PPO, severity 1
    assert leaves[4] == "0.401" and leaves[5] == "-"  # zero-shot at severity 1; SAC not planned there
    assert table["evasive"][0] == "evasive (on standard); no bound: capture rate"
    assert table["evasive"][2] == "0.900 (`classical`)"  # the score itself where there is no bound
    assert table["dusk"][1:] == ["not yet", "not yet", "-", "-", "-"]  # no runs and none planned


def test_ties_and_lone_figures_are_not_bold():
    r = _results()
    r["rows"] = [_ref("AmphibianHunt-v1", "oracle", 1.0), _ref("AmphibianHunt-v1", "classical", 1.0, "servo"),
                 _learned("AmphibianHunt-v1", "ppo", 1.0, 10)]
    table = {row[0]: row for row in headline.headline_rows(r, {})}
    assert "**" not in "".join(table["standard"])  # the servo and PPO tie
    r["rows"] = []
    leaves = {row[0]: row for row in headline.headline_rows(r, {})}["leaves"]
    assert leaves[4] == "0.401"  # the zero-shot figure alone: nothing to beat


def test_verdict_lines_group_the_tiers_and_skip_runs_without_a_verdict():
    (line,) = headline.verdict_lines(_results())
    assert line == ("- ppo against the best classical hunter, by the share of the ceiling: beats it on hard (+0.134), "
                    "leaves (+0.145); loses to it on easy (-0.008).")


def test_a_target_without_one_block_is_refused():
    with pytest.raises(ValueError, match="needs one headline block"):
        headline.replace_block("no block here", "x", "README.md")
    text = f"a\n{headline.START}\nold\n{headline.END}\nb"
    assert headline.replace_block(text, "NEW", "x") == "a\nNEW\nb"


def test_the_readme_and_the_benchmark_doc_show_the_committed_results_headline():
    """The README's and docs/benchmark.md's tables are the one made from results/benchmark.json and the
    grids' seed counts: a regenerated results/ or an edited grid without `python -m pipeline.headline` fails."""
    assert headline.main(["--check"]) == 0
