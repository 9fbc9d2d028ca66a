"""Evaluate agents on AmphibianHunt envs and write a report.

    python evaluate.py --agents servo,random,oracle,ppo=PATH,sac=PATH --env ID[,ID...] --episodes 200
                       --seed 10000 --out reports/NAME [--video]
    python evaluate.py --sweep runs/sweeps/NAME [--agents servo] [--episodes N] [--seed S] [--out DIR]
    python evaluate.py --benchmark runs/sweeps/benchmark-ppo [more sweep dirs] [--out results]

``oracle`` is the privileged ceiling (agents.OracleAgent: the servo's controller on the true state with a
planned target order; ``oracle:earliest_exit`` or ``oracle:nearest`` for another order); ``servo:earliest_exit``,
``servo:imm``, ``servo:predict``, ``servo:sweep``, ``servo:exact`` and their joins
(``servo:earliest_exit+imm+predict``) are the servo's classical variants (docs/servo.md). Every row carries
the reachability bound of its episodes (the fraction of their insects any agent could catch) and
``normalized_capture_rate`` = capture rate / bound, with 95% intervals.
Writes ``report.json`` ({"results": [one row per agent and env], "reachability_bound": {env: ...}, ...}),
``report.md`` (tables and plots), PNG plots (capture rate with 95% intervals, time-to-capture distributions,
learning curves from the runs' TensorBoard logs) and, with ``--video``, a GIF of one episode per agent.
Deterministic for a given seed.
A model's VecNormalize statistics and config are found from its path. Bad input: one line, exit code 2.

``--sweep`` evaluates every finished trial of a sweep dir (train.py --sweep) on the same episodes and reports
across seeds: IQM, mean, median and optimality gap with stratified bootstrap intervals (rliable style), the
``--agents`` as references (default: servo), and the trials that failed or were retried. Writes
``sweep_report.json``, ``sweep_report.md`` and ``sweep_iqm.png`` (default out: reports/sweep-NAME).

``--benchmark`` writes the benchmark's results (`pipeline.benchmark`): every tier the sweeps trained on, its
references (the bound, the oracle, the tier's best classical hunter, random) and each configuration's runs
across seeds, with the probability that a run beats the classical hunter; ``benchmark.json``,
``benchmark.md`` and the figures (default out: results/), as one set: a kill or a full disk leaves the old
set or the new one, never a mix (`pipeline.atomic.file_set`). It keeps a record of every finished
run in ``OUT/runs/<sweep>/`` (`pipeline.run_records`; ``--records DIR`` for another folder) and counts the
recorded runs whose trial dirs are not here (trained on another machine or in an earlier session): commit
``results/runs/`` with the results, or the runs are lost with the machine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.cli import WRITE_FAULTS, quiet_older_versions

quiet_older_versions()


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def _env_ids(text: str | None) -> list[str] | None:
    from agents.errors import ConfigError
    from pipeline.agent_specs import ENV_IDS

    if text is None:
        return None
    env_ids = [e.strip() for e in text.split(",") if e.strip()]
    bad = [e for e in env_ids if e not in ENV_IDS]
    if bad or not env_ids:
        raise ConfigError(f"unknown env id {bad[0] if bad else ''!r}; choose from {sorted(ENV_IDS)}")
    return env_ids


def evaluate_sweep_cli(args: argparse.Namespace) -> int:
    from pipeline.agent_specs import parse_agents
    from pipeline.sweep_report import evaluate_sweep, write_sweep_report

    sweep_dir = Path(args.sweep)
    refs = parse_agents(args.agents) if args.agents is not None else parse_agents("servo")
    report = evaluate_sweep(sweep_dir, args.episodes, args.seed, refs, _env_ids(args.env))
    out = Path(args.out or f"reports/sweep-{report['sweep']}")
    write_sweep_report(report, out)
    for g in report["overall"]:
        est, lo, hi = g["iqm"]
        print(f"{g['configuration']}: capture-rate IQM {est:.3f} [{lo:.3f}, {hi:.3f}] over {g['n_runs']} runs")
    for f in report["failed"]:
        print(f"evaluate.py: trial {f['trial']} failed and is left out: {f['error']}", file=sys.stderr)
    for u in report["unfinished"]:
        print(f"evaluate.py: trial {u['trial']} has not finished ({u['status']}) and is left out", file=sys.stderr)
    for name in report["recorded"]:
        print(f"evaluate.py: trial {name} finished elsewhere (a run record; its model is not here) and is left "
              "out; evaluate.py --benchmark counts it", file=sys.stderr)
    print(f"report: {out / 'sweep_report.md'}")
    return 0


def eval_cache_dir(args: argparse.Namespace) -> Path | None:
    """The evaluation cache --benchmark and --agents read and fill: --eval-cache, the default, or none."""
    from pipeline.eval_cache import DEFAULT_DIR

    return None if args.no_eval_cache else Path(args.eval_cache or DEFAULT_DIR)


def evaluate_benchmark_cli(args: argparse.Namespace) -> int:
    from agents.errors import ConfigError
    from pipeline.benchmark import build_results, write_results

    dirs = [Path(d) for d in args.benchmark]
    out = Path(args.out or "results")
    records = Path(args.records) if args.records is not None else out / "runs"
    if records.exists() and not records.is_dir():
        raise ConfigError(f"--records {records} is a file, not a folder")
    severities = None
    if args.robustness is not None:
        try:
            severities = [float(x) for x in args.robustness.split(",") if x.strip()]
        except ValueError:
            severities = []
        if not severities or not all(0.0 <= x <= 1.0 for x in severities):
            raise ConfigError(f"--robustness must be severities in [0, 1], comma-separated, got {args.robustness!r}")
    robustness_episodes = 100 if args.robustness_episodes is None else args.robustness_episodes
    from envs.hunt.vector import MAX_NUM_ENVS

    if not 1 <= robustness_episodes <= MAX_NUM_ENVS:
        raise ConfigError(f"--robustness-episodes must be in [1, {MAX_NUM_ENVS}], got {args.robustness_episodes}")
    if args.robustness_runs is not None and args.robustness_runs < 1:
        raise ConfigError(f"--robustness-runs must be >= 1, got {args.robustness_runs}")
    results = build_results(dirs, args.episodes, args.seed, severities=severities,
                            robustness_episodes=robustness_episodes, robustness_runs=args.robustness_runs,
                            cache_dir=eval_cache_dir(args), records_dir=records)
    from pipeline.benchmark import write_run_records

    written = write_run_records(results, records)  # first: nothing after this can lose a finished run
    write_results(results, out)  # before the export: an export that fails loses none of the evaluations
    if args.export_models is not None:
        from pipeline.reference_models import export_reference_models

        for path in export_reference_models(results, Path(args.export_models), args.export_min_seeds or 1):
            print(f"reference model: {path}")
        if args.verify_seed is not None:
            from pipeline.reference_models import verify_reference_models

            for c in verify_reference_models(results, args.verify_seed):
                lo, hi = c["agreement_interval"]
                print(f"{c['model']}: {c['score']:.3f} on seeds {c['seed']}+ against {c['committed']:.3f} "
                      f"({'reproduced' if c['reproduced'] else 'NOT reproduced'}: [{lo:.3f}, {hi:.3f}])")
        write_results(results, out)  # again, with the exports and their replays
    for v in results["verdicts"]:
        print(v["verdict"], f"({v['env']})")
    rec = results["records"]
    print(f"run records: {len(written)} written to {records}; {rec['recorded_runs']} runs counted from their "
          f"records (trial dirs not here)" + (f", {rec['evaluated_under_other_code']} of them evaluated under "
                                              "other code" if rec["evaluated_under_other_code"] else ""))
    print(f"results: {out / 'benchmark.md'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = _Parser(prog="evaluate.py", description=__doc__.splitlines()[0])
    ap.add_argument("--agents", default=None,
                    help="comma-separated: servo, random, oracle (privileged ceiling; oracle:ORDER with ORDER "
                         "best, earliest_exit or nearest), servo:earliest_exit (the servo choosing by its "
                         "tracks' exit times), servo:imm (the servo tracking with interacting multiple models), "
                         "servo:predict (the servo predicting over its eyes' latency), servo:sweep (the servo "
                         "searching the arena when it sees nothing), servo:exact (the servo triangulating through "
                         "the exact refraction), servo:height (the servo hunting only tracks above the water), "
                         "any of them joined by + "
                         "(servo:earliest_exit+imm+predict), ppo=PATH, sac=PATH; "
                         "default: servo,random (with --sweep: servo)")
    ap.add_argument("--env", default=None, help="default: AmphibianHunt-v2 (with --sweep: the sweep's envs)")
    ap.add_argument("--episodes", type=int, default=None, help="default: 200 (with --sweep: the sweep file's)")
    ap.add_argument("--seed", type=int, default=None, help="first episode seed; default 10000 (or the sweep's)")
    ap.add_argument("--out", default=None, help="default: reports/latest (with --sweep: reports/sweep-NAME)")
    ap.add_argument("--video", action="store_true",
                    help="also write a GIF of one episode per agent (the first env, seed --seed): every second "
                         "step to the episode's end, played at real time")
    ap.add_argument("--env-kwargs", nargs="+", default=None, metavar="NAME=VALUE",
                    help="env settings for every agent, e.g. obs_mode=pixels action_mode=velocity (a model "
                         "otherwise gets the ones its run was trained with, from its config)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (episodes done per agent)")
    ap.add_argument("--sweep", default=None, metavar="SWEEP_DIR", help="report across a sweep's seeds")
    ap.add_argument("--benchmark", nargs="+", default=None, metavar="SWEEP_DIR",
                    help="the benchmark's results (results/benchmark.json, .md): every finished trial of these sweep "
                         "dirs against the oracle, the bound, each tier's best classical hunter and random")
    ap.add_argument("--robustness", default=None, metavar="SEVERITIES",
                    help="with --benchmark: robustness curves at these severities (e.g. 0,0.5,1): the references "
                         "and the runs trained on each ladder tier or its base tier, evaluated over the severities")
    ap.add_argument("--robustness-episodes", type=int, default=None, help="episodes per robustness point (100)")
    ap.add_argument("--robustness-runs", type=int, default=None, metavar="N",
                    help="robustness curves from each configuration's first N runs by seed (default: all)")
    ap.add_argument("--eval-cache", default=None, metavar="DIR",
                    help="reuse the evaluations stored here and store the new ones (default "
                         "runs/eval_cache; keyed by the agent's files, the code of envs/, agents/ and the "
                         "evaluation, the package versions, the env id and kwargs, the episodes)")
    ap.add_argument("--no-eval-cache", action="store_true", help="evaluate everything anew")
    ap.add_argument("--records", default=None, metavar="DIR",
                    help="with --benchmark: the run records to read and write (default OUT/runs: results/runs)")
    ap.add_argument("--export-models", default=None, metavar="DIR",
                    help="with --benchmark: copy each configuration's median-seed run per tier into DIR (models/) "
                         "as CONFIGURATION-TIER.zip with its normalization stats, config and logs")
    ap.add_argument("--export-min-seeds", type=int, default=None, metavar="N",
                    help="with --export-models: only the rows with at least N runs (default 1: every row)")
    ap.add_argument("--verify-seed", type=int, default=None, metavar="SEED",
                    help="with --export-models: replay each exported model on the episodes from SEED and check it "
                         "lands inside its committed row's interval")
    args = ap.parse_args(argv)
    from agents.errors import ConfigError
    from pipeline.agent_specs import parse_agents
    from pipeline.hyperparams import check_env_kwargs, parse_env_kwargs
    from pipeline.report import headline_table, write_report, write_video

    try:
        from envs.hunt.vector import MAX_NUM_ENVS

        if args.episodes is not None and not 1 <= args.episodes <= MAX_NUM_ENVS:  # played side by side
            raise ConfigError(f"--episodes must be in [1, {MAX_NUM_ENVS}], got {args.episodes}")
        if args.seed is not None and not 0 <= args.seed <= 2**32 - 1 - (args.episodes or 200):
            raise ConfigError(f"--seed must be in [0, 2**32 - 1 - episodes], got {args.seed}")
        if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
            raise ConfigError(f"--out {args.out} is a file, not a folder")
        given = {"--robustness": args.robustness is not None, "--export-models": args.export_models is not None,
                 "--robustness-episodes": args.robustness_episodes is not None,
                 "--robustness-runs": args.robustness_runs is not None, "--verify-seed": args.verify_seed is not None,
                 "--export-min-seeds": args.export_min_seeds is not None, "--records": args.records is not None}
        if args.benchmark is None and any(given.values()):
            raise ConfigError(f"{next(k for k, v in given.items() if v)} only applies with --benchmark")
        for flag in ("--robustness-episodes", "--robustness-runs"):
            if given[flag] and not given["--robustness"]:
                raise ConfigError(f"{flag} only applies with --robustness")
        if args.eval_cache is not None and args.no_eval_cache:
            raise ConfigError("--eval-cache and --no-eval-cache exclude each other")
        if args.eval_cache is not None and Path(args.eval_cache).exists() and not Path(args.eval_cache).is_dir():
            raise ConfigError(f"--eval-cache {args.eval_cache} is a file, not a folder")
        for flag, value in (("--verify-seed", args.verify_seed), ("--export-min-seeds", args.export_min_seeds)):
            if value is not None and args.export_models is None:
                raise ConfigError(f"{flag} only applies with --export-models")
        if args.export_min_seeds is not None and args.export_min_seeds < 1:
            raise ConfigError(f"--export-min-seeds must be >= 1, got {args.export_min_seeds}")
        if args.verify_seed is not None and not 0 <= args.verify_seed <= 2**32 - 1 - (args.episodes or 200):
            raise ConfigError(f"--verify-seed must be in [0, 2**32 - 1 - episodes], got {args.verify_seed}")
        if args.export_models is not None and Path(args.export_models).exists() and \
                not Path(args.export_models).is_dir():
            raise ConfigError(f"--export-models {args.export_models} is a file, not a folder")
        if args.benchmark is not None:
            if args.sweep is not None or args.video or args.env_kwargs or args.agents is not None or args.env:
                raise ConfigError("--benchmark takes only --episodes, --seed, --out, --robustness, "
                                  "--robustness-episodes, --robustness-runs, --export-models, --export-min-seeds, "
                                  "--verify-seed, --eval-cache, --no-eval-cache and --records")
            return evaluate_benchmark_cli(args)
        if args.sweep is not None:
            for flag, on in (("--video", args.video), ("--env-kwargs", args.env_kwargs),
                             ("--eval-cache", args.eval_cache is not None), ("--no-eval-cache", args.no_eval_cache)):
                if on:
                    raise ConfigError(f"{flag} does not apply with --sweep")
            return evaluate_sweep_cli(args)
        specs = parse_agents(args.agents if args.agents is not None else "servo,random")
        env_ids = _env_ids(args.env) or ["AmphibianHunt-v2"]
        episodes = args.episodes or 200
        seed = 10000 if args.seed is None else args.seed
        out = Path(args.out or "reports/latest")
        env_kwargs = parse_env_kwargs(args.env_kwargs, env_ids[0])
        for e in env_ids[1:]:  # the same settings must fit every env evaluated
            check_env_kwargs(env_kwargs, e)
        from pipeline.eval_cache import evaluate_cached

        cache = eval_cache_dir(args)
        rows = [evaluate_cached(s, e, episodes, seed, env_kwargs, cache_dir=cache, progress=not args.no_progress)
                for e in env_ids for s in specs]
        out.mkdir(parents=True, exist_ok=True)
        videos = [write_video(s, env_ids[0], seed, out, env_kwargs) for s in specs] if args.video else []
        write_report(rows, specs, out, seed, episodes, videos)
    except ConfigError as exc:
        print(f"evaluate.py: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a full or read-only disk: results are written as one set, so the old set stands
        if exc.errno not in WRITE_FAULTS:
            raise
        print(f"evaluate.py: error: cannot write {exc.filename or 'the results'}: {exc.strerror or exc}; the "
              "results already there are kept", file=sys.stderr)
        return 2
    print(headline_table(rows))
    print(f"report: {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:  # Ctrl-C, also during the imports: one line, no traceback
        print("evaluate.py: interrupted", file=sys.stderr)
        sys.exit(130)
