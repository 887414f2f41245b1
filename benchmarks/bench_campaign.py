"""Benchmark: the synthetic campaign's bench, the batch diagram path against the RK4 reference loop.

Generates the same campaign (``--manoeuvres``, default 1342 as the paper's Figure 5;
the default manoeuvre mix; noise on) with ``bench="rk4"`` (the reference loop of
analysis/paper/campaign.py: RK4 on the slider kernel in numba prange over every core,
``hrate`` 1 as before and a finer ``--fine-hrate``) and with ``bench="batch"`` (the
bench diagram run by diagrams.batch: in this process, and on local worker processes),
all in this process after a warm-up, and prints wall and CPU time (this process and
its children, so the workers count) with the load average, and the ratios to the
RK4 loop at hrate 1. Also the largest |omega| and |tau| of each: the coarse RK4
loop's chatter at load reversals shows there.

Run: ``python benchmarks/bench_campaign.py [--manoeuvres 1342] [--workers 2]``
"""

from __future__ import annotations

import argparse
import os
import resource
import time


def _cpu() -> float:
    a = resource.getrusage(resource.RUSAGE_SELF)
    b = resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manoeuvres", type=int, default=1342)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--fine-hrate", type=float, default=0.25)
    args = ap.parse_args(argv)

    from slipsim.analysis.paper.campaign import synthetic_campaign

    synthetic_campaign(4, seed=1, bench="rk4")  # compile / load the caches first
    synthetic_campaign(4, seed=1, workers=1)
    runs = [("rk4 loop, hrate 1 (prange)", dict(bench="rk4")),
            (f"rk4 loop, hrate {args.fine_hrate:g} (prange)", dict(bench="rk4", hrate=args.fine_hrate)),
            ("batch diagram, this process", dict(workers=1)),
            (f"batch diagram, {args.workers} worker processes", dict(workers=args.workers))]
    base = None
    print(f"{args.manoeuvres} manoeuvres, seed {args.seed}, noise on")
    for label, kw in runs:
        l0 = os.getloadavg()[0]
        c0, t0 = _cpu(), time.perf_counter()
        c = synthetic_campaign(args.manoeuvres, seed=args.seed, **kw)
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        base = base or (wall, cpu)
        print(f"{label:40s} wall {wall:7.2f} s ({wall / base[0]:5.2f}x)  CPU {cpu:7.2f} s ({cpu / base[1]:5.2f}x)  "
              f"load {l0:.2f}->{os.getloadavg()[0]:.2f}  |omega| <= {abs(c.omega).max():.3g} rad/s  "
              f"|tau| <= {1e3 * c.meta['max_abs_tau']:.3g} N*mm", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
