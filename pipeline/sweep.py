"""Run a sweep on Ray Tune: locally by default, on an existing Ray cluster when given its address.

Each trial is an ordinary training run in ``<sweep dir>/trials/<name>/`` (config.yaml, tb/, checkpoints/,
model.zip), so ``train.py --resume`` and ``evaluate.py`` work on it directly. A trial that fails (it raises,
or its worker process dies) is retried up to ``max_failures`` times by Tune; every attempt resumes from the
trial's latest checkpoint. Each attempt is logged in the trial's ``attempts.jsonl``; ``sweep_results.json``
reports every trial's status, attempts and errors. Running the same sweep again skips finished trials and
resumes the rest. A trial with a run record (`pipeline.run_records`: ``results/runs/<sweep>/<trial>.json``,
committed, written by ``evaluate.py --benchmark``) finished on another machine or in an earlier session: it is
skipped too (status ``recorded``), if the sweep still gives it the settings it trained with. On a multi-node
cluster the sweep dir must be on storage every node sees (NFS).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.errors import ConfigError

from . import run_records as rr
from .sweep_spec import Sweep
from .training import latest_checkpoint, log_event, read_events

RESULTS = "sweep_results.json"
LOST = "worker died (no exit recorded)"
FAILED_OUTCOMES = ("error", "lost")


def trial_status(run_dir: Path) -> dict[str, Any]:
    """From the run's attempt log: each attempt's outcome (done / interrupted / error / lost) and error, and
    the status: done (finished, model.zip there), pending (never started) or unfinished (started, not done;
    running now, stopped, or failed: only the sweep's driver knows which, see write_results)."""
    attempts: list[dict[str, Any]] = []
    for e in read_events(run_dir):
        if e.get("event") == "start":
            attempts.append({"attempt": len(attempts) + 1, "pid": e.get("pid"), "host": e.get("host"),
                             "resumed_from": e.get("resumed_from"), "outcome": "lost", "error": LOST,
                             "timesteps": None})
        elif attempts and attempts[-1]["outcome"] == "lost":  # the attempt's end line
            event = e.get("event", "error")
            error = e.get("error") or ("interrupted; a checkpoint was saved" if event == "interrupted" else None)
            attempts[-1].update(outcome=event, error=error, timesteps=e.get("timesteps"))
    done = bool(attempts) and attempts[-1]["outcome"] == "done" and (Path(run_dir) / "model.zip").is_file()
    # retries: failed attempts that another attempt followed (a resume after Ctrl-C is not one)
    retries = sum(a["outcome"] in FAILED_OUTCOMES for a in attempts[:-1])
    return {"status": "done" if done else ("unfinished" if attempts else "pending"), "attempts": attempts,
            "retries": retries}


def trial_error(row: dict[str, Any]) -> str:
    """The error that ended a trial row of sweep_results.json."""
    if row.get("final_error"):
        return row["final_error"]
    if not row["attempts"]:
        return "never started"
    return row["attempts"][-1]["error"] or "no error recorded"


def _tune_report(every: int):
    """SB3 callback reporting progress to Tune every ``every`` env steps: steps and the recent capture rate."""
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from .train_callbacks import episode_capture_rate

    class TuneReport(BaseCallback):
        def _on_training_start(self) -> None:
            self.last = self.num_timesteps

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last >= every:
                self.last = self.num_timesteps
                eps = list(self.model.ep_info_buffer or [])  # VecMonitor's last 100 episodes
                rate = float(np.mean([episode_capture_rate(e) for e in eps])) if eps else 0.0
                tune.report({"timesteps": self.num_timesteps, "capture_rate": rate, "finished": 0})
            return True

    return TuneReport()


def run_trial(config: dict[str, Any], cells: dict[str, dict[str, Any]]) -> None:
    """Ray Tune trainable: one attempt at one trial, resumed from the trial's latest checkpoint."""
    import numba
    import torch
    from ray import tune

    from .training import train

    config = cells[config["trial"]]  # the grid cell: {"run_dir", "cfg", "cpus"}
    run_dir = Path(config["run_dir"])
    cfg = config["cfg"]
    cpus = max(1, int(config["cpus"]))
    torch.set_num_threads(cpus)
    # the env's parallel kernel (64+ envs) on the trial's own CPUs only: numba's threads beyond them spin on
    # the other trials' cores (measured: 1M-step runs of 64 envs at ~740 steps/s two at a time, against hard's
    # 32 serial envs at ~2,000); the chunks are independent, so the results do not change
    numba.set_num_threads(min(cpus, numba.config.NUMBA_NUM_THREADS))
    if trial_status(run_dir)["status"] != "done":  # done already: a retry after the worker died past its last line
        ckpt = latest_checkpoint(run_dir, cfg)
        status = train(cfg, run_dir, ckpt, progress=False, extra_callbacks=[_tune_report(cfg["checkpoint_every"])])
        if status != 0:
            raise RuntimeError(f"trial {run_dir.name} stopped with status {status}")
    tune.report({"timesteps": read_events(run_dir)[-1]["timesteps"], "finished": 1})


def _check_sweep_dir(sweep: Sweep, sweep_dir: Path) -> None:
    """A sweep dir holds one sweep, and a trial dir one run: refuse a different sweep (by name) and a trial
    whose saved config.yaml differs from what the sweep file now gives it (an edited hyperparameter file,
    say), which would resume old checkpoints under new settings. Retries, resources and evaluation may change."""
    saved = sweep_dir / "sweep.yaml"
    if saved.is_file():
        old = yaml.safe_load(saved.read_text())
        old_name = old.get("name") if isinstance(old, dict) else None
        if old_name != sweep.name:
            raise ConfigError(f"{sweep_dir} holds sweep {old_name!r}, not {sweep.name!r}; use a new --run-dir")
    for trial in sweep.trials:
        cfg_file = sweep.trial_dir(sweep_dir, trial) / "config.yaml"
        if cfg_file.is_file():
            old_cfg = yaml.safe_load(cfg_file.read_text()) or {}
            changed = rr.changed_keys(old_cfg, trial.cfg)
            if changed:
                raise ConfigError(f"trial {trial.name} already ran with a different {changed[0]} "
                                  f"({old_cfg.get(changed[0])!r}, now {trial.cfg.get(changed[0])!r}); "
                                  "use a new --run-dir, or restore the settings it ran with")
    sweep_dir.mkdir(parents=True, exist_ok=True)
    saved.write_text(yaml.safe_dump({**sweep.source, "name": sweep.name}, sort_keys=False))


def write_results(sweep: Sweep, sweep_dir: Path, tune_errors: dict[str, str],
                  interrupted: list[str] | None = None, recorded: set[str] | frozenset = frozenset()) -> dict[str, Any]:
    """sweep_results.json: a trial is failed only when Tune gave up on it (errors after every retry);
    ``recorded``: the trials that finished elsewhere (their run records), unless their dir here is done."""
    rows = []
    for trial in sweep.trials:
        run_dir = sweep.trial_dir(sweep_dir, trial)
        st = trial_status(run_dir)
        if trial.name in recorded and st["status"] != "done":
            st["status"] = "recorded"
        if trial.name in tune_errors and st["status"] != "done":
            st["status"] = "failed"
            st["final_error"] = tune_errors[trial.name]
        rows.append({"trial": trial.name, "configuration": trial.configuration, "algo": trial.algo,
                     "env": trial.env, "seed": trial.seed, "run_dir": str(run_dir.relative_to(sweep_dir)),
                     "timesteps": trial.cfg["timesteps"], **st})
    summary = {"sweep": sweep.name, "trials": rows, "evaluation": sweep.evaluation,
               "done": sum(r["status"] == "done" for r in rows),
               "recorded": sum(r["status"] == "recorded" for r in rows),
               "failed": [r["trial"] for r in rows if r["status"] == "failed"],
               "interrupted": list(interrupted or [])}
    tmp = sweep_dir / f".{RESULTS}.tmp"  # a reader (evaluate.py) never sees half a file
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, sweep_dir / RESULTS)
    return summary


