"""The evaluation cache (`pipeline.eval_cache`): a row is reused only for the same agent, env and episodes."""

import json

import pytest

import pipeline.eval_cache as ec
from pipeline.agent_specs import AgentSpec, parse_agents


def test_a_cached_row_is_the_evaluation_and_any_change_of_what_is_played_misses(tmp_path, monkeypatch):
    (servo,) = parse_agents("servo")
    row = ec.evaluate_cached(servo, "AmphibianHuntEasy-v1", 2, 10000, None, tmp_path)
    (stored,) = tmp_path.glob("*.json")
    assert json.loads(stored.read_text()) == json.loads(json.dumps(row))
    calls = []
    real = ec.evaluate_agent

    def counted(*args):
        calls.append(args)
        return real(*args)

    monkeypatch.setattr(ec, "evaluate_agent", counted)
    again = ec.evaluate_cached(servo, "AmphibianHuntEasy-v1", 2, 10000, None, tmp_path)
    assert calls == [] and again["capture_rate"] == row["capture_rate"]
    key = ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10000, None)
    for other in (ec.cache_key(servo, "AmphibianHuntEasy-v1", 3, 10000, None),
                  ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10001, None),
                  ec.cache_key(servo, "AmphibianHunt-v1", 2, 10000, None),
                  ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10000, {"pixel_noise": 1.0}),
                  ec.cache_key(parse_agents("servo:imm")[0], "AmphibianHuntEasy-v1", 2, 10000, None),
                  ec.cache_key(parse_agents("oracle")[0], "AmphibianHuntEasy-v1", 2, 10000, None)):
        assert other != key
    ec.evaluate_cached(servo, "AmphibianHuntEasy-v1", 2, 10000, None, None)  # no cache: evaluated, nothing stored
    assert len(calls) == 1 and len(list(tmp_path.glob("*.json"))) == 1


def test_a_models_key_follows_its_files_and_a_built_in_agents_its_code(tmp_path, monkeypatch):
    model = tmp_path / "model.zip"
    model.write_bytes(b"one")
    spec = AgentSpec("ppo:model", "ppo", model)
    key = ec.cache_key(spec, "AmphibianHuntEasy-v1", 2, 10000, None)
    assert ec.cache_key(AgentSpec("ppo:renamed", "ppo", model), "AmphibianHuntEasy-v1", 2, 10000, None) == key
    model.write_bytes(b"second")  # retrained: another model
    assert ec.cache_key(spec, "AmphibianHuntEasy-v1", 2, 10000, None) != key
    key = ec.cache_key(spec, "AmphibianHuntEasy-v1", 2, 10000, None)
    (tmp_path / "vecnormalize.pkl").write_bytes(b"stats")  # its normalization statistics appear beside it
    assert ec.cache_key(spec, "AmphibianHuntEasy-v1", 2, 10000, None) != key
    assert set(ec.code_sources()) >= {ec.ROOT / "envs" / "hunt" / "core.py", ec.ROOT / "agents" / "servo.py",
                                      ec.ROOT / "pipeline" / "evaluation.py", ec.ROOT / "configs" / "servo.yaml"}
    gains = tmp_path / "servo.yaml"
    gains.write_text("a: 1\n")
    monkeypatch.setattr(ec, "code_sources", lambda: [gains])
    (servo,) = parse_agents("servo")
    before = ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10000, None)
    gains.write_text("a: 22\n")  # an edited gain (or any edited source): everything plays anew
    assert ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10000, None) != before
    assert ec.cache_key(spec, "AmphibianHuntEasy-v1", 2, 10000, None) != key
    monkeypatch.setattr(ec, "ROW_VERSION", ec.ROW_VERSION + 1)
    assert ec.cache_key(servo, "AmphibianHuntEasy-v1", 2, 10000, None) != before


