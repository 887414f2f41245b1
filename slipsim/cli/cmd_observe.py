"""``slipsim observe``: replay a recorded wrench log through the estimator and controller."""

from __future__ import annotations

import argparse

from slipsim.cli._args import number
from slipsim.cli._common import input_argument, out_option, quiet_option, figures_option, object_option

HELP = "replay a recorded tactile log (CSV, NPZ, ROS 1/2 bag): omega_hat, c~, S, f_ref offline"
DESCRIPTION = """\
Run the CoR estimator (13)-(16), the velocity observer (21)-(22), the slippage
indicator (37) and the controller's force reference (34)-(36) offline on a recorded
wrench stream FILE: what the slip controller would have estimated and commanded on
a log from a real gripper. The blocks and their parameters are those of a closed-loop
diagram (--diagram, default the shipped slip_avoidance), cut at the tactile sensor.

Inputs (SI units unless said): f_t (N), tau (N*m, about the contact normal), f_n (N),
optional ground-truth omega (rad/s) for the observer's RMSE.
  CSV/TSV/NPZ: a header line of names, optionally with units ('tau [N*mm]'); a time
    column (t/time/stamp/timestamp, or --time); other spellings with --f-t/--tau/
    --f-n/--omega COLUMN; units the header does not give with --unit tau=N*mm.
  ROS 1 bag (.bag) or ROS 2 bag folder: --wrench-topic (geometry_msgs/WrenchStamped:
    f_n = |F along --normal-axis|, tau = torque about it, f_t = norm of the tangential
    force or one signed axis with --tangential) or --array-topic
    (std_msgs/Float64MultiArray with --layout f_t,tau,f_n); --omega-topic
    (std_msgs/Float64 or geometry_msgs/TwistStamped). Header stamps unless
    --receive-stamps.

Writes into DIR (default slipsim-observe/<file name>), all or nothing: observe.csv and
observe.npz (t and every input and output column), summary.json (RMSE against omega
when given, S statistics, force reference), observe.png (the paper's Figure 5/11
layout). Bad logs (missing topics or columns, gaps, non-monotonic stamps, NaN,
implausible units) stop with one line naming the file and the place; exit status 2."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    input_argument(parser, "recorded log: .csv/.tsv/.txt, .npz, a ROS 1 .bag or a ROS 2 bag folder")
    out_option(parser, "output directory (default slipsim-observe/<name>)")
    parser.add_argument("--diagram", default="slip_avoidance", metavar="FILE",
                        help="closed-loop diagram whose estimator and controller replay the log (default slip_avoidance)")
    parser.add_argument("--set", action="append", default=[], metavar="BLOCK.PARAM=VALUE",
                        help="override a parameter of the diagram (repeatable), e.g. observer.l=2000")
    object_option(parser, "contact object of the estimator side (sets 'object' on every block that has it)")
    parser.add_argument("--rate", type=number(0, 1e6, low_open=True), default=None, metavar="HZ",
                        help="run the estimator at this rate (Hz) instead of the diagram's (default: the diagram's)")
    parser.add_argument("--max-gap", type=number(0, 1e9, low_open=True), default=None, metavar="S",
                        help="longest accepted interval between samples (s; default five median periods)")
    g = parser.add_argument_group("tables (CSV, NPZ)")
    g.add_argument("--time", default=None, metavar="COL", help="time column (s)")
    for sig, unit in (("f_t", "N"), ("tau", "N*m"), ("f_n", "N"), ("omega", "rad/s")):
        g.add_argument(f"--{sig.replace('_', '-')}", dest=f"col_{sig}", default=None, metavar="COL",
                       help=f"column holding {sig} ({unit}) if not named '{sig}'")
    g.add_argument("--unit", action="append", default=[], metavar="SIG=UNIT",
                   help="unit of a column whose header gives none (e.g. tau=N*mm, f_n=mN); converted to SI")
    g = parser.add_argument_group("ROS bags")
    g.add_argument("--wrench-topic", default=None, metavar="TOPIC", help="geometry_msgs/WrenchStamped topic")
    g.add_argument("--array-topic", default=None, metavar="TOPIC", help="std_msgs/Float64MultiArray topic")
    g.add_argument("--layout", default="f_t,tau,f_n", metavar="NAMES",
                   help="signals in the array's data, in order (default f_t,tau,f_n; may include omega)")
    g.add_argument("--omega-topic", default=None, metavar="TOPIC", help="ground-truth velocity (rad/s): Float64 or TwistStamped")
    g.add_argument("--normal-axis", default="z", choices=("x", "y", "z"), help="sensor axis along the grasp normal (default z)")
    g.add_argument("--tangential", default="norm", choices=("norm", "x", "y", "z"),
                   help="f_t as the norm of the tangential force (default) or one signed axis")
    g.add_argument("--receive-stamps", action="store_true", help="use the bag's receive times, not header stamps")
    figures_option(parser, "skip observe.png", aliases=("--no-figure",))
    quiet_option(parser, "no progress, no summary lines")


def _pairs(items: list[str], what: str) -> dict[str, str]:
    out = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k.strip() or not v.strip():
            raise ValueError(f"{what}: expected NAME=VALUE, got {item!r}")
        out[k.strip()] = v.strip()
    return out


def _number_or_text(v: str):
    import yaml

    return yaml.safe_load(v)  # numbers, booleans and names as YAML reads them (safe_load, never eval)


def read_log(args: argparse.Namespace):
    """The recording named by the command line (table or bag)."""
    import sys
    from pathlib import Path

    from slipsim.blocks.library.recordings import RecordingError, plausible_wrench, read_bag, read_table

    p = Path(args.file)
    units = _pairs(args.unit, "--unit")
    is_bag = p.is_dir() or p.suffix.lower() in (".bag", ".db3", ".mcap")
    if args.wrench_topic or args.array_topic or is_bag:
        if not (args.wrench_topic or args.array_topic):
            raise RecordingError("a bag needs --wrench-topic or --array-topic", where=p)

        def progress(done: int, total: int) -> None:
            if not args.quiet and total > 100000:
                print(f"\r  reading {p.name}: {done}/{total} messages", end="", file=sys.stderr, flush=True)

        rec = read_bag(p, wrench_topic=args.wrench_topic, array_topic=args.array_topic,
                       layout=[s.strip() for s in args.layout.split(",") if s.strip()],
                       omega_topic=args.omega_topic, normal_axis=args.normal_axis, tangential=args.tangential,
                       header_stamps=not args.receive_stamps, units=units, max_gap=args.max_gap, progress=progress)
        if not args.quiet and len(rec) > 100000:
            print("", file=sys.stderr)
    else:
        rename = {getattr(args, f"col_{s}"): s for s in ("f_t", "tau", "f_n", "omega") if getattr(args, f"col_{s}")}
        # units are keyed by signal name (after --f-t/--tau/... renaming)
        rec = read_table(p, time=args.time, units=units, max_gap=args.max_gap, rename=rename)
        keep = [s for s in ("f_t", "tau", "f_n", "omega") if s in rec]
        missing = [s for s in ("f_t", "tau", "f_n") if s not in rec]
        if missing:
            raise RecordingError(
                f"no column for {', '.join(missing)} (columns: {', '.join(rec.names)}; "
                "name them with --f-t/--tau/--f-n COLUMN)", where=p
            )
        rec = rec.select(keep)
    plausible_wrench(rec)
    return rec


def run(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    import numpy as np

    from slipsim import jsonio
    from slipsim.analysis.paper.fig_replay import plot_replay
    from slipsim.blocks.library.recordings import write_table
    from slipsim.analysis.paper.replay import observe
    from slipsim.cli._output import check_out_dir, staged_dir
    from slipsim.cli.cmd_run import _resolve

    overrides = {k: _number_or_text(v) for k, v in _pairs(args.set, "--set").items()}
    out = check_out_dir(args.out if args.out else Path("slipsim-observe") / Path(args.file).stem)  # before the work
    from slipsim import diagrams

    t0 = time.perf_counter()
    d = diagrams.load(_resolve(args.diagram))
    if args.object:
        overrides.update({f"{n}.object": args.object for n, bt in d.block_types.items()
                          if any(p.name == "object" for p in bt.params) and bt.name != "slider"})
    rec = read_log(args)
    t_read = time.perf_counter() - t0
    rp = observe(rec, d, rate=args.rate, params=overrides, progress=not args.quiet)
    summ = rp.summary()
    summ["file"] = str(args.file)
    summ["diagram"] = d.source
    summ["timing_s"] = {"read": t_read, "simulate": rp.result.meta["timing_s"]["run"], "total": time.perf_counter() - t0}
    summ["units"] = rp.units

    # all or nothing (the shared staging of every command's outputs)
    with staged_dir(out, stale=("observe.png",)) as tmp:
        write_table(tmp / "observe.csv", rp.columns, rp.units)
        np.savez_compressed(tmp / "observe.npz", **rp.columns)
        jsonio.write(tmp / "summary.json", summ)
        if not args.no_figures:
            s_ref = next((b.param_values.get("S_a") for b in rp.diagram.blocks.values() if b.block_type == "pi_s"), None)
            plot_replay(rp.columns, tmp / "observe.png", title=f"{Path(args.file).name} replayed through {Path(d.source).stem}",
                        s_ref=s_ref, summary=summ)
    if not args.quiet:
        print(f"{args.file}: {summ['samples']} samples, {summ['duration_s']:.6g} s replayed in "
              f"{summ['timing_s']['simulate']:.2f} s (read {t_read:.2f} s, total {summ['timing_s']['total']:.1f} s)")
        for k in ("omega_rmse_rad_s", "S_max", "fraction_S_above_1", "omega_hat_abs_max_rad_s", "f_ref_final_N", "f_ref_max_N"):
            if k in summ:
                print(f"  {k:26s} {summ[k]:.5g}")
        print(f"wrote {out}/ (observe.csv, observe.npz, summary.json{'' if args.no_figures else ', observe.png'})")
    return 0
