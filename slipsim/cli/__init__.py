"""The ``slipsim`` command line.

Each subcommand lives in its own module ``slipsim.cli.cmd_<name>`` exposing ``HELP``
(one line), ``DESCRIPTION`` (the ``--help`` text), ``add_arguments(parser)`` and
``run(args) -> int``. Modules keep heavy imports inside ``run`` so that
``slipsim --help`` stays quick. User errors (bad files, bad parameters) are
``ValueError``/``OSError``: they print one line and exit with status 2 (a bad
option too: argparse's errors are one line); ``--debug`` shows the traceback
instead. Anything else is a bug: one line ``internal error`` and status 70.
Outputs are all-or-nothing (:mod:`slipsim.cli._output`).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Order is the order shown by --help.
COMMANDS = (
    "reproduce",
    "run",
    "validate",
    "blocks",
    "analyze",
    "sweep",
    "montecarlo",
    "campaign",
    "identify",
    "observe",
    "bench",
    "grasp",
    "cache",
)


def _load(name: str):
    try:
        return importlib.import_module(f"slipsim.cli.cmd_{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"slipsim.cli.cmd_{name}":
            return None  # command not built yet
        raise


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``slipsim CMD: error: ...``), status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        msg = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {msg} (see {self.prog} --help)\n")

    def _get_option_tuples(self, option_string: str) -> list:
        # an abbreviation of an option and of its hidden old spelling (--no-fig:
        # --no-figures, --no-figure) does one thing (same destination, kind and
        # constant): not ambiguous
        seen: set[tuple] = set()
        out = []
        for t in super()._get_option_tuples(option_string):
            key = (t[0].dest, type(t[0]), repr(t[0].const))
            if key not in seen:
                seen.add(key)
                out.append(t)
        return out


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="slipsim",
        description=(
            "Model-based robotic slip control (Costanzo, De Maria, Natale, Appl. Sci. 2023): "
            "simulate, reproduce and analyse the slip controller of the paper's Figure 6."
        ),
    )
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks for errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        mod = _load(name)
        if mod is None:
            continue
        p = sub.add_parser(name, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP))
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a bad option (its one line printed): a status, as from a command
        if exc.code in (0, None):  # --help
            raise
        return int(exc.code)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print("slipsim: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        if args.debug:
            raise
        print(f"slipsim {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError:
        if args.debug:
            raise
        print(f"slipsim {args.command}: error: out of memory (a smaller problem: shorter run, fewer signals or points)", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: still one line for the user, the traceback with --debug
        if args.debug:
            raise
        print(f"slipsim {args.command}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              f"(run with --debug for the traceback)", file=sys.stderr)
        return 70


def _one_line(exc: BaseException, limit: int = 500) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    return msg if len(msg) <= limit else msg[: limit - 3] + "..."


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
