"""The benchmark's headline table, made from ``results/benchmark.json`` alone, so the README, docs/benchmark.md
and results/ cannot disagree.

``python -m pipeline.headline`` rewrites the block between `START` and `END` in README.md and
docs/benchmark.md (``--check``: exit 1 where a block differs, as the tests check). One row per tier, at each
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
import sys
from pathlib import Path
from typing import Any

from envs.hunt.scenarios import DEFAULT_SEVERITY, LADDER, SCENARIOS

from .hyperparams import TIER_OF
from .sweep_spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "benchmark.json"
TARGETS = (ROOT / "README.md", ROOT / "docs" / "benchmark.md")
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


def _zero_shot(results: dict[str, Any], tier: str, algo: str) -> float | None:
    for c in results.get("robustness", []):
        if c["tier"] == tier and c["agent"] == algo and c["trained"].endswith("(zero-shot)"):
            if DEFAULT_SEVERITY in c["severities"]:
                return c["iqm"][c["severities"].index(DEFAULT_SEVERITY)]
    return None


def _learned_cell(row: dict[str, Any] | None, planned: int) -> tuple[str, float | None]:
    if row is None:
        return ("not yet" if planned else "-"), None
    value, ci = _norm(row)
    n = len(row["seeds"])
    seeds = f"{n} seed{'s' if n != 1 else ''}" + (f" of {planned}" if planned > n else "")
    budget = f"{_steps(row['env_steps'])} steps in {row['wall_clock_s'] / 60:.0f} min"
    interval = "" if ci is None or ci[0] is None else f" [{ci[0]:.3f}, {ci[1]:.3f}]"
    return f"{{v}}{interval}, {seeds}, {budget}", value


def headline_rows(results: dict[str, Any], planned: dict[tuple[str, str, str], int]) -> list[list[str]]:
    """The table's cells, one list per tier: tier, oracle, best classical, PPO, PPO zero-shot, SAC."""
    rows = [r for r in results["rows"] if _at_default(r)]
    table = []
    for tier in TIERS:
        env_id = SCENARIOS[tier]["id"]
        mine = [r for r in rows if r["env"] == env_id]
        ref = {r["agent"]: r for r in mine if r["kind"] == "reference"}
        label = tier
        if tier == "forage":
            label += " (value)"
        elif tier in LADDER and SCENARIOS[tier]["base"] != "hard":
            label += f" (on {SCENARIOS[tier]['base']})"
        if "oracle" in ref and ref["oracle"].get("normalized_score") is None:
            label += "; no bound: capture rate"
        cells: list[tuple[str, float | None]] = []
        if "classical" in ref:
            spec = ref["classical"]["agent_spec"]
            cells.append(("{v}" + f" (`{spec}`)", _norm(ref["classical"])[0]))
        else:
            cells.append(("not yet", None))
        for column in ("ppo", "zero-shot", "sac"):
            if column == "zero-shot":
                z = _zero_shot(results, tier, "ppo") if tier in LADDER else None
                cells.append(("-" if z is None else "{v}", z))
                continue
            algo, configuration = COLUMNS[column]
            learned = next((r for r in mine if r["kind"] == "learned" and r["algo"] == algo
                            and r["configuration"] == configuration), None)
            cells.append(_learned_cell(learned, planned.get((algo, configuration, env_id), 0)))
        values = [round(v, 3) for _, v in cells if v is not None]
        best = max(values) if len(values) > 1 and values.count(max(values)) == 1 else None
        shown = []
        for text, v in cells:
            if v is not None:
                figure = f"{v:.3f}"
                text = text.replace("{v}", f"**{figure}**" if round(v, 3) == best else figure)
            shown.append(text)
        oracle = f"{_norm(ref['oracle'])[0]:.3f}" if "oracle" in ref else "not yet"
        table.append([label, oracle, *shown])
    return table


def verdict_lines(results: dict[str, Any]) -> list[str]:
    """Per learned configuration: the tiers where it beats, ties or loses to the best classical hunter, and by
    how much of the ceiling (the report's verdicts)."""
    out = []
    by_agent: dict[str, dict[str, list[str]]] = {}
    for v in results.get("verdicts", []):
        text = v["verdict"]
        word = next((w for w in ("beats", "ties", "loses") if f" {w} " in text), None)
        if word is None:  # too few seeds for a verdict
            continue
        margin = text[text.rfind("(") + 1:text.rfind(" of the ceiling")]
        tier = TIER_OF[v["env"]]
        by_agent.setdefault(v["agent"], {}).setdefault(word, []).append(f"{tier} ({margin})")
    for agent, words in by_agent.items():
        phrase = {"beats": "beats it on", "ties": "ties it on", "loses": "loses to it on"}
        parts = [f"{phrase[w]} {', '.join(words[w])}" for w in phrase if w in words]
        out.append(f"- {agent} against the best classical hunter, by the share of the ceiling: {'; '.join(parts)}.")
    return out


def headline_block(results: dict[str, Any], planned: dict[tuple[str, str, str], int] | None = None) -> str:
    planned = planned_seeds() if planned is None else planned
    header = ["tier", "oracle", "best classical", "PPO trained on the tier", "PPO trained on its base, zero-shot",
              "SAC"]
    lines = [START, "", "| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in headline_rows(results, planned)]
    lines += ["", *verdict_lines(results)]
    steps, hours = results.get("total_env_steps"), results.get("total_wall_clock_s")
    if steps is not None and hours is not None:
        lines += [f"- Compute so far: {steps / 1e6:.0f}M env steps and {hours / 3600:.1f} h of training wall-clock, "
                  f"summed over {len(results['runs'])} runs."]
    lines += ["", END]
    return "\n".join(lines)


def replace_block(text: str, block: str, where: str) -> str:
    if text.count(START) != 1 or text.count(END) != 1 or text.index(START) > text.index(END):
        raise ValueError(f"{where}: needs one headline block ({START!r} ... {END!r})")
    return text[:text.index(START)] + block + text[text.index(END) + len(END):]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 where a block differs from results/ (no writing)")
    args = ap.parse_args(argv)
    block = headline_block(json.loads(RESULTS.read_text()))
    stale = []
    for path in TARGETS:
        text = path.read_text()
        try:
            new = replace_block(text, block, str(path.relative_to(ROOT)))
        except ValueError as exc:
            print(f"headline: {exc}", file=sys.stderr)
            return 2
        if new != text:
            stale.append(path.relative_to(ROOT))
            if not args.check:
                path.write_text(new)
    if args.check and stale:
        print(f"headline: {', '.join(map(str, stale))} differ from results/benchmark.json; run python -m "
              "pipeline.headline", file=sys.stderr)
        return 1
    print(f"headline: {'checked' if args.check else 'wrote'} {', '.join(str(p.relative_to(ROOT)) for p in TARGETS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
