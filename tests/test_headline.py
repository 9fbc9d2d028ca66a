"""The headline table (`pipeline.headline`): made from results/benchmark.json alone, and the README's and
docs/benchmark.md's copies are that table."""

from __future__ import annotations

import pytest

from pipeline import headline

HARD, LEAVES, EVASIVE, DUSK = ("AmphibianHuntHard-v1", "AmphibianHuntLeaves-v1", "AmphibianHuntEvasive-v1",
                               "AmphibianHuntDusk-v1")


def _ref(env, agent, norm, spec=None, severity=None, world=None):
    return {"kind": "reference", "agent": agent, "agent_spec": spec or agent, "env": env, "severity": severity,
            "world_kwargs": world or {}, "normalized_score": norm, "normalized_score_ci95": [norm, norm],
            "score_value": norm if norm is not None else 0.9, "score_ci95": [0.85, 0.95]}


def _learned(env, algo, norm, seeds, severity=None, configuration=None, world=None, sweep="s"):
    return {"kind": "learned", "agent": algo, "algo": algo, "configuration": configuration or algo, "env": env,
            "severity": severity, "world_kwargs": world or {}, "sweep": sweep, "normalized_score": norm,
            "normalized_score_ci95": [norm - 0.01, norm + 0.01], "score_value": norm, "score_ci95": [0, 1],
            "seeds": list(range(seeds)), "env_steps": 3_000_000, "wall_clock_s": 1500.0}


def _results():
    half = {"severity": 0.5}  # a run at another severity: its rows, world and verdict are not the headline's
    rows = [_ref(LEAVES, "oracle", 0.5, severity=0.5, world=half), _ref(LEAVES, "classical", 0.99, "servo", 0.5, half),
            _learned(LEAVES, "ppo", 0.1, 3, 0.5, world=half),  # the decoys first: a filter that lets them
            _learned(LEAVES, "ppo", 0.9, 3, 1.0, "ppo-measurements"),  # through picks them
            _ref(HARD, "oracle", 0.955), _ref(HARD, "classical", 0.760, "servo"), _learned(HARD, "ppo", 0.893, 10),
            _ref(LEAVES, "oracle", 0.955, severity=1.0), _ref(LEAVES, "classical", 0.346, "servo", 1.0),
            _learned(LEAVES, "ppo", 0.491, 3, 1.0),
            _ref(EVASIVE, "oracle", None, severity=1.0), _ref(EVASIVE, "classical", None, severity=1.0)]
    robustness = [{"tier": "leaves", "agent": "ppo", "trained": "leaves at severity 1", "severities": [0.0, 1.0],
                   "iqm": [0.5, 0.99]},  # trained on the tier: not the zero-shot figure
                  {"tier": "leaves", "agent": "ppo", "trained": "hard (zero-shot)", "severities": [0.0, 0.5, 1.0],
                   "iqm": [0.9, 0.7, 0.401]},
                  {"tier": "dusk", "agent": "oracle", "trained": "-", "severities": [0.0, 1.0], "iqm": [0.95, 0.956]},
                  {"tier": "dusk", "agent": "classical", "trained": "-", "severities": [0.0, 1.0],
                   "iqm": [0.7, 0.646]},
                  {"tier": "dusk", "agent": "ppo", "trained": "hard (zero-shot)", "severities": [0.0, 1.0],
                   "iqm": [0.9, 0.124]}]
    verdicts = [{"env": LEAVES, "severity": 0.5, "world_kwargs": half, "agent": "ppo",
                 "verdict": "ppo loses to servo (-0.300 of the ceiling)"},
                {"env": HARD, "severity": None, "world_kwargs": {}, "agent": "ppo",
                 "verdict": "ppo beats servo (+0.134 of the ceiling)"},
                {"env": LEAVES, "severity": 1.0, "world_kwargs": {}, "agent": "ppo",
                 "verdict": "ppo beats servo (+0.145 of the ceiling)"},
                {"env": "AmphibianHuntEasy-v1", "severity": None, "world_kwargs": {}, "agent": "ppo",
                 "verdict": "ppo loses to servo (-0.008 of the ceiling)"},
                {"env": EVASIVE, "severity": 1.0, "world_kwargs": {}, "agent": "ppo",
                 "verdict": "ppo ties servo:earliest_exit+imm (+0.012 of the score; no bound)"},
                {"env": DUSK, "severity": 1.0, "world_kwargs": {}, "agent": "ppo",
                 "verdict": "ppo has no verdict yet (1 seed) against servo"}]
    return {"rows": rows, "robustness": robustness, "verdicts": verdicts, "runs": [{}] * 13,
            "robustness_episodes": 100, "total_env_steps": 39_000_000, "total_wall_clock_s": 7200.0}


def _table(results, planned=None):
    return {row[0].split(" ")[0].rstrip(";"): row for row in headline.headline_rows(results, planned or {})}


