"""Run records: what the benchmark keeps of each finished trial, committed, so that no finished run is lost.

A sweep's trial dirs (``runs/sweeps/<sweep>/trials/``: checkpoints, TensorBoard logs, a 2 MB model each) stay
on the machine that trained them, outside git; a fresh checkout has none of them. A grid that takes days of a
2-core machine cannot be run again each session, so `evaluate.py --benchmark` writes one small JSON record per
finished trial beside its results, ``<out>/runs/<sweep>/<trial>.json`` (``results/runs/`` for the benchmark),
holding everything the results take from a run:

* ``config``: the trial's settings (its config.yaml), so a later sweep can tell the same trial from an edited
  one;
* ``run``: its row of the held-out evaluation (`pipeline.benchmark`'s run row: scores, energy, env steps,
  training wall-clock);
* ``learning_curve``: its training capture rate against env steps (from TensorBoard, at most
  `CURVE_MAX_POINTS` points);
* ``robustness``: the robustness-curve points it was evaluated at (env id, severity, episodes, first seed,
  score);
* ``code``: the code and package identity its evaluation ran on (`pipeline.eval_cache.code_identity`).

`evaluate.py --benchmark` then counts a recorded trial whose trial dir is gone as a finished run, and
`train.py --sweep` skips it (status ``recorded``): the same two commands finish a grid across machines and
sessions. A trial dir that is there and done is evaluated again and its record rewritten.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DIR = ROOT / "results" / "runs"
RECORD_VERSION = 1
CURVE_MAX_POINTS = 256  # a learning curve's stored points: enough for the report's 40-point grid


def record_path(records_dir: Path, sweep: str, trial: str) -> Path:
    return Path(records_dir) / sweep / f"{trial}.json"


def read_records(records_dir: Path | None, sweep: str) -> dict[str, dict[str, Any]]:
    """trial name -> record, for one sweep (none when the folder is absent). A record that does not parse, or
    of another `RECORD_VERSION`, is a ConfigError naming its file: a lost run must not pass unnoticed."""
    if records_dir is None:
        return {}
    folder = Path(records_dir) / sweep
    out: dict[str, dict[str, Any]] = {}
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        try:
            rec = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ConfigError(f"run record {path} does not parse ({exc}); restore it from git") from exc
        if not isinstance(rec, dict) or rec.get("record_version") != RECORD_VERSION or "run" not in rec:
            raise ConfigError(f"run record {path} is not a version-{RECORD_VERSION} record")
        if rec.get("trial") != path.stem or rec["run"].get("sweep") != sweep:
            raise ConfigError(f"run record {path} is of trial {rec.get('trial')!r} of sweep "
                              f"{rec['run'].get('sweep')!r}, not {path.stem!r} of {sweep!r}")
        out[path.stem] = rec
    return out


def write_record(records_dir: Path, record: dict[str, Any]) -> Path:
    """Write one record whole or not at all (a temp file, then a rename)."""
    path = record_path(records_dir, record["run"]["sweep"], record["trial"])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(record, indent=1) + "\n")
    tmp.replace(path)
    return path


def thin_curve(steps: np.ndarray, values: np.ndarray, max_points: int = CURVE_MAX_POINTS) -> dict[str, list]:
    """A learning curve as a record holds it: at most ``max_points`` of its logged points, evenly spaced by
    index, the first and last always kept."""
    steps, values = np.asarray(steps), np.asarray(values)
    idx = np.unique(np.linspace(0, len(steps) - 1, min(len(steps), max_points)).round().astype(int))
    return {"env_steps": [int(s) for s in steps[idx]], "capture_rate": [float(v) for v in values[idx]]}


def curve_arrays(curve: dict[str, list] | None) -> tuple[np.ndarray, np.ndarray] | None:
    if not curve or not curve.get("env_steps"):
        return None
    return np.asarray(curve["env_steps"], dtype=float), np.asarray(curve["capture_rate"], dtype=float)


def robustness_point(run: dict[str, Any], env_id: str, severity: float, episodes: int,
                     seed: int) -> dict[str, Any] | None:
    """A run's recorded robustness-curve point there ({"score": ...}, ...), None where it was not evaluated."""
    for p in run.get("robustness_points") or []:
        if (p["env"] == env_id and float(p["severity"]) == float(severity) and p["episodes"] == episodes
                and p["eval_seed"] == seed):
            return p
    return None


def add_robustness_point(run: dict[str, Any], env_id: str, severity: float, episodes: int, seed: int,
                         score: float) -> None:
    if robustness_point(run, env_id, severity, episodes, seed) is None:
        run.setdefault("robustness_points", []).append(
            {"env": env_id, "severity": float(severity), "episodes": episodes, "eval_seed": seed,
             "score": None if score is None else float(score)})  # unrounded: a regeneration is exact


RECORD_ONLY = ("learning_curve", "robustness_points", "config", "recorded_code")  # run keys kept out of the JSON


