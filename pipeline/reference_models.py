"""The committed reference models: each configuration's median-seed run per tier exported into models/ (with its
statistics, config and logs; an export stands only for its own run), and each replayed on other held-out
episodes to check that it reproduces its committed score within the agreement interval."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.errors import ConfigError
from envs.hunt.scenarios import DEFAULT_SEVERITY, TIER_OF, version_of

from . import run_records as rr
from .agent_specs import parse_agents
from .evaluation import evaluate_agent
from .robustness import has_model
from .scoring import score_cis, tier_score


def row_runs(results: dict[str, Any], row: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs a learned row of ``results`` sums up: its env, configuration, sweep and world."""
    return [r for r in results["runs"] if r["env"] == row["env"] and r["configuration"] == row["configuration"]
            and r["sweep"] == row["sweep"] and r["world_kwargs"] == row["world_kwargs"]]


def median_run(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The run with the median score (the lower of the two middle ones for an even count; ties by seed)."""
    order = sorted(runs, key=lambda r: (r["score_value"], r["seed"]))
    return order[(len(order) - 1) // 2]


REPO_ROOT = Path(__file__).resolve().parents[1]


def _export_config(src: Path, dst: Path) -> None:
    """Copy a run's config.yaml beside its exported model, its hyperparameter file's path made relative to the
    repository (a trial records the absolute path its workers read; a committed model must not name this
    machine's folders). Anything else is copied as it stands."""
    import yaml

    text = src.read_text()
    cfg = yaml.safe_load(text)
    portable = rr.portable_config(cfg) if isinstance(cfg, dict) else cfg
    if portable != cfg:
        text = yaml.safe_dump(portable, sort_keys=False)
    dst.write_text(text)


def _run_origin(run: dict[str, Any]) -> tuple:
    return run["env"], run["seed"], run["sweep"], run["configuration"]


def _export_origin(dst: Path) -> tuple | None:
    """The (env, seed, sweep, configuration) the model at ``dst`` was exported from, as its config names them;
    None where there is no model or config there."""
    import yaml

    cfg_file = dst.with_name(dst.stem + ".config.yaml")
    if not (dst.is_file() and cfg_file.is_file()):
        return None
    cfg = yaml.safe_load(cfg_file.read_text()) or {}
    sweep = cfg.get("sweep") or {}
    return cfg.get("env"), cfg.get("seed"), sweep.get("name"), sweep.get("configuration")


def _copy_model(src: Path, models_dir: Path, name: str) -> None:
    """Copy the run's model at ``src`` into ``models_dir`` as ``name`` with its statistics, config and logs,
    replacing a model of that name whole."""
    import shutil

    for old in (models_dir / f"{name}.zip", models_dir / f"{name}.vecnormalize.pkl",
                models_dir / f"{name}.config.yaml"):
        old.unlink(missing_ok=True)
    shutil.rmtree(models_dir / f"{name}.tb", ignore_errors=True)
    shutil.copyfile(src, models_dir / f"{name}.zip")
    if (src.parent / "vecnormalize.pkl").is_file():
        shutil.copyfile(src.parent / "vecnormalize.pkl", models_dir / f"{name}.vecnormalize.pkl")
    if (src.parent / "config.yaml").is_file():
        _export_config(src.parent / "config.yaml", models_dir / f"{name}.config.yaml")
    if (src.parent / "tb").is_dir():
        shutil.copytree(src.parent / "tb", models_dir / f"{name}.tb")


def export_reference_models(results: dict[str, Any], models_dir: Path, min_seeds: int = 1) -> list[Path]:
    """Copy each learned row's median-seed run into ``models_dir`` as ``<configuration>-<tier>.zip`` (its
    label's, with ``-severity<s>`` off a ladder tier's default, and ``-v<N>`` on an env version after v1) with
    its VecNormalize statistics, config and TensorBoard logs beside it (`evaluate.py` finds them from the
    zip's path, as for the committed models), and note it in the row (reference_model, reference_seed). A
    model of the same name there is replaced whole (zip, statistics, config, logs: nothing of the old one
    stays beside the new); two rows that would share a name are a ConfigError. Rows with fewer than
    ``min_seeds`` runs are left out (a grid still filling: its median seed would move, and each export is a
    committed binary). Where the median run is a recorded one (its trial dir, and model, gone): its earlier
    export in ``models_dir`` stands if there is one, else the run nearest to it in score of those here,
    counting the run an earlier stand-in export in ``models_dir`` is of (that export then stands), else none;
    ``reference_note`` says which."""
    models_dir = Path(models_dir)
    if models_dir.exists() and not models_dir.is_dir():
        raise ConfigError(f"--export-models {models_dir} is a file, not a folder")
    models_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for row in results["rows"]:
        if row["kind"] != "learned" or len(row["seeds"]) < min_seeds:
            continue
        runs = row_runs(results, row)
        pick = median_run(runs)
        name = f"{row['agent'].replace('/', '-')}-{TIER_OF[row['env']]}"
        if row["severity"] is not None and row["severity"] != DEFAULT_SEVERITY:
            name += f"-severity{row['severity']:g}"
        if version_of(row["env"]) > 1:  # v1's exports keep their names; a later version's carry it
            name += f"-v{version_of(row['env'])}"
        dst = models_dir / f"{name}.zip"
        if dst in written:
            raise ConfigError(f"--export-models: two rows would both be {dst} (rename a configuration)")
        copy = True  # False: the export already in models_dir stands
        if not has_model(pick):  # a recorded run: its model went with its trial dir
            origin = _export_origin(dst)  # (its config read once for all the row's runs)
            if origin == _run_origin(pick):  # ... but was exported before: the committed copy stands
                copy = False
            else:
                # the candidates: the runs here, and the run an earlier stand-in export is of (kept there)
                present = [r for r in runs if has_model(r) or _run_origin(r) == origin]
                if not present:
                    row["reference_note"] = (f"the median seed {pick['seed']}'s model is not kept (a recorded run) "
                                             "and no run of this row is here: nothing exported"
                                             + (f"; {dst}, another run's export, stays" if dst.is_file() else ""))
                    continue
                near = min(present, key=lambda r: (abs(r["score_value"] - pick["score_value"]), r["seed"]))
                row["reference_note"] = (f"seed {near['seed']}: of the runs here, the nearest to the median seed "
                                         f"{pick['seed']}, whose model is not kept (a recorded run)")
                pick, copy = near, has_model(near)
                if not copy:  # the earlier stand-in, itself recorded now
                    row["reference_note"] += f"; its earlier export {dst} stands"
        if copy:
            _copy_model(Path(pick["model"]), models_dir, name)
        row.update(reference_model=str(dst), reference_seed=pick["seed"], reference_score=pick["score_value"],
                   reference_score_ci95=pick["score_ci95"])
        written.append(dst)
    return written


def agreement_half_width(ci_a: list[float], ci_b: list[float]) -> float:
    """How far apart two means over independent episodes may lie and still agree: 1.96 sqrt(se_a^2 + se_b^2),
    each standard error read off its 95 % interval (half its width / 1.96)."""
    return 1.96 * float(np.hypot((ci_a[1] - ci_a[0]) / (2 * 1.96), (ci_b[1] - ci_b[0]) / (2 * 1.96)))


def verify_reference_models(results: dict[str, Any], seed: int, episodes: int | None = None) -> list[dict[str, Any]]:
    """Each exported reference model (`export_reference_models`) replayed on other held-out episodes (seeds
    ``seed``, ``seed + 1``, ...; a ConfigError where they overlap the benchmark's): its score there, and
    whether it reproduces the committed one: the difference of two means over independent episodes lies
    within 1.96 sqrt(se_committed^2 + se_fresh^2), each standard error read off its 95 % bootstrap interval
    over episodes (half its width / 1.96). (The committed interval itself would fail an unchanged model about
    one time in six: a fresh mean scatters sqrt(2) times as far from the old as the old from the truth.)"""
    checks = []
    for row in results["rows"]:
        if not row.get("reference_model"):
            continue
        n = episodes or row["episodes"]
        if seed < row["eval_seed"] + row["episodes"] and row["eval_seed"] < seed + n:
            raise ConfigError(f"--verify-seed {seed}: episodes {seed}-{seed + n - 1} overlap the benchmark's "
                              f"{row['eval_seed']}-{row['eval_seed'] + row['episodes'] - 1}; use other seeds")
        (spec,) = parse_agents(f"{row['algo']}={row['reference_model']}")
        again = evaluate_agent(spec, row["env"], n, seed, row.get("world_kwargs") or None)
        score, _ = tier_score(again, row["env"], row.get("world_kwargs"))
        fresh_ci, _ = score_cis(again, row["env"], row.get("world_kwargs"))
        committed = row["reference_score"]
        half = agreement_half_width(row["reference_score_ci95"], fresh_ci)
        checks.append({"model": row["reference_model"], "env": row["env"], "seed": seed, "episodes": n,
                       "score": score, "score_ci95": fresh_ci, "committed": committed,
                       "committed_ci95": row["reference_score_ci95"],
                       "agreement_interval": [committed - half, committed + half],
                       "reproduced": bool(abs(score - committed) <= half)})
    results["reference_checks"] = checks
    return checks
