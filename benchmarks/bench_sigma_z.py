"""Benchmark: where σ_z is seen. σ_z fitted alone (the others at the truth) per manoeuvre class.

A campaign of the bench (1342 manoeuvres, noise on, truth of ``bench_identification.TRUTHS``)
is cut by the design into pure twists (c~ = 0), near-translations (α < 10°), breakaway
steps and reversals; on each class (all: 300 evenly spread manoeuvres) σ_z alone is fitted
with the friction criterion from the truth, with g held over a sample (the default) and
interpolated within it (``g_between``), and its Gauss–Newton (Fisher) relative standard
error is printed. Where c~ is noisy, noise reaches g (18) and σ_z ż (README, 'Real sliding
data'); on the twists ∂g/∂c~ = 0.

Run: ``python benchmarks/bench_sigma_z.py [--truth B] [--out FILE]``
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truth", default="B")
    ap.add_argument("--out", default="benchmarks/results/identification_recovery/sigma_z.md")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_identification import TRUTHS, _NAMES

    from slipsim.analysis.paper.campaign import design_campaign, synthetic_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import gauss_newton_summary, identify

    truth = dict(zip(_NAMES, TRUTHS[args.truth]))
    kw = {"f_n_range": (1.0, 8.0)}  # the defaults of slipsim campaign
    c = synthetic_campaign(1342, 0, truth=truth, **kw)
    d = design_campaign(1342, 0, **kw)
    kind, twist = d.kinds(), np.isclose(d.alpha, 0.5 * math.pi)
    classes = {"all (300 evenly spread)": np.unique(np.linspace(0, 1341, 300).round().astype(np.int64)),
               "pure twists": np.flatnonzero(twist), "near-translations (alpha < 10 deg)": np.flatnonzero(d.alpha < math.radians(10)),
               "breakaway steps": np.flatnonzero(kind == 2), "reversals": np.flatnonzero(kind == 1)}
    lines = [f"# sigma_z alone per manoeuvre class (truth {args.truth}, noise on, the others at the truth)", "",
             "| class | manoeuvres | g held: error % | Fisher s.e. % | g interpolated: error % | Fisher s.e. % |",
             "|---|---|---|---|---|---|"]
    for name, idx in classes.items():
        cells = []
        for gb in (False, True):
            cost = FrictionCost(c.subset(idx), g_between=gb)
            r = identify(cost, truth, free=("sigma_z",), maxiter=20)
            se = gauss_newton_summary(cost, r.params, names=("sigma_z",))["relative_std_error"]["sigma_z"]
            cells += [f"{100 * (r.params['sigma_z'] / truth['sigma_z'] - 1):+.1f}", f"{100 * se:.1f}"]
        lines.append(f"| {name} | {idx.size} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    lines += ["", f"Produced by `python benchmarks/bench_sigma_z.py --truth {args.truth}`."]
    Path(args.out).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