def test_the_table_takes_each_tiers_default_severity_and_bolds_the_best_learned_or_classical_figure():
    planned = {("ppo", "ppo", LEAVES): 5, ("sac", "sac", HARD): 3}
    table = _table(_results(), planned)
    assert table["hard"] == ["hard (v1)", "0.955", "0.760 (`servo`)", "**0.893** [0.883, 0.903], 10 seeds, 3M steps "
                             "in 25 min", "-", "not yet"]  # SAC planned there, none yet
    leaves = table["leaves"]
    assert leaves[1:3] == ["0.955", "0.346 (`servo`)"]  # severity 1's references, not 0.5's
    assert leaves[3] == "**0.491** [0.481, 0.501], 3 seeds of 5, 3M steps in 25 min"  # features PPO, severity 1
    assert leaves[4] == "0.401" and leaves[5] == "-"  # the zero-shot curve at severity 1; SAC not planned there
    assert table["evasive"][0] == "evasive (on standard, v1); no bound: capture rate"
    assert table["evasive"][2] == "0.900 (`classical`)"  # the score itself where there is no bound


def test_a_tier_without_runs_takes_its_references_from_the_robustness_curves_marked():
    results = _results()
    dusk = _table(results)["dusk"]
    assert dusk[1:] == ["0.956†", "**0.646**† (`servo:imm+sweep+exact`)", "-", "0.124", "-"]
    assert "- †: no run trained on the tier yet, so from the robustness curves (100 episodes per point)." in \
        headline.headline_block(results, {})
    results["robustness"] = []
    assert _table(results)["dusk"][1:] == ["not yet", "not yet", "-", "-", "-"]  # no runs and none planned
    # the tier's bound decides the label, with no rows or curves at all
    assert _table({"rows": [], "verdicts": []})["evasive"][0] == "evasive (on standard); no bound: capture rate"


def test_each_tier_shows_its_newest_version_with_results_and_names_an_older_one():
    r = _results()
    hard2 = HARD.replace("-v1", "-v2")
    r["rows"] += [_ref(hard2, "oracle", 0.96), _ref(hard2, "classical", 0.70, "servo"), _learned(hard2, "ppo", 0.9, 5)]
    r["verdicts"].append({"env": hard2, "severity": None, "world_kwargs": {}, "agent": "ppo",
                          "verdict": "ppo beats servo (+0.200 of the ceiling)"})
    table = _table(r)
    assert table["hard"][:3] == ["hard", "0.960", "0.700 (`servo`)"]  # v2's rows, unmarked; not v1's 0.955
    assert table["leaves"][0] == "leaves (v1)"  # v1's rows only: marked
    block = headline.headline_block(r, {})
    assert "- (v1): from the `-v1` id, v2's not yet run: a whole tier (in its label) or one learner's cell" in block
    assert "hard (+0.200)" in block and "hard (+0.134)" not in block  # the verdict of the version shown
    r["rows"].append(_learned(HARD, "sac", 0.776, 3))  # SAC only on v1: its v1 cell, marked, not bold
    table = _table(r)
    assert table["hard"][5] == "0.776 [0.766, 0.786], 3 seeds, 3M steps in 25 min (v1)"
    r["rows"] = [row for row in r["rows"] if row["env"] == hard2]
    assert "(v1)" not in headline.headline_block(r, {})


def test_ties_and_lone_figures_are_not_bold_and_the_oracle_never_is():
    r = _results()
    r["rows"] = [_ref("AmphibianHunt-v1", "oracle", 1.0), _ref("AmphibianHunt-v1", "classical", 1.0, "servo"),
                 _learned("AmphibianHunt-v1", "ppo", 1.0, 10)]
    assert "**" not in "".join(_table(r)["standard"])  # the servo and PPO tie
    r["rows"] = [_ref(HARD, "oracle", 0.5), _ref(HARD, "classical", 0.4, "servo")]
    assert _table(r)["hard"][1:3] == ["0.500", "0.400 (`servo`)"]  # alone against the oracle: nothing bold
    r["rows"] = []
    assert _table(r)["leaves"][4] == "0.401"  # the zero-shot figure alone: nothing to beat


def test_two_learned_rows_of_one_configuration_on_a_tier_are_refused():
    r = _results()
    r["rows"].append(_learned(HARD, "ppo", 0.5, 3, sweep="other"))
    with pytest.raises(ValueError, match="2 learned rows of configuration 'ppo'"):
        headline.headline_rows(r, {})


def test_verdict_lines_take_the_default_worlds_and_skip_runs_without_a_verdict():
    (line,) = headline.verdict_lines(_results())
    assert line == ("- ppo against the best classical hunter, by the share of the ceiling: beats it on hard (+0.134), "
                    "leaves (+0.145); ties it on evasive (+0.012 of the score); loses to it on easy (-0.008).")


def test_a_target_without_one_block_is_refused():
    with pytest.raises(ValueError, match="needs one headline block"):
        headline.replace_block("no block here", "x", "README.md")
    text = f"a\n{headline.START}\nold\n{headline.END}\nb"
    assert headline.replace_block(text, "NEW", "x") == "a\nNEW\nb"


def test_the_readme_and_the_benchmark_doc_show_the_committed_results_headline():
    """The README's and docs/benchmark.md's tables are the one made from results/benchmark.json and the
    grids' seed counts: a regenerated results/ or an edited grid without `python -m pipeline.headline` fails."""
    assert headline.main(["--check"]) == 0