def _too_big(cpus_per_trial: float, have: float) -> str:
    return (f"resources.cpus_per_trial = {cpus_per_trial:g} but the local Ray has {have:g} CPUs; lower it or "
            "raise --num-cpus")


def recorded_trials(sweep: Sweep, records_dir: Path | None) -> set[str]:
    """The sweep's trials with a run record in ``records_dir``; a record of settings the sweep no longer
    gives its trial is a ConfigError (it would stand for a run these settings never trained)."""
    records = rr.read_records(records_dir, sweep.name)
    for trial in sweep.trials:
        if trial.name in records:
            rr.check_config(records[trial.name], trial.cfg, rr.record_path(records_dir, sweep.name, trial.name))
    return {t.name for t in sweep.trials if t.name in records}


def run_sweep(sweep: Sweep, sweep_dir: Path, address: str | None = None, num_cpus: int | None = None,
              verbose: int = 1, records_dir: Path | None = None) -> dict[str, Any]:
    """Run every unfinished trial of ``sweep`` on Ray Tune; returns (and writes) ``sweep_results.json``.
    ``records_dir``: trials with a run record there finished elsewhere and are skipped (None: none are)."""
    sweep_dir = Path(sweep_dir).resolve()
    recorded = recorded_trials(sweep, records_dir)  # (before anything is written: a refused record leaves no dir)
    _check_sweep_dir(sweep, sweep_dir)
    todo = [t for t in sweep.trials if trial_status(sweep.trial_dir(sweep_dir, t))["status"] != "done"
            and t.name not in recorded]
    tune_errors: dict[str, str] = {}
    write_results(sweep, sweep_dir, tune_errors, recorded=recorded)  # the trial list, even if the driver dies
    if todo:
        try:  # (only with work to do: a finished or recorded grid needs no Ray)
            import ray
            from ray import tune
        except ImportError as exc:
            raise ConfigError("--sweep needs Ray Tune: pip install -e '.[sweep]'") from exc
        os.environ.setdefault("RAY_CHDIR_TO_TRIAL_DIR", "0")  # trials use absolute paths; keep the cwd
        started_here = not ray.is_initialized()
        if started_here and address is None and num_cpus is not None and sweep.cpus_per_trial > num_cpus:
            raise ConfigError(_too_big(sweep.cpus_per_trial, num_cpus))  # known before starting Ray
        if started_here:
            try:
                # "local": a new local instance even when a `ray start` cluster runs on this machine (plain
                # ray.init() would join the latest one); a given address joins that cluster
                ray.init(address=address or "local", num_cpus=num_cpus if address is None else None,
                         include_dashboard=False, log_to_driver=verbose > 0)
            except ray.exceptions.AuthenticationError as exc:
                raise ConfigError(f"Ray at --address {address!r} wants its auth token: set RAY_AUTH_MODE=token "
                                  "and the cluster's token (~/.ray/auth_token or RAY_AUTH_TOKEN)") from exc
            except Exception as exc:  # Ray raises a bare Exception when its node times out starting (an
                # overloaded machine): one line, not its traceback, with the exception's type
                first = f"{type(exc).__name__}: " + (str(exc).splitlines() or [""])[0]
                where = f"reach Ray at --address {address!r}" if address else "start a local Ray instance"
                raise ConfigError(f"cannot {where}: {first}") from exc
        try:
            have = ray.cluster_resources().get("CPU", 0.0)
            if address is None and sweep.cpus_per_trial > have:  # (a cluster may autoscale; a local Ray cannot)
                raise ConfigError(_too_big(sweep.cpus_per_trial, have))
            # the grid searches trial names (Tune's table shows them); the cells travel once, by object store
            cells = {t.name: {"run_dir": str(sweep.trial_dir(sweep_dir, t)), "cfg": t.cfg,
                              "cpus": sweep.cpus_per_trial} for t in todo}
            tuner = tune.Tuner(
                tune.with_resources(tune.with_parameters(run_trial, cells=cells), {"cpu": sweep.cpus_per_trial}),
                param_space={"trial": tune.grid_search([t.name for t in todo])},
                tune_config=tune.TuneConfig(max_concurrent_trials=sweep.max_concurrent_trials,
                                            trial_name_creator=lambda tr: tr.config["trial"],
                                            trial_dirname_creator=lambda tr: tr.config["trial"]),
                run_config=tune.RunConfig(name=sweep.name, storage_path=str(sweep_dir / "tune"), verbose=verbose,
                                          failure_config=tune.FailureConfig(max_failures=sweep.max_failures)),
            )
            try:
                results = tuner.fit()  # Ctrl-C: Tune stops the trials and returns
            except KeyboardInterrupt:  # a second Ctrl-C while Tune winds down
                results = []
            for result in results:
                if result.error is not None:
                    last = (str(result.error).strip().splitlines() or [""])[-1][:300]
                    tune_errors[result.config["trial"]] = f"{type(result.error).__name__}: {last}"
        finally:
            if started_here:
                ray.shutdown()
    # unfinished without an error: the sweep was stopped (Ctrl-C); say so in the trial's own log
    interrupted = []
    for t in todo:
        run_dir = sweep.trial_dir(sweep_dir, t)
        st = trial_status(run_dir)
        if t.name not in tune_errors and st["status"] != "done":
            interrupted.append(t.name)
            if st["attempts"] and st["attempts"][-1]["outcome"] == "lost":
                log_event(run_dir, "interrupted", error="the sweep was stopped before this trial finished")
    return write_results(sweep, sweep_dir, tune_errors, interrupted, recorded)
