"""Benchmark: where a first run's time goes, from an empty compiled-code cache.

Each measurement is a fresh Python process with its own ``SLIPSIM_CACHE_DIR``:

* ``breakdown`` (empty cache, nothing in parallel): CPU and wall seconds of
  importing ``slipsim.diagrams``, loading the diagram (blocks built: contact
  tables, python-control models), compiling each distinct block kernel (in
  link order), compiling the run loop, running 0.01 s; and which heavy
  libraries the import pulled in;
* ``cold``: the ordinary ``simulate()`` of a 0.01 s run from an empty cache,
  wall and CPU (this process and its children: the loop's compile process);
* ``second_diagram``: a fresh process, another diagram of known block types
  (``--second``), with the cache the cold run left;
* ``warm``: the first diagram again, everything cached.

CPU time is the honest figure on a shared machine; wall time is printed with the
load average. Run: ``python benchmarks/bench_cold_start.py [--diagram NAME]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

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
out["heavy_imports"] = sorted(m for m in ("scipy", "control", "matplotlib", "pandas", "pyarrow") if m in sys.modules)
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
loop.run_chunk(0, 0, lay, sig, work, s)
t = mark("run loop", t)
loop.run_chunk(0, s.nsteps + 1, lay, sig, work, s)
t = mark("run 0.01 s", t)
print(json.dumps(out))
"""

FIRST_RUN = r"""
import json, resource, time
def cpu(who):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime
w0 = time.perf_counter()
from slipsim import diagrams
d = diagrams.load(NAME).replace(duration=0.01)
r = diagrams.simulate(d)
w = time.perf_counter() - w0
print(json.dumps({"wall": w, "cpu_self": cpu(resource.RUSAGE_SELF), "cpu_children": cpu(resource.RUSAGE_CHILDREN),
                  **r.meta["timing_s"]}))
"""


def _run(code: str, name: str, cache: str) -> dict:
    env = dict(os.environ, SLIPSIM_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", code.replace("NAME", repr(name))], env=env, capture_output=True,
                         text=True)
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-3000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diagram", default="slip_avoidance", help="shipped name or file (default slip_avoidance)")
    ap.add_argument("--second", default="exp2_small_resin", help="a second diagram of known block types")
    ap.add_argument("--no-breakdown", action="store_true", help="skip the sequential breakdown")
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    report: dict = {"load_average": os.getloadavg()}
    print(f"cold start of {args.diagram} (load average {report['load_average'][0]:.2f})")
    with tempfile.TemporaryDirectory() as tmp:
        if not args.no_breakdown:
            b = _run(BREAKDOWN, args.diagram, os.path.join(tmp, "breakdown"))
            report["breakdown"] = b
            print("breakdown, empty cache, one process (wall s, CPU s):")
            for name, w, c in b["phases"]:
                print(f"  {name:32s} {w:7.2f} {c:7.2f}")
            print(f"  heavy libraries imported by 'from slipsim import diagrams': {', '.join(b['heavy_imports']) or 'none'}")
            for name, w, c in sorted(b["kernels"], key=lambda k: -k[2]):
                print(f"    kernel {name:60s} {w:6.2f} {c:6.2f}")
        cache = os.path.join(tmp, "cache")
        for what, name in (("cold", args.diagram), ("second_diagram", args.second), ("warm", args.diagram)):
            r = _run(FIRST_RUN, name, cache)
            report[what] = r
            print(f"{what:15s} {name:18s} wall {r['wall']:6.2f} s, CPU {r['cpu_self']:6.2f} s "
                  f"+ children {r['cpu_children']:5.2f} s (compile_or_load {r['compile_or_load']:.2f} s)")
    report["load_average_end"] = os.getloadavg()
    print(f"load average at the end {report['load_average_end'][0]:.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
