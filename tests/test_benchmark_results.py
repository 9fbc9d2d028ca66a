"""The benchmark's robustness curves (`pipeline.benchmark.robustness`): references and runs evaluated over a
ladder tier's severities, a base tier's runs zero-shot; severity 0 is the base tier's world, so a zero-shot run
scores there what it scores on its own tier."""

from __future__ import annotations

import numpy as np

from pipeline.agent_specs import parse_agents
from pipeline.benchmark import write_results
from pipeline.benchmark_plots import curve_legend, plot_robustness
from pipeline.benchmark_report import markdown
from pipeline.evaluation import evaluate_agent
from pipeline.robustness import robustness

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


def _curve(tier, agent, trained):
    return {"tier": tier, "agent": agent, "trained": trained, "severities": [0.0, 1.0], "iqm": [0.5, 0.4],
            "ci95": [[0.4, 0.6], [0.3, 0.5]], "measure": "normalized score", "per_run": [[0.5], [0.4]]}


def test_robustness_legends_name_a_regime_the_same_on_every_tier_and_colour_it_alike(tmp_path, monkeypatch):
    curves = [_curve(t, a, tr) for t, base in (("leaves", "hard"), ("erratic", "standard")) for a, tr in
              (("oracle", "-"), ("classical", "-"), ("ppo", f"{t} at severity 1"), ("ppo", f"{base} (zero-shot)"),
               ("ppo-randomized", f"{t}, severity drawn from 0, 0.5, 1"))]
    names = [curve_legend(c) for c in curves]
    assert names[:5] == names[5:]  # the tier leaves no trace in the legend
    assert names[:5] == ["oracle", "classical (the tier's best)", "ppo, trained on the tier at severity 1",
                         "ppo, trained on the base tier (zero-shot)",
                         "ppo-randomized, trained on the tier, severity drawn from 0, 0.5, 1"]
    import matplotlib.axes

    drawn = []
    plot = matplotlib.axes.Axes.plot
    monkeypatch.setattr(matplotlib.axes.Axes, "plot",
                        lambda self, *a, **kw: drawn.append(kw["color"]) or plot(self, *a, **kw))
    plot_robustness(curves, tmp_path / "robustness.png")
    assert (tmp_path / "robustness.png").stat().st_size > 1000
    assert len(drawn) == 10 and drawn[:5] == drawn[5:] and len(set(drawn[:5])) == 5  # one colour a regime


def _fake_run(tmp_path, name, stats=True):
    run = tmp_path / "runs" / name
    (run / "tb" / "PPO_1").mkdir(parents=True)
    (run / "model.zip").write_bytes(b"new model " + name.encode())
    (run / "config.yaml").write_text("algo: ppo\n")
    (run / "tb" / "PPO_1" / "events.out.tfevents.new").write_text("new")
    if stats:
        (run / "vecnormalize.pkl").write_bytes(b"stats")
    return run


def _results(runs):
    rows = [{"kind": "learned", "agent": r["configuration"], "configuration": r["configuration"], "sweep": r["sweep"],
             "env": r["env"], "severity": None, "world_kwargs": {}, "seeds": [r["seed"]]} for r in runs]
    return {"rows": rows, "runs": runs}


