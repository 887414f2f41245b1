"""``slipsim bench``: run the simulator benchmark (benchmarks/bench_sim.py)."""

from __future__ import annotations

import argparse

from slipsim.cli._args import number
from slipsim.cli._common import out_option

HELP = "benchmark the simulator against python-control (times, ratios, differences)"
DESCRIPTION = """\
Run benchmarks/bench_sim.py: the same diagram (default slip_avoidance) simulated
by python-control's input_output_response on diagrams.to_iosys (LSODA and RK45),
by slipsim with every block continuous, and by slipsim at the real rates, in one
process. Prints times, speed ratios, the largest differences between the
python-control and slipsim trajectories of f_n, omega and z_hat, and the cold and
warm compile times. LSODA runs over the whole duration (about a minute), RK45 over
5 s (--rk45-horizon) unless --full; each ratio compares equal horizons. Needs a source checkout
(the benchmarks/ folder); --all also runs the other benchmarks/bench_*.py."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--diagram", default="slip_avoidance", metavar="FILE", help="diagram YAML file, or a shipped diagram name")
    parser.add_argument("--horizon", type=number(0, 1e6, low_open=True), default=None, help="LSODA horizon (s), default the whole duration")
    parser.add_argument("--rk45-horizon", type=number(0, 1e6, low_open=True), default=5.0, help="RK45 horizon (s), default 5")
    parser.add_argument("--full", action="store_true", help="python-control over the whole duration (slow)")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-compile measurements")
    out_option(parser, "also write the numbers to this JSON file", file=True, aliases=("--json",))
    parser.add_argument("--all", action="store_true", help="also run every other benchmarks/bench_*.py")


def _load(path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"slipsim_bench_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # our own benchmark scripts, from the checkout
    return mod


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from slipsim import diagrams
    from slipsim.cli._output import check_out_file

    diagrams.load(args.diagram)  # a bad name or file: one line, before any work
    if args.out:
        check_out_file(args.out)
    root = Path(__file__).resolve().parents[2] / "benchmarks"
    main = root / "bench_sim.py"
    if not main.is_file():
        raise OSError(f"{main}: not found (slipsim bench needs a source checkout with benchmarks/)")
    argv = ["--diagram", args.diagram, "--rk45-horizon", str(args.rk45_horizon)]
    if args.horizon is not None:
        argv += ["--horizon", str(args.horizon)]
    if args.full:
        argv.append("--full")
    if args.no_cold:
        argv.append("--no-cold")
    if args.out:
        argv += ["--json", args.out]
    rc = int(_load(main).main(argv) or 0)
    if args.all:
        for other in sorted(root.glob("bench_*.py")):
            if other.name == main.name:
                continue
            print(f"\n== {other.name}")
            mod = _load(other)
            if hasattr(mod, "main"):
                try:
                    rc = max(rc, int(mod.main([]) or 0))
                except SystemExit as exc:  # argparse-based scripts
                    rc = max(rc, int(exc.code or 0))
    return rc
