"""Benchmark: a first run's time, from an empty compiled-code cache onwards.

Every measurement is a fresh process with its own ``SLIPSIM_CACHE_DIR`` (a new
temporary folder), in this order, each row after the previous one's cache:

* ``fresh install``: an empty cache next to the compiled code the install
  ships (``slipsim/_precompiled``; built afresh by the build backend with
  ``--build-shipped``, or when it is not installed): the first diagram, and
  the second in a cache of its own. Every other row runs with
  ``SLIPSIM_PRECOMPILED=0``;
* ``cold``: empty cache, the first diagram (``--diagram``);
* ``warm``: the same diagram again, everything cached;
* ``second``: another diagram (``--second``) whose block types the first one
  had: only its few new kernels compile or load;
* ``edited``: after one block module (``--edit``) changed (a comment appended
  to its source, removed again afterwards): which kernels were recompiled.

Rows are run as ``simulate(load(NAME))`` in Python and as the command line
``slipsim run NAME -o DIR --no-figure`` (the cold CLI row from an empty cache
of its own; ``warm`` once more with the figure, to state its cost). Reported: wall and CPU seconds (the
process and its children: the loop's compile process), the load average
before the row, and for the Python rows the kernels compiled rather than
loaded (those not in the cache before the run; the parent and the compile
child share them). CPU time is the honest figure on a shared machine.

``--breakdown`` adds a sequential profile (import, load, each kernel, the
loop) from another empty cache.

Run: ``python benchmarks/bench_cold_start.py [--diagram NAME] [--second NAME] [--edit MODULE] [--build-shipped]``.

With the install's compiled code (load 1.2-1.4): fresh install 0.83 / 1.11
(exp. 4: 0.79 / 1.10, ``slipsim run`` 1.42 / 1.53), nothing compiled; empty
cache without it 8.77 / 16.94, warm 0.73 / 1.04, edited pi.py 1.75 / 3.09; the
install's compile 13.3 s wall. On the machine at half speed: fresh install
0.95, empty cache 11.47. The
older columns below were taken on faster or slower machines.

Measured on the 2-core machine (wall s / CPU s, load average), exp. 1:

=========================  ========================  ========================  ========================
case                       d4f6a37 (load 2.7-3.9)    compiled-only copies,     no reference counting,
                                                     scalar loop, memo         integrators by address
                                                     (load 4.7-4.9)            (f4ffe90, load 0.8-1.1)
=========================  ========================  ========================  ========================
cold, simulate()           15.86 / 15.50             14.59 / 13.77              6.30 / 12.05
cold, slipsim run          16.97 / 16.04             16.30 / 14.73              6.82 / 12.15
warm, simulate()            1.55 /  1.28              1.16 /  1.03              0.84 /  1.29
warm, slipsim run           2.36 /  1.61              1.99 /  1.36              1.76 /  1.96
second diagram (exp4)       1.52 /  1.24              1.13 /  0.98              0.83 /  1.28
edited pi.py                2.00 /  1.72              1.65 /  1.35              1.00 /  1.83
=========================  ========================  ========================  ========================

(the last stop's idle figures for the middle column: cold 7.46 / 13.14, warm 0.75 / 1.17.)
Same-process A/B (fresh caches, CPU s): the 23 kernels 6.55 -> 5.53 (compiled-only copies)
-> 5.1 (lean, without the reference-counting runtime); the loop 6.9 -> 6.3 (scalar) -> 4.65
(lean) -> 1.7 with the integrators compiled apart (explicit 1.1, Rosenbrock 2.1); a cold
``load()`` of exp. 1 1.23 -> 0.68 (the observer's check interpreted).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time

BREAKDOWN = r"""
import json, os, resource, sys, time
def now():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return time.perf_counter(), r.ru_utime + r.ru_stime
out = {"phases": [], "kernels": []}
def mark(name, t0):
    w, c = now()
    out["phases"].append([name, w - t0[0], c - t0[1]])
    return w, c
t = now()
from slipsim import diagrams
from slipsim.diagrams import plan as P, loop
from slipsim.diagrams._calls import kernel_address
t = mark("import slipsim.diagrams", t)
d = diagrams.load(NAME).replace(duration=0.01)
t = mark("load diagram (blocks built)", t)
plan = P.build_plan(d)
seen = []
for blk in plan.blocks.values():
    for f in (blk.kernel.output, blk.kernel.step if blk.nstates else None):
        if f is not None and f not in seen:
            seen.append(f)
            w0, c0 = now()
            kernel_address(f)
            w1, c1 = now()
            out["kernels"].append([f"{f.py_func.__module__}.{f.py_func.__qualname__}", w1 - w0, c1 - c0])
