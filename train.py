"""Train PPO or SAC on an AmphibianHunt env (the native vector env through the SB3 adapter).

    python train.py --algo {ppo,sac} --env AmphibianHunt-v0 [--config configs/ppo.yaml] [--timesteps N]
                    [--seed S] [--n-envs N] [--run-dir runs/NAME] [--resume CHECKPOINT] [-p key=value ...]

A run directory holds: ``config.yaml`` (the resolved configuration, which `evaluate.py` reads back),
``model.zip`` + ``vecnormalize.pkl`` (final), ``best/best_model.zip`` (evaluation callback on held-out
seeds), ``checkpoints/`` (model, VecNormalize statistics and, for SAC, the replay buffer), and ``tb/`` (
TensorBoard: SB3's scalars plus ``charts/capture_rate``, ``charts/time_to_capture_s``,
``charts/energy_j`` per episode). Ctrl-C or SIGTERM saves a checkpoint first; ``--resume`` continues the
same run, step counter and TensorBoard curves included. Bad input: one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any

DEFAULT_CONFIG = {"ppo": "configs/ppo.yaml", "sac": "configs/sac.yaml"}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints the whole usage)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def _fail(message: str) -> int:
    print(f"train.py: error: {message}", file=sys.stderr)
    return 2


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = _Parser(prog="train.py", description=__doc__.splitlines()[0])
    ap.add_argument("--algo", default="ppo", help="ppo or sac")
    ap.add_argument("--env", default="AmphibianHunt-v0", help="registered env id")
    ap.add_argument("--config", default=None, help="hyperparameter YAML keyed by env id")
    ap.add_argument("--timesteps", type=int, default=None, help="total env steps (default: the config's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-envs", type=int, default=None)
    ap.add_argument("--run-dir", default=None, help="default: runs/<algo>-<env>-<seed>")
    ap.add_argument("--resume", default=None, help="a checkpoint zip of an interrupted run")
    ap.add_argument("--checkpoint-every", type=int, default=50_000, help="env steps between checkpoints")
    ap.add_argument("--eval-every", type=int, default=50_000, help="env steps between evaluations")
    ap.add_argument("--eval-episodes", type=int, default=32)
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="KEY=VALUE",
                    help="override a hyperparameter (YAML value)")
    return ap.parse_args(argv)


def resolve(args: argparse.Namespace) -> tuple[dict[str, Any], Path]:
    """The resolved run configuration and run directory (from the checkpoint's run when resuming)."""
    import yaml

    from agents.rl import ALGOS, TIER_OF, ConfigError, apply_overrides, load_hyperparams

    if args.resume is not None:
        ckpt = Path(args.resume)
        if not ckpt.is_file():
            raise ConfigError(f"checkpoint not found: {ckpt}")
        run_dir = ckpt.parent.parent
        cfg_file = run_dir / "config.yaml"
        if not cfg_file.is_file():
            raise ConfigError(f"no config.yaml in the checkpoint's run {run_dir}")
        cfg = yaml.safe_load(cfg_file.read_text())
        if args.timesteps is not None:
            cfg["timesteps"] = args.timesteps
        return cfg, run_dir
    if args.algo not in ALGOS:
        raise ConfigError(f"unknown algorithm {args.algo!r}; choose one of {sorted(ALGOS)}")
    if args.env not in TIER_OF:
        raise ConfigError(f"unknown env id {args.env!r}; choose one of {sorted(TIER_OF)}")
    config_path = args.config or DEFAULT_CONFIG[args.algo]
    hyper = apply_overrides(load_hyperparams(config_path, args.env), args.param)
    if args.n_envs is not None:
        hyper["n_envs"] = args.n_envs
    for key in ("n_envs", "n_timesteps"):
        if not isinstance(hyper.get(key), int) or hyper[key] < 1:
            raise ConfigError(f"{key} must be a positive integer, got {hyper.get(key)!r}")
    timesteps = args.timesteps if args.timesteps is not None else hyper["n_timesteps"]
    if timesteps < 1:
        raise ConfigError(f"--timesteps must be >= 1, got {timesteps}")
    run_dir = Path(args.run_dir or f"runs/{args.algo}-{args.env}-{args.seed}")
    cfg = {"algo": args.algo, "env": args.env, "seed": args.seed, "timesteps": timesteps,
           "config_file": str(config_path), "hyperparams": hyper, "checkpoint_every": args.checkpoint_every,
           "eval_every": args.eval_every, "eval_episodes": args.eval_episodes}
    return cfg, run_dir


def train(cfg: dict[str, Any], run_dir: Path, resume: str | None, progress: bool) -> int:
    import yaml
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback

    from agents.rl import ALGOS, ConfigError, make_vec_env, sb3_kwargs
    from agents.train_callbacks import HuntMetricsCallback, checkpoint_paths, save_checkpoint

    algo_cls = ALGOS[cfg["algo"]]
    hyper = cfg["hyperparams"]
    n_envs = hyper["n_envs"]
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    stats = None
    if resume is not None:
        stats, buffer = checkpoint_paths(Path(resume))
    venv = make_vec_env(cfg["env"], n_envs, cfg["seed"], hyper.get("normalize", False), stats=stats)
    eval_env = make_vec_env(cfg["env"], min(cfg["eval_episodes"], 32), 10_000_000 + cfg["seed"],
                            hyper.get("normalize", False), stats=stats, training=False)
    if resume is not None:
        model = algo_cls.load(resume, env=venv, device="cpu", tensorboard_log=str(run_dir / "tb"))
        if buffer is not None and buffer.is_file() and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(str(buffer))
    else:
        try:
            model = algo_cls(hyper.get("policy", "MlpPolicy"), venv, seed=cfg["seed"], verbose=0, device="cpu",
                             tensorboard_log=str(run_dir / "tb"), **sb3_kwargs(hyper))
        except TypeError as exc:
            raise ConfigError(f"bad hyperparameter for {cfg['algo']}: {exc}") from exc
    per_env = lambda steps: max(steps // n_envs, 1)  # noqa: E731  (SB3 counts callback calls per env)
    callbacks = CallbackList([
        HuntMetricsCallback(),
        CheckpointCallback(per_env(cfg["checkpoint_every"]), str(run_dir / "checkpoints"), name_prefix="rl_model",
                           save_replay_buffer=True, save_vecnormalize=True),
        EvalCallback(eval_env, n_eval_episodes=cfg["eval_episodes"], eval_freq=per_env(cfg["eval_every"]),
                     best_model_save_path=str(run_dir / "best"), log_path=str(run_dir / "eval"),
                     deterministic=True, verbose=0),
    ])
    remaining = cfg["timesteps"] - model.num_timesteps
    status = 0
    previous = signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        if remaining > 0:
            model.learn(remaining, callback=callbacks, reset_num_timesteps=resume is None,
                        tb_log_name=cfg["algo"].upper(), progress_bar=progress)
    except KeyboardInterrupt:
        path = save_checkpoint(model, run_dir / "checkpoints")
        print(f"train.py: interrupted at {model.num_timesteps} steps; resume with --resume {path}",
              file=sys.stderr)
        status = 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    if status == 0:
        model.save(str(run_dir / "model.zip"))
        if hasattr(model.get_env(), "obs_rms"):
            model.get_env().save(str(run_dir / "vecnormalize.pkl"))
        print(f"trained {cfg['algo']} on {cfg['env']} for {model.num_timesteps} steps: {run_dir / 'model.zip'}")
    venv.close()
    eval_env.close()
    return status


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from agents.rl import ConfigError

    try:
        cfg, run_dir = resolve(args)
        return train(cfg, run_dir, args.resume, progress=not args.no_progress)
    except ConfigError as exc:
        return _fail(str(exc))


if __name__ == "__main__":
    sys.exit(main())
