"""Benchmark: a per-manoeuvre weighted polish of the friction criterion (tried on #12, not a default).

Reads a campaign CSV and the ``identification.json`` of ``slipsim identify`` on it; from the
all-manoeuvre fit (the profiles' centre) weighs each manoeuvre by the inverse of its residual's
RMS there (:meth:`FrictionCost.weigh_manoeuvres`, clipped to 1/10..10), polishes all six on all
manoeuvres (``MAXITER`` Jacobians, default 6), then refits σ_z on the twists jointly with
(δ, σ0) as ``slipsim identify`` does. Prints the errors against the file's truth and CPU times.

Run: ``python benchmarks/bench_weighted_polish.py CAMPAIGN.csv IDENTIFY_DIR/identification.json [MAXITER]``
"""

from __future__ import annotations

import json
import sys
import time


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (2, 3):
        raise SystemExit("usage: bench_weighted_polish.py CAMPAIGN.csv IDENTIFICATION.json [MAXITER]")
    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import identify, refit_sigma_z_on_twists

    c = load_campaign(argv[0])
    with open(argv[1], encoding="utf-8") as fh:
        rep = json.load(fh)
    truth, p = rep["truth"], (rep.get("profiles") or {}).get("centre") or rep["fitted"]

    def err(q):
        return ", ".join(f"{k} {100 * (q[k] / truth[k] - 1):+.1f} %" for k in truth)

    print("start (all-manoeuvre fit):", err(p), flush=True)
    t0 = time.process_time()
    cost = FrictionCost(c, inertia=rep["inertia"])
    fac = cost.weigh_manoeuvres(p)
    print(f"weights: min {fac.min():.3g}, median {sorted(fac)[len(fac) // 2]:.3g}, max {fac.max():.3g}", flush=True)
    r = identify(cost, p, maxiter=int(argv[2]) if len(argv) > 2 else 6, ftol=1e-9)
    print(f"weighted polish: {err(r.params)}; {r.message.split(';')[0]}; {time.process_time() - t0:.0f} s CPU", flush=True)
    cost.sample_scale = None
    tw = refit_sigma_z_on_twists(cost, r.params, jointly=("delta", "sigma0"))
    print(f"sigma_z on the twists jointly with delta, sigma0: {100 * (tw['sigma_z'] / truth['sigma_z'] - 1):+.1f} %; "
          f"{time.process_time() - t0:.0f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
