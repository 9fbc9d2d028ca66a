"""One training run: resolve its configuration and train it (the body of `train.py`, also a sweep trial).

A run directory holds: ``config.yaml`` (the resolved configuration, which `evaluate.py` reads back),
``model.zip`` + ``vecnormalize.pkl`` (final), ``best/best_model.zip`` (evaluation callback on held-out
seeds), ``checkpoints/`` (model, VecNormalize statistics and, for SAC, the replay buffer), and ``tb/``
(TensorBoard), ``attempts.jsonl`` (every start, resume and end of training). Ctrl-C or SIGTERM saves a
checkpoint first; resuming continues the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import socket
import sys
import threading
import time
import zipfile
from pathlib import Path
from typing import Any

from agents.policy import ALGO_NAMES, OFF_POLICY

# relative to the project root, where the CLIs run; a sweep passes absolute paths to its workers
DEFAULT_CONFIG = {name: f"configs/{name}.yaml" for name in ALGO_NAMES}  # one YAML per algorithm
ATTEMPTS = "attempts.jsonl"  # one line per attempt start and end, in every run dir


def latest_checkpoint(run_dir: Path, cfg: dict[str, Any] | None = None) -> Path | None:
    """The complete checkpoint with the most steps in ``run_dir/checkpoints`` (None if there is none).

    save_checkpoint writes the zip last and atomically; sets that still lack their statistics or replay buffer
    (SB3's own CheckpointCallback is not atomic) are skipped, as is a truncated zip, so a resume never loses them.
    """
    found = []
    for path in (Path(run_dir) / "checkpoints").glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps", path.stem)
        if m and zipfile.is_zipfile(path):
            found.append((int(m.group(1)), path))
    for _, path in sorted(found, reverse=True):
        if cfg is None or not missing_state(path, cfg):
            return path
    return None


def missing_state(ckpt: Path, cfg: dict[str, Any]) -> list[str]:
    """What a checkpoint of the run ``cfg`` lacks beside it: its VecNormalize statistics (a normalized run)
    and its replay buffer (an off-policy learner)."""
    from pipeline.train_callbacks import checkpoint_paths

    stats, buffer = checkpoint_paths(ckpt)
    missing = []
    if cfg["hyperparams"].get("normalize", False) and stats is None:
        missing.append("VecNormalize statistics")
    if cfg["algo"] in OFF_POLICY and buffer is None:
        missing.append("replay buffer")
    return missing


def run_dir_of(args: argparse.Namespace) -> Path:
    """The run folder a train.py invocation writes: the checkpoint's run when resuming, else --run-dir."""
    if args.resume is not None:
        return Path(args.resume).parent.parent
    return Path(args.run_dir or f"runs/{args.algo}-{args.env}-{args.seed}")


def resolve(args: argparse.Namespace) -> tuple[dict[str, Any], Path]:
    """The resolved run configuration and run directory (from the checkpoint's run when resuming)."""
    import yaml

    from agents.errors import ConfigError

    if args.resume is not None:
        from agents.policy import model_algo

        ckpt = Path(args.resume)
        if not ckpt.is_file():
            raise ConfigError(f"checkpoint not found: {ckpt}")
        algo = model_algo(ckpt)  # a truncated, empty or foreign zip is refused here, not deep inside SB3
        run_dir = run_dir_of(args)
        cfg_file = run_dir / "config.yaml"
        if not cfg_file.is_file():
            raise ConfigError(f"no config.yaml in the checkpoint's run {run_dir}")
        cfg = yaml.safe_load(cfg_file.read_text())
        for flag in ("algo", "env"):  # a resumed run is the run it was: refuse a change, not ignore it
            given = getattr(args, flag, None)
            if given is not None and given != cfg[flag]:
                raise ConfigError(f"--{flag} {given} differs from the resumed run's {cfg[flag]} ({cfg_file})")
        if algo != cfg["algo"]:
            raise ConfigError(f"{ckpt} is a {algo} checkpoint, but its run {run_dir} is {cfg['algo']}")
        if "VecNormalize statistics" in missing_state(ckpt, cfg):
            raise ConfigError(f"the checkpoint's VecNormalize statistics are missing beside {ckpt}: resuming "
                              "would start fresh statistics under a trained policy")
        given_kwargs = getattr(args, "env_kwargs", None)
        if given_kwargs is not None:
            from pipeline.hyperparams import merged_env_kwargs, parse_env_kwargs

            recipe = (cfg.get("hyperparams") or {}).get("env_kwargs")
            if merged_env_kwargs(recipe, parse_env_kwargs(given_kwargs, cfg["env"]), cfg["env"]) != \
                    (cfg.get("env_kwargs") or {}):
                raise ConfigError(f"--env-kwargs differ from the resumed run's {cfg.get('env_kwargs') or {}}")
        if args.timesteps is not None:
            cfg["timesteps"] = args.timesteps
        return cfg, run_dir
    run_dir = run_dir_of(args)
    held = [name for name in ("model.zip", "config.yaml") if (run_dir / name).exists()]
    if held and not getattr(args, "force", False):
        raise ConfigError(f"{run_dir} already holds a run ({held[0]}): --resume CHECKPOINT continues it, "
                          "--force starts afresh over it")
    if getattr(args, "force", False):
        clear_run(run_dir)
    cfg = run_config(args.algo, args.env, args.seed, args.timesteps, args.config, args.param, args.n_envs,
                     args.checkpoint_every, args.eval_every, args.eval_episodes,
                     env_kwargs=getattr(args, "env_kwargs", None))
    return cfg, run_dir


EVERY = 50_000  # default env steps between checkpoints and between evaluations (a quarter / half of a shorter run)
EVAL_EPISODES = 32


RUN_FILES = ("model.zip", "vecnormalize.pkl", "config.yaml", "profile.json", ATTEMPTS)
RUN_FOLDERS = ("checkpoints", "tb", "best", "eval")


def clear_run(run_dir: Path) -> None:
    """--force: remove what an earlier run wrote there (its files and folders by name, nothing else), so no
    stale checkpoint, curve or attempt is mistaken for the new run's."""
    import shutil

    for name in RUN_FILES:
        (Path(run_dir) / name).unlink(missing_ok=True)
    for name in RUN_FOLDERS:
        shutil.rmtree(Path(run_dir) / name, ignore_errors=True)


def run_config(algo: str, env: str, seed: int, timesteps: int | None = None, config: str | Path | None = None,
               params: list[str] | None = None, n_envs: int | None = None, checkpoint_every: int | None = None,
               eval_every: int | None = None, eval_episodes: int | None = None,
               env_kwargs: list[str] | dict[str, Any] | None = None) -> dict[str, Any]:
    """A new run's resolved configuration (what ``config.yaml`` holds); ConfigError names what is wrong.

    ``checkpoint_every`` and ``eval_every`` default to 50,000 env steps, or a quarter (checkpoints) and half
    (evaluations) of a shorter run, and ``eval_episodes`` to 32, or timesteps / 2000 (at least 4) for a short
    run: a 20k-step run still leaves checkpoints, two evaluations and a curve, and is not mostly evaluation.
    ``env_kwargs`` ("name=value" strings or a mapping) set the env's modes, over the recipe's own
    (`pipeline.hyperparams.merged_env_kwargs`), and are saved with the run."""
    from envs.hunt.vector import MAX_NUM_ENVS
    from pipeline.hyperparams import (
        TIER_OF,
        ConfigError,
        apply_overrides,
        check_env_kwargs,
        check_hyperparams,
        load_hyperparams,
        merged_env_kwargs,
        parse_env_kwargs,
    )

    if algo not in ALGO_NAMES:
        raise ConfigError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGO_NAMES)}")
    if env not in TIER_OF:
        raise ConfigError(f"unknown env id {env!r}; choose one of {sorted(TIER_OF)}")
    if not (isinstance(seed, int) and 0 <= seed <= 2**32 - 1 - 10_000_000):  # the eval envs use seed + 1e7
        raise ConfigError(f"--seed must be an integer in [0, 2**32 - 1 - 10**7], got {seed!r}")
    if isinstance(env_kwargs, dict):
        check_env_kwargs(env_kwargs, env)
        env_kwargs = dict(env_kwargs)
    else:
        env_kwargs = parse_env_kwargs(env_kwargs, env)
    config_path = config or DEFAULT_CONFIG[algo]
    hyper = apply_overrides(load_hyperparams(config_path, env), list(params or []))
    if n_envs is not None:
        hyper["n_envs"] = n_envs
    # n_timesteps is the run length only when --timesteps is not given
    for key in ("n_envs",) + (("n_timesteps",) if timesteps is None or "n_timesteps" in hyper else ()):
        if not isinstance(hyper.get(key), int) or isinstance(hyper.get(key), bool) or hyper[key] < 1:
            raise ConfigError(f"{key} must be a positive integer, got {hyper.get(key)!r}")
    if hyper["n_envs"] > MAX_NUM_ENVS:
        raise ConfigError(f"n_envs must be at most {MAX_NUM_ENVS} (one vector env's), got {hyper['n_envs']}")
    check_hyperparams(algo, hyper)
    env_kwargs = merged_env_kwargs(hyper.get("env_kwargs"), env_kwargs, env)
    timesteps = timesteps if timesteps is not None else hyper["n_timesteps"]
    if timesteps < 1:
        raise ConfigError(f"--timesteps must be >= 1, got {timesteps}")
    checkpoint_every = min(EVERY, max(timesteps // 4, 1)) if checkpoint_every is None else checkpoint_every
    eval_every = min(EVERY, max(timesteps // 2, 1)) if eval_every is None else eval_every
    if eval_episodes is None:  # one evaluation of 32 full episodes is 16k env steps: a short run's is smaller
        eval_episodes = min(EVAL_EPISODES, max(4, timesteps // 2000))
    for name, value in (("checkpoint_every", checkpoint_every), ("eval_every", eval_every),
                        ("eval_episodes", eval_episodes)):
        if not isinstance(value, int) or value < 1:
            raise ConfigError(f"{name} must be a positive integer, got {value!r}")
    if eval_episodes > MAX_NUM_ENVS:  # the periodic evaluation plays them side by side
        raise ConfigError(f"eval_episodes must be at most {MAX_NUM_ENVS}, got {eval_episodes}")
    cfg = {"algo": algo, "env": env, "seed": seed, "timesteps": timesteps, "config_file": str(config_path),
           "hyperparams": hyper, "checkpoint_every": checkpoint_every, "eval_every": eval_every,
           "eval_episodes": eval_episodes}
    if env_kwargs:
        cfg["env_kwargs"] = env_kwargs
    return cfg


def log_event(run_dir: Path, event: str, **fields: Any) -> None:
    """Append one line to the run's attempt log (appends survive a killed process)."""
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    with open(Path(run_dir) / ATTEMPTS, "a") as f:
        f.write(json.dumps({"event": event, "time": round(time.time(), 3), **fields}) + "\n")


def read_events(run_dir: Path) -> list[dict[str, Any]]:
    path = Path(run_dir) / ATTEMPTS
    if not path.is_file():
        return []
    events = []
    for line in path.read_text().splitlines():
        try:
            events.append(json.loads(line))
        except json.JSONDecodeError:  # a line torn by a crash (disk full, power): skip it, keep the rest
            continue
    return events


def train(cfg: dict[str, Any], run_dir: Path, resume: str | Path | None, progress: bool,
          extra_callbacks: list | None = None) -> int:
    """Train (or resume) one run; 0 when finished, 130 when interrupted by Ctrl-C, 143 by SIGTERM (a
    checkpoint is saved first).

    Every call is one attempt in the run's ``attempts.jsonl``: a ``start`` line (pid, host, resumed_from)
    and, unless the process dies, a ``done`` / ``interrupted`` / ``error`` line.
    """
    run_dir = Path(run_dir)
    log_event(run_dir, "start", pid=os.getpid(), host=socket.gethostname(),
              resumed_from=str(resume) if resume is not None else None)
    try:
        status, steps = _train(cfg, run_dir, resume, progress, extra_callbacks)
    except Exception as exc:
        log_event(run_dir, "error", error=f"{type(exc).__name__}: {exc}")
        raise
    log_event(run_dir, "done" if status == 0 else "interrupted", timesteps=steps)
    return status


def _train(cfg: dict[str, Any], run_dir: Path, resume: str | Path | None, progress: bool,
           extra_callbacks: list | None) -> tuple[int, int]:
    import yaml
    from stable_baselines3.common.callbacks import CallbackList

    from agents.errors import ConfigError
    from agents.policy import algo_class, load_model
    from pipeline.hyperparams import sb3_kwargs
    from pipeline.train_callbacks import (
        CheckpointEvery,
        HuntMetricsCallback,
        TimedEval,
        TimeProfile,
        UpdateThreads,
        checkpoint_paths,
        env_timer,
        save_checkpoint,
    )
    from pipeline.vec_env import make_vec_env

    algo_cls = algo_class(cfg["algo"])
    hyper = cfg["hyperparams"]
    n_envs = hyper["n_envs"]
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    stats = None
    if resume is not None:
        stats, buffer = checkpoint_paths(Path(resume))
    env_kwargs = cfg.get("env_kwargs") or {}
    venv = make_vec_env(cfg["env"], n_envs, cfg["seed"], hyper.get("normalize", False), stats=stats, **env_kwargs)
    eval_env = make_vec_env(cfg["env"], min(cfg["eval_episodes"], 32), 10_000_000 + cfg["seed"],
                            hyper.get("normalize", False), stats=stats, training=False, **env_kwargs)
    if resume is not None:
        try:
            model = load_model(cfg["algo"], resume, env=venv, device="cpu", tensorboard_log=str(run_dir / "tb"))
            if buffer is not None and buffer.is_file() and hasattr(model, "load_replay_buffer"):
                model.load_replay_buffer(str(buffer))
        except Exception as exc:  # a zip or buffer SB3 cannot read, or spaces that differ from the env's
            raise ConfigError(f"cannot resume from {resume}: {type(exc).__name__}: {exc}") from exc
    else:
        try:
            model = algo_cls(hyper.get("policy", "MlpPolicy"), venv, seed=cfg["seed"], verbose=0, device="cpu",
                             tensorboard_log=str(run_dir / "tb"), **sb3_kwargs(hyper))
        except (TypeError, ValueError, AssertionError, RuntimeError) as exc:  # what SB3 checks itself
            raise ConfigError(f"bad hyperparameter for {cfg['algo']}: {exc}") from exc
    per_env = lambda steps: max(steps // n_envs, 1)  # noqa: E731  (SB3 counts callback calls per env)
    evaluation = TimedEval(eval_env, n_eval_episodes=cfg["eval_episodes"], eval_freq=per_env(cfg["eval_every"]),
                           best_model_save_path=str(run_dir / "best"), log_path=str(run_dir / "eval"),
                           deterministic=True, verbose=0)
    profile = TimeProfile(env_timer(venv), evaluation, run_dir / "profile.json")
    threads = cfg.get("threads") or {}  # train.py's (a sweep trial sets its own and switches none)
    update = threads.get("torch_update")
    switch = [UpdateThreads(threads["torch"], update)] if update not in (None, threads.get("torch")) else []
    callbacks = CallbackList([
        *switch, HuntMetricsCallback(), *(extra_callbacks or []),
        CheckpointEvery(cfg["checkpoint_every"], run_dir / "checkpoints"), evaluation,
        profile,
    ])
    remaining = cfg["timesteps"] - model.num_timesteps
    status = 0
    # SIGTERM checkpoints like Ctrl-C; only the main thread may set handlers (a Ray Tune trial runs in another)
    in_main = threading.current_thread() is threading.main_thread()
    terminated = []

    def on_sigterm(*_: object) -> None:
        terminated.append(True)
        raise KeyboardInterrupt

    if in_main:
        previous = signal.signal(signal.SIGTERM, on_sigterm)
        # Ctrl-C stops a run even when it was started with SIGINT ignored (nohup, a background job, some CI)
        previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        if remaining > 0:
            model.learn(remaining, callback=callbacks, reset_num_timesteps=resume is None,
                        tb_log_name=cfg["algo"].upper(), progress_bar=progress)
    except KeyboardInterrupt:
        profile.on_training_end()  # the profile of the interrupted attempt, too
        path = save_checkpoint(model, run_dir / "checkpoints")
        how = "terminated (SIGTERM)" if terminated else "interrupted"
        print(f"train.py: {how} at {model.num_timesteps} steps; resume with --resume {path}", file=sys.stderr)
        status = 143 if terminated else 130
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
            signal.signal(signal.SIGINT, previous_int)
    if status == 0:
        model.save(str(run_dir / "model.zip"))
        if hasattr(model.get_env(), "obs_rms"):
            model.get_env().save(str(run_dir / "vecnormalize.pkl"))
        print(f"trained {cfg['algo']} on {cfg['env']} for {model.num_timesteps} steps: {run_dir / 'model.zip'}")
    venv.close()
    eval_env.close()
    return status, int(model.num_timesteps)