def public_run(run: dict[str, Any]) -> dict[str, Any]:
    """A run as benchmark.json lists it: its record-only fields left out (the record holds them)."""
    return {k: v for k, v in run.items() if k not in RECORD_ONLY}


def portable_path(path: str | Path) -> str:
    """A path as a committed file names it: relative to the repository where it lies inside."""
    p = Path(path).resolve()
    return p.relative_to(ROOT).as_posix() if p.is_relative_to(ROOT) else str(path)


def make_record(run: dict[str, Any], code: dict[str, Any], trial: str, source: str) -> dict[str, Any]:
    row = {**public_run(run), "model": portable_path(run["model"])}
    return {"record_version": RECORD_VERSION, "trial": trial, "source": source, "code": code,
            "config": run.get("config"), "run": row, "learning_curve": run.get("learning_curve"),
            "robustness": list(run.get("robustness_points") or [])}


def merged(new: dict[str, Any], old: dict[str, Any] | None) -> dict[str, Any]:
    """A trial's new record, keeping what its earlier record of the same run and code holds and this
    evaluation did not redo: robustness points it did not play again, and its learning curve where the logs
    gave none now."""
    if old is None or not same_code(old.get("code"), new["code"]) or changed_keys(old.get("config") or {},
                                                                                 new.get("config") or {}):
        return new
    played = {_point_key(p) for p in new["robustness"]}
    kept = [p for p in old.get("robustness") or [] if _point_key(p) not in played]
    return {**new, "robustness": new["robustness"] + kept,
            "learning_curve": new["learning_curve"] or old.get("learning_curve")}


def _point_key(p: dict[str, Any]) -> tuple:
    return p["env"], float(p["severity"]), p["episodes"], p["eval_seed"]


def run_from_record(rec: dict[str, Any]) -> dict[str, Any]:
    """The run row of a record, its curve and robustness points attached as a trial's are."""
    run = dict(rec["run"])
    run.update(learning_curve=rec.get("learning_curve"), robustness_points=list(rec.get("robustness") or []),
               config=rec.get("config"), recorded_code=rec.get("code"), source="record")
    return run


def portable_config(cfg: dict[str, Any]) -> dict[str, Any]:
    """A trial's settings with its hyperparameter file's path relative to the repository (a trial holds the
    absolute path its workers read; a record must compare equal in a clone elsewhere)."""
    path = cfg.get("config_file")
    if isinstance(path, str) and Path(path).is_absolute():
        cfg = {**cfg, "config_file": portable_path(path)}
    return cfg


def same_code(a: dict[str, Any] | None, b: dict[str, Any]) -> bool:
    """Whether a record's evaluation ran on this code: the same source files and row version (package
    versions are kept for reference, and are unknown in a recovered record)."""
    return bool(a) and (a.get("row_version"), a.get("files")) == (b.get("row_version"), b.get("files"))


def changed_keys(old: dict[str, Any], new: dict[str, Any], ignore: tuple[str, ...] = ()) -> list[str]:
    """The settings two trial configs differ in, sorted."""
    return sorted(k for k in set(old) | set(new) if k not in ignore and old.get(k) != new.get(k))


def check_config(rec: dict[str, Any], cfg: dict[str, Any], path: Path) -> None:
    """A record stands for a trial only if the sweep still gives that trial the settings it trained with
    (its hyperparameters are in them, resolved: where their file lies is not a setting)."""
    old = rec.get("config") or {}
    changed = changed_keys(old, cfg, ignore=("config_file",))
    if changed:
        raise ConfigError(f"trial {rec['trial']} is recorded ({path}) with a different {changed[0]} "
                          f"({old.get(changed[0])!r}, now {cfg.get(changed[0])!r}); restore the settings it ran "
                          "with, or rename the sweep")


RECOVERED_CURVES = "recovered_learning_curves.json"


def recovered_curves(records_dir: Path | None) -> list[dict[str, Any]]:
    """Learning curves kept whole from results whose runs' own curves were lost with their trial dirs
    (``<records dir>/recovered_learning_curves.json``: {"source": ..., "learning_curves": [...]})."""
    path = None if records_dir is None else Path(records_dir) / RECOVERED_CURVES
    if path is None or not path.is_file():
        return []
    data = json.loads(path.read_text())
    return [{**c, "recovered": data["source"]} for c in data["learning_curves"]]


def recovered_curve(recovered: list[dict[str, Any]], agent: str, env_id: str) -> dict[str, Any] | None:
    return next((c for c in recovered if c["agent"] == agent and c["env"] == env_id), None)


def fuller_curve(computed: dict[str, Any] | None, recovered: dict[str, Any] | None) -> dict[str, Any] | None:
    """Of a configuration's curve from its runs' own curves and a recovered one, the one over more runs (the
    computed one on a tie: it is this code's)."""
    if computed is None or (recovered is not None and recovered["runs"] > computed["runs"]):
        return recovered
    return computed
