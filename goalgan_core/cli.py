"""Command line: ``goalgan run ...`` trains one run into a run directory; ``goalgan show`` prints a
run's metrics. Any user error prints one line ``goalgan: error: ...`` and exits with status 2."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from typing import Sequence

from goalgan_core.config import DEFAULT_PROFILE, METHODS, PROFILES, SCALES
from goalgan_core.errors import ConfigError, GoalGANError
from goalgan_core.interrupts import sigterm_interrupts
from goalgan_core.tasks import TASKS

PROFILE_HELP = (f"hyperparameters: code (the authors' code) or supplement (the paper's supplement); default "
                f"{DEFAULT_PROFILE}, the profile of every committed figure, report and shipped run")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise ConfigError(f"{message} (see '{self.prog} --help')")  # prog: 'goalgan' or 'goalgan run'...


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="goalgan", description="Goal GAN curricula (Florensa et al., ICML 2018).")
    parser.add_argument("--version", action="version", version=f"goalgan {_version()}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    run = sub.add_parser("run", help="train one run (one env, method and seed) into a run directory")
    run.add_argument("--env", required=True, metavar="TASK",
                     help=f"task: {', '.join(TASKS)}; or module:factory (a GoalTask factory of yours), "
                          f"gym:ENV_ID (a gymnasium goal env, gym:module:ENV_ID imports module first)")
    run.add_argument("--method", default="goal-gan", metavar="METHOD",
                     help=f"goal generator: {', '.join(METHODS)}, or module:factory for your own (docs/methods.md)")
    run.add_argument("--seed", type=int, default=0, help="random seed")
    run.add_argument("--scale", default="quick", choices=SCALES, help="budget: smoke (seconds), quick (minutes), paper")
    run.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES, help=PROFILE_HELP)
    run.add_argument("--dim", type=int, default=None, help="dimension N (point-nd only)")
    run.add_argument("--maze-file", default=None, help="maze text file (env maze only)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a config value, e.g. --set trpo.max_kl=0.02 (repeatable)")
    run.add_argument("--out", required=True, help="run directory to create (or to continue with --resume)")
    run.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    run.add_argument("--log", default="", metavar="FORMATS",
                     help="also log every outer iteration as csv (<out>/metrics.csv) and/or tensorboard "
                          "(<out>/tensorboard/), comma-separated")
    _add_stop_arguments(run)
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    study = sub.add_parser("study", help="run a point-mass grid (envs x methods x seeds) and draw quick-look figures "
                                         "(the paper's figures: goalgan figures)")
    study.add_argument("--scale", default="quick", choices=SCALES)
    study.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES, help=PROFILE_HELP)
    study.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    study.add_argument("--methods", nargs="+", default=["goal-gan", "uniform"], choices=METHODS,
                       help="goal generators to run (default: goal-gan uniform)")
    study.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5, 6], help="N-dim point-mass dimensions")
    study.add_argument("--jobs", type=int, default=2, help="runs in parallel (one core each)")
    study.add_argument("--results", default="results", help="results tree (reused and resumed)")
    study.add_argument("--figures", default="study_figures", help="where its quick-look figures go")
    sweep = sub.add_parser("sweep", help="run a grid of (env, method, seed) runs in parallel, locally or on Ray")
    sweep.add_argument("--envs", nargs="+", required=True,
                       help="tasks, e.g. point-maze point-nd, or module:factory / gym:ENV_ID")
    sweep.add_argument("--methods", nargs="+", default=["goal-gan"], help="goal generators")
    sweep.add_argument("--seeds", default="0", help="seeds: 0-9, 0,3,7 or 4")
    sweep.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5, 6], help="point-nd dimensions")
    sweep.add_argument("--scale", default="quick", choices=SCALES)
    sweep.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES, help=PROFILE_HELP)
    sweep.add_argument("--out", required=True, help="results tree (finished runs skipped, interrupted ones resumed)")
    sweep.add_argument("--executor", default="local", choices=("local", "ray"))
    sweep.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at a time (default: the cores)")
    sweep.add_argument("--ray-address", default=None, help="an existing Ray cluster ('auto' or host:port)")
    sweep.add_argument("--dry-run", action="store_true", help="print the runs and their projected cost, run nothing")
    sweep.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                       help="override a config value in every run (repeatable)")
    sweep.add_argument("--threads", type=int, default=None,
                       help="threads per run (physics and TRPO; a Ray task asks for this many CPUs); "
                            "default: the cores / --jobs locally, 1 on Ray")
    _add_stop_arguments(sweep)
    sweep.add_argument("--no-progress", action="store_true", help="no periodic status lines")
    figs = sub.add_parser("figures", help="run every figure notebook (papermill) into paper_figures/, and REPRODUCTION.md")
    figs.add_argument("--scale", default="quick", choices=SCALES, help="budget of the runs the figures use")
    figs.add_argument("--only", default=None, help="comma-separated notebook names, e.g. fig06_ndim_coverage")
    figs.add_argument("--jobs", type=int, default=2,
                      help="runs computed in parallel when missing; notebooks executed in parallel when none is")
    figs.add_argument("--results", default="results", help="results tree (reused and resumed)")
    figs.add_argument("--no-compute", action="store_true", help="only re-plot from the runs in --results")
    figs.add_argument("--unfinished", action="store_true",
                      help="figures that can (fig02, supp12) also draw runs still in progress, saying how far they got")
    figs.add_argument("--figures", default=None,
                      help="where figures, executed notebooks and reports go (default: paper_figures/ at quick, "
                           "paper_figures/<scale>/ at the other scales)")
    conf = sub.add_parser("config", help="list the --set keys (--list), or print the resolved config of a run's arguments")
    conf.add_argument("--list", action="store_true", help="every --set key with its type, default and meaning")
    conf.add_argument("--profiles", action="store_true", help="the profile tables as markdown (docs/profiles.md)")
    conf.add_argument("--env", default="point-maze", metavar="TASK")
    conf.add_argument("--method", default="goal-gan", metavar="METHOD",
                      help=f"goal generator: {', '.join(METHODS)}, or module:factory")
    conf.add_argument("--seed", type=int, default=0)
    conf.add_argument("--scale", default="quick", choices=SCALES)
    conf.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES, help=PROFILE_HELP)
    conf.add_argument("--dim", type=int, default=None)
    conf.add_argument("--maze-file", default=None)
    conf.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    from goalgan_core.study.grids import GRIDS  # the registry only: its modules load on use

    names = "\n".join(f"  {g.name}: {g.description}" for g in GRIDS.values())
    grid = sub.add_parser("grid", help="advance one of the study's long grids until a stop condition, or say where "
                                       "its runs stand", description=f"The study's grids:\n{names}",
                          formatter_class=argparse.RawDescriptionHelpFormatter)
    grid.add_argument("name", choices=list(GRIDS), metavar="NAME", help=", ".join(GRIDS))
    grid.add_argument("--out", default="results", help="results tree (default: results)")
    grid.add_argument("--jobs", type=int, default=1, help="runs at a time (default 1: one core each)")
    grid.add_argument("--threads", type=int, default=1, help="threads per run (default 1)")
    grid.add_argument("--minutes", "--stop-after-minutes", dest="stop_after_minutes", type=float, default=None,
                      metavar="M", help="start no outer iteration that would end more than M minutes from now")
    grid.add_argument("--status", action="store_true", help="print where each run stands, run nothing")
    grid.add_argument("--dry-run", action="store_true",
                      help="print each run's standing and the core-hours left at its method's measured seconds per "
                           "outer iteration, and their sum; run nothing")
    grid.add_argument("--no-progress", action="store_true", help="no periodic status lines")
    rep = sub.add_parser("reproduce", help="recompute stored runs from their config and seed and compare the metrics")
    rep.add_argument("run_dirs", nargs="*", metavar="RUN_DIR")
    rep.add_argument("--shipped", metavar="RESULTS", default=None,
                     help="every run of this results tree (the runs the figures are drawn from), cheapest first")
    rep.add_argument("--cheapest", type=int, default=None, metavar="N", help="with --shipped: only the N cheapest")
    rep.add_argument("--method", default=None, choices=METHODS,
                     help="with --shipped: only this method's runs (goal-gan reaches every kernel: GAN, TRPO, policy)")
    rep.add_argument("--reference", metavar="RESULTS", default=None,
                     help="the reference runs of this results tree (RESULTS/reference/): smoke-scale runs computed "
                          "with the numerics pin, which every machine should recompute bit for bit")
    rep.add_argument("--until-iteration", type=int, default=None, metavar="K",
                     help="compare the first K outer iterations only (a spot check)")
    rep.add_argument("--out", default=None,
                     help="where the recomputed runs go (default: temporary directories); one subfolder per run")
    rep.add_argument("--jobs", type=int, default=1, help="runs recomputed at a time, one process each (default 1)")
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    show = sub.add_parser("show", help="print the metrics of a run directory")
    show.add_argument("run_dir")
    costs = sub.add_parser("costs", help="print what an outer iteration of each method costs (seconds, env steps), "
                                         "measured from the stored runs of one scale, as a markdown table")
    costs.add_argument("--results", default="results", help="results tree (default: results)")
    costs.add_argument("--scale", default="quick", choices=SCALES)
    costs.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES, help=PROFILE_HELP)
    costs.add_argument("--tasks", nargs="+", default=["ant-maze", "free-ant"], metavar="TASK")
    for command, func in ((run, _run), (study, _study), (sweep, _sweep), (figs, _figures), (conf, _config),
                          (grid, _grid), (rep, _reproduce), (show, _show), (costs, _costs)):
        command.set_defaults(func=func)
    return parser


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("goalgan")
    except metadata.PackageNotFoundError:  # a checkout on sys.path, not installed
        from goalgan_core import __version__

        return __version__


def _add_stop_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--until-iteration", type=int, default=None, metavar="K",
                        help="stop once K outer iterations are done (continue later with --resume)")
    parser.add_argument("--stop-after-minutes", type=float, default=None, metavar="M",
                        help="start no outer iteration that would end more than M minutes from now "
                             "(continue later with --resume)")


def _stop_condition(args: argparse.Namespace) -> tuple[int | None, float | None]:
    """(until_iteration, deadline as a time.time() value) from the stop arguments."""
    until = getattr(args, "until_iteration", None)  # ant-queue has no --until-iteration
    if until is not None and until < 0:
        raise ConfigError(f"--until-iteration {until} must be >= 0")
    if args.stop_after_minutes is not None and not args.stop_after_minutes > 0:
        raise ConfigError(f"--stop-after-minutes {args.stop_after_minutes} must be > 0")
    deadline = None if args.stop_after_minutes is None else time.time() + 60.0 * args.stop_after_minutes
    return until, deadline


def parse_overrides(items: Sequence[str]) -> dict[str, str]:
    """``--set section.key=value`` items as the overrides ``build_config`` takes."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r} must look like section.key=value, e.g. --set trpo.max_kl=0.02")
        out[key.strip()] = value.strip()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    with sigterm_interrupts():  # a scheduler's or a closing session's SIGTERM stops a run as Ctrl-C does
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "func", None) is None:
            build_parser().print_help()
            return 2
        return args.func(args)
    except GoalGANError as err:
        print(f"goalgan: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        how = "--resume" if getattr(args, "command", None) == "run" else "the same command"
        print(f"goalgan: interrupted; finished iterations are saved, continue with {how}", file=sys.stderr)
        return 130


def _run(args: argparse.Namespace) -> int:
    from goalgan_core.profiles import build_config
    from goalgan_core.experiment import run_experiment

    cfg = build_config(env=args.env, method=args.method, seed=args.seed, scale=args.scale, profile=args.profile,
                       dim=args.dim, maze_file=args.maze_file, overrides=parse_overrides(args.overrides))
    from goalgan_core.tasks import make_task

    make_task(cfg.env, cfg.eval)  # a bad maze file or env setting fails before the run directory exists
    until, deadline = _stop_condition(args)
    from goalgan_core.logging import loggers

    callbacks = loggers([f.strip() for f in args.log.split(",") if f.strip()], args.out)
    metrics = run_experiment(cfg, args.out, resume=args.resume, progress=not args.no_progress,
                             until_iteration=until, deadline=deadline, callbacks=callbacks)
    last = metrics.iloc[-1]
    done = int(last["outer_iteration"])
    print(f"{args.out}: {done} outer iterations, coverage {last['coverage']:.3f}, "
          f"{int(last['env_steps'])} env steps, {last['wall_time_s']:.1f} s")
    if done < cfg.run.outer_iterations:
        print(f"{args.out}: stopped at {done} of {cfg.run.outer_iterations} outer iterations; "
              f"continue with the same command and --resume")
    return 0


def _study(args: argparse.Namespace) -> int:
    from pathlib import Path

    from goalgan_core.study.reports import write_reports
    from goalgan_core.study.pointmass import point_mass_figures, point_mass_specs, run_study
    from goalgan_core.study.results_tree import load_runs

    specs = point_mass_specs(args.seeds, args.methods, args.dims)
    print(f"point-mass study: {len(specs)} runs at {args.scale} scale ({args.profile} profile), {args.jobs} at a time")
    failures = run_study(specs, args.scale, args.profile, Path(args.results), args.jobs)
    metrics = load_runs(args.results, args.scale, args.profile, runs=specs)
    for path in point_mass_figures(metrics, args.scale, args.profile, Path(args.results), Path(args.figures)):
        print(f"wrote {path}")
    write_reports(Path(args.results), args.scale, Path(args.figures))
    for failure in failures:
        print(f"goalgan: error: run failed: {failure}", file=sys.stderr)
    return 1 if failures else 0


def _sweep(args: argparse.Namespace) -> int:
    from goalgan_core.study import budget, grid, sweep

    specs = grid.expand_grid(args.envs, args.methods, grid.parse_seeds(args.seeds), args.dims)
    overrides = parse_overrides(args.overrides)
    if args.dry_run:
        table, total = budget.dry_run(specs, args.scale, args.profile, args.out, overrides)
        budget.print_table(table)
        print(f"{len(specs)} runs, {int((table['state'] == 'done').sum())} done; projected {total / 3600:.2f} h of "
              f"one core, about {total / 3600 / max(1, args.jobs):.2f} h with {args.jobs} jobs")
        return 0
    print(f"sweep: {len(specs)} runs at {args.scale} scale ({args.profile} profile), {args.executor} executor, "
          f"{args.jobs} at a time -> {args.out}")
    start = time.perf_counter()
    until, deadline = _stop_condition(args)
    if args.threads is not None and args.threads < 1:
        raise ConfigError(f"--threads {args.threads} must be >= 1")
    report = sweep.run_sweep(specs, args.scale, args.profile, args.out, args.executor, args.jobs, args.ray_address,
                             progress=not args.no_progress, overrides=overrides, threads=args.threads,
                             until_iteration=until, deadline=deadline)
    print(f"\nbudget ({time.perf_counter() - start:.0f} s wall for this sweep):")
    budget.print_table(budget.budget_table(specs, args.scale, args.profile, args.out))
    print(f"{len(report.done)} run, {len(report.stopped)} stopped by the stop condition (continue: the same "
          f"command), {len(report.skipped)} already complete, {len(report.failed)} failed")
    for spec, error in report.failed:
        print(f"goalgan: error: run failed: {spec.task}/{spec.method}/seed_{spec.seed}: {error}", file=sys.stderr)
    return 1 if report.failed else 0


def _grid(args: argparse.Namespace) -> int:
    """``goalgan grid NAME``: print where its runs stand (``--status``, ``--dry-run`` with the cost
    left), or advance it until the stop condition."""
    from goalgan_core.study.grids import grid

    chosen = grid(args.name)
    if args.status or args.dry_run:
        import pandas as pd

        rows = chosen.status(args.out)
        table = pd.DataFrame(rows).fillna("")  # a column only some rows have (the recomputes' "why")
        print((table if args.dry_run or table.empty else table.drop(columns="left_h")).to_string(index=False), flush=True)
        if args.dry_run:
            print(f"about {sum(r['left_h'] for r in rows):.1f} core-hours left (each run at its method's measured "
                  "seconds per outer iteration on its task)")
        return 0
    if args.jobs < 1 or args.threads < 1:
        raise ConfigError(f"--jobs {args.jobs} and --threads {args.threads} must be >= 1")
    _, deadline = _stop_condition(args)
    rows = chosen.load().status(args.out)
    left = sum(r["done"] < r["total"] for r in rows)
    print(f"grid {args.name}: {left} of {len(rows)} runs unfinished, {args.jobs} at a time -> {args.out}", flush=True)
    reports = chosen.advance(args.out, args.jobs, args.threads, deadline, progress=not args.no_progress)
    failed = [f for r in reports for f in r.failed]
    for spec, error in failed:
        print(f"goalgan: error: run failed: {spec.task}/{spec.method}/seed_{spec.seed}: {error}", file=sys.stderr)
    return 1 if failed else 0


def _figures(args: argparse.Namespace) -> int:
    from goalgan_core.study.notebook_runner import run_figures

    if args.jobs < 1:
        raise ConfigError(f"--jobs {args.jobs} must be >= 1")
    only = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
    failures = run_figures(args.scale, only, args.jobs, args.results, args.figures, compute=not args.no_compute,
                           unfinished=args.unfinished)
    for failure in failures:
        print(f"goalgan: error: figure failed: {failure}", file=sys.stderr)
    return 1 if failures else 0


def _config(args: argparse.Namespace) -> int:
    import json

    from goalgan_core.config import config_keys
    from goalgan_core.profiles import build_config

    if args.profiles:
        from goalgan_core.profiles import profile_tables_markdown

        print(profile_tables_markdown(), end="")
        return 0
    if args.list:
        for row in config_keys():
            rule = f" [{row['rule']}]" if row["rule"] else ""
            print(f"{row['key']:32s} {row['type']:22s} default {row['default']:14s} {row['doc']}{rule}")
        return 0
    cfg = build_config(env=args.env, method=args.method, seed=args.seed, scale=args.scale, profile=args.profile,
                       dim=args.dim, maze_file=args.maze_file, overrides=parse_overrides(args.overrides))
    print(json.dumps(cfg.to_dict(), indent=2, sort_keys=True, default=str))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from pathlib import Path

    from goalgan_core.study.reproduce import reference_runs, reproduce, shipped_runs

    runs = [Path(d) for d in args.run_dirs]
    if args.reference:
        reference = reference_runs(args.reference)
        if not reference:
            raise ConfigError(f"{args.reference} holds no reference runs ({args.reference}/reference/); "
                              "name the results tree that has them")
        runs += reference
    if args.shipped:
        runs += shipped_runs(args.shipped, args.method)[:args.cheapest]
    if not runs:
        raise ConfigError("name the run directories to reproduce, --shipped RESULTS for every run of a results "
                          "tree, or --reference RESULTS for its reference runs")
    until = getattr(args, "until_iteration", None)  # ant-queue has no --until-iteration
    if until is not None and until < 0:
        raise ConfigError(f"--until-iteration {until} must be >= 0")
    if args.jobs < 1:
        raise ConfigError(f"--jobs {args.jobs} must be >= 1")
    outs = [None if args.out is None else Path(args.out) / "_".join(run.resolve().parts[-5:]) for run in runs]
    differ = 0
    with contextlib.ExitStack() as stack:
        if args.jobs == 1 or len(runs) == 1:
            verdicts = (reproduce(run, out, progress=not args.no_progress, until_iteration=until)
                        for run, out in zip(runs, outs))
        else:  # one process per run (spawned: each pins its kernels as a fresh goalgan process does), in order
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            pool = stack.enter_context(ProcessPoolExecutor(min(args.jobs, len(runs)),
                                                           mp_context=multiprocessing.get_context("spawn")))
            verdicts = pool.map(reproduce, runs, outs, [False] * len(runs), [until] * len(runs))
        for run, verdict in zip(runs, verdicts):
            print(f"{run}: {verdict} (recomputed run: {verdict.out_dir})", flush=True)
            differ += verdict.first_difference is not None
    if len(runs) > 1:
        print(f"reproduced {len(runs)} runs: {len(runs) - differ} identical, {differ} differ")
    return 0 if differ == 0 else 1


def _show(args: argparse.Namespace) -> int:
    from goalgan_core.results import RunStore

    store = RunStore(args.run_dir)
    store.read_manifest()
    metrics = store.read_metrics()
    cols = [c for c in ("outer_iteration", "coverage", "env_steps", "wall_time_s", "frac_low", "frac_goid",
                        "frac_high", "replay_size") if c in metrics]
    print(metrics[cols].to_string(index=False))
    return 0


def _costs(args: argparse.Namespace) -> int:
    from pathlib import Path

    from goalgan_core.study.costs import markdown, method_costs

    if not (Path(args.results) / args.scale / args.profile).is_dir():
        raise ConfigError(f"--results {args.results} holds no {args.scale}/{args.profile} runs; "
                          "point it at a results tree (default: results)")
    table = method_costs(args.results, args.scale, args.profile, args.tasks)
    if table.empty:
        raise ConfigError(f"no stored {args.scale}-scale run of {', '.join(args.tasks)} has finished an outer "
                          "iteration after iteration 0")
    print(markdown(table))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