def test_an_export_replaces_a_model_whole_and_refuses_two_rows_of_one_name(tmp_path):
    import pytest

    from agents.errors import ConfigError
    from pipeline.reference_models import export_reference_models

    models = tmp_path / "models"
    models.mkdir()
    for stale in ("ppo-easy.zip", "ppo-easy.vecnormalize.pkl", "ppo-easy.config.yaml"):
        (models / stale).write_text("old")
    (models / "ppo-easy.tb" / "PPO_1").mkdir(parents=True)
    (models / "ppo-easy.tb" / "PPO_1" / "events.out.tfevents.old").write_text("old")
    run = _fake_run(tmp_path, "a", stats=False)
    r = {"env": "AmphibianHuntEasy-v1", "configuration": "ppo", "sweep": "s", "world_kwargs": {}, "seed": 0,
         "score_value": 0.5, "score_ci95": [0.4, 0.6], "model": str(run / "model.zip")}
    results = _results([r])
    (path,) = export_reference_models(results, models)
    assert path.read_bytes() == b"new model a" and (models / "ppo-easy.config.yaml").read_text() == "algo: ppo\n"
    assert not (models / "ppo-easy.vecnormalize.pkl").exists()  # the old model's statistics do not stay
    assert [p.name for p in (models / "ppo-easy.tb" / "PPO_1").iterdir()] == ["events.out.tfevents.new"]
    assert results["rows"][0]["reference_seed"] == 0
    few = _results([r])
    few["rows"][0]["seeds"] = [0]
    assert export_reference_models(few, tmp_path / "other", min_seeds=2) == []  # a grid still filling: left out
    assert not (tmp_path / "other" / "ppo-easy.zip").exists()
    twin = {**r, "sweep": "t"}
    with pytest.raises(ConfigError, match="two rows would both be"):
        export_reference_models(_results([r, twin]), models)
    later = {**r, "env": "AmphibianHuntEasy-v2", "model": str(_fake_run(tmp_path, "b", stats=False) / "model.zip")}
    paths = export_reference_models(_results([r, later]), models)  # the same tier on v1 and v2: two names
    assert [p.name for p in paths] == ["ppo-easy.zip", "ppo-easy-v2.zip"]
    assert (models / "ppo-easy-v2.zip").read_bytes() == b"new model b"


