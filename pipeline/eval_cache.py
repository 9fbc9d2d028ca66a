"""A cache of evaluation rows, so that regenerating the benchmark's results evaluates only what is new.

`evaluate.py --benchmark` evaluates every finished run, the references and (``--robustness``) every point
of the robustness curves: hours once the grids are full, nearly all of it the same as last time. An
evaluation is deterministic given what it plays and the code that plays and scores it, so its row is stored
under a key of all of that:

* the agent: its kind, name and options; a model by the sha256 of its files (the zip, its VecNormalize
  statistics and its run config: `agents.policy.PolicyAgent.load` reads these three);
* the code: the sha256 of every source file of ``envs/`` and ``agents/``, of the evaluation, its agents,
  its bounds and its statistics (``pipeline/evaluation.py``, ``agent_specs.py``, ``bounds.py``, ``stats.py``)
  and of the agents' gain files (``configs/servo.yaml``, ``configs/oracle.yaml``), and the versions of numpy,
  numba, torch, stable-baselines3 and gymnasium, and `ROW_VERSION` (the row's fields). Any edit there evaluates anew:
  the cache saves the work between regenerations of unchanged code (as a grid fills), never at the price of
  a stale row;
* the env id and its effective keywords (the model's own merged with the evaluation's, a ladder tier's default
  severity filled in, numbers as floats: the same world gives one key), the episode count and the first seed.

One JSON file per row, named by the key's sha256, under the cache dir (``runs/eval_cache`` by default,
outside git), for `evaluate.py --benchmark` and ``--agents`` alike (`make run` evaluates only its new model
the second time). ``--no-eval-cache`` evaluates everything anew.
"""

from __future__ import annotations

import hashlib
import json
from importlib import metadata
from pathlib import Path
from typing import Any

from agents.policy import PolicyAgent
from envs.hunt.scenarios import DEFAULT_SEVERITY, LADDER, TIER_OF

from .agent_specs import AgentSpec
from .atomic import write_text_atomic
from .evaluation import evaluate_agent

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DIR = ROOT / "runs" / "eval_cache"
ROW_VERSION = 2  # bump when evaluate_agent's row gains or changes a field
PACKAGES = ("numpy", "numba", "torch", "stable_baselines3", "gymnasium")


def code_sources() -> list[Path]:
    """Every file whose content an evaluation's row depends on (module doc)."""
    return [*sorted((ROOT / "envs").rglob("*.py")), *sorted((ROOT / "agents").glob("*.py")),
            ROOT / "pipeline" / "evaluation.py", ROOT / "pipeline" / "agent_specs.py", ROOT / "pipeline" / "bounds.py",
            ROOT / "pipeline" / "stats.py",
            ROOT / "configs" / "servo.yaml", ROOT / "configs" / "oracle.yaml"]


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
    """What an agent's actions depend on beyond the code: its model's files (a built-in agent: its name)."""
    ident: dict[str, Any] = {"kind": spec.kind, "options": spec.options}
    if spec.path is not None:
        files = [Path(spec.path), PolicyAgent.beside(Path(spec.path), "vecnormalize.pkl"),
                 PolicyAgent.beside(Path(spec.path), "config.yaml")]
        ident["files"] = [_file_digest(f) for f in files]
    else:
        ident["name"] = spec.name
    return ident


def code_identity() -> dict[str, Any]:
    """The code and packages an evaluation runs on (module doc)."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name.replace("_", "-"))
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"row_version": ROW_VERSION, "packages": versions, "files": files_digest()}


def files_digest(commit: str | None = None) -> str:
    """One sha256 over `code_sources` (each by its path in the repository and the sha256 of its bytes): of the
    working tree, or of a git ``commit``'s versions of the same files (what a recovered run record was
    evaluated on)."""
    import subprocess

    files = hashlib.sha256()
    for f in code_sources():
        name = f.relative_to(ROOT) if f.is_relative_to(ROOT) else f  # (a clone elsewhere keeps its keys)
        if commit is None:
            digest = _file_digest(f)
        else:
            shown = subprocess.run(["git", "show", f"{commit}:{Path(name).as_posix()}"], cwd=ROOT,
                                   capture_output=True)
            digest = hashlib.sha256(shown.stdout).hexdigest() if shown.returncode == 0 else "absent"
        files.update(f"{name}:{digest}\n".encode())
    return files.hexdigest()


def effective_kwargs(spec: AgentSpec, env_id: str, env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env keywords an evaluation plays with (evaluate_agent's merge), a ladder tier's default severity
    filled in and numbers as floats, so that one world has one key."""
    kwargs = {**spec.env_kwargs, **(env_kwargs or {})}
    if TIER_OF.get(env_id) in LADDER:
        kwargs.setdefault("severity", DEFAULT_SEVERITY)
    return {k: float(v) if isinstance(v, int | float) and not isinstance(v, bool) else v for k, v in kwargs.items()}


def cache_key(spec: AgentSpec, env_id: str, episodes: int, seed: int, env_kwargs: dict[str, Any] | None) -> str:
    text = json.dumps({"agent": agent_identity(spec), "code": code_identity(), "env": env_id,
                       "episodes": int(episodes), "seed": int(seed),
                       "env_kwargs": effective_kwargs(spec, env_id, env_kwargs)}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def evaluate_cached(spec: AgentSpec, env_id: str, episodes: int, seed: int,
                    env_kwargs: dict[str, Any] | None = None, cache_dir: Path | None = DEFAULT_DIR,
                    progress: bool = False) -> dict[str, Any]:
    """`pipeline.evaluation.evaluate_agent`'s row, from the cache when it holds this evaluation (then with
    this spec's name and model path), else evaluated and stored. ``cache_dir`` None: no cache."""
    if cache_dir is None:
        return evaluate_agent(spec, env_id, episodes, seed, env_kwargs, progress)
    path = Path(cache_dir) / f"{cache_key(spec, env_id, episodes, seed, env_kwargs)}.json"
    if path.is_file():
        try:
            row = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):  # unreadable or cut short: evaluate again
            row = None
        if isinstance(row, dict) and row.get("env") == env_id and row.get("episodes") == episodes:
            return {**row, "agent": spec.name, "model": None if spec.path is None else str(spec.path)}
    row = evaluate_agent(spec, env_id, episodes, seed, env_kwargs, progress)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(row))  # whole or not at all, one temporary file per writer
    return row