def test_one_world_has_one_key():
    """A ladder tier's default severity, an int or a float, and a model's own keywords merged with the
    evaluation's give the same key; another severity or observation does not."""
    (servo,) = parse_agents("servo")
    leaves = "AmphibianHuntLeaves-v1"
    same = {ec.cache_key(servo, leaves, 2, 10000, kw) for kw in (None, {"severity": 1}, {"severity": 1.0})}
    assert len(same) == 1
    assert ec.cache_key(servo, leaves, 2, 10000, {"severity": 0.5}) not in same
    model = AgentSpec("ppo:m", "ppo", ec.ROOT / "models" / "ppo-hard.zip", {"obs_mode": "features"})
    bare = AgentSpec("ppo:m", "ppo", ec.ROOT / "models" / "ppo-hard.zip")
    assert ec.cache_key(model, leaves, 2, 10000, None) == ec.cache_key(bare, leaves, 2, 10000, {"obs_mode": "features"})
    assert ec.cache_key(model, leaves, 2, 10000, {"obs_mode": "state"}) != ec.cache_key(model, leaves, 2, 10000, None)


def test_a_row_cut_short_is_evaluated_again(tmp_path):
    (servo,) = parse_agents("servo")
    path = tmp_path / f"{ec.cache_key(servo, 'AmphibianHuntEasy-v1', 2, 10000, None)}.json"
    path.write_text('{"capture_rate": 0.')
    row = ec.evaluate_cached(servo, "AmphibianHuntEasy-v1", 2, 10000, None, tmp_path)
    assert json.loads(path.read_text())["capture_rate"] == row["capture_rate"] == pytest.approx(1.0)


def test_evaluate_agents_reuses_its_rows_and_no_eval_cache_plays_again(tmp_path, monkeypatch):
    import evaluate

    argv = ["--agents", "servo,random", "--env", "AmphibianHuntEasy-v2", "--episodes", "3", "--no-progress",
            "--eval-cache", str(tmp_path / "cache"), "--out", str(tmp_path / "a")]
    assert evaluate.main(argv) == 0
    assert len(list((tmp_path / "cache").glob("*.json"))) == 2  # one row an agent
    calls = []
    real = ec.evaluate_agent

    def counted(*args):
        calls.append(args[0].name)
        return real(*args)

    monkeypatch.setattr(ec, "evaluate_agent", counted)
    assert evaluate.main([*argv[:-1], str(tmp_path / "b")]) == 0
    assert calls == []  # both rows from the cache, and the same report
    assert (tmp_path / "a" / "report.json").read_text() == (tmp_path / "b" / "report.json").read_text()
    assert evaluate.main([*argv[:7], "--no-eval-cache", "--out", str(tmp_path / "c")]) == 0
    assert calls == ["servo", "random"]


FILLER = """
import json, sys
sys.path.insert(0, {root!r})
import pipeline.eval_cache as ec
from pipeline.agent_specs import parse_agents
(spec,) = parse_agents("random")
for seed in {seeds!r}:  # the two processes share two of their seeds: the same key written by both at once
    ec.evaluate_cached(spec, "AmphibianHuntEasy-v1", 2, seed, None, {cache!r})
"""


def test_two_processes_filling_one_cache_at_once_leave_every_row_whole_and_right(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[1])
    cache = tmp_path / "cache"
    seeds = ([10000, 10001, 10002, 10003], [10002, 10003, 10004, 10005])
    procs = [subprocess.Popen([sys.executable, "-c", FILLER.format(root=root, seeds=s, cache=str(cache))])
             for s in seeds]
    assert all(p.wait(timeout=600) == 0 for p in procs)
    stored = sorted(cache.glob("*.json"))
    assert len(stored) == 6 and not list(cache.glob(".*"))  # one row per key, no temporary file left
    (spec,) = parse_agents("random")
    for seed in range(10000, 10006):  # each row is the one this process evaluates (ignoring the cache)
        path = cache / f"{ec.cache_key(spec, 'AmphibianHuntEasy-v1', 2, seed, None)}.json"
        direct = ec.evaluate_cached(spec, "AmphibianHuntEasy-v1", 2, seed, None, None)
        assert json.loads(path.read_text()) == json.loads(json.dumps(direct))
