"""Benchmark: what σ_z's refit on the pure twists inherits from the other five parameters.

Reads a campaign CSV and the ``identification.json`` of ``slipsim identify`` on it, and
refits σ_z alone on the pure twists (:func:`refit_sigma_z_on_twists`, as ``slipsim
identify`` does by default) with the other parameters at the truth, at the fit, and at the
fit with one of them set back to the truth. Prints σ_z and its error for each.

Run: ``python benchmarks/bench_twist_refit.py CAMPAIGN.csv IDENTIFY_DIR/identification.json``
"""

from __future__ import annotations

import json
import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        raise SystemExit("usage: bench_twist_refit.py CAMPAIGN.csv IDENTIFICATION.json")
    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    camp = load_campaign(argv[0])
    with open(argv[1], encoding="utf-8") as fh:
        rep = json.load(fh)
    truth, fit = rep["truth"], rep["fitted"]
    cost = FrictionCost(camp, inertia=rep["inertia"])
    starts = [("truth", truth), ("fit", fit)] + [(f"fit, {k} at truth", dict(fit, **{k: truth[k]}))
                                                 for k in ("mu", "beta_a", "sigma0", "delta", "gamma")]
    for label, p in starts:
        r = refit_sigma_z_on_twists(cost, dict(p, sigma_z=fit["sigma_z"]))
        if r is None:
            raise SystemExit(f"{label}: fewer than 10 pure twists in {argv[0]}")
        print(f"{label:22s} sigma_z on {r['manoeuvres']} twists: {r['sigma_z']:.5g} "
              f"({100 * (r['sigma_z'] / truth['sigma_z'] - 1):+.1f} %)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
