"""Which hunters an evaluation can play, named on the command line: the built-in servo (with its classical
variants as options: ``servo:earliest_exit+imm``), random and the oracle, and learned models (``ppo=PATH``);
`BEST_CLASSICAL`, each tier's strongest classical hunter (chosen on training seeds, docs/servo.md); and
`make_agent`, the agent for a vector env."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import envs  # noqa: F401
from agents import OracleAgent, RandomAgent, VisualServoAgent
from agents.errors import ConfigError
from agents.planner import ORDERS
from agents.policy import ALGO_NAMES, model_algo, model_config
from agents.servo import DELAYS, SCREENS, SEARCHES, TARGET_ORDERS, TRACKERS, TRIANGULATIONS
from envs.hunt.scenarios import TIER_OF

ENV_IDS = set(TIER_OF)


BUILT_IN = ("servo", "random", "oracle")  # agents without a model file


# built-in agents with options (``servo:ORDER+TRACKER+DELAY+SEARCH+TRIANGULATION+SCREEN``, any of them alone,
# ``oracle:ORDER``): for each option, in the order a name lists them, its keyword, its name in messages and its
# choices
WITH_OPTIONS = {"servo": (("target_order", "servo target order", TARGET_ORDERS),
                          ("tracker", "servo tracker", TRACKERS),
                          ("delay", "servo delay handling", DELAYS),
                          ("search", "servo search", SEARCHES),
                          ("triangulation", "servo triangulation", TRIANGULATIONS),
                          ("screen", "servo screen", SCREENS)),
                "oracle": (("order", "oracle order", ORDERS),)}


TRAINING_ONLY_KWARGS = ("severity_levels",)  # env keywords of a run that its evaluation leaves out


# the strongest classical hunter of each tier: the servo variant that caught most on the tier's training seeds
# 0-99 at severity 1 (docs/servo.md, "The classical reference per tier"); the benchmark's classical reference,
# never the privileged oracle. The base tiers' is the servo itself (docs/servo.md, "Classical variants").
BEST_CLASSICAL = {
    "easy": "servo", "standard": "servo", "hard": "servo",
    "erratic": "servo:earliest_exit+imm", "evasive": "servo:earliest_exit+imm", "waves": "servo:earliest_exit+imm",
    "leaves": "servo", "latency": "servo:earliest_exit+imm+predict", "dusk": "servo:imm+sweep+exact",
    "canopy": "servo:imm+exact", "forage": "servo:imm", "current": "servo:predict",
    "debris": "servo:imm+exact+height",
}


def _parse_options(item: str, kind: str, text: str) -> tuple[str, dict[str, str]]:
    """``KIND:A+B`` -> (its name, with the options in `WITH_OPTIONS` order, and {keyword: choice}), or a
    ConfigError naming the option (or the options a token could have been)."""
    slots = WITH_OPTIONS[kind]
    options: dict[str, str] = {}
    for token in text.split("+"):
        slot = next((s for s in slots if token in s[2]), None)
        if slot is None:
            if len(slots) == 1:
                keyword, what, choices = slots[0]
                raise ConfigError(f"unknown {what} {token!r} in {item!r}; use one of {list(choices)}")
            allowed = "; ".join(f"{what} ({keyword}) one of {list(choices)}" for keyword, what, choices in slots)
            raise ConfigError(f"unknown {' or '.join(s[1] for s in slots)} {token!r} in {item!r}; give at most one "
                              f"of each, joined by '+': {allowed}")
        keyword, what, _ = slot
        if keyword in options:
            raise ConfigError(f"{what} given twice in {item!r} ({options[keyword]!r} and {token!r})")
        options[keyword] = token
    name = "+".join(options[s[0]] for s in slots if s[0] in options)
    return f"{kind}:{name}", options


@dataclass
class AgentSpec:
    name: str  # unique in a report: servo, random, ppo:ppo-standard, ppo:run-a/model
    kind: str  # servo, random, oracle, ppo, sac (for a model: the algorithm that wrote it)
    path: Path | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # a model's obs/action modes (its run config)
    options: dict[str, Any] = field(default_factory=dict)  # the agent's own: oracle:ORDER -> {"order": ORDER}


def parse_agents(text: str) -> list[AgentSpec]:
    """``servo,random,oracle,ppo=PATH,sac=PATH``: each agent once, each model under the algorithm that wrote
    it (read from its config or zip) and a name unique in the report (the run dir joins the file name when two
    models share one). ``oracle:ORDER`` is the oracle with another target order (agents.oracle.ORDERS),
    ``servo:ORDER`` the servo with another target choice from its own tracks (agents.servo.TARGET_ORDERS),
    ``servo:TRACKER`` with another tracker (agents.servo.TRACKERS: ``imm``), ``servo:DELAY`` with its eyes'
    latency handled (agents.servo.DELAYS: ``predict``), ``servo:SEARCH`` searching where it sees nothing
    (agents.servo.SEARCHES: ``sweep``), ``servo:TRIANGULATION`` triangulating through the exact refraction
    (agents.servo.TRIANGULATIONS: ``exact``), ``servo:SCREEN`` hunting only the tracks above the water
    (agents.servo.SCREENS: ``height``), or any of them joined by ``+`` (named in that order:
    ``servo:imm+earliest_exit`` is ``servo:earliest_exit+imm``)."""
    specs = []
    for item in [t.strip() for t in text.split(",") if t.strip()]:
        if item in BUILT_IN:
            specs.append(AgentSpec(item, item))
            continue
        kind, colon, rest = item.partition(":")
        if colon and kind in WITH_OPTIONS:
            name, options = _parse_options(item, kind, rest)
            specs.append(AgentSpec(name, kind, options=options))
            continue
        kind, sep, path = item.partition("=")
        if not sep or kind not in ALGO_NAMES:
            raise ConfigError(f"unknown agent {item!r}; use {', '.join(BUILT_IN)}, servo:ORDER[+TRACKER], "
                              f"oracle:ORDER or ALGO=PATH with ALGO one of {sorted(ALGO_NAMES)}")
        p = Path(path)
        cfg = model_config(p)
        algo = model_algo(p, cfg)
        if algo != kind:
            raise ConfigError(f"{item}: {p} is a {algo} model, not {kind} (write {algo}={p})")
        # the run's env keywords, less its training distribution over severities (an evaluation plays one)
        kwargs = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k not in TRAINING_ONLY_KWARGS}
        specs.append(AgentSpec(f"{kind}:{p.stem}", kind, p, kwargs))
    if not specs:
        raise ConfigError("no agents given")
    shared = {s.name for s in specs if s.path is not None and sum(t.name == s.name for t in specs) > 1}
    seen: dict[str, AgentSpec] = {}
    for spec in specs:
        if spec.name in shared:
            spec.name = f"{spec.kind}:{spec.path.resolve().parent.name}/{spec.path.stem}"
        if spec.name in seen:
            raise ConfigError(f"agent {spec.name} is given twice" + (
                f" ({spec.path})" if spec.path is not None else ""))
        seen[spec.name] = spec
    return specs


def make_agent(spec: AgentSpec, env: Any, seed: int, env_id: str = ""):
    if spec.kind == "servo":
        return VisualServoAgent.from_env(env, **spec.options)
    if spec.kind == "random":
        return RandomAgent(seed)
    if spec.kind == "oracle":
        return OracleAgent.from_env(env, **spec.options)
    from agents.policy import PolicyAgent  # torch only for a learned hunter

    agent = PolicyAgent.load(spec.path)
    if hasattr(env, "single_observation_space"):
        agent.check_spaces(env, f"{spec.name} ({spec.path})", env_id)
    return agent
