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
to compare.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from slipsim import diagrams
from slipsim.diagrams.batch import Batch, Case, DaskExecutor, LocalExecutor, SerialExecutor


def _peak(t, signals, case):
    return float(np.max(signals["finger.f_n"]))


def cases(n: int) -> list[Case]:
    rng = np.random.default_rng(1)
    return [Case(i, {"slider.mu": float(rng.normal(0.7, 0.03))}, 1000 + i) for i in range(n)]


def time_simulate(d, cs) -> float:
    t0 = time.perf_counter()
    for c in cs:
        diagrams.simulate(d.with_params(c.params).replace(seed=c.seed).replace(log=["finger.f_n"]))
    return time.perf_counter() - t0


def time_batch(d, cs, executor) -> float:
    t0 = time.perf_counter()
    b = Batch(d, log=["finger.f_n"])
    recs = b.run(cs, reduce=_peak, executor=executor)
    assert all(r.ok for r in recs)
    return time.perf_counter() - t0


def dask_ratio(d, n: int) -> tuple[float, float]:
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
            b.run(cs, reduce=_peak, executor=ex, chunk_size=max(1, n // (8 * workers)))
            rates.append(n / (time.perf_counter() - t0))
            ex.close()
    return rates[0], rates[1]


def dask_cli_ratio(d, n: int) -> tuple[float, float]:
    """2 workers against 1 as a cluster is deployed: ``dask scheduler`` and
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
            t0 = time.perf_counter()
            b.run(cases(n), reduce=_peak, executor=ex, chunk_size=max(1, n // (8 * workers)))
            rates.append(n / (time.perf_counter() - t0))
            ex.close()
    finally:
        for p in procs[::-1]:
            p.terminate()
            p.wait(30)
    return rates[0], rates[1]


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
    diagrams.simulate(d)  # compile / load the cache outside the timings
    print(f"{d.source}, {a.duration:g} s per run; load average at start {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'N':>6} | {'simulate runs/s':>16} | {'batch 1 proc':>12} | {'batch ' + str(a.workers) + ' procs':>12} | "
          f"{'x sim (1)':>9} | {'x sim (' + str(a.workers) + ')':>9} | {str(a.workers) + ' vs 1':>7}")
    for n in [int(x) for x in a.ns.split(",")] if a.table else []:
        cs = cases(n)
        m = min(n, a.sim_max)
        r_sim = m / time_simulate(d, cs[:m])
        r1 = n / time_batch(d, cs, SerialExecutor())
        rk = n / time_batch(d, cs, LocalExecutor(a.workers))
        star = "*" if m < n else " "
        print(f"{n:>6} | {r_sim:>15.1f}{star} | {r1:>12.1f} | {rk:>12.1f} | {r1 / r_sim:>9.2f} | {rk / r_sim:>9.2f} | {rk / r1:>7.2f}",
              flush=True)
    if a.dask:
        r1, r2 = dask_ratio(d, a.dask)
        print(f"Dask LocalCluster, {a.dask} runs: 1 worker {r1:.1f} runs/s, 2 workers {r2:.1f} runs/s: {r2 / r1:.2f}x", flush=True)
        r1, r2 = dask_cli_ratio(d, a.dask)
        print(f"Dask scheduler + workers in their own sessions, {a.dask} runs: 1 worker {r1:.1f} runs/s, "
              f"2 workers {r2:.1f} runs/s: {r2 / r1:.2f}x")
    print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
