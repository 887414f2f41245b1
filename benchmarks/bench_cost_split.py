"""Benchmark: where a fit's criterion beats the truth's, per manoeuvre class.

Reads a campaign CSV (made by ``slipsim campaign`` with the defaults of the recovery table)
and an ``identification.json`` of ``slipsim identify`` on it; evaluates the default
criterion (FrictionCost, Huber loss, as ``slipsim identify``) at the truth, at the fit, and
at the truth with only ``--move`` (default delta, gamma) set to the fitted values. Prints,
per manoeuvre class (pure twists, near-translations α < 10°, ramps, reversals, breakaway
steps), the class's share of the mean loss at the truth and the change of that share
(negative: the class prefers the fitted values, i.e. pulls towards them).

Run: ``python benchmarks/bench_cost_split.py CAMPAIGN.csv IDENTIFY_DIR [--twist-fraction 0.15]``
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np


def _per_manoeuvre_loss(cost, params: dict, starts: np.ndarray) -> np.ndarray:
    """Sum of the Huber loss per manoeuvre, divided by all samples (the classes add up to the objective)."""
    r = cost.residual(params)
    f = float(cost.f_scale)
    z = (r / f) ** 2
    rho = f * f * np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0)
    return np.add.reduceat(rho, starts[:-1]) / r.size


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign")
    ap.add_argument("identify_dir")
    ap.add_argument("--twist-fraction", type=float, default=0.15, help="the campaign's (to rebuild its design)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--move", default="delta,gamma", help="parameters moved alone from the truth to the fit")
    args = ap.parse_args(argv)
    from slipsim.analysis.paper.campaign import design_campaign
    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost

    camp = load_campaign(args.campaign)
    rep = json.loads((Path(args.identify_dir) / "identification.json").read_text())
    truth, fitted = rep["truth"], rep["fitted"]
    moved = dict(truth, **{k: fitted[k] for k in args.move.split(",")})
    d = design_campaign(camp.n_manoeuvres, args.seed, f_n_range=(1.0, 8.0), twist_fraction=args.twist_fraction)
    kind, twist = d.kinds(), np.isclose(d.alpha, 0.5 * math.pi)
    near = (d.alpha < math.radians(10)) & ~twist
    classes = {"pure twists": twist, "near-translations (alpha < 10 deg)": near,
               "other ramps": (kind == 0) & ~twist & ~near, "other reversals": (kind == 1) & ~twist & ~near,
               "other breakaway steps": (kind == 2) & ~twist & ~near}
    cost = FrictionCost(camp, inertia=rep.get("inertia"))
    starts = np.asarray(camp.starts)
    at = {name: _per_manoeuvre_loss(cost, p, starts) for name, p in
          (("truth", truth), ("fit", fitted), ("moved", moved))}
    total = at["truth"].sum()
    print(f"objective: truth {total:.6e}, fit {at['fit'].sum():.6e} ({100 * (at['fit'].sum() / total - 1):+.2f} %), "
          f"truth with {args.move} of the fit {at['moved'].sum():.6e} ({100 * (at['moved'].sum() / total - 1):+.2f} %)")
    print(f"| class | manoeuvres | share of the truth's loss % | fit - truth, % of the truth's loss "
          f"| {args.move} moved - truth, % |")
    print("|---|---|---|---|---|")
    for name, m in classes.items():
        t = at["truth"][m].sum()
        print(f"| {name} | {int(m.sum())} | {100 * t / total:.1f} | {100 * (at['fit'][m].sum() - t) / total:+.2f} "
              f"| {100 * (at['moved'][m].sum() - t) / total:+.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
