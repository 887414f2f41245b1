"""Benchmark: a (k_p, k_i) stability/margin sweep of the sampled-data Figure 6 loop.

Linearises slip_avoidance once at a 1 N hold, then maps 50 x 50 = 2,500 gain pairs
(batched substitution of the PI's affine linear model into the lifted 50 Hz loop),
and compares with the naive way (re-linearise the whole diagram and rebuild the
loop for every point) timed on a few points and extrapolated. Prints wall times and
the ratio; no assertion (speed is reported, not tested).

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
    print(f"hold solve: {t_op:.2f} s")
    print(f"sweep: {m['points']} points in {t_map:.2f} s ({1e3 * t_map / m['points']:.2f} ms/point), "
          f"stable {int(m['stable'].sum())}/{m['points']}, PI substitution affine: {m['affine']}")
    print(f"naive per-point linearisation: {1e3 * t_naive:.0f} ms/point -> {t_naive * m['points']:.0f} s "
          f"for the same grid; batched/naive speed-up x{t_naive * m['points'] / t_map:.0f}")
    print(f"under one minute: {t_map < 60.0}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
