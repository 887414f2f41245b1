"""``slipsim identify``: fit the observer's contact parameters to a sliding campaign (32)-(33)."""

from __future__ import annotations

import argparse

from slipsim.cli._args import integer, number

HELP = "identify mu, beta_a, sigma0, sigma_z, delta, gamma from a sliding campaign CSV (eqs. 32-33)"
DESCRIPTION = """\
Fit the parameters of the sliding-velocity observer (paper Section 4, eqs. 32-33) to
a campaign CSV (columns t [s], manoeuvre, f_n [N], f_t [N], tau [N*m],
omega [rad/s]; see 'slipsim campaign'). Every manoeuvre is replayed through the CoR
estimator and the RK4 observer blocks, reset at its start; the cost is the mean
squared error of omega_hat. SQP (scipy trust-constr with a Gauss-Newton Hessian, or
SLSQP) under bounds (0 < gamma < 1/3, physical ranges, and a factor around the
guess), in log coordinates. The initial guess comes from single manoeuvres (see
analysis.identification.initial_guess) or, with --guess-offset, from the file's
true parameters moved by that fraction (synthetic campaigns only). Progress goes to
stderr. Writes to DIR: params.yaml (the six block parameters, usable in a diagram's
contact set), identification.json (fit, RMSE, truth and errors if known, timings,
history, identifiability), figure5.png (omega, omega_hat and error with two zooms)
and profiles.png (cost along each parameter, +-30 %)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="campaign CSV file")
    parser.add_argument("-o", "--out", default="slipsim-identify", metavar="DIR", help="output directory (default slipsim-identify)")
    parser.add_argument("--guess-offset", type=number(-1, 1, low_open=True, high_open=True), default=None, metavar="F",
                        help="start from the file's truth moved by the relative offset F (dimensionless) on every parameter (e.g. 0.3)")
    parser.add_argument("--method", choices=("trust-constr", "SLSQP"), default="trust-constr", help="SQP method (default trust-constr)")
    parser.add_argument("--maxiter", type=integer(1, 10**6), default=100, help="iteration limit (default 100)")
    parser.add_argument("--bound-factor", type=number(1, 1e6, low_open=True), default=10.0,
                        help="bounds: guess divided/multiplied by this dimensionless factor, within the physical bounds (default 10)")
    parser.add_argument("--fix", action="append", default=[], metavar="NAME",
                        help="keep a parameter at its guess (repeatable), e.g. --fix sigma0")
    parser.add_argument("--no-scan", action="store_true", help="skip the +-30 %% cost profiles")
    parser.add_argument("--l", type=number(0, low_open=True), default=None, help="observer gain l, in 1/(kg*m^2) (default: the observer block's, 1/J)")
    parser.add_argument("--substeps", type=integer(1, 100000), default=None, help="observer RK4 substeps (default: the block's, 10)")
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


def run(args: argparse.Namespace) -> int:
    import time

    from slipsim.analysis.paper.campaign import load_campaign
    from slipsim.analysis.paper.identification import PARAM_NAMES

    from slipsim.cli._args import input_file
    from slipsim.cli._output import check_out_dir, staged_dir

    t_all = time.perf_counter()
    bad = [k for k in args.fix if k not in PARAM_NAMES]
    if bad:
        raise ValueError(f"--fix: unknown parameter(s) {', '.join(bad)} (known: {', '.join(PARAM_NAMES)})")
    final = check_out_dir(args.out)
    campaign = load_campaign(input_file(args.file))
    with staged_dir(final, stale=("profiles.png",)) as out:
        return _identify(args, campaign, out, final, t_all)


def _identify(args, campaign, out, final, t_all) -> int:
    import json
    import math
    import time
    from pathlib import Path

    from slipsim.analysis.paper.fig_identification import figure5, profile_figure
    from slipsim.analysis.paper.identification import (
        PARAM_NAMES, ObserverCost, gauss_newton_summary, identify, initial_guess, offset_guess,
        profile_scan, stderr_progress,
    )

    cost = ObserverCost(campaign, l=args.l, substeps=args.substeps, c_tilde_max=args.c_tilde_max)
    truth = campaign.truth()
    truth = {k: truth[k] for k in PARAM_NAMES} if truth and all(k in truth for k in PARAM_NAMES) else None
    if args.guess_offset is not None:
        if truth is None:
            raise ValueError(f"{args.file}: --guess-offset needs the true parameters ('# truth.<name> = value' lines)")
        guess = offset_guess(truth, args.guess_offset)
        guess_info = {"rule": f"truth moved by {args.guess_offset:+.0%} (mu, sigma0, delta up; beta_a, sigma_z, gamma down)"}
    else:
        ig = initial_guess(campaign, c_tilde_max=cost.c_tilde_max)
        guess = ig["params"]
        guess_info = {"rule": "single manoeuvres", "rotational": ig["rotational"],
                      "translational": ig["translational"], "notes": ig["notes"]}
    stderr_progress(f"identify: {campaign.n_manoeuvres} manoeuvres, {campaign.n_samples} samples, "
                    f"dt = {cost.dt:g} s, l = {cost.l:.6g}, substeps = {cost.substeps}")
    free = tuple(k for k in PARAM_NAMES if k not in args.fix)
    res = identify(cost, guess, free=free, method=args.method, maxiter=args.maxiter,
                   bound_factor=args.bound_factor, progress=stderr_progress)
    stderr_progress(f"done: {res.message} ({res.n_iterations} iterations, {res.n_evals} cost evaluations, "
                    f"{res.seconds:.1f} s; {res.eval_seconds / max(res.n_evals, 1):.3f} s per evaluation)")
    omega_hat = cost.omega_hat(res.params)
    report = {
        "file": str(args.file),
        "n_manoeuvres": campaign.n_manoeuvres,
        "n_samples": campaign.n_samples,
        "dt": cost.dt,
        "observer": {"l": cost.l, "substeps": cost.substeps, "c_tilde_max": cost.c_tilde_max, "zeta": cost.zeta},
        "method": args.method,
        "free": list(res.free),
        "guess": res.guess,
        "guess_rule": guess_info,
        "bounds": {k: list(v) for k, v in res.bounds.items()},
        "fitted": res.params,
        "rmse": res.rmse,
        "rmse_guess": math.sqrt(res.cost_guess),
        "rmse_paper": 0.0222,
        "at_bound": res.at_bound,
        "success": res.success,
        "message": res.message,
        "iterations": res.n_iterations,
        "cost_evaluations": res.n_evals,
        "seconds": res.seconds,
        "seconds_per_evaluation": res.eval_seconds / max(res.n_evals, 1),
        "history": res.history,
    }
    if truth:
        report["truth"] = truth
        report["rmse_truth"] = cost.rmse(truth)
        report["relative_error"] = {k: res.params[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    if not args.no_scan:
        stderr_progress("identifiability: cost profiles +-30 % around the fit ...")
        scan = profile_scan(cost, res.params)
        gn = gauss_newton_summary(cost, res.params)
        report["profiles"] = scan
        report["gauss_newton"] = gn
        report["flat_parameters"] = [k for k, v in scan["rise_at_span"].items() if v < 0.01]
        profile_figure(scan, out / "profiles.png", truth=truth, fitted=res.params)
    (out / "params.yaml").write_text(_yaml_text(res.params, Path(args.file).name, res.rmse, campaign.n_samples,
                                                campaign.n_manoeuvres), encoding="utf-8")
    (out / "identification.json").write_text(json.dumps(report, indent=1), encoding="utf-8")
    figure5(campaign, omega_hat, out / "figure5.png", rmse=res.rmse)
    # the summary on stdout
    print(f"RMSE of omega_hat: {res.rmse:.5f} rad/s (guess {math.sqrt(res.cost_guess):.5f}"
          + (f", truth {report['rmse_truth']:.5f}" if truth else "") + "; paper 0.0222)")
    for k in PARAM_NAMES:
        line = f"  {k:8s} {res.params[k]:12.6g}"
        if truth:
            line += f"   truth {truth[k]:12.6g}   error {100 * report['relative_error'][k]:+7.2f} %"
        if "flat_parameters" in report and k in report["flat_parameters"]:
            line += "   (flat: < 1 % cost rise at +-30 %, poorly identified by these data)"
        if k in res.at_bound:
            line += "   (at its bound)"
        print(line)
    print(f"{res.n_evals} cost evaluations, {res.seconds:.1f} s of optimisation, total {time.perf_counter() - t_all:.1f} s; "
          f"wrote {final}/params.yaml, identification.json, figure5.png" + ("" if args.no_scan else ", profiles.png"))
    return 0
