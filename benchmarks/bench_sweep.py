"""Benchmark: a (k_p, k_i) stability/margin sweep of the sampled-data Figure 6 loop.

Linearises slip_avoidance once at a 1 N hold, then maps 50 x 50 = 2,500 gain pairs
(batched substitution of the PI's affine linear model into the lifted 50 Hz loop),
and compares with the naive way (re-linearise the whole diagram and rebuild the
loop for every point) timed on a few points and extrapolated, and with the same
map whose crossovers are left at the grid's brackets (the cost and the accuracy of
solving them on the exact response). Prints wall times and ratios; no assertion
(speed is reported, not tested).

    /work/venv/bin/python benchmarks/bench_sweep.py [n_kp n_ki]
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear import robustness as rb
from slipsim.analysis.linear.linearize import linearize_diagram
from slipsim.analysis.linear.loops import analyze_loop


def main(argv: list[str]) -> int:
    warnings.simplefilter("ignore")
    nkp, nki = (int(argv[0]), int(argv[1])) if len(argv) >= 2 else (50, 50)
    t0 = time.perf_counter()
    d, op = opm.hold_point(diagrams.load("slip_avoidance"), f_n=1.0, l_cog=0.002, t=12.0)
    t_op = time.perf_counter() - t0
    kp = np.linspace(0.25, 40.0, nkp)
    ki = np.linspace(0.5, 200.0, nki)
    rb.gain_map(d, op, kp[:2], ki[:2], progress=False)  # warm-up (first numpy/numba calls)
    t1 = time.perf_counter()
    m = rb.gain_map(d, op, kp, ki, progress=True)
    t_map = time.perf_counter() - t1
    # naive: per point, rebuild + re-linearise the diagram, monodromy and loop margins
    n_naive = 5
    t2 = time.perf_counter()
    for a, b in zip(kp[:n_naive], ki[:n_naive]):
        dd = d.with_params({"pi.k_p": float(a), "pi.k_i": float(b)})
        ld = linearize_diagram(dd, op)
        Phi, _ = ld.monodromy()
        np.max(np.abs(np.linalg.eigvals(Phi)))
        analyze_loop(ld, "f_ref", types=rb.types_of(dd))
    t_naive = (time.perf_counter() - t2) / n_naive
    # the crossovers solved on the exact response (bisection) against the grid's
    # brackets alone (no bisection step: the bracket's midpoint), same grid
    exact_bisect = rb._batched_bisect
    rb._batched_bisect = lambda *a, **k: exact_bisect(*a, **{**k, "iters": 0})
    try:
        t3 = time.perf_counter()
        m0 = rb.gain_map(d, op, kp, ki, progress=False)
        t_grid = time.perf_counter() - t3
    finally:
        rb._batched_bisect = exact_bisect
    both = np.isfinite(m["gm"]) & np.isfinite(m0["gm"])
    gm_err = np.abs(m0["gm"][both] / m["gm"][both] - 1)
    print(f"hold solve: {t_op:.2f} s")
    print(f"exact crossovers cost x{t_map / t_grid:.2f} the grid-bracket-only map; the grid alone is off by up to "
          f"{100 * gm_err.max():.2f} % in GM ({int((gm_err > 0.005).sum())} of {both.sum()} points > 0.5 %)")
    print(f"sweep: {m['points']} points in {t_map:.2f} s ({1e3 * t_map / m['points']:.2f} ms/point), "
          f"stable {int(m['stable'].sum())}/{m['points']}, PI substitution affine: {m['affine']}")
    print(f"naive per-point linearisation: {1e3 * t_naive:.0f} ms/point -> {t_naive * m['points']:.0f} s "
          f"for the same grid; batched/naive speed-up x{t_naive * m['points'] / t_map:.0f}")
    print(f"under one minute: {t_map < 60.0}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
