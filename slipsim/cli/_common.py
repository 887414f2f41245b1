"""The options several subcommands share, spelled one way everywhere.

Each helper adds one option with its canonical spelling, metavar and checked
type (:mod:`slipsim.cli._args`), so ``slipsim run``, ``montecarlo``, ``observe``
and the others accept ``-o/--out``, ``--seed S``, ``--workers K``, ``-q/--quiet``
and ``--no-figures`` the same way. Old spellings (``reproduce --output``,
``sweep --no-progress``, ``run/observe --no-figure``, ``bench --json FILE``)
stay accepted as hidden aliases: they set the same destination and are not
shown by ``--help``. ``tests/test_cli_options.py`` checks every subcommand
against :data:`SPELLINGS`.
"""

from __future__ import annotations

import argparse

from slipsim.cli._args import integer, number

__all__ = ["SPELLINGS", "MAX_SEED", "input_argument", "out_option", "seed_option", "workers_option",
           "scheduler_option", "quiet_option", "figures_option", "duration_option", "object_option"]

# diagrams.schema.MAX_SEED (2^52), not imported: ``slipsim --help`` must not load the simulator
MAX_SEED = 2**52
MAX_WORKERS = 1024

# canonical option -> (its short form, admissible metavars (() for a flag), old spellings kept as hidden aliases)
SPELLINGS: dict[str, tuple[str | None, tuple[str, ...], tuple[str, ...]]] = {
    "--out": ("-o", ("DIR", "FILE"), ("--output", "--json")),
    "--seed": (None, ("S",), ()),
    "--workers": (None, ("K",), ()),
    "--scheduler": (None, ("ADDRESS",), ()),
    "--quiet": ("-q", (), ("--no-progress",)),
    "--no-figures": (None, (), ("--no-figure",)),
    "--duration": (None, ("T",), ()),
    "--object": (None, ("NAME",), ()),
}


def _alias(parser: argparse.ArgumentParser, spelling: str, dest: str, **kw) -> None:
    """An old spelling of an option: same destination, not shown by --help."""
    parser.add_argument(spelling, dest=dest, default=argparse.SUPPRESS, help=argparse.SUPPRESS, **kw)


def input_argument(parser: argparse.ArgumentParser, help: str, *, nargs: str | None = None) -> None:
    """The positional input file ``FILE`` (a diagram, a log, a campaign)."""
    parser.add_argument("file", metavar="FILE", nargs=nargs, help=help)


def out_option(parser: argparse.ArgumentParser, help: str, *, default: str | None = None, file: bool = False,
               required: bool = False, aliases: tuple[str, ...] = ()) -> None:
    """``-o/--out DIR`` (or ``FILE`` with ``file=True``) into ``args.out``."""
    parser.add_argument("-o", "--out", dest="out", metavar="FILE" if file else "DIR", default=default,
                        required=required, help=help)
    for a in aliases:
        _alias(parser, a, "out", metavar="FILE" if file else "DIR")


def seed_option(parser: argparse.ArgumentParser, help: str, *, default: int | None = 0, high: int = MAX_SEED - 1) -> None:
    """``--seed S``: a non-negative integer up to ``high`` into ``args.seed``."""
    parser.add_argument("--seed", type=integer(0, high), default=default, metavar="S", help=help)


def workers_option(parser: argparse.ArgumentParser, help: str = "local worker processes (default: every core; 1: this process)") -> None:
    """``--workers K``: an integer in [1, 1024] (None: every core) into ``args.workers``."""
    parser.add_argument("--workers", type=integer(1, MAX_WORKERS), default=None, metavar="K", help=help)


def scheduler_option(parser: argparse.ArgumentParser) -> None:
    """``--scheduler ADDRESS``: a Dask scheduler to run on instead of local processes."""
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None, help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")


def quiet_option(parser: argparse.ArgumentParser, help: str, *, aliases: tuple[str, ...] = ()) -> None:
    """``-q/--quiet`` into ``args.quiet``: no progress display (results are still printed)."""
    parser.add_argument("-q", "--quiet", dest="quiet", action="store_true", help=help)
    for a in aliases:
        _alias(parser, a, "quiet", action="store_true")


def figures_option(parser: argparse.ArgumentParser, help: str, *, aliases: tuple[str, ...] = ()) -> None:
    """``--no-figures`` into ``args.no_figures``."""
    parser.add_argument("--no-figures", dest="no_figures", action="store_true", help=help)
    for a in aliases:
        _alias(parser, a, "no_figures", action="store_true")


def duration_option(parser: argparse.ArgumentParser, help: str = "simulated time (s), overrides the file") -> None:
    """``--duration T``: a finite time in (0, 1e9] s (diagrams.schema.MAX_TIME) into ``args.duration``."""
    parser.add_argument("--duration", type=number(0, 1e9, low_open=True), default=None, metavar="T", help=help)


def object_option(parser: argparse.ArgumentParser, help: str) -> None:
    """``--object NAME``: a contact preset of Table 2 (e.g. aluminum_can) into ``args.object``."""
    parser.add_argument("--object", default=None, metavar="NAME", help=help)
