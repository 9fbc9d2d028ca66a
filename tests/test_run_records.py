"""Run records (`pipeline.run_records`): a finished trial's results outlive its trial dir, so a grid finishes
across machines and sessions: `evaluate.py --benchmark` counts a recorded run, `train.py --sweep` skips it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.errors import ConfigError
from pipeline import run_records as rr
from pipeline.benchmark import build_results
from pipeline.benchmark_report import markdown
from pipeline.eval_cache import code_identity
from pipeline.reference_models import export_reference_models
from pipeline.robustness import robustness
from pipeline.sweep_spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
EASY = "AmphibianHuntEasy-v1"


def _record(seed: int, score: float, sweep: str = "grid", episodes: int = 3, env: str = EASY, **run) -> dict:
    trial = f"ppo-{env}-s{seed}"
    row = {"sweep": sweep, "trial": trial, "configuration": "ppo", "algo": "ppo",
           "model": f"runs/sweeps/{sweep}/trials/{trial}/model.zip", "world_kwargs": {}, "severity_levels": None,
           "env": env, "seed": seed, "severity": None, "env_kwargs": {}, "episodes": episodes, "eval_seed": 10000,
           "score_value": score, "normalized_score": score, "score_ci95": [score - 0.1, score],
           "capture_rate": score, "normalized_capture_rate": score, "value_rate": score,
           "normalized_value_rate": score, "mean_time_to_first_capture_s": 0.5, "mean_energy_j": 0.2,
           "mean_debris_taken": 0.0, "env_steps": 1000, "wall_clock_s": 10.0, "source": "trial", **run}
    return rr.make_record(row, code_identity(), trial, "a test")


def _write(records_dir: Path, *recs: dict) -> None:
    for rec in recs:
        rr.write_record(records_dir, rec)


def test_recorded_runs_alone_give_the_results_of_a_sweep_whose_dir_is_gone(tmp_path):
    records = tmp_path / "runs"
    curve = {"env_steps": [0, 500, 1000], "capture_rate": [0.0, 0.5, 1.0]}
    _write(records, *(_record(s, v, learning_curve=curve) for s, v in ((0, 0.5), (1, 1.0), (2, 0.75))))
    results = build_results([tmp_path / "not-here" / "grid"], reps=200, records_dir=records)
    (row,) = [r for r in results["rows"] if r["kind"] == "learned"]
    assert row["seeds"] == [0, 1, 2] and row["per_seed_score"] == [0.5, 1.0, 0.75]
    assert row["episodes"] == 3  # the records' evaluation, the references played on the same episodes
    refs = [r for r in results["rows"] if r["kind"] == "reference"]
    assert {r["episodes"] for r in refs} == {3} and len(refs) == 3
    assert results["records"] == {"dir": str(records), "recorded_runs": 3, "evaluated_under_other_code": 0}
    assert all(r["source"] == "record" for r in results["runs"])
    (lc,) = results["learning_curves"]  # from the records' own curves
    assert lc["runs"] == 3 and lc["iqm"][0] == 0.0 and lc["iqm"][-1] == 1.0
    assert "3 of the 3 runs count from their run records" in markdown(results)
    # a sweep with neither a dir nor records is still an error that names it
    with pytest.raises(ConfigError, match="no run records of sweep 'other'"):
        build_results([tmp_path / "other"], reps=200, records_dir=records)


def test_a_record_of_other_episodes_or_that_does_not_parse_is_named(tmp_path):
    records = tmp_path / "runs"
    _write(records, _record(0, 0.5))
    with pytest.raises(ConfigError, match=r"ppo-AmphibianHuntEasy-v1-s0\.json was evaluated on 3 episodes"):
        build_results([tmp_path / "grid"], episodes=5, reps=200, records_dir=records)
    (records / "grid" / "ppo-AmphibianHuntEasy-v1-s0.json").write_text("{cut sh")
    with pytest.raises(ConfigError, match="does not parse"):
        rr.read_records(records, "grid")
    (records / "grid" / "ppo-AmphibianHuntEasy-v1-s0.json").write_text(json.dumps({"record_version": 0, "run": {}}))
    with pytest.raises(ConfigError, match="not a version-1 record"):
        rr.read_records(records, "grid")


def test_a_recorded_run_counts_on_a_robustness_curve_only_with_every_point(tmp_path):
    points = [{"env": "AmphibianHuntErratic-v1", "severity": s, "episodes": 2, "eval_seed": 10000, "score": v}
              for s, v in ((0.0, 0.9), (1.0, 0.4))]
    std = "AmphibianHunt-v1"  # the erratic and evasive tiers' base
    full = rr.run_from_record(_record(0, 0.5, sweep="g", env=std, robustness_points=points))
    part = rr.run_from_record(_record(1, 0.5, sweep="g", env=std, robustness_points=points[:1]))
    curves = robustness([part, full], [0.0, 1.0], episodes=2, seed=10000, reps=200)
    (ppo,) = [c for c in curves if c["tier"] == "erratic" and c["agent"] == "ppo"]
    assert ppo["seeds"] == [0] and ppo["per_run"] == [[0.9], [0.4]]  # seed 1 lacks severity 1: left out
    assert not [c for c in curves if c["agent"] == "ppo" and c["tier"] == "evasive"]  # no points there at all


def test_a_recorded_median_keeps_its_earlier_export_or_the_nearest_run_here_is_exported(tmp_path):
    recs = [rr.run_from_record(_record(s, v)) for s, v in ((0, 0.2), (1, 0.5), (2, 0.9))]
    here = tmp_path / "trial" / "model.zip"
    here.parent.mkdir()
    here.write_bytes(b"seed 2's model")
    recs[2].update(model=str(here), source="trial")  # seed 2 trained here
    row = {"kind": "learned", "agent": "ppo", "configuration": "ppo", "sweep": "grid", "env": EASY, "severity": None,
           "world_kwargs": {}, "seeds": [0, 1, 2]}
    models = tmp_path / "models"
    (written,) = export_reference_models({"rows": [row], "runs": recs}, models)
    assert written.read_bytes() == b"seed 2's model" and row["reference_seed"] == 2  # median seed 1 is not here
    assert "nearest to the median seed 1" in row["reference_note"]
    # seed 1's earlier export (its config names the run) stands, whatever the runs here
    (models / "ppo-easy.zip").write_bytes(b"seed 1's model")
    (models / "ppo-easy.config.yaml").write_text(yaml.safe_dump(
        {"env": EASY, "seed": 1, "sweep": {"name": "grid", "configuration": "ppo"}}))
    row = {**row}
    row.pop("reference_note")
    export_reference_models({"rows": [row], "runs": recs}, models)
    assert (models / "ppo-easy.zip").read_bytes() == b"seed 1's model"
    assert row["reference_seed"] == 1 and row["reference_score"] == 0.5 and "reference_note" not in row
    # seed 2's earlier stand-in export, its trial dir gone too (a fresh checkout): it stands, the row says so
    recs[2].update(model="gone/model.zip", source="record")
    (models / "ppo-easy.zip").write_bytes(b"seed 2's model")
    (models / "ppo-easy.config.yaml").write_text(yaml.safe_dump(
        {"env": EASY, "seed": 2, "sweep": {"name": "grid", "configuration": "ppo"}}))
    row = {k: v for k, v in row.items() if not k.startswith("reference")}
    assert export_reference_models({"rows": [row], "runs": recs}, models) == [models / "ppo-easy.zip"]
    assert (models / "ppo-easy.zip").read_bytes() == b"seed 2's model" and row["reference_seed"] == 2
    assert "nearest to the median seed 1" in row["reference_note"] and "earlier export" in row["reference_note"]
    # nothing here and no earlier export: nothing is exported, and the row says why
    recs[2]["model"] = "gone/model.zip"
    (models / "ppo-easy.config.yaml").write_text(yaml.safe_dump({"env": EASY, "seed": 0}))
    row = {k: v for k, v in row.items() if not k.startswith("reference")}
    assert export_reference_models({"rows": [row], "runs": recs}, models) == []
    assert "nothing exported" in row["reference_note"] and "reference_model" not in row


TINY = {"name": "recorded-tiny", "seeds": [0, 1], "envs": [EASY],
        "configurations": {"ppo": {"algo": "ppo", "timesteps": 256, "n_envs": 2}},
        "trial": {"checkpoint_every": 128, "eval_every": 256, "eval_episodes": 1},
        "resources": {"cpus_per_trial": 1}, "evaluation": {"episodes": 3, "seed": 10000}}


def test_a_sweep_skips_its_recorded_trials_and_refuses_a_record_of_other_settings(tmp_path):
    spec = tmp_path / "recorded-tiny.yaml"
    spec.write_text(yaml.safe_dump(TINY))
    sweep = load_sweep(spec)
    records = tmp_path / "records"
    for t in sweep.trials:  # both trials finished elsewhere: nothing to run, Ray is not started
        rec = _record(t.seed, 0.5, sweep=sweep.name)
        rec["config"] = rr.portable_config(t.cfg)
        _write(records, rec)
    out = subprocess.run([sys.executable, "train.py", "--sweep", str(spec), "--run-dir", str(tmp_path / "sweep"),
                          "--records", str(records), "--no-progress"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "0/2 trials done (and 2 finished elsewhere" in out.stdout
    summary = json.loads((tmp_path / "sweep" / "sweep_results.json").read_text())
    assert [t["status"] for t in summary["trials"]] == ["recorded", "recorded"] and summary["recorded"] == 2
    # the sweep file now trains s1 longer: its record no longer stands for it
    spec.write_text(yaml.safe_dump({**TINY, "configurations": {"ppo": {**TINY["configurations"]["ppo"],
                                                                      "timesteps": 512}}}))
    out = subprocess.run([sys.executable, "train.py", "--sweep", str(spec), "--run-dir", str(tmp_path / "sweep2"),
                          "--records", str(records)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and "is recorded" in out.stderr and "different timesteps" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and not (tmp_path / "sweep2").exists()  # refused first


def test_a_learning_curve_is_stored_thinned_with_its_ends():
    steps, values = np.arange(1000) * 10, np.linspace(0, 1, 1000)
    c = rr.thin_curve(steps, values, max_points=50)
    assert len(c["env_steps"]) == 50 and c["env_steps"][0] == 0 and c["env_steps"][-1] == 9990
    assert c["capture_rate"][-1] == 1.0 and rr.thin_curve(steps[:3], values[:3])["env_steps"] == [0, 10, 20]


def test_the_committed_records_are_the_committed_results_runs():
    """results/runs/ holds a record of every run results/benchmark.json lists, with the same evaluation."""
    results = json.loads((ROOT / "results" / "benchmark.json").read_text())
    runs = {(r["sweep"], f"{r['configuration']}-{r['env']}-s{r['seed']}"): r for r in results["runs"]}
    recorded = {}
    for sweep in {s for s, _ in runs}:
        recorded.update({(sweep, k): v for k, v in rr.read_records(ROOT / "results" / "runs", sweep).items()})
    assert set(recorded) == set(runs)
    for key, rec in recorded.items():
        run = runs[key]
        assert (rec["run"]["score_value"], rec["run"]["episodes"], rec["run"]["env_steps"]) == \
            (run["score_value"], run["episodes"], run["env_steps"]), key


def _done_sweep(tmp_path: Path, seeds: tuple[int, ...] = (0, 1), done: tuple[int, ...] = (0,)) -> Path:
    """A sweep dir "grid" whose trial s0 finished here (the committed easy model as its model), the others not."""
    import shutil

    from pipeline.training import log_event

    sweep = tmp_path / "sweeps" / "grid"
    trials = []
    for s in seeds:
        name = f"ppo-{EASY}-s{s}"
        run = sweep / "trials" / name
        run.mkdir(parents=True)
        if s in done:
            for src, dst in (("ppo-easy.zip", "model.zip"), ("ppo-easy.vecnormalize.pkl", "vecnormalize.pkl"),
                             ("ppo-easy.config.yaml", "config.yaml")):
                shutil.copyfile(ROOT / "models" / src, run / dst)
            log_event(run, "start", pid=1, host="h", resumed_from=None)
            log_event(run, "done", timesteps=1000)
        trials.append({"trial": name, "configuration": "ppo", "algo": "ppo", "env": EASY, "seed": s,
                       "run_dir": f"trials/{name}", "timesteps": 1000, "status": "done" if s in done else "pending",
                       "attempts": [], "retries": 0})
    (sweep / "sweep_results.json").write_text(json.dumps(
        {"sweep": "grid", "trials": trials, "evaluation": {"episodes": 3, "seed": 10000}}))
    return sweep


def test_a_trial_done_here_counts_once_and_its_rewritten_record_keeps_what_was_not_replayed(tmp_path):
    from pipeline.benchmark import write_run_records

    sweep, records = _done_sweep(tmp_path), tmp_path / "runs"
    old_point = {"env": "AmphibianHuntLeaves-v1", "severity": 0.5, "episodes": 100, "eval_seed": 10000,
                 "score": 0.25}
    curve = {"env_steps": [0, 1000], "capture_rate": [0.0, 1.0]}
    s0 = _record(0, 0.1, learning_curve=curve, robustness_points=[old_point])
    s0["config"] = rr.portable_config(yaml.safe_load((sweep / "trials" / f"ppo-{EASY}-s0" / "config.yaml").read_text()))
    _write(records, s0, _record(1, 0.75))
    results = build_results([sweep], reps=200, records_dir=records)
    assert [(r["seed"], r["source"]) for r in results["runs"]] == [(0, "trial"), (1, "record")]
    assert results["runs"][0]["score_value"] != 0.1  # played here, not read from the record
    (path,) = write_run_records(results, records)
    rec = json.loads(path.read_text())
    assert rec["source"] == "trial" and rec["run"]["score_value"] == results["runs"][0]["score_value"]
    assert rec["run"]["model"] == rr.portable_path(sweep / "trials" / f"ppo-{EASY}-s0" / "model.zip")
    assert rec["robustness"] == [old_point]  # not played this time: kept
    assert rec["learning_curve"] == curve  # this copy of the model has no logs of its own beside it
    # a record of other code: kept out of the merge, and counted as such once its trial dir is gone
    other = {**rec, "code": {**rec["code"], "files": "0" * 64}}
    assert rr.merged({**rec, "robustness": [], "learning_curve": None}, other)["robustness"] == []
    rr.write_record(records, other)
    alone = build_results([tmp_path / "gone" / "grid"], reps=200, records_dir=records)
    assert alone["records"]["evaluated_under_other_code"] == 1
    assert "1 of them were evaluated under other code" in markdown(alone)


def test_a_record_of_no_trial_of_the_sweep_and_runs_of_other_episodes_are_refused(tmp_path):
    sweep, records = _done_sweep(tmp_path), tmp_path / "runs"
    _write(records, _record(7, 0.5))  # the grid has seeds 0 and 1
    with pytest.raises(ConfigError, match=r"ppo-AmphibianHuntEasy-v1-s7 in .* are of no trial of sweep 'grid'"):
        build_results([sweep], reps=200, records_dir=records)
    (records / "grid" / f"ppo-{EASY}-s7.json").unlink()
    _write(records, _record(0, 0.5, sweep="other", episodes=5))
    with pytest.raises(ConfigError, match="evaluated on different episodes"):
        build_results([sweep, tmp_path / "other"], reps=200, records_dir=records)


def test_an_earlier_export_stands_only_for_its_own_run():
    from pipeline.reference_models import _export_origin, _run_origin

    origin = _export_origin(ROOT / "models" / "ppo-hard.zip")
    run = {"env": "AmphibianHuntHard-v1", "seed": 2, "sweep": "benchmark-ppo", "configuration": "ppo"}
    assert origin == _run_origin(run)
    for key, value in (("seed", 3), ("sweep", "benchmark-robust"), ("configuration", "ppo-pixels"),
                       ("env", "AmphibianHuntLeaves-v1")):
        assert origin != _run_origin({**run, key: value}), key


def test_the_committed_records_stand_for_the_grids_trials_and_hold_the_curves_points():
    """The committed grids accept their records (the settings they trained with), and each robustness curve of
    results/benchmark.json is its runs' recorded points, seed by seed."""
    from pipeline.sweep import recorded_trials

    records = ROOT / "results" / "runs"
    names = sorted(d.name for d in records.iterdir() if d.is_dir())
    assert {"benchmark-ppo-base", "benchmark-ppo"} <= set(names)
    for name in names:
        sweep = load_sweep(ROOT / "configs" / "sweeps" / f"{name}.yaml")
        assert len(recorded_trials(sweep, records)) == len(rr.read_records(records, name)) > 0
    results = json.loads((records.parent / "benchmark.json").read_text())
    runs = [rr.run_from_record(r) for name in names for r in rr.read_records(records, name).values()]
    from envs.hunt.scenarios import SCENARIOS

    checked = 0
    for c in results["robustness"]:
        if c["trained"] == "-" or not c.get("seeds"):
            continue
        env_id = SCENARIOS[c["tier"]]["id"]
        for i, severity in enumerate(c["severities"]):
            for seed, value in zip(c["seeds"], c["per_run"][i], strict=True):
                (run,) = [r for r in runs if r["seed"] == seed and rr.robustness_point(
                    r, env_id, severity, results["robustness_episodes"], results["eval_seed"]) is not None
                    and (r["env"] == env_id) == c["trained"].startswith(c["tier"])
                    and r["configuration"] == c["agent"].split("/")[-1]]
                point = rr.robustness_point(run, env_id, severity, results["robustness_episodes"],
                                            results["eval_seed"])
                assert round(point["score"], 4) == value
                checked += 1
    assert checked > 0
