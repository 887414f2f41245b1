"""``slipsim identify``: fit the observer's contact parameters to a sliding campaign (32)-(33)."""

from __future__ import annotations

import argparse

from slipsim.cli._args import integer, number

HELP = "identify mu, beta_a, sigma0, sigma_z, delta, gamma from a sliding campaign CSV (eqs. 32-33)"
DESCRIPTION = """\
Fit the parameters of the sliding-velocity observer (paper Section 4, eqs. 32-33) to
a campaign CSV (columns t [s], manoeuvre, f_n [N], f_t [N], tau [N*m],
omega [rad/s]; format and conventions in the README, 'Real sliding data'). Every
manoeuvre is replayed through the CoR estimator and the RK4 observer blocks, reset
at its start. The default criterion ('friction') runs the LuGre model (1)-(2)
forwards from the measured omega and compares its friction torque with
y = tau - c f_t (20) of the CoR estimator (no observer lag; the wrench low-passed
at --prefilter Hz, the model torque through the same filter; Huber loss at three
times the torque noise read at rest); '--criterion observer' is the paper's (32),
the mean squared error of omega_hat. Either way the observer's omega_hat RMSE is
reported. The default solver
is scipy's least_squares (trust-region reflective, bounds 0 < gamma < 1/3, physical
ranges and a factor around the guess, Jacobian scaling, log coordinates); it stops
on the gradient norm or the relative cost change and says which. The cost
profiles (+-30 % along each parameter) go through the optimum; a profile point
below it restarts the fit from there (--restarts). The initial guess comes from
single manoeuvres (analysis.paper.identification.initial_guess) or, with
--guess-offset, from the file's true parameters moved by that fraction (synthetic
campaigns only). After the fit delta, gamma and sigma_z are read on the pure twists
(where the CoR's noise does not reach g) and mu, beta_a, sigma0 refitted on all
manoeuvres with delta, gamma held (--no-twist-delta-gamma, --no-twist-sigma-z,
--twist-jointly). Warnings (omega's sign looks reversed, a manoeuvre not starting
at rest) and progress go to stderr. Writes to DIR: params.yaml (the six block
parameters, usable in a diagram's contact set), identification.json (fit, RMSE,
truth and errors if known, timings, history, identifiability), figure5.png and
profiles.png."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="campaign CSV file")
    parser.add_argument("-o", "--out", default="slipsim-identify", metavar="DIR", help="output directory (default slipsim-identify)")
    parser.add_argument("--guess-offset", type=number(-1, 1, low_open=True, high_open=True), default=None, metavar="F",
                        help="start from the file's truth moved by the relative offset F (dimensionless) on every parameter (e.g. 0.3)")
    parser.add_argument("--criterion", choices=("friction", "observer"), default="friction",
                        help="what the fit makes small: 'friction' (default), the model's friction torque from the measured "
                             "omega against y (20), free of the observer's lag; 'observer', the paper's (32) on omega_hat")
    parser.add_argument("--method", choices=("least_squares", "trust-constr", "SLSQP"), default="least_squares",
                        help="solver (default least_squares; trust-constr and SLSQP are the paper's SQP)")
    parser.add_argument("--restarts", type=integer(0, 100), default=2,
                        help="refits from a profile point below the optimum, at most (default 2)")
    parser.add_argument("--stage-manoeuvres", type=integer(0, 10**6), default=300, metavar="N",
                        help="fit first on N evenly spread manoeuvres, then polish on all (default 300; 0 = one stage "
                             "on all; campaigns of at most 2N manoeuvres take one stage)")
    parser.add_argument("--maxiter", type=integer(1, 10**6), default=100, help="iteration limit (default 100)")
    parser.add_argument("--polish-iterations", type=integer(1, 10**6), default=6, metavar="N",
                        help="the second stage's (polish on all manoeuvres) step limit (default 6, at most --maxiter)")
    parser.add_argument("--bound-factor", type=number(1, 1e6, low_open=True), default=10.0,
                        help="bounds: guess divided/multiplied by this dimensionless factor, within the physical bounds (default 10)")
    parser.add_argument("--fix", action="append", default=[], metavar="NAME",
                        help="keep a parameter at its guess (repeatable), e.g. --fix sigma0")
    parser.add_argument("--no-scan", action="store_true", help="skip the +-30 %% cost profiles")
    parser.add_argument("--l", type=number(0, low_open=True), default=None,
                        help="observer gain l of the fit, in 1/(kg*m^2) (default: the observer block's, 1/J); a "
                             "larger l lags less, so the minimum of (32) sits closer to the plant's parameters")
    parser.add_argument("--relax-rate", type=number(0, low_open=True), default=None,
                        help="observer bristle-bound relaxation rate r in 1/s (default: the block's 1000, or l if --l is "
                             "given: r must outrun the sigma_z feedback beyond the bound, which grows with l)")
    parser.add_argument("--prefilter", type=number(0), default=None, metavar="HZ",
                        help="zero-phase low-pass before the fit, Hz (0 = none). friction criterion: of f_t, tau, f_n, "
                             "and the model torque alike (default 20); observer criterion: of f_t, tau, f_n and omega "
                             "(default 0; 20 removes most sensor noise, which otherwise biases (32))")
    parser.add_argument("--substeps", type=integer(1, 100000), default=None, help="observer RK4 substeps (default: the block's, 10)")
    parser.add_argument("--inertia", type=number(0), default=None, metavar="J",
                        help="friction criterion: the slider's inertia about the contact centre in kg*m^2, whose inertial "
                             "wrench J*domega/dt the sensor misses, added back before the CoR estimator (default: the "
                             "file's '# J = ...' line, else 0 = none)")
    parser.add_argument("--multistart", type=integer(0, 10**6), default=60, metavar="N",
                        help="initial guess: fits from a log grid of beta_a, sigma0, sigma_z on N evenly spread "
                             "manoeuvres, the best kept (default 60; 0 = off)")
    parser.add_argument("--no-twist-sigma-z", action="store_true",
                        help="keep sigma_z of the all-manoeuvre fit (default: refit sigma_z on the pure twists, "
                             "|c~| < 0.05 while sliding, where the CoR's noise does not reach g; README)")
    parser.add_argument("--no-twist-delta-gamma", action="store_true",
                        help="keep delta and gamma of the all-manoeuvre fit (default: read them on the pure twists, "
                             "jointly with sigma0 and sigma_z, where the CoR's noise does not reach g, then refit mu, "
                             "beta_a, sigma0 on all manoeuvres with them held; README)")
    parser.add_argument("--twist-jointly", default="delta,sigma0", metavar="NAMES",
                        help="parameters refitted with sigma_z on the pure twists, comma-separated (default "
                             "delta,sigma0: on a twist g = mu zeta delta f_n^(1+gamma) and the bristle rate sigma_z "
                             "multiplies depends on sigma0/g; only sigma_z is taken over); 'none' = sigma_z alone")
    parser.add_argument("--c-tilde-max", type=number(0, low_open=True), default=None, help="CoR saturation |c~|, dimensionless (default: the CoR estimator's, 1.5)")


def _yaml_text(params: dict, source: str, rmse: float, n_samples: int, n_man: int) -> str:
    lines = [
        f"# slipsim identify: contact parameters fitted to {source} (paper eqs. 32-33)",
        f"# RMSE of omega_hat {rmse:.5f} rad/s over {n_samples} samples, {n_man} manoeuvres",
        "# Use as a diagram's contact set, e.g.  shared: {contact: &contact {mu: ..., ...}}",
        "# (block parameter names and SI units; zeta stays at its default 0.6354)",
    ]
    units = {"mu": "1", "beta_a": "N*s/m^3", "sigma0": "N*m/rad", "sigma_z": "N*m*s/rad", "delta": "m/N^gamma", "gamma": "1"}
    for k, v in params.items():
        lines.append(f"{k}: {v:.8g}    # {units[k]}")
    return "\n".join(lines) + "\n"


def _lowest_free_point(scan: dict, params: dict, free: tuple) -> dict | None:
    """The lowest profile point of a free parameter below the optimum (by > 1e-4 of it), or None."""
    from slipsim.analysis.paper.identification import PHYSICAL_BOUNDS

    best = None
    for k in free:
        for f, v in zip(scan["factors"], scan["profiles"][k]):
            if v < scan["cost0"] * (1.0 - 1e-4) and (best is None or v < best["cost"]):
                lo, hi = PHYSICAL_BOUNDS[k]  # as profile_scan clips
                best = {"name": k, "value": min(max(params[k] * f, lo), hi), "cost": v}
    return best


def _fit(cost, guess: dict, free: tuple, args: argparse.Namespace, say):
    """The fit, then the profiles through its optimum; a profile point below it restarts the fit."""
    from slipsim.analysis.paper.identification import identify, identify_in_stages

    if args.stage_manoeuvres:
        res = identify_in_stages(cost, guess, stage_manoeuvres=args.stage_manoeuvres, free=free, method=args.method,
                                 maxiter=args.maxiter, polish_iterations=args.polish_iterations,
                                 bound_factor=args.bound_factor, progress=say)
    else:
        res = identify(cost, guess, free=free, method=args.method, maxiter=args.maxiter,
                       bound_factor=args.bound_factor, progress=say)
    say(f"fit: {res.message} ({res.n_iterations} iterations, {res.n_evals} cost evaluations, {res.seconds:.1f} s; "
        f"{res.eval_seconds / max(res.n_evals, 1):.3f} s per evaluation)")
    if args.no_scan:
        return res, None, []
    return _profiles_and_restarts(cost, res, free, args, say)


def _profiles_and_restarts(cost, res, free: tuple, args: argparse.Namespace, say):
    """Profiles ±30 % through ``res``; from a profile point below its cost, a short refit (``--restarts`` times)."""
    from slipsim.analysis.paper.identification import PARAM_NAMES, identify, profile_scan

    restarts = []
    for attempt in range(args.restarts + 1):
        say(f"cost profiles +-30 % through the optimum ({len(PARAM_NAMES)} x 4 evaluations) ...")
        scan = profile_scan(cost, res.params, points=5)
        lower = _lowest_free_point(scan, res.params, free)
        if lower is None or attempt == args.restarts:
            break
        say(f"profile of {lower['name']} falls below the optimum ({lower['cost']:.6e} < {scan['cost0']:.6e}); "
            f"refit from there")
        k = lower["name"]
        start = dict(res.params, **{k: lower["value"]})
        # a polish from a nearby point: a few iterations (a rough cost would otherwise stall long)
        res2 = identify(cost, start, free=free, method=args.method, maxiter=min(args.maxiter, 8),
                        bounds=res.bounds | {k: (min(res.bounds[k][0], lower["value"]), max(res.bounds[k][1], lower["value"]))},
                        progress=say)
        restarts.append({"from": lower, "cost": res2.cost, "message": res2.message})
        if res2.cost >= res.cost:
            break  # the same optimum again: the profile point was noise of the cost
        res2.guess, res2.cost_guess = res.guess, res.cost_guess
        res2.n_evals += res.n_evals
        res2.seconds += res.seconds
        res2.eval_seconds += res.eval_seconds
        res2.history = res.history + res2.history
        res = res2
    return res, scan, restarts


def run(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.analysis.paper.identification import PARAM_NAMES, stderr_progress

    from slipsim.cli._args import input_file
    from slipsim.cli._output import check_out_dir, staged_dir

    t_all = time.perf_counter()

    def say(msg: str) -> None:
        stderr_progress(f"[{time.perf_counter() - t_all:6.1f} s] {msg}")

    # every option checked before any work; the results land in OUT only when complete
    bad = [k for k in args.fix if k not in PARAM_NAMES]
    if bad:
        raise ValueError(f"--fix: unknown parameter(s) {', '.join(bad)} (known: {', '.join(PARAM_NAMES)})")
    args.twist_jointly = _jointly(args.twist_jointly, PARAM_NAMES)
    final = check_out_dir(args.out)
    campaign = load_campaign(input_file(args.file))  # errors stay one line: progress starts after the read
    say(f"read {args.file}")
    with staged_dir(final, stale=("profiles.png",)) as out:
        return _identify(args, campaign, Path(out), final, say, t_all)


def _jointly(text: str, names: tuple) -> tuple:
    """--twist-jointly: 'none' or comma-separated parameter names other than sigma_z."""
    if text.strip().lower() in ("", "none"):
        return ()
    got = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in got if k not in names or k == "sigma_z"]
    if bad:
        raise ValueError(f"--twist-jointly: unknown or not allowed parameter(s) {', '.join(bad)} "
                         f"(allowed: {', '.join(k for k in names if k != 'sigma_z')}, or none)")
    return got


def _criterion(args: argparse.Namespace, campaign, say):
    """(cost, campaign the observer sees) for ``--criterion``; sets ``args.prefilter`` to the one used."""
    from slipsim.analysis.paper.identification import ObserverCost, prefilter

    relax = args.relax_rate if args.relax_rate is not None else (max(args.l, 1000.0) if args.l else None)
    if args.criterion == "friction":
        from slipsim.analysis.paper.friction_cost import FrictionCost

        hz = 20.0 if args.prefilter is None else args.prefilter
        say(f"friction criterion; zero-phase low-pass of the wrench at {hz:g} Hz ..." if hz else "friction criterion ...")
        cost = FrictionCost(campaign, prefilter_hz=hz, l=args.l, substeps=args.substeps, c_tilde_max=args.c_tilde_max,
                            relax_rate=relax, inertia=args.inertia)
        args.prefilter = hz
        return cost, campaign
    args.prefilter = args.prefilter or 0.0
    if args.prefilter:
        say(f"zero-phase low-pass at {args.prefilter:g} Hz ...")
        campaign = prefilter(campaign, args.prefilter)
    return ObserverCost(campaign, l=args.l, substeps=args.substeps, c_tilde_max=args.c_tilde_max, relax_rate=relax), campaign


def _guess(args: argparse.Namespace, campaign, cost, truth, say) -> tuple[dict, dict]:
    """(guess, how it was obtained): the truth moved by --guess-offset, or the data's own
    (single manoeuvres, the (sigma0, sigma_z) grid, then the multi-start on a subset)."""
    import numpy as np

    from slipsim.analysis.paper.initial_guess import initial_guess, multistart_guess, offset_guess, refine_guess

    if args.guess_offset is not None:
        if truth is None:
            raise ValueError(f"{args.file}: --guess-offset needs the true parameters ('# truth.<name> = value' lines)")
        return offset_guess(truth, args.guess_offset), {
            "rule": f"truth moved by {args.guess_offset:+.0%} (mu, sigma0, delta up; beta_a, sigma_z, gamma down)"}
    relax = args.relax_rate if args.relax_rate is not None else (max(args.l, 1000.0) if args.l else None)
    ig = initial_guess(campaign, c_tilde_max=cost.c_tilde_max,
                       cost_options={"l": args.l, "substeps": args.substeps, "relax_rate": relax})
    info = {"rule": "single manoeuvres", "rotational": ig["rotational"], "translational": ig["translational"],
            "notes": ig["notes"]}
    # the grids and the multi-start on evenly spread manoeuvres: a guess, not the fit
    m = campaign.n_manoeuvres
    n_sub = args.multistart or min(m, 300)
    sub = cost.on(campaign.subset(np.unique(np.linspace(0, m - 1, min(n_sub, m)).round().astype(np.int64))))
    # sigma0, sigma_z of one stick phase can be decades off: a log grid of the criterion first
    rg = refine_guess(sub, ig["params"])
    info["refined"] = rg["notes"]
    say("initial guess refined: " + "; ".join(f"{k} {v.split(':')[0]}" for k, v in rg["notes"].items()))
    guess = rg["params"]
    if args.multistart:
        ms = multistart_guess(sub, guess, manoeuvres=sub.campaign.n_manoeuvres, progress=say)
        info["multistart"] = {"notes": ms["notes"], "starts": ms["starts"]}
        guess = ms["params"]
    if "sigma_z" not in args.fix and not args.no_twist_sigma_z:
        from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

        # sigma_z is flat and biased low on all manoeuvres (the grids above can leave it decades low): start the
        # fit from the twists' value, as it will end
        jointly = tuple(k for k in args.twist_jointly if k not in args.fix)
        tw = refit_sigma_z_on_twists(cost, guess, jointly=jointly, maxiter=8, progress=say)
        if tw is not None:
            info["twists"] = {"sigma_z": f"{guess['sigma_z']:.4g} -> {tw['sigma_z']:.4g} on {tw['manoeuvres']} pure twists"}
            guess = dict(guess, sigma_z=tw["sigma_z"])
    return guess, info


def _identify(args, campaign, out, final, say, t_all) -> int:
    import time

    from slipsim.analysis.paper.identification import PARAM_NAMES, check_conventions, gauss_newton_summary

    cost, campaign = _criterion(args, campaign, say)
    truth = campaign.truth()
    truth = {k: truth[k] for k in PARAM_NAMES} if truth and all(k in truth for k in PARAM_NAMES) else None
    say(f"{campaign.n_manoeuvres} manoeuvres, {campaign.n_samples} samples, dt = {cost.dt:g} s, "
        f"l = {cost.l:.6g}, substeps = {cost.substeps}; initial guess ...")
    guess, guess_info = _guess(args, campaign, cost, truth, say)
    warn = check_conventions(cost, guess)
    for w in warn:
        say(f"WARNING: {w}")
    free = tuple(k for k in PARAM_NAMES if k not in args.fix)
    res, scan, restarts = _fit(cost, guess, free, args, say)
    twists = geometry = None
    if scan is not None:
        scan["centre"] = dict(res.params)  # the profiles' point: the all-manoeuvre optimum
    if "sigma_z" in free and not args.no_twist_sigma_z and not args.no_twist_delta_gamma and {"delta", "gamma"} & set(free):
        res, geometry = _delta_gamma_from_twists(cost, res, free, args, say)
    if "sigma_z" in free and not args.no_twist_sigma_z:
        from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

        # the profiles above are those of the all-manoeuvre optimum; sigma_z then comes from the pure twists
        jointly = tuple(k for k in args.twist_jointly if k in free)
        twists = refit_sigma_z_on_twists(cost, res.params, jointly=jointly, progress=say)
        if twists is not None:
            res.params = dict(res.params, sigma_z=twists["sigma_z"])
            res.cost = cost(res.params)  # the criterion on all manoeuvres at the final parameters
            res.rmse = res.cost ** 0.5
    say("Gauss-Newton (Fisher) summary ...")
    gn = gauss_newton_summary(cost, res.params, names=free)
    omega_hat = cost.omega_hat(res.params)
    report = _report(args, campaign, cost, res, guess_info, warn, restarts, gn, omega_hat, truth)
    report["sigma_z_twists"] = twists
    report["twist_delta_gamma"] = geometry
    _write_outputs(args, campaign, cost, res, scan, report, omega_hat, truth, out, say)
    report["total_seconds"] = time.perf_counter() - t_all
    from slipsim import jsonio

    jsonio.write(out / "identification.json", report, indent=1)
    _print_summary(args, cost, res, report, truth, warn, final)
    return 0


def _delta_gamma_from_twists(cost, res, free: tuple, args: argparse.Namespace, say):
    """(result, summary): δ, γ read on the pure twists (jointly with σ0, σ_z), then μ, β_A, σ0 refitted
    on all manoeuvres with δ, γ held (at most ``--polish-iterations`` steps).

    On a twist c~ = 0 and g = μ ζ δ f_n^(1+γ) (4), (18): the CoR's noise, which pulls the
    all-manoeuvre minimum off in δ, γ (the near-translations: c~ saturated), does not reach it.
    The twists see μ δ, not μ and δ apart, so δ is read at the fitted μ, and μ (with β_A, σ0,
    which were fitted against the old δ, γ: σ1 ∝ β_A δ⁴ f_n^(4γ)) is refitted on all manoeuvres.
    """
    from slipsim.analysis.paper.identification import identify, refit_sigma_z_on_twists

    geo = tuple(k for k in ("delta", "gamma") if k in free)
    tw = refit_sigma_z_on_twists(cost, res.params, jointly=geo + tuple(k for k in ("sigma0",) if k in free), progress=say)
    if tw is None:
        return res, None
    start = dict(res.params, **{k: tw["jointly"][k] for k in geo})
    rest = tuple(k for k in free if k not in ("delta", "gamma", "sigma_z"))
    summary = {"twists": tw["manoeuvres"], "from": {k: res.params[k] for k in geo}, "to": {k: start[k] for k in geo}}
    if not rest:
        res.params = start
        return res, summary
    say(f"delta, gamma from the twists; {', '.join(rest)} refitted on all manoeuvres with them held ...")
    bounds = {k: (min(lo, start[k]), max(hi, start[k])) for k, (lo, hi) in res.bounds.items()}
    n = int(args.polish_iterations)
    r2 = identify(cost, start, free=rest, method=args.method, maxiter=n, ftol=1e-9, max_nfev=n, bounds=bounds,
                  progress=say)
    summary.update(refit=list(rest), message=r2.message)
    r2.free, r2.guess, r2.cost_guess, r2.stages = res.free, res.guess, res.cost_guess, res.stages
    r2.n_evals += res.n_evals
    r2.n_iterations += res.n_iterations
    r2.seconds += res.seconds
    r2.eval_seconds += res.eval_seconds
    r2.history = res.history + r2.history
    return r2, summary


def _report(args, campaign, cost, res, guess_info, warn, restarts, gn, omega_hat, truth) -> dict:
    """The content of identification.json (without the profiles and the total time)."""
    import math

    import numpy as np

    from slipsim.analysis.paper.identification import PARAM_NAMES

    report = {
        "file": str(args.file), "n_manoeuvres": campaign.n_manoeuvres, "n_samples": campaign.n_samples, "dt": cost.dt,
        "observer": {"l": cost.l, "substeps": cost.substeps, "relax_rate": cost.relax_rate,
                     "c_tilde_max": cost.c_tilde_max, "zeta": cost.zeta},
        "prefilter_hz": args.prefilter, "method": args.method, "free": list(res.free), "guess": res.guess,
        "guess_rule": guess_info, "warnings": warn, "bounds": {k: list(v) for k, v in res.bounds.items()},
        "fitted": res.params, "criterion": cost.criterion, "criterion_unit": cost.unit, "criterion_rmse": res.rmse,
        "criterion_rmse_guess": math.sqrt(res.cost_guess), "loss": cost.loss, "huber_scale": cost.f_scale,
        "inertia": getattr(cost, "inertia", None),
        "rmse": float(np.sqrt(np.mean((omega_hat - campaign.omega) ** 2))), "rmse_paper": 0.0222,
        "at_bound": res.at_bound, "success": res.success, "message": res.message, "grad_norm": res.grad_norm,
        "iterations": res.n_iterations, "stages": res.stages, "cost_evaluations": res.n_evals, "restarts": restarts,
        "seconds": res.seconds, "seconds_per_evaluation": res.eval_seconds / max(res.n_evals, 1),
        "history": res.history, "gauss_newton": gn,
    }
    if truth:
        report["truth"] = truth
        report["criterion_rmse_truth"] = cost.rmse(truth)
        report["rmse_truth"] = cost.omega_rmse(truth)
        report["relative_error"] = {k: res.params[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    return report


def _write_outputs(args, campaign, cost, res, scan, report, omega_hat, truth, out, say) -> None:
    """profiles.png (with the scan into ``report``), params.yaml, figure5.png."""
    from pathlib import Path

    from slipsim.analysis.paper.fig_identification import figure5, profile_figure

    if scan is not None:
        report["profiles"] = scan
        report["flat_parameters"] = [k for k, v in scan["rise_at_span"].items() if v < 0.01]
        label = "cost (32)" if cost.criterion == "observer" else "friction criterion (torque, N*m)"
        profile_figure(scan, out / "profiles.png", truth=truth, fitted=scan.get("centre", res.params),
                       criterion=f"{label}, {cost.loss} loss")
    (out / "params.yaml").write_text(_yaml_text(res.params, Path(args.file).name, report["rmse"], campaign.n_samples,
                                                campaign.n_manoeuvres), encoding="utf-8")
    say("writing figures ...")
    figure5(campaign, omega_hat, out / "figure5.png", rmse=report["rmse"])


def _print_summary(args, cost, res, report, truth, warn, final) -> None:
    """The summary on stdout: RMSEs, the stop, one line per parameter."""
    import math

    from slipsim.analysis.paper.identification import PARAM_NAMES

    print(f"criterion '{cost.criterion}': RMSE {res.rmse:.5g} {cost.unit} (guess {math.sqrt(res.cost_guess):.5g}"
          + (f", truth {report['criterion_rmse_truth']:.5g}" if truth else "") + ")")
    print(f"RMSE of omega_hat (32): {report['rmse']:.5f} rad/s" + (f" (truth {report['rmse_truth']:.5f})" if truth else "")
          + "; paper 0.0222")
    print(f"stopped: {res.message}")
    se = report["gauss_newton"]["relative_std_error"]
    for k in PARAM_NAMES:
        line = f"  {k:8s} {res.params[k]:12.6g}"
        if k in se and math.isfinite(se[k]):
            line += f"  (Fisher s.e. {100 * se[k]:6.2f} %)"
        if truth:
            line += f"   truth {truth[k]:12.6g}   error {100 * report['relative_error'][k]:+7.2f} %"
        if k in args.fix:
            line += "   (fixed)"
        if k in report.get("flat_parameters", ()):
            line += "   (flat: < 1 % cost rise at +-30 %, poorly identified by these data)"
        if k in res.at_bound:
            line += "   (at its bound)"
        print(line)
    for w in warn:
        print(f"WARNING: {w}")
    print(f"{res.n_evals} cost evaluations, {res.seconds:.1f} s of optimisation, total {report['total_seconds']:.1f} s; "
          f"wrote {final}/params.yaml, identification.json, figure5.png" + ("" if args.no_scan else ", profiles.png"))
