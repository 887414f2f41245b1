"""Benchmark: slipsim's compiled multi-rate simulator vs python-control.

One process, the same diagram (default: the shipped slip_avoidance), four ways:

1. python-control ``input_output_response`` on ``diagrams.to_iosys(diagram)``
   (the continuous idealisation: every block dt = 0) with LSODA,
2. the same with solve_ivp's default RK45,
3. slipsim's simulator with every block continuous (``continuous=True``): the
   same ODE, our adaptive integrator,
4. slipsim's simulator at the real rates (1 kHz / 500 Hz / 50 Hz / continuous).

python-control sweeps every subsystem in Python on each right-hand-side call,
so it is slow: LSODA runs over the whole duration by default (``--horizon`` to
shorten it), RK45 over ``--rk45-horizon`` (default 5 s). slipsim is timed on
each horizon too, so every ratio compares equal horizons. Tolerances: both integrators at the diagram's rtol/atol unless
``--pc-rtol``/``--pc-atol``; python-control with ``max_step`` 0.05 s
(``--pc-max-step``): without it LSODA's long steps in the hold can step over the
0.3 s disturbance pushes entirely (seen: its ω then misses a whole push).
Also printed: the largest difference of f_n, ω and ẑ between python-control and
slipsim's continuous run, and the compile times in fresh processes: cold
(an empty cache), a second diagram of the same block types (``--second``) with
that cache, and warm (everything cached).

Run: ``python benchmarks/bench_sim.py`` or ``slipsim bench``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

SIGNALS = ("finger.f_n", "slider.omega", "observer.z_hat")


def _best(fn, repeats: int):
    """Best wall time of ``repeats`` runs (and that run's CPU time, result)."""
    best, out = (float("inf"), float("inf")), None
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        w, c = time.perf_counter() - t, time.process_time() - c
        if w < best[0]:
            best = (w, c)
    return best, out


def _first_run(diagram_name: str, cache: str) -> dict:
    """A fresh process's first simulate() of a 0.01 s run: its compile/load phases (s)."""
    code = (
        "import json, time\n"
        "from slipsim import diagrams\n"
        f"d = diagrams.load({diagram_name!r}).replace(duration=0.01)\n"
        "t = time.perf_counter(); r = diagrams.simulate(d); w = time.perf_counter() - t\n"
        "print(json.dumps({'simulate': w, **r.meta['timing_s']}))\n"
    )
    env = dict(os.environ, SLIPSIM_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _compile_report(first: str, second: str) -> dict:
    """Cold (empty cache), a second diagram of known block types, warm: in fresh processes."""
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "slipsim")
        return {"cold": _first_run(first, cache), "second_diagram": _first_run(second, cache),
                "warm": _first_run(first, cache)}


def _versus_python_control(d, method: str, H: float, rtol: float, atol: float, args) -> dict:
    """python-control's input_output_response (``method``) against slipsim over H seconds."""
    import control

    from slipsim import diagrams

    dh = d.replace(duration=H)
    (t_real_h, c_real_h), _ = _best(lambda: diagrams.simulate(dh), args.repeats)
    (t_cont_h, c_cont_h), r_cont_h = _best(lambda: diagrams.simulate(dh, continuous=True), args.repeats)
    sys_ = diagrams.to_iosys(dh)
    tt = r_cont_h.t
    t0, c0 = time.perf_counter(), time.process_time()
    ivp = dict(rtol=rtol, atol=atol)
    if args.pc_max_step > 0:
        ivp["max_step"] = args.pc_max_step
    res = control.input_output_response(
        sys_, tt, 0, X0=sys_.x0, t_eval=tt, solve_ivp_method=method, solve_ivp_kwargs=ivp,
    )
    tp, cp = time.perf_counter() - t0, time.process_time() - c0
    diffs = {}
    for name in SIGNALS:
        a = res.outputs[sys_.output_labels.index(sys_.signal_names[name])]
        b = r_cont_h[name]
        scale = float(np.abs(a).max()) or 1.0
        diffs[name] = {"max_abs": float(np.abs(a - b).max()), "max_rel_to_peak": float(np.abs(a - b).max() / scale)}
    print(f"python-control {method:5s} over {H:g} s (rtol {rtol:g}, atol {atol:g}, max_step {args.pc_max_step:g} s): "
          f"{tp:.2f} s wall ({cp:.2f} s CPU); "
          f"slipsim on the same {H:g} s: real rates {t_real_h:.3f} s -> {tp / t_real_h:.0f}x faster "
          f"(CPU {cp / c_real_h:.0f}x), continuous {t_cont_h:.3f} s -> {tp / t_cont_h:.0f}x (CPU {cp / c_cont_h:.0f}x)")
    for name, dd in diffs.items():
        print(f"    {name:16s} largest |python-control - slipsim continuous| = {dd['max_abs']:.3g} "
              f"({dd['max_rel_to_peak']:.2g} of its peak)")
    return {
        "horizon_s": H, "time_s": tp, "cpu_s": cp, "slipsim_real_s": t_real_h, "slipsim_continuous_s": t_cont_h,
        "slipsim_real_cpu_s": c_real_h, "slipsim_continuous_cpu_s": c_cont_h,
        "ratio_vs_real": tp / t_real_h, "ratio_vs_continuous": tp / t_cont_h,
        "cpu_ratio_vs_real": cp / c_real_h, "cpu_ratio_vs_continuous": cp / c_cont_h, "difference": diffs,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diagram", default="slip_avoidance", help="diagram file or shipped name")
    ap.add_argument("--horizon", type=float, default=None, help="LSODA horizon (s), default the diagram's duration")
    ap.add_argument("--rk45-horizon", type=float, default=5.0, help="RK45 horizon (s), default 5")
    ap.add_argument("--full", action="store_true", help="run both python-control methods over the whole duration")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of the slipsim runs (best is reported)")
    ap.add_argument("--pc-rtol", type=float, default=None, help="python-control rtol (default: the diagram's)")
    ap.add_argument("--pc-atol", type=float, default=None, help="python-control atol (default: the diagram's)")
    ap.add_argument("--pc-max-step", type=float, default=0.05,
                    help="python-control max_step (s), default 0.05: without it LSODA's long steps in the hold "
                         "can step over the 0.3 s disturbance pushes (0 = no limit)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile measurements (subprocesses)")
    ap.add_argument("--second", default="exp2_small_resin",
                    help="a second diagram of the same block types, timed after the cold run (default exp2_small_resin)")
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)

    from slipsim import diagrams

    report: dict = {}
    print(f"slipsim simulator benchmark: {args.diagram}")
    if not args.no_cold:
        comp = _compile_report(args.diagram, args.second)
        report["compile_s"] = comp
        for what, c in comp.items():
            print(f"compile, {what:14s}: simulate() {c['simulate']:.2f} s in a fresh process, of which compiling "
                  f"or loading {c['compile_or_load']:.2f} s (kernels {c['plan_and_link_kernels']:.2f} s, then the "
                  f"loop {c['compile_or_load'] - c['plan_and_link_kernels']:.2f} s more)")

    d = diagrams.load(args.diagram)
    T_full = d.duration
    rtol = args.pc_rtol if args.pc_rtol is not None else d.solver.rtol
    atol = args.pc_atol if args.pc_atol is not None else d.solver.atol
    horizons = {
        "LSODA": T_full if (args.full or args.horizon is None) else min(args.horizon, T_full),
        "RK45": T_full if args.full else min(args.rk45_horizon, T_full),
    }
    diagrams.simulate(d.replace(duration=0.01))  # compile / load once
    diagrams.simulate(d.replace(duration=0.01), continuous=True)

    (t_real_full, c_real_full), r_real_full = _best(lambda: diagrams.simulate(d), args.repeats)
    (t_cont_full, c_cont_full), _ = _best(lambda: diagrams.simulate(d, continuous=True), args.repeats)
    ig = r_real_full.meta["integrator"]
    print(f"slipsim, real rates, {T_full:g} s: {t_real_full:.3f} s wall, {c_real_full:.3f} s CPU  ({ig['rhs_evaluations']} "
          f"rhs evaluations, {ig['substeps']} substeps, {ig['rejected']} rejected)")
    print(f"slipsim, continuous, {T_full:g} s: {t_cont_full:.3f} s wall, {c_cont_full:.3f} s CPU")
    report["slipsim_s"] = {"real_full": t_real_full, "continuous_full": t_cont_full, "full_duration": T_full,
                           "real_full_cpu": c_real_full, "continuous_full_cpu": c_cont_full}
    report["python_control"] = {}
    for method, H in horizons.items():
        report["python_control"][method] = _versus_python_control(d, method, H, rtol, atol, args)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
