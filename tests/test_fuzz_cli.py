"""Fuzzed command lines (hypothesis): train.py and evaluate.py called with random combinations of their flags,
each with valid, odd and wrong values (negative, zero, huge, non-numeric, empty, missing files, a file where a
folder belongs, unknown names). Every case ends in one of two ways: exit code 2 with one line on stderr naming
the problem, or the command accepted and reaching the work itself (training, a sweep, an evaluation, the
benchmark), which the test stands in for: the checks of every flag up to there are what is fuzzed, never a
traceback from deep inside. Derandomized: every run tries the same cases (docs/reliability.md)."""

from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import evaluate  # noqa: E402
import train  # noqa: E402

CLI = settings(max_examples=500, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
INTS = ["0", "-1", "1", "2", "4", "128", "1e3", "1.5", "x", "", "99999999999999999999", "4294967296"]


class Accepted(Exception):
    """The command got past its checks to the work itself."""


def _accept(*args, **kwargs):
    raise Accepted


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, str]:
    base = tmp_path_factory.mktemp("cli")
    (base / "a-file").write_text("not a folder")
    (base / "bad.yaml").write_text("AmphibianHunt-v2: [unclosed")
    (base / "list.yaml").write_text("- 1\n- 2\n")
    (base / "not-a.zip").write_text("PK? no")
    (base / "sweep-bad.yaml").write_text("name: x\nenvs: [Nope-v1]\nconfigurations: {ppo: {algo: ppo}}\n")
    return {"dir": str(base / "run"), "file": str(base / "a-file"), "bad_yaml": str(base / "bad.yaml"),
            "list_yaml": str(base / "list.yaml"), "not_zip": str(base / "not-a.zip"),
            "missing": str(base / "missing" / "x.zip"), "sweep_bad": str(base / "sweep-bad.yaml"),
            "nested": str(base / "deep" / "er" / "run ü"), "base": str(base)}


def _flag_values(paths: dict[str, str]) -> dict[str, list[str] | None]:
    """Each flag's candidate values (None: a flag without a value)."""
    where = [paths["dir"], paths["file"], paths["nested"], paths["missing"]]
    return {
        "train.py": {
            "--algo": ["ppo", "sac", "tqc", "crossq", "dqn", "", "PPO"],
            "--env": ["AmphibianHuntEasy-v2", "AmphibianHunt-v1", "AmphibianHuntLeaves-v2", "CartPole-v1",
                      "AmphibianHunt-v9", "", "../x"],
            "--config": ["configs/ppo.yaml", "configs/sac.yaml", paths["bad_yaml"], paths["list_yaml"],
                         paths["missing"], paths["base"]],
            "--timesteps": INTS, "--seed": INTS, "--n-envs": INTS, "--checkpoint-every": INTS,
            "--eval-every": INTS, "--eval-episodes": INTS, "--threads": INTS, "--num-cpus": INTS,
            "--run-dir": where, "--records": where,
            "--resume": [paths["missing"], paths["not_zip"], paths["base"]],
            "--force": None, "--no-progress": None,
            "--env-kwargs": ["obs_mode=pixels", "severity=2", "nope=1", "=", "obs_mode", "action_mode=velocity"],
            "--sweep": ["configs/sweeps/ppo-quick.yaml", paths["sweep_bad"], paths["bad_yaml"], paths["missing"]],
            "--address": ["auto", "nowhere:1"],
            "-p": ["n_steps=32", "n_steps=-1", "nope=1", "=", "learning_rate=abc", "batch_size=1e9",
                   "gamma=2"],
        },
        "evaluate.py": {
            "--agents": ["servo", "random", "servo,random", "oracle", "ppo=" + paths["missing"], "nope",
                         "servo,servo", "", "ppo=models/ppo-standard.zip"],
            "--env": ["AmphibianHunt-v2", "AmphibianHuntEasy-v1", "AmphibianHunt-v2,AmphibianHuntHard-v2",
                      "CartPole-v1", ""],
            "--episodes": INTS, "--seed": INTS, "--robustness-episodes": INTS, "--robustness-runs": INTS,
            "--export-min-seeds": INTS, "--verify-seed": INTS,
            "--out": where, "--eval-cache": where, "--records": where, "--export-models": where,
            "--video": None, "--no-progress": None, "--no-eval-cache": None,
            "--env-kwargs": ["obs_mode=pixels", "severity=2", "nope=1", "="],
            "--sweep": [paths["dir"], paths["file"], paths["missing"]],
            "--benchmark": [paths["missing"], paths["file"], "results/runs/benchmark-ppo"],
            "--robustness": ["0,0.5,1", "2", "x", "", "0.5"],
        },
    }


def _argv(data, table: dict[str, list[str] | None]) -> list[str]:
    flags = data.draw(st.lists(st.sampled_from(sorted(table)), max_size=4, unique=True))
    argv = []
    for flag in flags:
        argv.append(flag)
        if table[flag] is not None:
            argv.append(data.draw(st.sampled_from(table[flag])))
    return argv


def _outcome(main, argv: list[str]) -> tuple[str, str]:
    """("accepted" | "refused", stderr) for one call; anything else propagates and fails the test."""
    err = io.StringIO()
    threads = torch.get_num_threads()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except Accepted:
        return "accepted", err.getvalue()
    except SystemExit as exc:  # argparse's and the CLIs' own early exits
        code = exc.code
    finally:
        torch.set_num_threads(threads)
    assert code == 2, (argv, code, err.getvalue()[-500:])
    return "refused", err.getvalue()


def _one_line(prog: str, argv: list[str], stderr: str) -> None:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: "), (argv, stderr[-800:])
    assert "Traceback" not in stderr


@CLI
@given(data=st.data())
def test_a_fuzzed_train_command_line_is_one_line_exit_2_or_accepted(data, paths, monkeypatch):
    import pipeline.sweep as sweep
    import pipeline.training as training

    monkeypatch.setattr(training, "train", _accept)
    monkeypatch.setattr(sweep, "run_sweep", _accept)
    import numba

    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_THREADING_LAYER"):  # set by train.py: restored after
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(numba.config, "THREADING_LAYER", numba.config.THREADING_LAYER)
    argv = _argv(data, _flag_values(paths)["train.py"])
    kind, stderr = _outcome(train.main, argv)
    if kind == "refused":
        _one_line("train.py", argv, stderr)


@CLI
@given(data=st.data())
def test_a_fuzzed_evaluate_command_line_is_one_line_exit_2_or_accepted(data, paths, monkeypatch):
    import pipeline.benchmark as benchmark
    import pipeline.eval_cache as eval_cache
    import pipeline.evaluation as evaluation
    import pipeline.sweep_report as sweep_report

    monkeypatch.setattr(evaluation, "evaluate_agent", _accept)
    monkeypatch.setattr(eval_cache, "evaluate_cached", _accept)  # (a cached row would skip evaluate_agent)
    monkeypatch.setattr(sweep_report, "evaluate_sweep", _accept)
    monkeypatch.setattr(benchmark, "build_results", _accept)
    argv = _argv(data, _flag_values(paths)["evaluate.py"])
    kind, stderr = _outcome(evaluate.main, argv)
    if kind == "refused":
        _one_line("evaluate.py", argv, stderr)
