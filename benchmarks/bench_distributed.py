"""Speed of the distributed-contact plant against the reduced slider, in one process.

Runs the paper's experiments (``diagrams/paper``, 25-27 s each) with the reduced
``slider`` and with the ``distributed_slider`` swapped in
(:func:`analysis.paper.plant_swap.swap_plant`), after a warm-up run of each
(numba compilation excluded), and prints the wall time of each run, the ratio
distributed / reduced (the issue's target: <= 20 at a 21 x 21-class grid) and
the plant's state size. ``--cells`` and ``--substeps`` change the grid and the
integration; ``--cases`` the experiments.

Run: ``python benchmarks/bench_distributed.py [--cases exp2 exp1] [--cells 21] [--substeps 2]``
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
        t0 = time.perf_counter()
        diagrams.simulate(d)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["exp2", "exp1", "exp3", "exp4_full", "exp4_empty"])
    ap.add_argument("--cells", type=int, default=21)
    ap.add_argument("--grid", default="square", choices=("square", "polar"))
    ap.add_argument("--substeps", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args(argv)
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
