"""``slipsim run``: simulate a diagram and write its signals, a figure and a summary."""

from __future__ import annotations

import argparse

from slipsim.cli._common import input_argument, out_option, seed_option, quiet_option, figures_option, duration_option

HELP = "simulate a diagram: signals (CSV, NPZ), a figure and summary.json"
DESCRIPTION = """\
Simulate the closed loop of a YAML diagram FILE (a path, or the name of a shipped
diagram such as slip_avoidance or pivoting) with every block at its own rate:
continuous plant and finger, 1 kHz robot, 500 Hz sensor/estimators/controller,
50 Hz gripper command (fixed-step multi-rate, zero-order hold between rates).
The file is validated first; a bad file gives one line FILE:LINE: field: problem.

Writes into DIR (default slipsim-run/<diagram name>): signals.csv and signals.npz
(every logged signal, SI units), meta.json (the diagram text, resolved parameters,
seed, rates, solver, library versions), figure.png (the diagram's plot panels;
torques in N*mm) and summary.json (final and peak value of each logged signal).

--continuous runs the continuous idealisation instead (every block dt = 0, the
system that `diagrams.to_iosys` hands to python-control).

Nothing is written unless the run and every output succeed: the files are written
to a temporary folder next to DIR and moved into DIR at the end. A log that would
not fit in memory is refused before the run, with its size and the way out.

Exit status: 0 done, 2 bad file or option (one line), 3 the run stopped (a NaN or
Inf appeared, or the integrator gave up: one line with time, block and signal)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    input_argument(parser, "diagram YAML file, or a shipped diagram name")
    out_option(parser, "output directory (default slipsim-run/<name>)")
    duration_option(parser)
    seed_option(parser, "noise seed, overrides the file", default=None)
    parser.add_argument("--continuous", action="store_true", help="all blocks continuous (dt = 0): the continuous idealisation")
    figures_option(parser, "skip figure.png", aliases=("--no-figure",))
    quiet_option(parser, "no progress bar, no summary lines")


def run(args: argparse.Namespace) -> int:
    import sys
    import time
    from pathlib import Path

    from slipsim import diagrams, jsonio
    from slipsim.diagrams.figure import plot_result, summary

    from slipsim.cli._output import check_out_dir, staged_dir

    t0 = time.perf_counter()
    d = diagrams.load(_resolve(args.file))
    changes = {}
    if args.duration is not None:
        changes["duration"] = args.duration
    if args.seed is not None:
        changes["seed"] = args.seed
    if changes:
        d = d.replace(**changes)
    out = check_out_dir(args.out if args.out else Path("slipsim-run") / Path(d.source).stem)
    try:
        result = diagrams.simulate(d, continuous=args.continuous, progress=not args.quiet)
    except diagrams.SimulationError as exc:
        # the diagram was valid but the run hit NaN/Inf or the integrator gave up:
        # one line naming time, block and signal, exit status 3
        if getattr(args, "debug", False):
            raise
        print(f"slipsim run: simulation stopped: {' '.join(str(exc).split())}", file=sys.stderr)
        return 3
    summ = summary(d, result)
    with staged_dir(out, stale=("figure.png",)) as tmp:
        result.save(tmp)
        jsonio.write(tmp / "summary.json", summ)
        if not args.no_figures:
            plot_result(d, result, tmp / "figure.png")
    if not args.quiet:
        rt = result.meta["timing_s"]["run"]
        ct = result.meta["timing_s"].get("compile_or_load", 0.0)
        print(
            f"{d.source}: simulated {d.duration:g} s in {rt:.2f} s after {ct:.2f} s compiling or loading "
            f"({'continuous idealisation' if args.continuous else 'real rates'}; "
            f"{len(result.signals)} signals, {result.t.size} samples); total {time.perf_counter() - t0:.1f} s"
        )
        for name in summ["key"][:8]:
            s = summ["signals"][name]
            print(f"  {name:28s} final {s['final']:11.5g}  peak {s['peak_abs']:11.5g} at {s['t_peak']:.3f} s  ({s['unit']})")
        print(f"wrote {out}/ (signals.csv, signals.npz, meta.json, summary.json{'' if args.no_figures else ', figure.png'})")
    return 0


def _resolve(name: str):
    """A path as given, else a shipped diagram name; a clear OSError otherwise."""
    from pathlib import Path

    from slipsim import diagrams

    p = Path(name)
    if p.exists():
        return p
    if not name.endswith((".yaml", ".yml")):
        try:
            return diagrams.shipped(name)
        except OSError:
            pass
    shipped = ", ".join(diagrams.list_shipped())
    raise OSError(f"{name}: no such file (shipped diagrams: {shipped})")
