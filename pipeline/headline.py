"""The benchmark's headline table, made from ``results/benchmark.json`` alone, so the README, docs/benchmark.md
and results/ cannot disagree.

``python -m pipeline.headline`` rewrites the block between `START` and `END` in README.md and
docs/benchmark.md, and README's tier table and speed line (`pipeline.landing`); ``--check``: exit 1 where a
block differs, as the tests check. One row per tier, at each
ladder tier's default severity: the oracle, the tier's best classical hunter, PPO trained on the tier (the
features observation: configuration ``ppo`` of the benchmark's grids), the same policy trained on the tier's
base and played zero-shot (the robustness curves' point at the default severity), and SAC. Learned cells hold
the IQM over training seeds with its 95 % stratified bootstrap interval, the seeds so far against the grid's
count, and the budget per run (env steps, mean wall-clock on 2 cores). The best non-oracle figure of a row is
bold (none where two tie or it stands alone).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from envs.hunt import HuntConfig
from envs.hunt.scenarios import (
    DEFAULT_SEVERITY,
    LADDER,
    LATEST_VERSION,
    SCENARIOS,
    TIER_OF,
    VERSIONS,
    env_id,
    version_of,
)

from . import landing
from .agent_specs import BEST_CLASSICAL
from .atomic import recover
from .bounds import bound_refusal
from .formatting import interval
from .sweep_spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "benchmark.json"
README = ROOT / "README.md"
BENCHMARK_DOC = ROOT / "docs" / "benchmark.md"
TARGETS = (README, BENCHMARK_DOC)
PERFORMANCE = ROOT / "results" / "performance.json"
SWEEPS = ROOT / "configs" / "sweeps"
START = "<!-- headline: made by `python -m pipeline.headline` from results/benchmark.json; do not edit -->"
END = "<!-- /headline -->"
TIERS = ("easy", "standard", "hard", *LADDER)
COLUMNS = {"ppo": ("ppo", "ppo"), "sac": ("sac", "sac")}  # headline column: (algo, configuration)


def planned_seeds(sweeps_dir: Path = SWEEPS) -> dict[tuple[str, str, str], int]:
    """(algo, configuration, env id) -> the training seeds the benchmark's grids give it
    (configs/sweeps/benchmark-*.yaml)."""
    counts: dict[tuple[str, str, str], int] = {}
    for path in sorted(Path(sweeps_dir).glob("benchmark-*.yaml")):
        for t in load_sweep(path).trials:
            key = (t.algo, t.configuration, t.env)
            counts[key] = counts.get(key, 0) + 1
    return counts


def _at_default(row: dict[str, Any]) -> bool:
    return row["severity"] in (None, DEFAULT_SEVERITY) and not row.get("world_kwargs")


def _steps(n: int) -> str:
    return f"{n / 1e6:g}M" if n >= 1_000_000 else f"{n / 1e3:g}k"


def _norm(row: dict[str, Any]) -> tuple[float, list[float] | None]:
    """A row's headline figure: the normalized score where the tier has a bound, else the score."""
    if row.get("normalized_score") is not None:
        return row["normalized_score"], row.get("normalized_score_ci95")
    return row["score_value"], row.get("score_ci95")


def _curve_at_default(results: dict[str, Any], tier: str, agent: str, zero_shot: bool = False) -> float | None:
    """A robustness curve's IQM at the default severity: a reference's (``trained`` "-") or, ``zero_shot``,
    the policy trained on the tier's base."""
    for c in results.get("robustness", []):
        if c["tier"] != tier or c["agent"] != agent or DEFAULT_SEVERITY not in c["severities"]:
            continue
        if (c["trained"].endswith("(zero-shot)") if zero_shot else c["trained"] == "-"):
            return c["iqm"][c["severities"].index(DEFAULT_SEVERITY)]
    return None


def _bounded(tier: str) -> bool:
    """Whether the tier at its default severity has a reachability bound (evading insects have none)."""
    # `bound_refusal` reads an env's `config`: the tier's own, no env built
    return bound_refusal(SimpleNamespace(config=HuntConfig.from_kwargs(tier))) is None


def _learned_cell(row: dict[str, Any] | None, planned: int) -> tuple[str, float | None]:
    if row is None:
        return ("not yet" if planned else "-"), None
    value, ci = _norm(row)
    n = len(row["seeds"])
    seeds = f"{n} seed{'s' if n != 1 else ''}" + (f" of {planned}" if planned > n else "")
    budget = f"{_steps(row['env_steps'])} steps in {row['wall_clock_s'] / 60:.0f} min"
    shown = "" if ci is None or ci[0] is None else f" {interval(ci)}"
    return f"{{v}}{shown}, {seeds}, {budget}", value


