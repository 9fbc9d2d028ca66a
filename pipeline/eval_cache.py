"""A cache of evaluation rows, so that regenerating the benchmark's results evaluates only what is new.

`evaluate.py --benchmark` evaluates every finished run, the references and (``--robustness``) every point
of the robustness curves: hours once the grids are full, nearly all of it the same as last time. An
evaluation is deterministic given what it plays (the agent, the env id, its keywords, the episodes and
their seed), so its row is stored under a key of exactly that:

* the agent: its kind, name and options; a model by the sha256 of its files (the zip, its VecNormalize
  statistics and its run config: `agents.policy.PolicyAgent.load` reads these three); a built-in agent (the
  servo's variants, the oracle, random) by the sha256 of its code and gains (``agents/*.py``,
  ``configs/servo.yaml``, ``configs/oracle.yaml``), so an edited controller evaluates anew;
* the env id (versioned: a change that alters a tier's results bumps it, the project's rule, and so misses
  the cache), the env keywords, the episode count and the first seed.

One JSON file per row, named by the key's sha256, under the cache dir (``runs/eval_cache`` by default,
outside git). ``--no-eval-cache`` evaluates everything anew.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from agents.policy import PolicyAgent

from .evaluation import AgentSpec, evaluate_agent

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DIR = ROOT / "runs" / "eval_cache"
BUILT_IN_SOURCES = (*sorted((ROOT / "agents").glob("*.py")), ROOT / "configs" / "servo.yaml",
                    ROOT / "configs" / "oracle.yaml")
_digests: dict[tuple[str, float, int], str] = {}


def _file_digest(path: Path) -> str:
    """sha256 of a file's bytes ("absent" for none), memoized by path, mtime and size."""
    if not path.is_file():
        return "absent"
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime, st.st_size)
    if key not in _digests:
        _digests[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return _digests[key]


def agent_identity(spec: AgentSpec) -> dict[str, Any]:
    """What an agent's actions depend on: its model's files, or a built-in agent's code and gains."""
    ident: dict[str, Any] = {"kind": spec.kind, "options": spec.options, "env_kwargs": spec.env_kwargs}
    if spec.path is not None:
        files = [Path(spec.path), PolicyAgent.beside(Path(spec.path), "vecnormalize.pkl"),
                 PolicyAgent.beside(Path(spec.path), "config.yaml")]
        ident["files"] = [_file_digest(f) for f in files]
    else:
        ident["name"] = spec.name
        ident["code"] = [_file_digest(f) for f in BUILT_IN_SOURCES]
    return ident


def cache_key(spec: AgentSpec, env_id: str, episodes: int, seed: int, env_kwargs: dict[str, Any] | None) -> str:
    text = json.dumps({"agent": agent_identity(spec), "env": env_id, "episodes": int(episodes), "seed": int(seed),
                       "env_kwargs": env_kwargs or {}}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def evaluate_cached(spec: AgentSpec, env_id: str, episodes: int, seed: int,
                    env_kwargs: dict[str, Any] | None = None, cache_dir: Path | None = DEFAULT_DIR) -> dict[str, Any]:
    """`pipeline.evaluation.evaluate_agent`'s row, from the cache when it holds this evaluation (then with
    this spec's name and model path), else evaluated and stored. ``cache_dir`` None: no cache."""
    if cache_dir is None:
        return evaluate_agent(spec, env_id, episodes, seed, env_kwargs)
    path = Path(cache_dir) / f"{cache_key(spec, env_id, episodes, seed, env_kwargs)}.json"
    if path.is_file():
        try:
            row = json.loads(path.read_text())
        except json.JSONDecodeError:  # a row cut short (the process killed while writing): evaluate again
            row = None
        if isinstance(row, dict):
            return {**row, "agent": spec.name, "model": None if spec.path is None else str(spec.path)}
    row = evaluate_agent(spec, env_id, episodes, seed, env_kwargs)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(row))
    tmp.replace(path)  # whole or not at all
    return row
