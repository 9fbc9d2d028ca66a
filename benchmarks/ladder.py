"""The assumption ladder's table: each ladder tier at severities 0, 0.5 and 1, its reachability bound and the
servo, the oracle and random, on held-out episodes (docs/env.md, "Ladder results").

Each agent plays the first episode of N native vector envs seeded seed, seed+1, ... (like `evaluate.py`: the
same episodes for every agent). The bound (`envs.world.ceiling`) flies each episode's insects on that episode's
own flight draws (`HuntBatch.flight_noise`), so it holds on erratic flight too. Prints one markdown row per tier,
severity and agent: capture rate with its 95 % bootstrap interval, the bound, the normalized capture rate
(capture rate / bound, paired 95 % interval), the success rate, and the same for the value caught (the
forage tier's prey kinds; equal to the capture figures where every insect is worth 1).

Run: .venv/bin/python benchmarks/ladder.py [--episodes 100] [--seed 10000] [--tiers erratic]
[--severities 0,0.5,1] [--agents servo,oracle,random] (``classical``: each tier's strongest classical hunter,
`pipeline.agent_specs.BEST_CLASSICAL`)
"""

from __future__ import annotations

import argparse
import time

import envs  # noqa: F401  (registers the ids)
from envs.hunt.scenarios import LADDER, SCENARIOS, TIER_OF
from pipeline.agent_specs import BEST_CLASSICAL, parse_agents
from pipeline.evaluation import evaluate_agent


def play(agent_name: str, env_id: str, severity: float, episodes: int, seed: int, **overrides) -> dict:
    """`pipeline.evaluation.evaluate_agent`'s row for one agent at one severity (``classical``: the tier's
    strongest classical hunter, chosen on training seeds)."""
    if agent_name == "classical":
        agent_name = BEST_CLASSICAL[TIER_OF[env_id]]
    (spec,) = parse_agents(agent_name)  # servo:ORDER+TRACKER+DELAY+SEARCH+TRIANGULATION, oracle:ORDER
    return evaluate_agent(spec, env_id, episodes, seed, {"severity": severity, **overrides})


def _f(x: float | None, fmt: str = ".3f") -> str:
    return "n/a" if x is None else format(x, fmt)


def _first(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"  # nothing caught


def _ci(pair: list) -> str:
    return "n/a" if pair[0] is None else f"[{pair[0]:.3f}, {pair[1]:.3f}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=10000)
    ap.add_argument("--tiers", default=",".join(LADDER))
    ap.add_argument("--severities", default="0,0.5,1")
    ap.add_argument("--agents", default="servo,oracle,random")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="NAME=VALUE", help="overrides (exploration)")
    args = ap.parse_args()
    from pipeline.hyperparams import parse_pairs

    overrides = parse_pairs(args.env_kwargs, "--env-kwargs", "name")
    if "severity" in overrides:
        ap.error("--env-kwargs: severity is the table's own loop; use --severities")
    print(f"{args.episodes} episodes, seeds {args.seed}-{args.seed + args.episodes - 1}, overrides {overrides}")
    print("| tier | severity | agent | capture rate | 95% CI | bound | normalized | 95% CI | success | 1st catch (s) | "
          "value rate | 95% CI | value bound | normalized value | 95% CI | specks taken |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for tier in args.tiers.split(","):
        env_id = SCENARIOS[tier]["id"]
        for severity in (float(s) for s in args.severities.split(",")):
            for name in args.agents.split(","):
                t = time.perf_counter()
                r = play(name, env_id, severity, args.episodes, args.seed, **overrides)
                took = time.perf_counter() - t
                if r["bound_refusal"]:
                    print(f"<!-- no bound: {r['bound_refusal']} -->")
                shown = f"classical: {BEST_CLASSICAL[tier]}" if name == "classical" else name
                print(f"| {tier} | {severity:g} | {shown} | {r['capture_rate']:.3f} | {_ci(r['capture_rate_ci95'])} | "
                      f"{_f(r['reachability_bound'])} | {_f(r['normalized_capture_rate'])} | "
                      f"{_ci(r['normalized_capture_rate_ci95'])} | {r['success_rate']:.2f} | "
                      f"{_first(r['mean_time_to_first_capture_s'])} | {r['value_rate']:.3f} | "
                      f"{_ci(r['value_rate_ci95'])} | {_f(r['value_bound'])} | {_f(r['normalized_value_rate'])} | "
                      f"{_ci(r['normalized_value_rate_ci95'])} | {r['mean_debris_taken']:.2f} | "
                      f"<!-- {took:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