def _learned_row(rows: list[dict[str, Any]], env_id: str, algo: str, configuration: str) -> dict[str, Any] | None:
    found = [r for r in rows if r["kind"] == "learned" and r["env"] == env_id and r["algo"] == algo
             and r["configuration"] == configuration]
    if len(found) > 1:
        raise ValueError(f"{env_id}: {len(found)} learned rows of configuration {configuration!r} (from sweeps "
                         f"{sorted(r.get('sweep', '?') for r in found)}); the headline needs one")
    return found[0] if found else None


def shown_version(env_ids: list[str], tier: str) -> int:
    """The env version a tier's headline row shows: the newest of the tier's ids among ``env_ids`` (those
    with results; the latest where there is none), so no figure of an older version is shown as a newer
    one's."""
    have = {version_of(e) for e in env_ids if e in {env_id(tier, v) for v in VERSIONS}}
    return max(have, default=LATEST_VERSION)


def headline_rows(results: dict[str, Any], planned: dict[tuple[str, str, str], int]) -> list[list[str]]:
    """The table's cells, one list per tier: tier, oracle, best classical, PPO, PPO zero-shot, SAC, from the
    tier's newest env version with results (`shown_version`; an older one is named in the tier's label). A
    tier without a row of its own (no run trained on it yet) takes the oracle and the classical hunter from
    the robustness curves, marked with a dagger (their episodes, `robustness_episodes`). A learned column with no
    run on the row's version shows its newest older version's figure, marked "(v1)", never bold."""
    rows = [r for r in results["rows"] if _at_default(r)]
    table = []
    for tier in TIERS:
        version = shown_version([r["env"] for r in rows], tier)
        id_ = env_id(tier, version)
        ref = {r["agent"]: r for r in rows if r["env"] == id_ and r["kind"] == "reference"}
        notes = []
        if tier == "forage":
            notes.append("value")
        elif tier in LADDER and SCENARIOS[tier]["base"] != "hard":
            notes.append(f"on {SCENARIOS[tier]['base']}")
        if version < LATEST_VERSION:
            notes.append(f"v{version}")
        label = tier + (f" ({', '.join(notes)})" if notes else "")
        if not _bounded(tier):
            label += "; no bound: capture rate"
        refs: dict[str, tuple[str, float | None]] = {}
        for name in ("oracle", "classical"):
            if name in ref:
                spec = ref[name]["agent_spec"]
                refs[name] = ("{v}", _norm(ref[name])[0])
            else:
                v = _curve_at_default(results, tier, name)
                spec = BEST_CLASSICAL.get(tier, "servo")
                refs[name] = ("not yet", None) if v is None else ("{v}†", v)
            if name == "classical" and refs[name][1] is not None:
                refs[name] = (refs[name][0] + f" (`{spec}`)", refs[name][1])
        cells = [refs["classical"]]
        for column in ("ppo", "zero-shot", "sac"):
            if column == "zero-shot":
                z = _curve_at_default(results, tier, "ppo", zero_shot=True) if tier in LADDER else None
                cells.append(("-" if z is None else "{v}", z))
                continue
            algo, configuration = COLUMNS[column]
            learned = _learned_row(rows, id_, algo, configuration)
            cell = _learned_cell(learned, planned.get((algo, configuration, id_), 0))
            older = [] if learned is not None else [
                (v, r) for v in range(version - 1, 0, -1)
                if (r := _learned_row(rows, env_id(tier, v), algo, configuration)) is not None]
            if older:  # no run on this version yet: the newest older version's, marked, and never the best
                v, row = older[0]
                text, fig = _learned_cell(row, 0)
                cell = (text.replace("{v}", f"{fig:.3f}") + f" (v{v})", None)
            cells.append(cell)
        values = [round(v, 3) for _, v in cells if v is not None]
        best = max(values) if len(values) > 1 and values.count(max(values)) == 1 else None
        shown = []
        for i, (text, v) in enumerate([refs["oracle"], *cells]):
            if v is not None:  # the oracle (i = 0) is the ceiling's reference, never the row's best
                figure = f"{v:.3f}"
                text = text.replace("{v}", f"**{figure}**" if i > 0 and round(v, 3) == best else figure)
            shown.append(text)
        table.append([label, *shown])
    return table


MARGIN = re.compile(r"\(([+-]\d+\.\d+) of the (ceiling|score)")


