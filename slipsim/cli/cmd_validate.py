"""``slipsim validate``: check a diagram file without running it."""

from __future__ import annotations

import argparse

from slipsim.cli._common import input_argument, quiet_option

HELP = "check a diagram file (every error as FILE:LINE: field: problem)"
DESCRIPTION = """\
Read and fully validate a YAML diagram FILE without simulating it: YAML syntax,
unsafe tags, duplicate keys, top-level keys, block types, parameter names, kinds
and physical ranges, sample times (multiples of the base step), connections
(signal names, directions, two drivers on one input, unconnected inputs) and
algebraic loops (the blocks on the cycle are named). Prints a one-line summary
(blocks, rates, base step, execution order) and exits 0 if the file is valid, or
prints one line FILE:LINE: field: problem and exits 2."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    input_argument(parser, "diagram YAML file(s), or shipped diagram names", nargs="+")
    quiet_option(parser, "print nothing when valid")


def run(args: argparse.Namespace) -> int:
    from slipsim import diagrams

    from slipsim.cli.cmd_run import _resolve

    for f in args.file:
        d = diagrams.validate(_resolve(f))
        if args.quiet:
            continue
        rates = sorted({b.kernel.dt for b in d.blocks.values()})
        rate_txt = ", ".join("continuous" if r == 0 else f"{1 / r:g} Hz" for r in rates)
        print(
            f"{d.source}: valid: {len(d.blocks)} blocks, {len(d.connections)} connections, "
            f"rates {rate_txt}, base step {d.base_step:g} s, duration {d.duration:g} s, "
            f"{len(d.log)} logged signals"
        )
        print(f"  output order: {' -> '.join(d.output_order)}")
    return 0
