"""Run records recovered from a committed ``benchmark.json``, for runs whose trial dirs are gone.

Results written before run records existed (`pipeline.run_records`) list every run's evaluation row and, for
the runs a robustness curve used, its points (``robustness[].per_run``, runs in seed order), but not its
learning curve: each recovered record has ``learning_curve`` None, and the configurations' curves are kept
whole in ``recovered_learning_curves.json``. The results' ``--commit`` gives the rest: the code the runs were
evaluated on (`pipeline.eval_cache.files_digest` of that commit's files, so a record of other code than
today's says so), and the trials' settings, which are the ones their sweep files give them now only if
configs/ is unchanged since that commit (checked: else an error).

    python -m pipeline.recover_records --commit 9678c4e     # -> results/runs/
"""

from __future__ import annotations

import argparse
import json
import subprocess
from collections import defaultdict
from pathlib import Path
from typing import Any

from envs.hunt.scenarios import SCENARIOS

from . import run_records as rr
from .eval_cache import ROW_VERSION, files_digest
from .sweep_spec import load_sweep, trial_name

SWEEPS = rr.ROOT / "configs" / "sweeps"


def _trained_env(tier: str, trained: str) -> str:
    """The env id the runs of a robustness curve trained on: the tier's, or its base's (zero-shot)."""
    if trained.endswith("(zero-shot)"):
        return SCENARIOS[trained.removesuffix(" (zero-shot)")]["id"]
    return SCENARIOS[tier]["id"]


def configs_unchanged_since(commit: str) -> bool:
    return subprocess.run(["git", "diff", "--quiet", commit, "--", "configs"], cwd=rr.ROOT).returncode == 0


def recover(results: dict[str, Any], commit: str, sweeps_dir: Path = SWEEPS) -> tuple[list[dict], dict]:
    """(records, recovered learning curves) from a results dict committed at ``commit`` (module doc)."""
    if not configs_unchanged_since(commit):
        raise ValueError(f"configs/ changed since {commit}: the sweeps no longer give the trials the settings "
                         "they trained with")
    source = f"recovered from results/benchmark.json of commit {commit}"
    code = {"row_version": ROW_VERSION, "files": files_digest(commit), "packages": None}  # (packages unknown)
    specs = {}
    by_group: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in results["runs"]:
        by_group[(r["env"], r["configuration"])].append(r)
    points: dict[int, list[dict[str, Any]]] = defaultdict(list)  # id(run) -> its robustness points
    episodes, seed = results["robustness_episodes"], results["eval_seed"]
    for c in results.get("robustness") or []:
        if c["trained"] == "-":
            continue
        group = sorted(by_group[(_trained_env(c["tier"], c["trained"]), c["agent"])], key=lambda r: r["seed"])
        env_id = SCENARIOS[c["tier"]]["id"]
        for i, severity in enumerate(c["severities"]):
            if len(c["per_run"][i]) > len(group):
                raise ValueError(f"robustness curve {c['tier']}/{c['trained']}: {len(c['per_run'][i])} runs, "
                                 f"{len(group)} in results")
            for run, score in zip(group, c["per_run"][i], strict=False):
                points[id(run)].append({"env": env_id, "severity": float(severity), "episodes": episodes,
                                        "eval_seed": seed, "score": score})
    records = []
    for r in results["runs"]:
        trial = trial_name(r["configuration"], r["env"], r["seed"])
        if r["sweep"] not in specs:
            specs[r["sweep"]] = {t.name: t for t in load_sweep(Path(sweeps_dir) / f"{r['sweep']}.yaml").trials}
        if trial not in specs[r["sweep"]]:
            raise ValueError(f"{trial} is not a trial of configs/sweeps/{r['sweep']}.yaml")
        run = {**r, "trial": trial, "source": "record", "robustness_points": points[id(r)],
               "config": rr.portable_config(specs[r["sweep"]][trial].cfg), "learning_curve": None}
        records.append(rr.make_record(run, code, trial, source))
    curves = {"source": f"{source}: the runs' own curves were not kept",
              "learning_curves": results.get("learning_curves") or []}
    return records, curves


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--commit", required=True, help="the commit whose results/benchmark.json to recover from")
    ap.add_argument("--records", default=str(rr.DEFAULT_DIR), help="records dir (default results/runs)")
    args = ap.parse_args(argv)
    shown = subprocess.run(["git", "show", f"{args.commit}:results/benchmark.json"], cwd=rr.ROOT,
                           capture_output=True, text=True, check=True)
    records, curves = recover(json.loads(shown.stdout), args.commit)
    for rec in records:
        rr.write_record(Path(args.records), rec)
    (Path(args.records) / rr.RECOVERED_CURVES).write_text(json.dumps(curves, indent=1) + "\n")
    print(f"{len(records)} run records and {len(curves['learning_curves'])} learning curves in {args.records}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