t = mark("block kernels (%d)" % len(seen), t)
import numpy as np
s = P.settings(d)
sig = P.new_signals(plan)
work = P.new_work(plan, d, (s.nsteps // s.log_every + 1, len(d.log)))
lay = P.link(plan, np.array([plan.y_index[n] for n in d.log], dtype=np.int64))
from slipsim.diagrams import warmup
with warmup.scalar_codegen():  # as simulate() compiles it
    loop.run_chunk(0, 0, lay, sig, work, s)
t = mark("run loop", t)
print(json.dumps(out))
"""

SIMULATE = r"""
import json, resource, sys, time
w0 = time.perf_counter()
from slipsim import diagrams
d = diagrams.load(NAME)
t_stale = time.perf_counter()
# what this run has to compile (in either process): kernels and loop not in the cache before it
from slipsim.diagrams import _calls, plan, warmup
from slipsim.blocks._compiled_only import compiled_copy
compiled = sorted(f"{f.py_func.__module__}.{f.py_func.__qualname__}" for f in plan.kernels_of(plan.build_plan(d))
                  if compiled_copy(f, _calls.KERNEL_SIGNATURE.args) is None)
t_stale = time.perf_counter() - t_stale
r = diagrams.simulate(d)
w = time.perf_counter() - w0 - t_stale  # the check above is the benchmark's, not the run's
heavy = [m for m in ("control", "scipy.signal", "scipy.stats", "matplotlib") if m in sys.modules]
print(json.dumps({"wall": w, "compiled": compiled, "heavy": heavy, **r.meta["timing_s"]}))
"""


# a first run as a user's: nothing before it reads the cache (a check would copy the
# shipped entries outside the timed run); what compiled is read from the cache after
PLAIN = r"""
import json, time
w0 = time.perf_counter()
from slipsim import diagrams
r = diagrams.simulate(diagrams.load(NAME))
print(json.dumps({"wall": time.perf_counter() - w0, **r.meta["timing_s"]}))
"""


def _machine_s() -> float:
    """A reference on this machine now: a 5M-iteration pure-Python loop (s), to compare runs taken
    when the machine was faster or slower (a shared machine's speed varies by 2x in an hour)."""
    t = time.perf_counter()
    s = 0
    for i in range(5_000_000):
        s += i
    return time.perf_counter() - t


def _cpu_children() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(cmd: list[str], cache: str, shipped: str = "0", **extra: str) -> tuple[float, float, str]:
    """(wall s, CPU s of the process and all its children, stdout) of one fresh process
    (``shipped``: $SLIPSIM_PRECOMPILED, the install's compiled code; "0" none; ``extra``: more variables)."""
    env = dict(os.environ, SLIPSIM_CACHE_DIR=cache, SLIPSIM_PRECOMPILED=shipped, **extra)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # an installed package has its bytecode: time it that way
    c0, w0 = _cpu_children(), time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    w, c = time.perf_counter() - w0, _cpu_children() - c0
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {out.stderr[-3000:]}")
    return w, c, out.stdout


def _python_row(name: str, cache: str) -> dict:
    w, c, out = _timed([sys.executable, "-c", SIMULATE.replace("NAME", repr(name))], cache)
    return {"wall": w, "cpu": c, **json.loads(out.strip().splitlines()[-1])}


def _cli_row(name: str, cache: str, out_dir: str, figure: bool = False, shipped: str = "0") -> dict:
    cmd = [sys.executable, "-m", "slipsim", "run", name, "-o", out_dir, "--quiet"] + ([] if figure else ["--no-figure"])
    w, c, _ = _timed(cmd, cache, shipped)
    return {"wall": w, "cpu": c}


def _compiled_in(debug: str) -> list[str]:
    """The functions numba compiled and saved, from its NUMBA_DEBUG_CACHE lines (the
    shipped entries are copied by slipsim's writer: numba logs no data save for them)."""
    out = []
    for line in debug.splitlines():
        if line.startswith("[cache] data saved to "):
            path = line.split(" to ", 1)[1].strip("'\"")
            module, name = os.path.basename(os.path.dirname(path)), os.path.basename(path)
            out.append(f"{module}.{name.split('-')[0].split('.', 1)[-1]}")
    return sorted(set(out))


def _fresh_install_row(name: str, cache: str, shipped: str) -> dict:
    w, c, out = _timed([sys.executable, "-c", PLAIN.replace("NAME", repr(name))], cache, shipped,
                       NUMBA_DEBUG_CACHE="1")  # its prints cost ~nothing
    return {"wall": w, "cpu": c, "compiled": _compiled_in(out), **json.loads(out.strip().splitlines()[-1])}


def _shipped(args, tmp: str) -> tuple[str, float | None]:
    """(the install's compiled code to measure with, seconds it took to build, None if installed)."""
    from pathlib import Path

    import slipsim

    installed = Path(slipsim.__file__).resolve().parent / "_precompiled"
    if installed.is_dir() and not args.build_shipped:
        return str(installed), None
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("slipsim_build", root / "_backend" / "slipsim_build.py")
    backend = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(backend)
    t = time.perf_counter()
    folder = backend.precompile(root, target=os.path.join(tmp, "_precompiled"))
    if folder is None:
        raise SystemExit("the build backend shipped no compiled code (see its messages above)")
    return str(folder), time.perf_counter() - t


class _Edited:
    """Append a comment line to a module's source for the duration (restored after)."""

    def __init__(self, module: str) -> None:
        spec = importlib.util.find_spec(module)
        if spec is None or not spec.origin:
            raise SystemExit(f"--edit: no module {module}")
        self.path = spec.origin

    def __enter__(self):
        with open(self.path, "rb") as fh:
            self.text = fh.read()
        with open(self.path, "ab") as fh:
            fh.write(b"\n# bench_cold_start: an edit (removed after the measurement)\n")
        return self

    def __exit__(self, *exc):
        with open(self.path, "wb") as fh:
            fh.write(self.text)


def _rows(args, tmp: str) -> list[tuple[str, str, str, dict]]:
    cache, out = os.path.join(tmp, "cache"), os.path.join(tmp, "out")
    rows = []

    def row(what: str, name: str, how: str, fn) -> None:
        la = os.getloadavg()[0]
        rows.append((what, name, how, {**fn(), "load": la}))

    def both(what: str, name: str, cli_cache: str = cache) -> None:
        row(what, name, "simulate()", lambda: _python_row(name, cache))
        row(what, name, "slipsim run --no-figure", lambda: _cli_row(name, cli_cache, out))

    shipped, built = _shipped(args, tmp)
    if built is not None:
        print(f"the install's compile (every shipped diagram, as pip install runs it): {built:.1f} s wall")
    row("fresh install", args.diagram, "simulate()",
        lambda: _fresh_install_row(args.diagram, os.path.join(tmp, "cache-fresh"), shipped))
    row("fresh install", args.diagram, "slipsim run --no-figure",
        lambda: _cli_row(args.diagram, os.path.join(tmp, "cache-fresh-cli"), out, shipped=shipped))
    row("fresh install", args.second, "simulate()",
        lambda: _fresh_install_row(args.second, os.path.join(tmp, "cache-fresh-2"), shipped))
    # the rest without the install's compiled code: what compiles, and when
    both("cold (empty cache)", args.diagram, cli_cache=os.path.join(tmp, "cache-cli"))  # two empty caches
    both("warm", args.diagram)
    row("warm", args.diagram, "slipsim run (with figure)", lambda: _cli_row(args.diagram, cache, out, True))
    both("second diagram", args.second)
    with _Edited(args.edit):
        row(f"edited {args.edit.rsplit('.', 1)[-1]}.py", args.diagram, "simulate()", lambda: _python_row(args.diagram, cache))
    row("after the edit undone", args.diagram, "simulate()", lambda: _python_row(args.diagram, cache))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diagram", default="paper/exp1_big_resin", help="shipped name or file (default paper/exp1_big_resin)")
    ap.add_argument("--second", default="paper/exp4_can_full", help="a second diagram of known block types")
    ap.add_argument("--edit", default="slipsim.blocks.paper.pi", help="module whose edit is measured")
    ap.add_argument("--breakdown", action="store_true", help="also the sequential breakdown of a cold start")
    ap.add_argument("--build-shipped", action="store_true",
                    help="build the install's compiled code afresh (as pip install does; timed) even if installed")
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    report: dict = {"cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory() as tmp:
        if args.breakdown:
            _, _, out = _timed([sys.executable, "-c", BREAKDOWN.replace("NAME", repr(args.diagram))],
                               os.path.join(tmp, "breakdown"))
            b = report["breakdown"] = json.loads(out.strip().splitlines()[-1])
            print(f"breakdown of a cold start of {args.diagram}, one process, nothing in parallel (wall s, CPU s):")
            for name, w, c in b["phases"]:
                print(f"  {name:32s} {w:7.2f} {c:7.2f}")
            for name, w, c in sorted(b["kernels"], key=lambda k: -k[2])[:8]:
                print(f"    kernel {name:56s} {w:6.2f} {c:6.2f}")
        before = _machine_s()
        rows = _rows(args, tmp)
        report["machine_s"] = [before, _machine_s()]
    report["rows"] = [{"case": c, "diagram": d, "how": h, **r} for c, d, h, r in rows]
    print(f"\n{'case':24s} {'diagram':22s} {'how':26s} {'wall s':>7s} {'CPU s':>7s} {'load':>5s}  compiled (Python rows)")
    for c, d, h, r in rows:
        comp = r.get("compiled")
        what = "" if comp is None else (f"{len(comp)}: " + ", ".join(x.rsplit(".", 2)[-2] + "." + x.rsplit(".", 1)[-1]
                                                                     if "." in x else x for x in comp[:6])
                                        + (" ..." if len(comp) > 6 else "") if comp else "nothing")
        print(f"{c:24s} {d:22s} {h:26s} {r['wall']:7.2f} {r['cpu']:7.2f} {r['load']:5.2f}  {what}")
        if r.get("heavy"):
            print(f"{'':24s} heavy libraries imported: {', '.join(r['heavy'])}")
    print(f"(CPU = the process and its children; load = 1-min load average before the row; {report['cpus']} CPUs;\n"
          f" machine reference, a 5M-iteration Python loop: {report['machine_s'][0]:.2f} s before the rows, "
          f"{report['machine_s'][1]:.2f} s after)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
