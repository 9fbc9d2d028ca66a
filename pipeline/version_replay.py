"""The committed results' agents replayed on the latest env version, each on the episodes of its committed
figure: every tier's references (the oracle, the tier's best classical hunter, random; the benchmark's 200
held-out episodes) and every committed reference model (`models/`; the 200 episodes of its replay check),
next to their figures on the version they ran on, with whether the two agree.

Agreement: the difference lies within 1.96 sqrt(se_old^2 + se_new^2), each standard error read off its 95 %
bootstrap interval over episodes (as the reference models' replay check). The episodes are the same, so
this is conservative for a change in the physics alone.

``python -m pipeline.version_replay`` writes results/version_replay.json and .md (3-15 minutes on 2 cores
per tier: the bound and the classical hunter dominate); ``--tiers hard,leaves`` replays those tiers only,
keeping the other tiers' rows of an earlier run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from datetime import date
from pathlib import Path
from typing import Any

from envs.hunt.scenarios import LATEST_VERSION, SCENARIOS, TIER_OF, env_id, version_of

from .agent_specs import parse_agents
from .atomic import write_text_atomic
from .evaluation import evaluate_agent
from .reference_models import agreement_half_width
from .scoring import score_cis, tier_score

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "benchmark.json"


def _replay(agent: str, spec_text: str, old_env: str, episodes: int, seed: int, world: dict[str, Any],
            old: float, old_ci: list[float]) -> dict[str, Any]:
    tier = TIER_OF[old_env]
    new_env = env_id(tier, LATEST_VERSION)
    (spec,) = parse_agents(spec_text)
    t = time.perf_counter()
    row = evaluate_agent(spec, new_env, episodes, seed, world or None)
    new, _ = tier_score(row, new_env, world)
    new_ci, _ = score_cis(row, new_env, world)
    half = agreement_half_width(old_ci, new_ci)
    agree = bool(abs(new - old) <= half)
    return {"tier": tier, "agent": agent, "spec": spec_text, "episodes": episodes, "eval_seed": seed,
            "world_kwargs": world, "old_env": old_env, "old_version": version_of(old_env), "old_score": old,
            "old_ci95": old_ci, "new_env": new_env, "new_version": LATEST_VERSION, "new_score": new,
            "new_ci95": new_ci, "difference": new - old, "agreement_half_width": half, "agree": agree,
            "seconds": round(time.perf_counter() - t, 1)}


def replay(results: dict[str, Any], tiers: list[str]) -> list[dict[str, Any]]:
    """Every reference row at its tier's default world and every replay-checked reference model of ``tiers``,
    played on the latest version."""
    out = []
    for r in results["rows"]:
        if r["kind"] != "reference" or r["world_kwargs"] or TIER_OF[r["env"]] not in tiers:
            continue
        if version_of(r["env"]) == LATEST_VERSION:
            continue
        out.append(_replay(r["agent"], r["agent_spec"], r["env"], r["episodes"], r["eval_seed"], {},
                           r["score_value"], r["score_ci95"]))
        print(_line(out[-1]), flush=True)
    worlds = {r["reference_model"]: r.get("world_kwargs") or {} for r in results["rows"] if r.get("reference_model")}
    for c in results.get("reference_checks", []):
        if TIER_OF[c["env"]] not in tiers or version_of(c["env"]) == LATEST_VERSION:
            continue
        algo = Path(c["model"]).name.split("-")[0]
        out.append(_replay(Path(c["model"]).stem, f"{algo}={ROOT / c['model']}", c["env"], c["episodes"], c["seed"],
                           worlds.get(c["model"], {}), c["score"], c["score_ci95"]))
        print(_line(out[-1]), flush=True)
    return out


def _line(r: dict[str, Any]) -> str:
    return (f"{r['tier']:9s} {r['agent']:22s} v{r['old_version']} {r['old_score']:.3f} -> v{r['new_version']} "
            f"{r['new_score']:.3f} ({r['difference']:+.3f}, {'agree' if r['agree'] else 'DIFFER'}; {r['seconds']} s)")


def markdown(report: dict[str, Any]) -> str:
    rows = report["rows"]
    lines = [f"# Committed agents replayed on v{LATEST_VERSION}", "",
             f"Made by `python -m pipeline.version_replay` ({report['date']}, {report['machine']}). Each agent on "
             "the episodes of its committed figure: the references on the benchmark's held-out episodes, the "
             "reference models on those of their replay check. Agree: the difference within 1.96 "
             "sqrt(se_old² + se_new²). Score: the normalized score's numerator, the capture rate (the value "
             "rate on forage).", "",
             "| tier | agent | episodes (first seed) | old | new | difference | agree |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['tier']} | {r['agent']} | {r['episodes']} ({r['eval_seed']}) | v{r['old_version']} "
                     f"{r['old_score']:.3f} [{r['old_ci95'][0]:.3f}, {r['old_ci95'][1]:.3f}] | v{r['new_version']} "
                     f"{r['new_score']:.3f} [{r['new_ci95'][0]:.3f}, {r['new_ci95'][1]:.3f}] | "
                     f"{r['difference']:+.3f} | {'yes' if r['agree'] else '**no**'} |")
    n = sum(r["agree"] for r in rows)
    lines += ["", f"{n} of {len(rows)} agree."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    import platform

    import numba

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tiers", default=",".join(SCENARIOS), help="comma-separated tiers (default: every tier)")
    ap.add_argument("--out", default=str(ROOT / "results"), help="folder for version_replay.json and .md")
    args = ap.parse_args(argv)
    tiers = [t.strip() for t in args.tiers.split(",") if t.strip()]
    bad = [t for t in tiers if t not in SCENARIOS]
    if bad or not tiers:
        print(f"version_replay: error: --tiers: unknown tier {bad[0] if bad else ''!r}; choose from "
              f"{sorted(SCENARIOS)}", file=sys.stderr)
        return 2
    out = Path(args.out)
    rows = replay(json.loads(RESULTS.read_text()), tiers)
    earlier = out / "version_replay.json"
    if earlier.is_file():  # the tiers not replayed this time keep their rows
        kept = [r for r in json.loads(earlier.read_text())["rows"] if r["tier"] not in tiers]
        rows = sorted(kept + rows, key=lambda r: (list(SCENARIOS).index(r["tier"]), r["agent"]))
    report = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
              f"cores", "rows": rows}
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "version_replay.json", json.dumps(report, indent=1) + "\n")
    write_text_atomic(out / "version_replay.md", markdown(report))
    print(f"version_replay: {sum(r['agree'] for r in rows)} of {len(rows)} agree; wrote {out / 'version_replay.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
