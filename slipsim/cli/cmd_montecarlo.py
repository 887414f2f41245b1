"""``slipsim montecarlo``: a Monte-Carlo robustness study of a diagram."""

from __future__ import annotations

import argparse

from slipsim.cli._args import integer, number
from slipsim.cli._common import input_argument, out_option, seed_option, workers_option, scheduler_option, quiet_option, figures_option, duration_option

HELP = "Monte-Carlo robustness study: N runs with varied parameters, Parquet table, figures"
DESCRIPTION = """\
Run the diagram FILE (a path or a shipped name) N times with parameters drawn from
named, seeded distributions, and summarise every run:

  slipsim montecarlo exp1_big_resin --samples 1000 \\
      --vary 'slider.mu=normal(0.85,0.03)' --vary 'load.mass=uniform(0.6,0.8)' \\
      --vary 'load.pulses[0,2]=uniform(1.5,2.5)' -o mc-exp1

--vary KEY=DIST(ARGS): KEY is block.param, or block.param[row,column] for an entry
of a table (load.pulses[0,2]: the force of the first disturbance pulse); DIST is
normal(mean,std), truncnormal(mean,std,low,high), uniform(low,high),
loguniform(low,high), lognormal(median,gsd), triangular(low,mode,high),
choice(v1,v2,...) or const(v), in the parameter's SI unit. Draws are a function of
--seed and the key; each run also gets its own noise seed (--fixed-seed keeps the
file's). Everything is checked before any run: an unknown parameter, a
distribution reaching outside the parameter's range or a value a block rejects is
a one-line error.

Per run (for the paper's loop; --metric NAME=REDUCTION(block.signal[,x]) replaces
them; found by the roles the blocks declare, so any plant with the slip role works):
slip_rotation (rad) and slip_translation (m) as excursions of the plant's
theta and slip, f_n_peak and f_n_final (N), S_peak, S_mean, S_at_limit, settle_f_n
(s), and whether the run stopped (NaN/Inf or integrator failure: status and error).
A run fails when any --fail criterion holds (default: slip_translation>0.001 or
slip_rotation>0.01745, 1 mm or 1 degree).

Writes into DIR (default slipsim-montecarlo/<diagram>): runs.parquet (one row per
run; pandas.read_parquet reads it), study.json, parts/ (one Parquet file per
finished chunk), summary.json and summary.md, distributions.png, p_fail.png and
worst/ (the --worst worst runs re-simulated with full traces, each checked to
reproduce its row). An interrupted study resumes: run the same command again.

Runs on local processes (--workers, default every core) or, with --scheduler
ADDRESS, on a Dask distributed cluster (same numbers bit for bit).

Exit status: 0 done, 2 bad specification (one line), 130 interrupted (resumable)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    input_argument(parser, "diagram YAML file, or a shipped diagram name")
    parser.add_argument("--samples", "-n", type=integer(1, 10**9), required=True, metavar="N", help="number of runs")
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=DIST(ARGS)", help="a varied parameter (repeatable)")
    seed_option(parser, "study seed: draws and per-run noise seeds (default 0)")
    parser.add_argument("--fixed-seed", action="store_true", help="every run keeps the diagram's noise seed")
    parser.add_argument("--metric", action="append", default=[], metavar="NAME=RED(SIGNAL)", help="a per-run metric (repeatable; replaces the defaults)")
    parser.add_argument("--fail", action="append", default=[], metavar="METRIC>X", help="a failure criterion (repeatable)")
    duration_option(parser)
    parser.add_argument("--max-substeps", type=integer(1, 10**9), default=None, metavar="K",
                        help="integrator substeps allowed per base step (default: the diagram's); a lower cap stops hopeless runs sooner")
    out_option(parser, "output directory (default slipsim-montecarlo/<name>)")
    workers_option(parser)
    scheduler_option(parser)
    parser.add_argument("--scheduler-timeout", type=number(0, 1e6, low_open=True), default=10.0, metavar="S", help="time the scheduler has to answer (s, default 10)")
    parser.add_argument("--chunk", type=integer(1, 10**6), default=25, metavar="C", help="runs per task and per part file (default 25)")
    parser.add_argument("--worst", type=integer(0, 1000), default=3, metavar="K", help="worst runs re-simulated with full traces (default 3)")
    parser.add_argument("--overwrite", action="store_true", help="start afresh in a directory holding another study")
    figures_option(parser, "table and summary only")
    quiet_option(parser, "no progress")


def _spec(args, d):
    from slipsim.analysis.paper.robustness_metrics import default_criteria, default_metrics
    from slipsim.analysis.studies.distributions import parse_vary
    from slipsim.analysis.studies.metrics import parse_criterion, parse_metric

    vary = [parse_vary(v) for v in args.vary]
    metrics = [parse_metric(m) for m in args.metric] or default_metrics(d)
    if not metrics:
        raise ValueError(f"{d.source}: no default metrics for this diagram (no block declares the roles slip, grasp_force or slip_indicator); give --metric")
    criteria = [parse_criterion(c) for c in args.fail] if args.fail else (default_criteria(metrics) if not args.metric else [])
    return vary, metrics, criteria


def run(args: argparse.Namespace) -> int:
    import sys
    import time
    from pathlib import Path

    from slipsim import diagrams
    from slipsim.analysis.studies import fig_montecarlo as fig
    from slipsim.analysis.studies.montecarlo import prepare
    from slipsim.diagrams.batch import make_executor
    from slipsim.cli._output import check_out_dir

    from slipsim.cli.cmd_run import _resolve

    t0 = time.perf_counter()
    d = diagrams.load(_resolve(args.file))
    out = check_out_dir(args.out if args.out else Path("slipsim-montecarlo") / Path(d.source).stem)  # before any work
    if args.duration is not None:
        d = d.replace(duration=args.duration)
    if args.max_substeps is not None:
        d = d.replace(solver={"max_substeps": args.max_substeps})
    vary, metrics, criteria = _spec(args, d)
    study = prepare(d, vary, samples=args.samples, seed=args.seed, metrics=metrics, criteria=criteria,
                    per_run_seeds=not args.fixed_seed, chunk_size=args.chunk)
    executor = make_executor(args.scheduler, args.workers, timeout=args.scheduler_timeout)  # a silent scheduler: one line, before any run
    if not args.quiet:
        where = f"Dask at {args.scheduler}" if args.scheduler else f"{executor.workers} local process(es)"
        print(f"{d.source}: {args.samples} runs of {d.duration:g} s on {where} -> {out}", file=sys.stderr)
    try:
        df = study.run(out, executor=executor, progress=not args.quiet, overwrite=args.overwrite)
    except KeyboardInterrupt:
        print(f"slipsim montecarlo: interrupted; finished chunks are in {out}/parts: run the same command to resume",
              file=sys.stderr)
        return 130
    finally:
        executor.close()
    wall = time.perf_counter() - t0
    summary = fig.summarise(study, df)
    summary["wall_s"] = wall
    summary["this_run"] = study.last_run
    if not args.no_figures:
        fig.plot_distributions(study, df, out / "distributions.png")
        fig.plot_p_fail(study, df, out / "p_fail.png")
        summary["worst"] = fig.worst_runs(study, df, out / "worst", args.worst)
    fig.write_summary(summary, out)
    print(f"{summary['runs']} runs ({summary['stopped']} stopped): {summary['failed']} failed, P(fail) = "
          f"{summary['p_fail']:.4g} [{summary['p_fail_95ci'][0]:.3g}, {summary['p_fail_95ci'][1]:.3g}]; "
          f"{wall:.1f} s; {out / 'runs.parquet'}")
    return 0
