"""Batch throughput: runs per second of diagrams.batch against N separate
simulate() calls in the same process, scaling with local processes, and Dask
with 2 workers against 1.

    python benchmarks/bench_batch.py [--diagram slip_avoidance] [--duration 2]
        [--ns 1,10,100,1000,10000] [--sim-max 1000] [--workers 2] [--dask 200]

Each run varies the plant's friction and seed (a Monte-Carlo case). The
simulate() baseline rebuilds the diagram per run, as a user loop would
(``simulate(d.with_params({...}).replace(seed=s))``); for N above --sim-max it is
timed on the first --sim-max runs and its rate is marked '*'. Times include
building the batch (plan, compiled loop import) and starting the worker
processes. The 1-minute load average is printed: on a shared machine other
processes take cores, and the ratios, all measured in this process, are what
to compare. CPU time per run (ms; this process and its reaped worker
processes, ``resource.getrusage``) does not depend on the load: it is the
number to project a study from (runs x CPU per run / cores).
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

from slipsim import diagrams
from slipsim.diagrams.batch import Batch, Case, DaskExecutor, LocalExecutor, SerialExecutor


def _peak(t, signals, case):
    return float(np.max(signals["finger.f_n"]))


#: the plant's friction of the diagram run (set in main); runs vary it up to 10 % above,
#: where every shipped diagram holds (below the controllers' own mu some stop)
MU0 = 0.7


def cases(n: int) -> list[Case]:
    rng = np.random.default_rng(1)
    return [Case(i, {"slider.mu": float(MU0 * rng.uniform(1.0, 1.1))}, 1000 + i) for i in range(n)]


def _cpu() -> float:
    """CPU seconds of this process and of its finished (reaped) children."""
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def time_simulate(d, cs) -> tuple[float, float]:
    """(wall s, CPU s) of separate simulate() calls."""
    t0, c0 = time.perf_counter(), _cpu()
    for c in cs:
        diagrams.simulate(d.with_params(c.params).replace(seed=c.seed).replace(log=["finger.f_n"]))
    return time.perf_counter() - t0, _cpu() - c0


def time_batch(d, cs, executor) -> tuple[float, float]:
    """(wall s, CPU s) of one batch, building it included."""
    t0, c0 = time.perf_counter(), _cpu()
    b = Batch(d, log=["finger.f_n"])
    recs = b.run(cs, reduce=_peak, executor=executor)
    assert all(r.ok for r in recs)
    return time.perf_counter() - t0, _cpu() - c0


def dask_ratio(d, n: int) -> list[tuple[float, float, float]]:
    """[(runs/s, worker CPU s per run, load average)] with 1 and 2 workers of a LocalCluster."""
    from distributed import LocalCluster

    rates = []
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None, silence_logs=50) as cl:
            ex = DaskExecutor(cl.scheduler_address, timeout=60)
            b = Batch(d, log=["finger.f_n"])
            b.run(cases(2 * workers), reduce=_peak, executor=ex, chunk_size=1)  # warm every worker
            cs = cases(n)
            t0 = time.perf_counter()
            recs = b.run(cs, reduce=_peak, executor=ex, chunk_size=max(1, n // (8 * workers)))
            rates.append((n / (time.perf_counter() - t0), sum(r.cpu_s for r in recs) / n, os.getloadavg()[0]))
            ex.close()
    return rates


def dask_cli_ratio(d, n: int) -> list[tuple[float, float, float]]:
    """As :func:`dask_ratio`, 2 workers against 1 as a cluster is deployed: ``dask scheduler`` and
    ``dask worker`` processes, each in its own session. (On a shared Linux
    machine with autogroup scheduling the kernel shares the CPU per session,
    so processes of one session, a LocalCluster's too, share one slice.)"""
    import socket
    import subprocess
    import sys

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    exe = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    wexe = [sys.executable, "-m", "distributed.cli.dask_worker"]
    procs = [subprocess.Popen(exe + ["--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                              start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    rates = []
    try:
        for workers in (1, 2):
            while len(procs) - 1 < workers:
                procs.append(subprocess.Popen(wexe + [addr, "--nthreads", "1", "--nworkers", "1", "--no-nanny"],
                                              start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            time.sleep(2.0)
            ex = DaskExecutor(addr, timeout=120)
            ex.client.wait_for_workers(workers, timeout=300)
            b = Batch(d, log=["finger.f_n"])
            b.run(cases(4 * workers), reduce=_peak, executor=ex, chunk_size=1)  # warm every worker
            cs = cases(n)
            t0 = time.perf_counter()
            recs = b.run(cs, reduce=_peak, executor=ex, chunk_size=max(1, n // (8 * workers)))
            rates.append((n / (time.perf_counter() - t0), sum(r.cpu_s for r in recs) / n, os.getloadavg()[0]))
            ex.close()
    finally:
        for p in procs[::-1]:
            p.terminate()
            p.wait(30)
    return rates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diagram", default="slip_avoidance")
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--ns", default="1,10,100,1000,10000")
    ap.add_argument("--sim-max", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--dask", type=int, default=200, help="runs for the Dask 2-vs-1 worker ratio (0: skip)")
    ap.add_argument("--table", action=argparse.BooleanOptionalAction, default=True, help="the runs/s table over N")
    a = ap.parse_args()
    d = diagrams.load(a.diagram).replace(duration=a.duration)
    global MU0
    MU0 = float(d.resolved_params()["slider"]["mu"])
    diagrams.simulate(d)  # compile / load the cache outside the timings
    print(f"{d.source}, {a.duration:g} s per run; load average at start {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    k = a.workers
    if a.table:
        print("runs/s (wall) and [CPU ms per run]; * = simulate timed on the first --sim-max runs")
        print(f"{'N':>6} | {'simulate':>17} | {'batch 1 proc':>17} | {'batch ' + str(k) + ' procs':>17} | "
              f"{'x sim (1)':>9} | {'x sim (' + str(k) + ')':>9} | {str(k) + ' vs 1':>7} | load")
    for n in [int(x) for x in a.ns.split(",")] if a.table else []:
        cs = cases(n)
        m = min(n, a.sim_max)
        (w_sim, c_sim), (w1, c1), (wk, ck) = time_simulate(d, cs[:m]), time_batch(d, cs, SerialExecutor()), \
            time_batch(d, cs, LocalExecutor(k))
        r_sim, r1, rk = m / w_sim, n / w1, n / wk
        star = "*" if m < n else " "
        cell = lambda r, c, nn: f"{r:>7.1f} [{1e3 * c / nn:>7.1f}]"  # noqa: E731
        print(f"{n:>6} | {cell(r_sim, c_sim, m)}{star}| {cell(r1, c1, n)} | {cell(rk, ck, n)} | {r1 / r_sim:>9.2f} | "
              f"{rk / r_sim:>9.2f} | {rk / r1:>7.2f} | {os.getloadavg()[0]:.1f}", flush=True)
    for what, f in (("LocalCluster (one session)", dask_ratio), ("scheduler + workers in their own sessions", dask_cli_ratio)):
        if not a.dask:
            break
        (r1, c1, l1), (r2, c2, l2) = f(d, a.dask)
        print(f"Dask {what}, {a.dask} runs: 1 worker {r1:.2f} runs/s [{1e3 * c1:.1f} ms CPU/run, load {l1:.1f}], "
              f"2 workers {r2:.2f} runs/s [{1e3 * c2:.1f} ms CPU/run, load {l2:.1f}]: {r2 / r1:.2f}x", flush=True)
    print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
