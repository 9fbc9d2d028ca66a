"""Sweeps on Ray Tune (train.py --sweep) and their report across seeds (evaluate.py --sweep), tiny budgets."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.errors import ConfigError
from pipeline.sweep_spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
# the tests of the module's one sweep run on one worker, which builds it once (`make test`'s --dist loadgroup);
# the other Ray tests spread over the workers
on_the_sweep = pytest.mark.xdist_group("sweep")

TINY = {
    "name": "tiny",
    "seeds": [0, 1],
    "envs": ["AmphibianHuntEasy-v1"],
    # 12k steps at ~1-3k steps/s leave seconds to kill a worker after its first checkpoint (512 steps in)
    "configurations": {"ppo": {"algo": "ppo", "timesteps": 12000, "n_envs": 4,
                               "params": {"n_steps": 64, "batch_size": 128, "n_epochs": 1}}},
    "trial": {"checkpoint_every": 512, "eval_every": 4096, "eval_episodes": 2},
    "resources": {"cpus_per_trial": 1},
    "max_failures": 1,
    "evaluation": {"episodes": 3, "seed": 10000},
}
KILLED = "ppo-AmphibianHuntEasy-v1-s0"


def write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def cli(*args: str, timeout: int = 400) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def killed_sweep(tmp_path_factory):
    """The 2-trial sweep; trial s0's Ray worker is SIGKILLed once its first checkpoint zip (written last) exists."""
    base = tmp_path_factory.mktemp("sweep")
    spec, out = write(base / "tiny.yaml", TINY), base / "out"
    proc = subprocess.Popen([sys.executable, "train.py", "--sweep", str(spec), "--run-dir", str(out),
                             "--no-progress"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    trial, killed = out / "trials" / KILLED, None
    deadline = time.time() + 240
    while killed is None and time.time() < deadline and proc.poll() is None:
        log = trial / "attempts.jsonl"
        if log.is_file() and list((trial / "checkpoints").glob("rl_model_*_steps.zip")):
            killed = json.loads(log.read_text().splitlines()[0])["pid"]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.1)
    output, _ = proc.communicate(timeout=400)
    return {"spec": spec, "out": out, "rc": proc.returncode, "output": output, "killed": killed}


@on_the_sweep
def test_a_killed_trial_is_retried_from_its_checkpoint_and_the_sweep_finishes(killed_sweep):
    assert killed_sweep["killed"] is not None, "the trial finished before a checkpoint appeared"
    assert killed_sweep["rc"] == 0, killed_sweep["output"][-3000:]
    results = json.loads((killed_sweep["out"] / "sweep_results.json").read_text())
    rows = {r["trial"]: r for r in results["trials"]}
    assert set(rows) == {KILLED, "ppo-AmphibianHuntEasy-v1-s1"} and results["failed"] == []
    killed = rows[KILLED]
    assert killed["status"] == "done" and killed["retries"] == 1 and len(killed["attempts"]) == 2
    first, second = killed["attempts"]
    assert first["pid"] == killed_sweep["killed"] and first["outcome"] == "lost"
    assert second["outcome"] == "done" and second["resumed_from"] and "checkpoints/rl_model_" in second["resumed_from"]
    untouched = rows["ppo-AmphibianHuntEasy-v1-s1"]
    assert untouched["retries"] == 0 and untouched["attempts"][0]["resumed_from"] is None
    from stable_baselines3 import PPO

    for row in rows.values():  # each trial is an ordinary run: full budget, its config, TensorBoard logs
        run = killed_sweep["out"] / row["run_dir"]
        assert PPO.load(run / "model.zip", device="cpu").num_timesteps >= 12000
        cfg = yaml.safe_load((run / "config.yaml").read_text())
        assert cfg["seed"] == row["seed"] and cfg["sweep"] == {"name": "tiny", "configuration": "ppo"}
        assert list(run.glob("tb/*/events.out.tfevents.*"))
    # the resumed run continues one TensorBoard run rather than starting a second
    assert len(list((killed_sweep["out"] / killed["run_dir"]).glob("tb/*"))) == 1


@on_the_sweep
def test_sweep_results_reach_the_report_across_seeds(killed_sweep, tmp_path):
    out = cli("evaluate.py", "--sweep", str(killed_sweep["out"]), "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "sweep_report.json").read_text())
    assert report["episodes"] == 3 and report["seed"] == 10000  # the sweep file's evaluation settings
    (group,) = report["per_env"]
    assert group["configuration"] == "ppo" and group["n_runs"] == 2
    runs = {r["seed"]: r for r in report["runs"]}
    assert sorted(runs) == [0, 1] and sorted(group["scores"]) == sorted(round(r["capture_rate"], 4)
                                                                         for r in runs.values())
    # a run's score is the same evaluation evaluate.py gives its model alone
    from pipeline.agent_specs import AgentSpec
    from pipeline.evaluation import evaluate_agent

    model = killed_sweep["out"] / "trials" / KILLED / "model.zip"
    alone = evaluate_agent(AgentSpec("ppo", "ppo", model), "AmphibianHuntEasy-v1", 3, 10000)
    assert runs[0]["capture_rate"] == alone["capture_rate"]
    est, lo, hi = report["overall"][0]["iqm"]
    assert lo <= est <= hi
    assert [r["agent"] for r in report["references"]] == ["servo"]
    assert report["retried"][0]["trial"] == KILLED and report["failed"] == []
    md = (tmp_path / "sweep_report.md").read_text()
    assert "retried ppo-AmphibianHuntEasy-v1-s0" in md and (tmp_path / "sweep_iqm.png").stat().st_size > 1000


@on_the_sweep
def test_running_a_finished_sweep_again_starts_nothing(killed_sweep):
    before = (killed_sweep["out"] / "trials" / KILLED / "attempts.jsonl").read_text()
    t0 = time.time()
    out = cli("train.py", "--sweep", str(killed_sweep["spec"]), "--run-dir", str(killed_sweep["out"]),
              "--no-progress")
    assert out.returncode == 0, out.stderr
    assert "2/2 trials done" in out.stdout
    assert (killed_sweep["out"] / "trials" / KILLED / "attempts.jsonl").read_text() == before
    assert time.time() - t0 < 60


def test_a_trial_that_keeps_failing_is_retried_and_reported(tmp_path):
    # a failure no check can see before training: torch refuses a log-std of "big" when the policy is built
    bad = {**TINY, "name": "bad", "seeds": [0], "max_failures": 1,
           "configurations": {"broken": {"algo": "ppo", "timesteps": 256, "n_envs": 2,
                                         "params": {"policy_kwargs": {"net_arch": [8], "log_std_init": "big"}}}}}
    out = cli("train.py", "--sweep", str(write(tmp_path / "bad.yaml", bad)), "--run-dir", str(tmp_path / "o"),
              "--no-progress")
    assert out.returncode == 1, out.stdout[-2000:]
    assert "trial broken-AmphibianHuntEasy-v1-s0 failed after 2 attempts" in out.stderr
    assert "bad hyperparameter for ppo" in out.stderr
    results = json.loads((tmp_path / "o" / "sweep_results.json").read_text())
    (row,) = results["trials"]
    assert row["status"] == "failed" and [a["outcome"] for a in row["attempts"]] == ["error", "error"]
    assert row["retries"] == 1
    assert results["failed"] == ["broken-AmphibianHuntEasy-v1-s0"]
    # its report (evaluate.py --sweep's two calls, here in-process: the CLI is tested on the module's sweep)
    from pipeline.agent_specs import parse_agents
    from pipeline.sweep_report import evaluate_sweep, write_sweep_report

    write_sweep_report(evaluate_sweep(tmp_path / "o", references=parse_agents("servo")), tmp_path / "r")
    report = json.loads((tmp_path / "r" / "sweep_report.json").read_text())
    assert report["per_env"] == [] and report["failed"][0]["attempts"] == 2
    assert "FAILED broken-AmphibianHuntEasy-v1-s0" in (tmp_path / "r" / "sweep_report.md").read_text()


def test_the_headline_sweep_covers_ppo_and_sac_on_every_tier_with_five_seeds():
    from envs.hunt.scenarios import BASE_TIERS, env_id

    sweep = load_sweep(ROOT / "configs" / "sweeps" / "headline.yaml")
    cells = {(t.algo, t.env) for t in sweep.trials}
    # every base tier (easy, standard, hard) at the latest version; the ladder's tiers are swept elsewhere
    assert cells == {(a, env_id(tier)) for a in ("ppo", "sac") for tier in BASE_TIERS}
    for algo, env in cells:
        seeds = [t.seed for t in sweep.trials if (t.algo, t.env) == (algo, env)]
        assert len(seeds) >= 5 and len(set(seeds)) == len(seeds)
    assert len({t.name for t in sweep.trials}) == len(sweep.trials)


@pytest.mark.parametrize("change, message", [
    ({"envs": ["Nope-v0"]}, "unknown env id in envs: 'Nope-v0'"),
    ({"seeds": [0, 0]}, "seeds must not repeat"),
    ({"seeds": 0}, "seeds must be a positive integer"),
    ({"colour": 1}, "unknown key sweep.colour"),
    ({"configurations": {"x": {"algo": "dqn"}}}, "configurations.x.algo must be one of"),
    ({"configurations": {"x": {"algo": "ppo", "timesteps": -5}}}, "configurations.x.timesteps must be a positive"),
    ({"configurations": {"x": {"algo": "ppo", "lr": 1}}}, "unknown key configurations.x.lr"),
    ({"trial": {"eval_every": 0}}, "eval_every must be a positive integer"),
    ({"resources": {"cpus_per_trial": 0}}, "resources.cpus_per_trial must be a positive number"),
    ({"max_failures": -1}, "max_failures must be a non-negative integer"),
    ({"configurations": {"x": {"algo": "ppo", "params": 5}}}, "configurations.x.params must be a mapping"),
    ({"configurations": {"x": {"algo": "ppo", "params": {"no_such_arg": 1}}}},
     "configurations.x: unknown hyperparameter 'no_such_arg' for ppo"),
    ({"configurations": {"x": {"algo": "ppo", "config": "nope.yaml"}}},
     "configurations.x.config: config file not found: nope.yaml"),
    ({"configurations": {1: {"algo": "ppo"}, "1": {"algo": "sac"}}}, "two trials the same name '1-"),
])
def test_bad_sweep_files_name_the_key(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        load_sweep(write(tmp_path / "s.yaml", {**TINY, **change}))


def test_sweep_cli_errors_are_one_line_exit_2(tmp_path):
    out = cli("train.py", "--sweep", str(tmp_path / "missing.yaml"))
    assert out.returncode == 2
    assert out.stderr.strip() == f"train.py: error: sweep file not found: {tmp_path}/missing.yaml"
    out = cli("train.py", "--address", "auto")
    assert out.returncode == 2 and "only apply with --sweep" in out.stderr and len(out.stderr.splitlines()) == 1
    out = cli("evaluate.py", "--sweep", str(tmp_path))
    assert out.returncode == 2 and "not a sweep dir" in out.stderr and len(out.stderr.splitlines()) == 1


def test_a_sweep_dir_refuses_another_sweep_and_trials_whose_settings_changed(tmp_path):
    from pipeline.sweep import _check_sweep_dir

    first = load_sweep(write(tmp_path / "a.yaml", TINY))
    _check_sweep_dir(first, tmp_path / "o")
    with pytest.raises(ConfigError, match="holds sweep 'tiny', not 'other'"):
        _check_sweep_dir(load_sweep(write(tmp_path / "b.yaml", {**TINY, "name": "other"})), tmp_path / "o")
    # a trial that ran: its config.yaml is what a resume would continue
    run = first.trial_dir(tmp_path / "o", first.trials[0])
    run.mkdir(parents=True)
    (run / "config.yaml").write_text(yaml.safe_dump(first.trials[0].cfg))
    # retries, resources, evaluation and more seeds may change: no trial's run changes
    _check_sweep_dir(load_sweep(write(tmp_path / "c.yaml", {**TINY, "max_failures": 3, "seeds": [0, 1, 2],
                                                             "evaluation": {"episodes": 9}})), tmp_path / "o")
    faster = {**TINY, "configurations": {"ppo": {**TINY["configurations"]["ppo"],
                                                 "params": {**TINY["configurations"]["ppo"]["params"],
                                                            "learning_rate": 0.01}}}}
    with pytest.raises(ConfigError, match=f"trial {first.trials[0].name} already ran with a different hyperparams"):
        _check_sweep_dir(load_sweep(write(tmp_path / "d.yaml", faster)), tmp_path / "o")


def test_sweep_flags_that_only_fit_one_run_are_refused(tmp_path):
    spec = str(write(tmp_path / "s.yaml", TINY))
    for extra, needle in ((["--timesteps", "5"], "--timesteps does not apply with --sweep"),
                          (["--algo", "sac"], "--algo does not apply with --sweep"),
                          (["-p", "gamma=0.9"], "-p does not apply with --sweep"),
                          (["--address", "auto", "--num-cpus", "2"], "--num-cpus only applies to a local Ray")):
        out = cli("train.py", "--sweep", spec, *extra, timeout=120)
        assert out.returncode == 2 and needle in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_trial_names_and_configs_follow_the_grid(tmp_path):
    spec = {**TINY, "seeds": 3, "envs": ["AmphibianHuntEasy-v1", "AmphibianHuntHard-v1"],
            "configurations": {"a": {"algo": "ppo", "params": {"learning_rate": 0.001}},
                               "b": {"algo": "sac", "timesteps": 777}}}
    sweep = load_sweep(write(tmp_path / "g.yaml", spec))
    assert len(sweep.trials) == 2 * 2 * 3
    names = [t.name for t in sweep.trials]
    assert names[0] == "a-AmphibianHuntEasy-v1-s0" and names[-1] == "b-AmphibianHuntHard-v1-s2"
    # seed-major: every cell gets seed 0 before any gets seed 1 (a grid run across sessions stays even)
    assert names[:4] == ["a-AmphibianHuntEasy-v1-s0", "a-AmphibianHuntHard-v1-s0",
                         "b-AmphibianHuntEasy-v1-s0", "b-AmphibianHuntHard-v1-s0"]
    a = next(t for t in sweep.trials if t.configuration == "a")
    ppo = yaml.safe_load((ROOT / "configs" / "ppo.yaml").read_text())["AmphibianHuntEasy-v1"]
    assert a.cfg["hyperparams"]["learning_rate"] == 0.001 and a.cfg["timesteps"] == ppo["n_timesteps"]
    assert Path(a.cfg["config_file"]).is_absolute()  # workers may run from another directory
    assert all(t.cfg["timesteps"] == 777 and t.algo == "sac" for t in sweep.trials if t.configuration == "b")


def test_seeds_per_env_gives_one_env_more_seeds_and_a_stray_one_is_named(tmp_path):
    spec = {**TINY, "seeds": 2, "envs": ["AmphibianHuntEasy-v1", "AmphibianHuntHard-v1"],
            "seeds_per_env": {"AmphibianHuntHard-v1": 4}, "configurations": {"a": {"algo": "ppo"}}}
    names = [t.name for t in load_sweep(write(tmp_path / "p.yaml", spec)).trials]
    assert sorted(names) == sorted([f"a-AmphibianHuntEasy-v1-s{s}" for s in range(2)]
                                   + [f"a-AmphibianHuntHard-v1-s{s}" for s in range(4)])
    assert names[-2:] == ["a-AmphibianHuntHard-v1-s2", "a-AmphibianHuntHard-v1-s3"]  # still seed-major
    stray = {**spec, "seeds_per_env": {"AmphibianHuntLeaves-v1": 3}}
    with pytest.raises(ConfigError, match="seeds_per_env.AmphibianHuntLeaves-v1"):
        load_sweep(write(tmp_path / "q.yaml", stray))
    with pytest.raises(ConfigError, match="seeds_per_env.AmphibianHuntHard-v1 must not repeat"):
        load_sweep(write(tmp_path / "r.yaml", {**spec, "seeds_per_env": {"AmphibianHuntHard-v1": [1, 1]}}))


def test_a_configuration_sets_the_envs_keywords_and_a_bad_one_names_it(tmp_path):
    spec = {**TINY, "envs": ["AmphibianHuntEasy-v1", "AmphibianHuntForage-v1"],
            "configurations": {"eyes": {"algo": "ppo", "env_kwargs": {"obs_mode": "pixels"}},
                               "plain": {"algo": "ppo"}}}
    sweep = load_sweep(write(tmp_path / "k.yaml", spec))
    eyes = [t for t in sweep.trials if t.configuration == "eyes"]
    assert eyes and all(t.cfg["env_kwargs"] == {"obs_mode": "pixels"} for t in eyes)
    assert all(not t.cfg.get("env_kwargs") for t in sweep.trials if t.configuration == "plain")
    ladder = {**spec, "envs": ["AmphibianHuntForage-v1"],
              "configurations": {"calm": {"algo": "ppo", "env_kwargs": {"severity": 0}}}}
    (calm,) = load_sweep(write(tmp_path / "l.yaml", {**ladder, "seeds": [0]})).trials
    assert calm.cfg["env_kwargs"] == {"severity": 0}
    with pytest.raises(ConfigError, match=r"^configurations\.calm\.env_kwargs: unknown parameter 'severity'"):
        load_sweep(write(tmp_path / "m.yaml", {**ladder, "envs": ["AmphibianHuntEasy-v1"]}))
    with pytest.raises(ConfigError, match=r"configurations\.x\.env_kwargs must be a mapping"):
        load_sweep(write(tmp_path / "n.yaml", {**TINY, "configurations": {"x": {"algo": "ppo", "env_kwargs": [1]}}}))


def test_latest_checkpoint_skips_incomplete_sets(tmp_path):
    import zipfile

    from pipeline.training import latest_checkpoint

    ck = tmp_path / "checkpoints"
    ck.mkdir()
    for steps in (100, 200):
        with zipfile.ZipFile(ck / f"rl_model_{steps}_steps.zip", "w") as z:
            z.writestr("data", "{}")
    (ck / "rl_model_vecnormalize_100_steps.pkl").write_bytes(b"x")
    (ck / "rl_model_300_steps.zip").write_bytes(b"PK\x03\x04truncated")  # a zip cut off mid-write
    cfg = {"algo": "ppo", "hyperparams": {"normalize": True}}
    assert latest_checkpoint(tmp_path, cfg).name == "rl_model_100_steps.zip"  # 200 lacks its statistics
    assert latest_checkpoint(tmp_path).name == "rl_model_200_steps.zip"
    assert latest_checkpoint(tmp_path, {"algo": "sac", "hyperparams": {}}) is None  # no replay buffer saved


def test_a_save_killed_midway_leaves_no_checkpoint_zip(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    tmp_path = tmp_path / "checkpoints"  # latest_checkpoint looks in <run dir>/checkpoints

    from pipeline.train_callbacks import save_checkpoint
    from pipeline.vec_env import make_vec_env

    venv = make_vec_env("AmphibianHuntEasy-v1", 2, 0, normalize=True)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, device="cpu")
    path = save_checkpoint(model, tmp_path)
    assert path.name == "rl_model_0_steps.zip" and (tmp_path / "rl_model_vecnormalize_0_steps.pkl").is_file()
    assert list((tmp_path / ".partial").iterdir()) == []  # nothing half-written left behind
    model.num_timesteps = 64

    def die(*args, **kwargs):
        raise KeyboardInterrupt("killed while writing the model")

    monkeypatch.setattr(model, "save", die)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path)
    assert not (tmp_path / "rl_model_64_steps.zip").exists()  # the statistics were written, the zip never
    from pipeline.training import latest_checkpoint

    assert latest_checkpoint(tmp_path.parent).name == "rl_model_0_steps.zip"
    venv.close()


def test_a_sweep_runs_on_an_existing_ray_cluster_given_its_address(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ray_bin = Path(sys.executable).with_name("ray")
    # --block: the head lives as long as this process; terminating it stops the cluster's processes
    head = subprocess.Popen([str(ray_bin), "start", "--head", f"--port={port}", "--num-cpus=1",
                             "--include-dashboard=false", "--block"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        deadline, seen = time.time() + 90, ""
        while "Ray runtime started" not in seen and time.time() < deadline and head.poll() is None:
            seen += head.stdout.readline()
        assert "Ray runtime started" in seen, seen[-2000:]
        one = {**TINY, "name": "oncluster", "seeds": [3],
               "configurations": {"ppo": {**TINY["configurations"]["ppo"], "timesteps": 1024}}}
        env = {**os.environ, "RAY_AUTH_MODE": "token"}  # the head enables token auth; the token is ~/.ray's
        out = subprocess.run([sys.executable, "train.py", "--sweep", str(write(tmp_path / "c.yaml", one)),
                              "--run-dir", str(tmp_path / "o"), "--address", f"127.0.0.1:{port}", "--no-progress"],
                             cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
        assert out.returncode == 0, out.stderr[-3000:]
        assert "Connected to Ray cluster" in out.stderr  # joined the head rather than starting a local Ray
        results = json.loads((tmp_path / "o" / "sweep_results.json").read_text())
        assert results["done"] == 1
        assert (tmp_path / "o" / "trials" / "ppo-AmphibianHuntEasy-v1-s3" / "model.zip").is_file()
    finally:
        head.terminate()
        head.wait(timeout=60)


def test_a_trial_bigger_than_the_local_ray_is_refused_up_front(tmp_path):
    big = {**TINY, "name": "big", "seeds": [0], "resources": {"cpus_per_trial": 3}}
    out = cli("train.py", "--sweep", str(write(tmp_path / "big.yaml", big)), "--run-dir", str(tmp_path / "o"),
              "--num-cpus", "2", "--no-progress")
    assert out.returncode == 2, out.stderr[-2000:]
    assert out.stderr.strip().splitlines()[-1] == ("train.py: error: resources.cpus_per_trial = 3 but the local "
                                                   "Ray has 2 CPUs; lower it or raise --num-cpus")


def test_trial_status_reads_each_attempts_outcome_from_the_log(tmp_path):
    from pipeline.sweep import LOST, trial_status
    from pipeline.training import log_event

    assert trial_status(tmp_path) == {"status": "pending", "attempts": [], "retries": 0}
    log_event(tmp_path, "start", pid=1, host="h", resumed_from=None)
    log_event(tmp_path, "start", pid=2, host="h", resumed_from="c/rl_model_512_steps.zip")  # 1 died silently
    log_event(tmp_path, "error", error="ValueError: boom")
    log_event(tmp_path, "start", pid=3, host="h", resumed_from="c/rl_model_512_steps.zip")
    log_event(tmp_path, "interrupted", timesteps=900)
    with open(tmp_path / "attempts.jsonl", "a") as f:
        f.write('{"event": "do')  # a line torn by a crash is skipped, the rest still reads
    st = trial_status(tmp_path)
    assert st["status"] == "unfinished" and st["retries"] == 2  # two failed attempts were followed by another
    assert [(a["outcome"], a["error"]) for a in st["attempts"]] == [
        ("lost", LOST), ("error", "ValueError: boom"), ("interrupted", "interrupted; a checkpoint was saved")]
    with open(tmp_path / "attempts.jsonl", "a") as f:
        f.write("\n")
    log_event(tmp_path, "start", pid=4, host="h", resumed_from="c/rl_model_900_steps.zip")
    log_event(tmp_path, "done", timesteps=2048)
    assert trial_status(tmp_path)["status"] == "unfinished"  # done, but no model.zip: not finished
    (tmp_path / "model.zip").write_bytes(b"")
    st = trial_status(tmp_path)
    assert st["retries"] == 2  # the interrupted attempt was resumed, not retried
    assert st["status"] == "done" and st["attempts"][-1] == {"attempt": 4, "pid": 4, "host": "h", "resumed_from":
                                                             "c/rl_model_900_steps.zip", "outcome": "done",
                                                             "error": None, "timesteps": 2048}


def test_ctrl_c_stops_the_sweep_and_the_same_command_resumes_it(tmp_path):
    one = {**TINY, "name": "intr", "seeds": [0],
           "configurations": {"ppo": {**TINY["configurations"]["ppo"], "timesteps": 8000}}}
    args = [sys.executable, "train.py", "--sweep", str(write(tmp_path / "i.yaml", one)), "--run-dir",
            str(tmp_path / "o"), "--no-progress"]
    # its own process group, signalled as a whole: what Ctrl-C in a terminal does
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    trial = tmp_path / "o" / "trials" / KILLED
    deadline = time.time() + 240
    while time.time() < deadline and not list((trial / "checkpoints").glob("rl_model_*_steps.zip")):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err[-2000:]
    assert "sweep interrupted with 1 trials unfinished; the same command resumes them" in err
    results = json.loads((tmp_path / "o" / "sweep_results.json").read_text())
    assert results["interrupted"] == [KILLED] and results["failed"] == []
    assert results["trials"][0]["attempts"][0]["outcome"] == "interrupted"
    again = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    from pipeline.sweep import trial_status

    st = trial_status(trial)
    assert st["status"] == "done" and st["attempts"][1]["resumed_from"] is not None  # continued, not restarted


@on_the_sweep
def test_the_report_counts_a_trial_finished_after_the_sweep_recorded_it(killed_sweep, tmp_path):
    import shutil

    sweep = tmp_path / "sweep"
    shutil.copytree(killed_sweep["out"], sweep)
    results = json.loads((sweep / "sweep_results.json").read_text())
    row = next(r for r in results["trials"] if r["trial"] != KILLED)
    row.update(status="failed", final_error="RayTaskError: gone", retries=5)  # as a failed sweep left it
    results["failed"] = [row["trial"]]
    (sweep / "sweep_results.json").write_text(json.dumps(results))
    from pipeline.sweep_report import evaluate_sweep

    report = evaluate_sweep(sweep, episodes=1, references=[])
    assert report["failed"] == [] and report["per_env"][0]["n_runs"] == 2  # its run dir says it finished
    assert [r["trial"] for r in report["retried"]] == [KILLED]


@on_the_sweep
def test_the_benchmark_results_pool_a_sweeps_runs_against_the_references(killed_sweep, tmp_path, capsys,
                                                                          monkeypatch):
    cache = tmp_path / "cache"
    out = cli("evaluate.py", "--benchmark", str(killed_sweep["out"]), "--episodes", "3", "--out", str(tmp_path),
              "--export-models", str(tmp_path / "models"), "--verify-seed", "20000", "--eval-cache", str(cache))
    assert out.returncode == 0, out.stderr
    results = json.loads((tmp_path / "benchmark.json").read_text())
    rows = {r["agent"]: r for r in results["rows"]}
    assert list(rows) == ["oracle", "classical", "random", "ppo"]
    assert rows["classical"]["agent_spec"] == "servo" and rows["oracle"]["seeds"] is None
    ppo = rows["ppo"]
    assert ppo["seeds"] == [0, 1] and ppo["env"] == "AmphibianHuntEasy-v1" and ppo["severity"] is None
    assert ppo["env_steps"] >= 12000 and ppo["wall_clock_s"] > 0
    # each seed's score is evaluate.py's row for its model on the same episodes
    from pipeline.agent_specs import AgentSpec, parse_agents
    from pipeline.evaluation import evaluate_agent

    for seed, score in zip(ppo["seeds"], ppo["per_seed_capture_rate"], strict=True):
        model = killed_sweep["out"] / "trials" / f"ppo-AmphibianHuntEasy-v1-s{seed}" / "model.zip"
        alone = evaluate_agent(AgentSpec("ppo", "ppo", model), "AmphibianHuntEasy-v1", 3, 10000)
        assert score == round(alone["capture_rate"], 4)
    # the median seed's run is exported with its stats and config, and scores its row's per-seed score again
    ref = Path(ppo["reference_model"])
    assert ref == tmp_path / "models" / "ppo-easy.zip" and ref.with_suffix(".vecnormalize.pkl").is_file()
    assert (tmp_path / "models" / "ppo-easy.config.yaml").is_file()
    assert ppo["reference_seed"] in ppo["seeds"]
    again = evaluate_agent(parse_agents(f"ppo={ref}")[0], "AmphibianHuntEasy-v1", 3, 10000)
    assert round(again["capture_rate"], 4) == ppo["per_seed_capture_rate"][ppo["seeds"].index(ppo["reference_seed"])]
    (check,) = results["reference_checks"]  # the exported model replayed on other episodes
    fresh = evaluate_agent(parse_agents(f"ppo={ref}")[0], "AmphibianHuntEasy-v1", 3, 20000)
    assert check["model"] == str(ref) and check["score"] == fresh["capture_rate"] and check["seed"] == 20000
    lo, hi = check["agreement_interval"]
    assert lo <= check["committed"] <= hi and check["reproduced"] == (lo <= fresh["capture_rate"] <= hi)
    servo = rows["classical"]["score_value"]
    share = np.mean([(s > servo) + 0.5 * (s == servo) for s in ppo["per_seed_score"]])
    assert ppo["probability_of_improvement"] == pytest.approx(share, abs=1e-4)
    lo, hi = ppo["probability_of_improvement_ci95"]
    assert 0 <= lo <= ppo["probability_of_improvement"] <= hi <= 1
    # every evaluation was stored (2 runs, 3 references); built again from the cache alone, the rows are the same
    assert len(list(cache.glob("*.json"))) == 5
    import pipeline.eval_cache
    from pipeline.benchmark import build_results

    def no_evaluation(*args, **kwargs):
        raise AssertionError("evaluated despite the cache")

    monkeypatch.setattr(pipeline.eval_cache, "evaluate_agent", no_evaluation)
    again_rows = build_results([killed_sweep["out"]], episodes=3, cache_dir=cache)["rows"]
    assert [r["agent"] for r in again_rows] == list(rows)
    for a, b in zip(again_rows, results["rows"], strict=True):  # (the exported models' rows gained their paths)
        for key in ("capture_rate", "capture_rate_ci95", "normalized_capture_rate", "score_value"):
            assert a[key] == b[key], key
    assert again_rows[-1]["per_seed_score"] == ppo["per_seed_score"]
    (verdict,) = results["verdicts"]
    assert verdict["verdict"].startswith("ppo has no verdict yet (2 seeds) against servo (")  # 3 runs at least
    assert "of the ceiling" in verdict["verdict"]
    md = (tmp_path / "benchmark.md").read_text()
    assert "| easy | - | ppo | 2 |" in md and (tmp_path / "benchmark_profile.png").stat().st_size > 1000
    # the learning curve: both runs' training capture rates on one env-step grid, and the wall-clock axis
    (curve,) = results["learning_curves"]
    assert curve["agent"] == "ppo" and curve["runs"] == 2 and len(curve["iqm"]) == len(curve["env_steps"]) > 1
    assert curve["env_steps"] == sorted(curve["env_steps"]) and curve["wall_clock_h"][-1] > 0
    assert all(lo <= v <= hi for v, (lo, hi) in zip(curve["iqm"], curve["ci95"], strict=True))
    assert (tmp_path / "learning_curves.png").stat().st_size > 1000 and "## Learning curves" in md
    # each finished run left its record beside the results; the records alone give the same results once the
    # trial dirs are gone (a fresh machine), without one evaluation of a run
    records = tmp_path / "runs"
    names = sorted(p.stem for p in (records / "tiny").glob("*.json"))
    assert names == [f"ppo-AmphibianHuntEasy-v1-s{s}" for s in (0, 1)]
    alone = build_results([tmp_path / "gone" / "tiny"], episodes=3, cache_dir=cache, records_dir=records)
    assert [r["agent"] for r in alone["rows"]] == list(rows) and alone["records"]["recorded_runs"] == 2
    for key in ("per_seed_score", "score_ci95", "probability_of_improvement", "env_steps", "wall_clock_s"):
        assert alone["rows"][-1][key] == results["rows"][-1][key], key
    assert alone["learning_curves"][0]["iqm"] == curve["iqm"] and alone["verdicts"] == results["verdicts"]
    for bad in (["--benchmark", str(tmp_path / "nope")],
                ["--benchmark", str(killed_sweep["out"]), "--agents", "servo"],
                ["--benchmark", str(killed_sweep["out"]), "--robustness", "0,2"],
                ["--export-models", str(tmp_path / "m")],
                ["--benchmark", str(killed_sweep["out"]), "--verify-seed", "5"]):
        import evaluate  # in-process: the same main() the CLI runs, without a new interpreter per case

        assert evaluate.main(bad) == 2
        err = capsys.readouterr().err
        assert err.startswith("evaluate.py: error: ") and len(err.strip().splitlines()) == 1, err


def test_probability_of_improvement_and_the_performance_profile_count_runs():
    from pipeline.benchmark_plots import performance_profile
    from pipeline.scoring import probability_of_improvement

    p, lo, hi = probability_of_improvement(np.array([0.5, 0.7, 0.9, 0.7]), 0.7)
    assert p == pytest.approx((0 + 0.5 + 1 + 0.5) / 4) and lo <= p <= hi
    assert probability_of_improvement(np.array([0.9, 0.95]), 0.5)[:3] == [1.0, 1.0, 1.0]
    results = {"rows": [{"agent": "a", "normalized_score": 0.6, "per_seed_normalized_score": [0.2, 0.6, 1.0]},
                        {"agent": "a", "normalized_score": 0.5, "per_seed_normalized_score": [0.5]},
                        {"agent": "b", "normalized_score": None}]}
    prof = performance_profile(results, np.array([0.0, 0.55, 0.9]))
    assert list(prof) == ["a"]
    np.testing.assert_allclose(prof["a"], [(1 + 1) / 2, (2 / 3 + 0) / 2, (1 / 3 + 0) / 2])
