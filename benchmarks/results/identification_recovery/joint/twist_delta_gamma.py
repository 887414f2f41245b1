"""δ, γ from the twists (jointly with σ0, σ_z), then μ, β_A, σ0 on all manoeuvres, then σ_z on the twists,
from an identify result's all-manoeuvre fit: the experiment behind section 4 of ../README.md (now the
default of slipsim identify, slipsim/cli/cmd_identify.py::_delta_gamma_from_twists).

Run: python twist_delta_gamma.py CAMPAIGN.csv IDENTIFY_DIR/identification.json
"""
import json, sys, time
from slipsim.analysis.paper.campaign_io import load_campaign
from slipsim.analysis.paper.friction_cost import FrictionCost
from slipsim.analysis.paper.identification import identify, refit_sigma_z_on_twists
c = load_campaign(sys.argv[1]); rep = json.load(open(sys.argv[2]))
T = rep["truth"]; p = rep["profiles"]["centre"]
err = lambda q: ", ".join(f"{k} {100*(q[k]/T[k]-1):+.1f}" for k in T)
t0 = time.process_time()
cost = FrictionCost(c, inertia=rep["inertia"])
tw = refit_sigma_z_on_twists(cost, p, jointly=("delta", "gamma", "sigma0"))
q = dict(p, delta=tw["jointly"]["delta"], gamma=tw["jointly"]["gamma"])
print("delta, gamma from the twists:", err(q), "%.0f s" % (time.process_time()-t0), flush=True)
r = identify(cost, q, free=("mu", "beta_a", "sigma0"), maxiter=6, ftol=1e-9)
print("mu, beta_a, sigma0 refit on all:", err(r.params), r.message.split(";")[0], "%.0f s" % (time.process_time()-t0), flush=True)
tw2 = refit_sigma_z_on_twists(cost, r.params, jointly=("delta", "sigma0"))
print("sigma_z twists: %+.1f" % (100*(tw2["sigma_z"]/T["sigma_z"]-1)), "%.0f s CPU" % (time.process_time()-t0))
