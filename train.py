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
import sys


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


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from agents.rl import ConfigError
    from agents.training import resolve, train

    try:
        cfg, run_dir = resolve(args)
        return train(cfg, run_dir, args.resume, progress=not args.no_progress)
    except ConfigError as exc:
        return _fail(str(exc))


if __name__ == "__main__":
    sys.exit(main())