def test_an_exported_config_names_its_hyperparameter_file_relative_to_the_repository(tmp_path):
    import yaml

    from pipeline.reference_models import REPO_ROOT, export_reference_models

    run = _fake_run(tmp_path, "a")
    cfg = {"algo": "ppo", "config_file": str(REPO_ROOT / "configs" / "ppo.yaml"), "hyperparams": {"n_envs": 32}}
    (run / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    r = {"env": "AmphibianHuntEasy-v1", "configuration": "ppo", "sweep": "s", "world_kwargs": {}, "seed": 0,
         "score_value": 0.5, "score_ci95": [0.4, 0.6], "model": str(run / "model.zip")}
    export_reference_models(_results([r]), tmp_path / "models")
    exported = yaml.safe_load((tmp_path / "models" / "ppo-easy.config.yaml").read_text())
    assert exported == {**cfg, "config_file": "configs/ppo.yaml"}
    outside = {**cfg, "config_file": str(tmp_path / "mine.yaml")}  # not ours to rewrite: kept as it stands
    (run / "config.yaml").write_text(yaml.safe_dump(outside, sort_keys=False))
    export_reference_models(_results([r]), tmp_path / "models")
    assert yaml.safe_load((tmp_path / "models" / "ppo-easy.config.yaml").read_text()) == outside


def test_bad_benchmark_flags_are_one_line_errors_before_any_work(tmp_path, capsys):
    import evaluate

    (tmp_path / "file").write_text("x")
    for argv, needle in ((["--robustness-runs", "2"], "--robustness-runs only applies with --benchmark"),
                         (["--benchmark", str(tmp_path), "--robustness-runs", "2"],
                          "--robustness-runs only applies with --robustness"),
                         (["--benchmark", str(tmp_path), "--export-models", "m", "--verify-seed", "-1"],
                          "--verify-seed must be in"),
                         (["--benchmark", str(tmp_path), "--export-min-seeds", "3"],
                          "--export-min-seeds only applies with --export-models"),
                         (["--benchmark", str(tmp_path), "--export-models", "m", "--export-min-seeds", "0"],
                          "--export-min-seeds must be >= 1"),
                         (["--benchmark", str(tmp_path), "--export-models", str(tmp_path / "file")],
                          "is a file, not a folder"),
                         (["--sweep", str(tmp_path), "--no-eval-cache"], "--no-eval-cache does not apply with --sweep"),
                         (["--benchmark", str(tmp_path), "--eval-cache", "c", "--no-eval-cache"],
                          "--eval-cache and --no-eval-cache exclude each other"),
                         (["--benchmark", str(tmp_path), "--eval-cache", str(tmp_path / "file")],
                          "--eval-cache " + str(tmp_path / "file") + " is a file, not a folder"),
                         (["--env-kwargs", "severity_levels=[0,1]", "--env", "AmphibianHuntLeaves-v1"],
                          "severity_levels is a training distribution")):
        assert evaluate.main(argv) == 2
        err = capsys.readouterr().err
        assert needle in err and len(err.strip().splitlines()) == 1, err


def test_the_levels_observations_follow_any_order_of_envs_and_the_oracle_refuses_them():
    import pytest

    from agents import OracleAgent
    from envs.hunt.vector import HuntingVectorEnv

    vec = HuntingVectorEnv(6, scenario="leaves", max_episode_steps=1500, severity_levels=[0.0, 1.0])
    obs, _ = vec.reset(seed=2)
    order = np.array([4, 1, 5, 0])
    np.testing.assert_array_equal(vec._batch.observations(order), obs[order])
    assert vec._batch.observations(np.array([], dtype=int)).shape == (0, obs.shape[1])
    with pytest.raises(ValueError, match="need one severity"):
        OracleAgent.from_env(vec)


def test_the_benchmark_grids_cover_every_tier_with_the_issues_seed_counts():
    """PPO on every tier (10 seeds on the base tiers and hard, >= 5 on each ladder tier), SAC >= 3 on standard,
    hard and two ladder tiers, pixels >= 3 on easy and standard, measurements and randomized severity on the
    ladder tiers: a new tier missing from the grids fails here."""
    from collections import Counter
    from pathlib import Path

    from envs.hunt.scenarios import LADDER, SCENARIOS
    from pipeline.sweep_spec import load_sweep

    root = Path(__file__).resolve().parents[1] / "configs" / "sweeps"
    seeds = {name: Counter(t.env for t in load_sweep(root / f"benchmark-{name}.yaml").trials)
             for name in ("ppo", "ppo-base", "sac", "pixels", "measurements", "robust")}
    ids = {tier: SCENARIOS[tier]["id"] for tier in SCENARIOS}
    ppo = seeds["ppo"] + seeds["ppo-base"]
    assert set(ppo) == set(ids.values())
    assert all(ppo[ids[t]] >= 10 for t in ("easy", "standard", "hard"))
    assert all(ppo[ids[t]] >= 5 for t in LADDER)
    assert {ids["standard"], ids["hard"]} <= set(seeds["sac"]) and len(seeds["sac"]) >= 4
    assert all(n >= 3 for n in seeds["sac"].values())
    assert all(seeds["pixels"][ids[t]] >= 3 for t in ("easy", "standard"))
    assert set(seeds["measurements"]) == {ids[t] for t in LADDER}
    hard_based = {ids[t] for t in LADDER if SCENARIOS[t]["base"] == "hard"}
    assert set(seeds["robust"]) == hard_based and all(n >= 3 for n in seeds["robust"].values())


def test_the_report_names_the_robustness_flags_that_made_it():
    from pipeline.benchmark_report import _robustness_flags

    assert _robustness_flags({"robustness": []}) == ""
    curves = [{"severities": [0.0, 0.5, 1.0]}]
    assert _robustness_flags({"robustness": curves, "robustness_episodes": 100, "robustness_runs": 3}) == \
        " --robustness 0,0.5,1 --robustness-runs 3"
    assert _robustness_flags({"robustness": curves, "robustness_episodes": 50, "robustness_runs": None}) == \
        " --robustness 0,0.5,1 --robustness-episodes 50"


def test_a_runs_wall_clock_counts_its_attempts_since_its_last_start_from_scratch(tmp_path):
    """Resumed attempts add up; an attempt that left no checkpoint (the next one starts from scratch) gave the
    model nothing and is not its training time."""
    import json

    from pipeline.result_rows import wall_clock_s

    events = [("start", 0, None), ("interrupted", 100, None), ("start", 200, None), ("interrupted", 300, None),
              ("start", 400, "checkpoints/rl_model_512_steps.zip"), ("done", 450, None)]
    (tmp_path / "attempts.jsonl").write_text("".join(
        json.dumps({"event": e, "time": t, **({"resumed_from": r} if e == "start" else {})}) + "\n"
        for e, t, r in events))
    assert wall_clock_s(tmp_path) == 150.0  # 100 s, then 50 s resumed; the first attempt's 100 s were lost
