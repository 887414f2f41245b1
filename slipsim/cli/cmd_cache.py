"""``slipsim cache``: where the compiled-code cache is, how big, and cleaning it."""

from __future__ import annotations

import argparse

from slipsim.cli._args import number

HELP = "show (info), clean (prune), empty (clear) or fill (warm) the compiled-code cache"
DESCRIPTION = """\
The compiled-code cache holds numba's machine code of slipsim's kernels and run
loop, and memoised results (memo/: the contact's k(zeta) and tables)
($SLIPSIM_CACHE_DIR, else $XDG_CACHE_HOME/slipsim, else ~/.cache/slipsim).
  info   its directory, size, entries, and what a prune would remove (default)
  prune  remove stale entries, compiled or memo (modules gone, edited sources,
         other numba or Python versions, orphan and abandoned files), then the
         least recently used entries beyond the size bound (--max-mb, else
         $SLIPSIM_CACHE_MAX_MB, else 1024 MiB). slipsim also does this by itself at most once a day.
  clear  remove everything in it (it is rebuilt: the next run compiles again,
         or loads what the install shipped: slipsim/_precompiled, read-only).
  warm   compile what the given diagrams' runs link (default: every shipped
         diagram), so that their first run starts at once: for a container
         image, a cluster node's set-up, a timed session. Runs one base step each."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", nargs="?", default="info", choices=("info", "prune", "clear", "warm"),
                        help="what to do (default: info)")
    parser.add_argument("diagrams", nargs="*", metavar="DIAGRAM",
                        help="warm: diagram files or shipped names (default: every shipped diagram)")
    parser.add_argument("--max-mb", type=number(0, low_open=True), default=None, metavar="MB",
                        help="size bound for prune and info, MiB (> 0)")


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def _reasons(report) -> str:
    return ", ".join(f"{n} {why}" for why, n in sorted(report.reasons.items())) or "nothing"


def _warm(names: list[str]) -> int:
    from slipsim import diagrams
    from slipsim.diagrams.engine import SimulationError
    from slipsim.diagrams.precompile import precompile

    failed = 0
    for name in names or diagrams.list_shipped():
        try:
            r = precompile(diagrams.load(name))
        except SimulationError as exc:  # its first step failed: everything was compiled by then
            print(f"{name}: compiled (its first step failed: {exc})")
            continue
        except Exception as exc:  # noqa: BLE001 (a diagram that does not load or compile: say so, go on)
            print(f"{name}: not warmed: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
            failed += 1
            continue
        what = [f"{len(r.compiled)} of {r.kernels} kernels"] + (["the run loop"] if r.loop else []) + \
            [f"the {i} integrator" for i in r.integrators]
        done = "everything was cached" if not (r.compiled or r.loop or r.integrators) else "compiled " + ", ".join(what)
        print(f"{name}: {done} ({r.seconds:.1f} s)")
    return 1 if failed else 0


def run(args: argparse.Namespace) -> int:
    from slipsim.blocks import _numba_cache as nc

    if args.diagrams and args.action != "warm":
        raise SystemExit(f"slipsim cache {args.action}: takes no diagram (only warm does)")
    if args.action in ("warm", "clear") and args.max_mb is not None:
        raise SystemExit(f"slipsim cache {args.action}: --max-mb is for info and prune")
    if args.action == "warm":
        return _warm(args.diagrams)

    limit = None if args.max_mb is None else int(args.max_mb * 2**20)
    if args.action == "clear":
        r = nc.clear()
        print(f"{nc.cache_dir()}: removed {r.removed_files} files ({_mib(r.removed_bytes)})")
    elif args.action == "prune":
        r = nc.prune(limit=limit)
        print(f"{nc.cache_dir()}: removed {r.removed_files} files ({_mib(r.removed_bytes)}: {_reasons(r)}); "
              f"kept {r.kept_entries} entries ({_mib(r.kept_bytes)}; memo {r.memo_entries}, {_mib(r.memo_bytes)})")
    else:
        r = nc.prune(dry_run=True, limit=limit)
        print(f"cache directory: {nc.cache_dir()}")
        print(f"this numba and Python: {nc.numba_dir().name}")
        from slipsim.blocks._shipped_cache import describe

        print(f"shipped with the install: {describe(nc.numba_dir().name)}")
        print(f"entries in use: {r.kept_entries} ({_mib(r.kept_bytes)}), of them memoised results "
              f"(memo/): {r.memo_entries} ({_mib(r.memo_bytes)})")
        print(f"a prune would remove: {r.removed_files} files ({_mib(r.removed_bytes)}: {_reasons(r)})")
    return 0
