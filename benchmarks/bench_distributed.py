"""Speed of the distributed-contact plant against the reduced slider, in one process.

Runs the paper's experiments (``diagrams/paper``, 25-27 s each) with the reduced
``slider`` and with the ``distributed_slider`` swapped in
(:func:`analysis.paper.plant_swap.swap_plant`), after a warm-up run of each
(numba compilation excluded), and prints the CPU time of each run, the ratio
distributed / reduced (the issue's target: <= 20 at a 21 x 21-class grid) and
the plant's state size. ``--cells``, ``--substeps`` and ``--calm-substeps`` change the grid and
the integration (the plant with calm stepping off, and on); ``--cases`` the
experiments. Times are CPU seconds (``time.process_time``).

``--ls-table`` prints instead the quasi-static convergence table: the grid's limit
surface (steady sliding about a sweep of CoRs, every cell at its Coulomb level)
against :func:`blocks.paper.contact.ls_functions`, max |error| of f* and τ* over
c~ in [0, 100] per grid shape and size, and the grid's ζ and area.

Run: ``python benchmarks/bench_distributed.py [--cases exp2 exp1] [--cells 21] [--substeps 8] [--ls-table]``
"""

from __future__ import annotations

import argparse
import math
import time

from slipsim import diagrams
from slipsim.analysis.paper import experiments as E
from slipsim.analysis.paper.plant_swap import swap_plant


def _best(d, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        diagrams.simulate(d)
        best = min(best, time.process_time() - t0)
    return best


def ls_table() -> None:
    import numpy as np

    from slipsim.blocks.paper import contact as C
    from slipsim.blocks.paper.distributed_contact import contact_grid, ls_grid

    cp = C.ContactParams()
    c = np.concatenate([[0.0], np.geomspace(1e-3, 100.0, 400)])
    f_ref, t_ref = C.ls_functions(c, zeta=cp.zeta)
    print("| grid | cells across | cells | max abs err f* | max abs err tau* | zeta_grid / zeta - 1 | area / pi - 1 |")
    print("|---|---|---|---|---|---|---|")
    for shape in ("square", "polar"):
        for n in (11, 21, 41, 81):
            g = contact_grid(n, shape, cp.k)
            f, t = ls_grid(g, c, cp.zeta)
            zg = float(np.sum(g[:, 3] * np.hypot(g[:, 0], g[:, 1])))
            print(f"| {shape} | {n} | {len(g)} | {np.abs(f - f_ref).max():.2e} | {np.abs(t - t_ref).max():.2e} "
                  f"| {zg / cp.zeta - 1:+.2e} | {g[:, 2].sum() / np.pi - 1:+.1e} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["exp2", "exp1", "exp3", "exp4_full", "exp4_empty"])
    ap.add_argument("--cells", type=int, default=21)
    ap.add_argument("--grid", default="square", choices=("square", "polar"))
    ap.add_argument("--substeps", type=int, default=8)
    ap.add_argument("--calm-substeps", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--ls-table", action="store_true", help="print the limit-surface convergence table and exit")
    a = ap.parse_args(argv)
    if a.ls_table:
        ls_table()
        return 0
    print(f"{'case':12s} {'sim s':>6s} {'reduced s':>10s} {'fixed s':>8s} {'ratio':>6s} {'calm s':>7s} {'ratio':>6s} "
          f"{'substeps/step':>13s} {'states':>7s}   (CPU seconds; fixed: {a.substeps} substeps every step, "
          f"calm: {a.calm_substeps} while the contact is calm)")
    worst = [0.0, 0.0]
    for key in a.cases:
        red = E.load_case(key)
        fixed = swap_plant(red, "distributed", cells=a.cells, grid=a.grid, substeps=a.substeps,
                           calm_substeps=a.substeps)
        calm = swap_plant(red, "distributed", cells=a.cells, grid=a.grid, substeps=a.substeps,
                          calm_substeps=a.calm_substeps)
        for d in (red, fixed, calm):  # warm-up: compile / load the caches
            diagrams.simulate(d.replace(duration=0.05))
        tr = _best(red, a.repeat)
        tf = _best(fixed, a.repeat)
        tc = _best(calm, a.repeat)
        used = float(diagrams.simulate(calm)["slider.substeps"].mean())
        nx = calm.blocks["slider"].nstates
        worst = [max(worst[0], tf / tr), max(worst[1], tc / tr)]
        print(f"{key:12s} {red.duration:6.1f} {tr:10.3f} {tf:8.3f} {tf / tr:6.1f} {tc:7.3f} {tc / tr:6.1f} "
              f"{used:13.2f} {nx:7d}")
    print(f"ratio distributed / reduced, max over the cases: fixed {worst[0]:.1f}, calm {worst[1]:.1f}; "
          f"target <= 20 ({a.cells}-cell {a.grid} grid)")
    with open("/proc/loadavg") as f:
        print("load average:", " ".join(f.read().split()[:3]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
