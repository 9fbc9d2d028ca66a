"""The README's generated blocks besides the headline: the tier table, made from the scenario definitions
(`envs.hunt.scenarios.SCENARIOS`), and the speed line, made from ``results/performance.json``
(`benchmarks/bench_env.py`). `pipeline.headline` writes and checks them with the headline.
"""

from __future__ import annotations

from typing import Any

from envs.hunt.scenarios import LADDER, LATEST_VERSION, SCENARIOS, env_id, version_of

TIERS_START = "<!-- tiers: made by `python -m pipeline.headline` from envs/hunt/scenarios.py; do not edit -->"
TIERS_END = "<!-- /tiers -->"
SPEED_START = "<!-- speed: made by `python -m pipeline.headline` from results/performance.json; do not edit -->"
SPEED_END = "<!-- /speed -->"


def _knobs(severity: dict[str, tuple]) -> str:
    return ", ".join(f"`{name}` {lo:g} → {hi:g}" for name, (lo, hi) in severity.items())


def tiers_block() -> str:
    """One row per tier: its latest id, its base tier, what it breaks and its severity knobs from 0 to 1."""
    lines = [TIERS_START, "", "| id | on the world of | what it breaks: how | `severity` 0 → 1 (default 1) |",
             "| --- | --- | --- | --- |"]
    for tier, spec in SCENARIOS.items():
        if tier in LADDER:
            breaks = spec["breaks"]
            breaks = f"assumption {breaks}" if breaks[0].isdigit() else breaks
            lines.append(f"| `{env_id(tier)}` | {spec['base']} | {breaks}: {spec['mechanism']} "
                         f"| {_knobs(spec['severity'])} |")
        else:
            lines.append(f"| `{env_id(tier)}` | - | {spec['summary']} | - |")
    lines += ["", TIERS_END]
    return "\n".join(lines)


def _span(values: list[float]) -> str:
    return f"{min(values):.2f}-{max(values):.2f}x"


def speed_block(perf: dict[str, Any]) -> str:
    """The latest version's speed against Reacher-v5 and MuJoCo, each range over every registered id."""
    ids = {k: v for k, v in perf["envs"]["ids"].items() if version_of(k) == LATEST_VERSION}
    if not ids:
        raise ValueError(f"results/performance.json has no v{LATEST_VERSION} id; run benchmarks/bench_env.py")
    single = [v["single_ratio"] for v in ids.values()]
    vector = [v["vector_ratio"] for v in ids.values()]
    mj = perf["mujoco"]
    t = perf["targets"]
    text = (f"Speed of the v{LATEST_VERSION} ids ({perf['date']}, {perf['machine']}, `benchmarks/bench_env.py`): "
            f"a single env steps at {_span(single)} Reacher-v5's rate (target {t['single']:g}x), the native "
            f"vector env of 1024 at {_span(vector)} a SyncVectorEnv of 16 Reacher-v5 (target {t['vector']:g}x, "
            f"met on {sum(v >= t['vector'] for v in vector)} of {len(vector)} tiers); the physics runs "
            f"{mj['ratio_batch']:.1f}x MuJoCo {mj['mujoco_version']} batched and {mj['ratio_single']:.1f}x one "
            f"state per call on the same chain at equal accuracy (target {t['mujoco']:g}x).")
    return "\n".join([SPEED_START, text, SPEED_END])
