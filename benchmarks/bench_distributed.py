"""Speed of the distributed-contact plant against the reduced slider, in one process.

Runs the paper's experiments (``diagrams/paper``, 25-27 s each) with the reduced
``slider`` and with the ``distributed_slider`` swapped in
(:func:`analysis.paper.plant_swap.swap_plant`), after a warm-up run of each
(numba compilation excluded), and prints the wall time of each run, the ratio
distributed / reduced (the issue's target: <= 20 at a 21 x 21-class grid) and
the plant's state size. ``--cells`` and ``--substeps`` change the grid and the
integration; ``--cases`` the experiments.

``--ls-table`` prints instead the quasi-static convergence table: the grid's limit
surface (steady sliding about a sweep of CoRs, every cell at its Coulomb level)
against :func:`blocks.paper.contact.ls_functions`, max |error| of f* and τ* over
c~ in [0, 100] per grid shape and size, and the grid's ζ and area.

Run: ``python benchmarks/bench_distributed.py [--cases exp2 exp1] [--cells 21] [--substeps 2] [--ls-table]``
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
    ap.add_argument("--substeps", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--ls-table", action="store_true", help="print the limit-surface convergence table and exit")
    a = ap.parse_args(argv)
    if a.ls_table:
        ls_table()
        return 0
    print(f"{'case':12s} {'sim s':>6s} {'reduced s':>10s} {'distributed s':>14s} {'ratio':>7s} {'states':>7s}")
    ratios = []
    for key in a.cases:
        red = E.load_case(key)
        dis = swap_plant(red, "distributed", cells=a.cells, grid=a.grid, substeps=a.substeps)
        diagrams.simulate(red.replace(duration=0.05))  # warm-up: compile / load the caches
        diagrams.simulate(dis.replace(duration=0.05))
        tr = _best(red, a.repeat)
        td = _best(dis, a.repeat)
        nx = dis.blocks["slider"].nstates
        ratios.append(td / tr)
        print(f"{key:12s} {red.duration:6.1f} {tr:10.3f} {td:14.3f} {td / tr:7.1f} {nx:7d}")
    print(f"ratio distributed / reduced: max {max(ratios):.1f}, target <= 20 "
          f"({a.cells}-cell {a.grid} grid, {a.substeps} substeps per 1 ms)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
