"""Benchmark: what σ_z's refit on the pure twists inherits from the other five parameters.

Reads a campaign CSV and the ``identification.json`` of ``slipsim identify`` on it, and
refits σ_z alone on the pure twists (:func:`refit_sigma_z_on_twists`, as ``slipsim
identify`` does by default) with the other parameters at the truth, at the fit, and at the
fit with one of them set back to the truth. Prints σ_z and its error for each.

With ``--joint``: from the all-manoeuvre fit (the profiles' centre, before the twist refit),
σ_z refitted on the twists jointly with each of :data:`JOINT` (``jointly=`` of
:func:`refit_sigma_z_on_twists`); prints σ_z's error, the jointly refitted values' errors
and the CPU time of each refit.

Run: ``python benchmarks/bench_twist_refit.py CAMPAIGN.csv IDENTIFY_DIR/identification.json [--joint]``
"""

from __future__ import annotations

import json
import sys


#: Parameters refitted with σ_z on the twists in ``--joint`` mode (what g and σ1 depend on there).
JOINT = ((), ("delta",), ("delta", "gamma"), ("delta", "sigma0"), ("mu",), ("delta", "gamma", "sigma0"))


def joint(cost, rep) -> None:
    """σ_z on the twists jointly with each of JOINT, from the all-manoeuvre fit."""
    import time

    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    truth = rep["truth"]
    fit = (rep.get("profiles") or {}).get("centre") or rep["fitted"]
    print("all-manoeuvre fit: " + ", ".join(f"{k} {100 * (fit[k] / truth[k] - 1):+.1f} %" for k in truth), flush=True)
    for names in JOINT:
        t0 = time.process_time()
        r = refit_sigma_z_on_twists(cost, fit, jointly=names)
        also = "".join(f", {k} {100 * (v / truth[k] - 1):+.1f} %" for k, v in r["jointly"].items())
        print(f"jointly with {','.join(names) or '-':22s} sigma_z on {r['manoeuvres']} twists: {r['sigma_z']:.5g} "
              f"({100 * (r['sigma_z'] / truth['sigma_z'] - 1):+.1f} %){also}  [{time.process_time() - t0:.0f} s CPU]",
              flush=True)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    mode_joint = "--joint" in argv
    argv = [a for a in argv if a != "--joint"]
    if len(argv) != 2:
        raise SystemExit("usage: bench_twist_refit.py CAMPAIGN.csv IDENTIFICATION.json [--joint]")
    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    camp = load_campaign(argv[0])
    with open(argv[1], encoding="utf-8") as fh:
        rep = json.load(fh)
    truth, fit = rep["truth"], rep["fitted"]
    cost = FrictionCost(camp, inertia=rep["inertia"])
    if mode_joint:
        joint(cost, rep)
        return 0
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