def verdict_lines(results: dict[str, Any]) -> list[str]:
    """Per learned configuration: the tiers (each at its default severity, in its own world) where it beats,
    ties or loses to the best classical hunter, and by how much of the ceiling (of the score where a tier
    has no bound): the report's verdicts."""
    out = []
    by_agent: dict[str, dict[str, list[str]]] = {}
    shown = [r["env"] for r in results["rows"] if _at_default(r)] + [v["env"] for v in results.get("verdicts", [])]
    for v in results.get("verdicts", []):
        if v["severity"] not in (None, DEFAULT_SEVERITY) or v.get("world_kwargs", {}).keys() - {"severity"}:
            continue
        if version_of(v["env"]) != shown_version(shown, TIER_OF[v["env"]]):  # the table's version only
            continue
        text = v["verdict"]
        word = next((w for w in ("beats", "ties", "loses") if f" {w} " in text), None)
        margin = MARGIN.search(text)
        if word is None or margin is None:  # too few seeds for a verdict
            continue
        figure = margin.group(1) + ("" if margin.group(2) == "ceiling" else " of the score")
        by_agent.setdefault(v["agent"], {}).setdefault(word, []).append(f"{TIER_OF[v['env']]} ({figure})")
    phrase = {"beats": "beats it on", "ties": "ties it on", "loses": "loses to it on"}
    for agent, words in by_agent.items():
        parts = [f"{phrase[w]} {', '.join(words[w])}" for w in phrase if w in words]
        out.append(f"- {agent} against the best classical hunter, by the share of the ceiling: {'; '.join(parts)}.")
    return out


def headline_block(results: dict[str, Any], planned: dict[tuple[str, str, str], int] | None = None,
                   verdicts: bool = True) -> str:
    """The table, its notes and (``verdicts``) each learned configuration's verdicts and the compute spent."""
    planned = planned_seeds() if planned is None else planned
    header = ["tier", "oracle", "best classical", "PPO trained on the tier", "PPO trained on its base, zero-shot",
              "SAC"]
    lines = [START, "", "| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    table = headline_rows(results, planned)
    lines += ["| " + " | ".join(r) + " |" for r in table]
    lines += [""]
    if any("†" in cell for row in table for cell in row):
        lines += [f"- †: no run trained on the tier yet, so from the robustness curves "
                  f"({results.get('robustness_episodes')} episodes per point)."]
    shown = [r["env"] for r in results["rows"] if _at_default(r)]
    older = {shown_version(shown, t) for t in TIERS} - {LATEST_VERSION}
    older |= {int(m.group(1)) for row in table for cell in row[1:] for m in [re.search(r"\(v(\d+)\)$", cell)] if m}
    for v in sorted(older):
        lines += [f"- (v{v}): from the `-v{v}` id, v{LATEST_VERSION}'s not yet run: a whole tier (in its label) or "
                  "one learner's cell (at its end, never bold)."]
    if verdicts:
        lines += verdict_lines(results)
    steps, hours = results.get("total_env_steps"), results.get("total_wall_clock_s")
    if verdicts and steps is not None and hours is not None:
        lines += [f"- Compute so far: {steps / 1e6:.0f}M env steps and {hours / 3600:.1f} h of training wall-clock, "
                  f"summed over {len(results['runs'])} runs."]
    lines += ["", END]
    return "\n".join(lines)


def replace_block(text: str, block: str, where: str, start: str = START, end: str = END) -> str:
    """``text`` with its one block from ``start`` to ``end`` replaced by ``block``."""
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        kind = start.removeprefix("<!-- ").split(":")[0]
        raise ValueError(f"{where}: needs one {kind} block ({start!r} ... {end!r})")
    return text[:text.index(start)] + block + text[text.index(end) + len(end):]


def blocks() -> list[tuple[str, str, str, tuple[Path, ...]]]:
    """Every generated block: (start, end, text, the files that carry it)."""
    results = json.loads(RESULTS.read_text())
    return [(START, END, headline_block(results, verdicts=False), (README,)),  # the landing page: the table
            (START, END, headline_block(results), (BENCHMARK_DOC,)),
            (landing.TIERS_START, landing.TIERS_END, landing.tiers_block(), (README,)),
            (landing.SPEED_START, landing.SPEED_END, landing.speed_block(json.loads(PERFORMANCE.read_text())),
             (README,))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 where a block differs from results/ (no writing)")
    args = ap.parse_args(argv)
    recover(RESULTS.parent)  # a killed writer's results: the old set or the new one, not a mix
    old = {path: path.read_text() for path in TARGETS}
    new = dict(old)
    for start, end, block, paths in blocks():
        for path in paths:
            try:
                new[path] = replace_block(new[path], block, str(path.relative_to(ROOT)), start, end)
            except ValueError as exc:  # before any file is written
                print(f"headline: {exc}", file=sys.stderr)
                return 2
    stale = [path for path in TARGETS if new[path] != old[path]]
    if args.check:
        if stale:
            print(f"headline: {', '.join(str(p.relative_to(ROOT)) for p in stale)} differ from "
                  "results/benchmark.json; run python -m pipeline.headline", file=sys.stderr)
            return 1
    else:
        for path in stale:
            path.write_text(new[path])
    print(f"headline: {'checked' if args.check else 'wrote'} {', '.join(str(p.relative_to(ROOT)) for p in TARGETS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
