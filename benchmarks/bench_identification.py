"""Benchmark: identification on a full 1342-manoeuvre synthetic campaign (paper §4).

Generates the campaign (slider plant + sensor noise; Table 1 truth unless
``--truth mu=0.6,beta_a=3e8,...``; the bench's default manoeuvre mix within the
sensor range), starts the fit (``--method``, default least_squares; ``--l``,
``--prefilter`` as ``slipsim identify``) from a guess 30 % off on every parameter,
and prints the fitted parameters
next to the truth, the RMSE of ω̂ next to the paper's 0.0222 rad/s and the RMSE
with the true parameters (the floor set by the noise and by the observer's lag),
the time to identify, the number of cost evaluations and the time per evaluation,
and the identifiability profiles (cost rise at ±30 %). Also writes the JSON and
figures to ``--out``.

Run: ``python benchmarks/bench_identification.py [--manoeuvres 1342] [--out DIR]``

Recovery table: ``python benchmarks/bench_identification.py --truths A,B,C,D`` runs the
whole commands ``slipsim campaign`` (noise on, the truth of :data:`TRUTHS`) and
``slipsim identify`` (the data's own initial guess) per truth, times each (wall, CPU
of the child processes, load average) and writes the table to
``benchmarks/results/identification_recovery/`` (README.md, recovery.json).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path


#: Hidden truths of the recovery table (mu, beta_a, sigma0, sigma_z, delta, gamma): away from Table 1
#: (0.47, 4.9e9, 16.66, 2, 1.8e-3, 0.254), 0 < gamma < 1/3; B has a Table-2-like beta_a.
TRUTHS = {
    "A": (0.6, 3e8, 8.0, 0.3, 2.2e-3, 0.2),
    "B": (0.8, 2e7, 30.0, 0.1, 1.5e-3, 0.3),
    "C": (0.35, 1e9, 5.0, 0.05, 3e-3, 0.12),
    "D": (1.0, 8e7, 20.0, 0.02, 2.5e-3, 0.28),
}
_NAMES = ("mu", "beta_a", "sigma0", "sigma_z", "delta", "gamma")


def _timed(cmd: list[str], log: Path) -> dict:
    """Run ``cmd`` (output to ``log``): wall and CPU seconds of the child, load average before and after."""
    import os
    import resource
    import subprocess

    load0 = os.getloadavg()[0]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        rc = subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if rc != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {rc}); see {log}")
    return {"wall_s": wall, "cpu_s": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime),
            "load": [load0, os.getloadavg()[0]]}


def recovery(names: list[str], out: Path, manoeuvres: int, extra: list[str], campaign_extra: list[str] = ()) -> int:
    """The recovery table: per truth the whole ``slipsim campaign`` + ``slipsim identify``, errors and times."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in names:
        truth = dict(zip(_NAMES, TRUTHS[name]))
        csv = out / f"campaign_{name}.csv"
        cmd = [sys.executable, "-m", "slipsim", "campaign", "-o", str(csv), "--manoeuvres", str(manoeuvres)]
        for k, v in truth.items():
            cmd += [f"--{k.replace('_', '-')}", repr(v)]
        cmd += list(campaign_extra)
        gen = _timed(cmd, out / f"campaign_{name}.log")
        fit_dir = out / f"identify_{name}"
        ident = _timed([sys.executable, "-m", "slipsim", "identify", str(csv), "-o", str(fit_dir)] + extra,
                       out / f"identify_{name}.log")
        rep = json.loads((fit_dir / "identification.json").read_text())
        rows.append({"truth_name": name, "truth": truth, "campaign_options": list(campaign_extra), "fitted": rep["fitted"], "relative_error": rep["relative_error"],
                     "success": rep["success"], "message": rep["message"], "campaign": gen, "identify": ident,
                     "flat": rep.get("flat_parameters", []),
                     "fisher_se": rep["gauss_newton"]["relative_std_error"],
                     "criterion_rmse": rep["criterion_rmse"], "criterion_rmse_truth": rep["criterion_rmse_truth"]})
        csv.unlink()  # 60 MB each: the command above regenerates it
        print(_row_md(rows[-1]), flush=True)
    _write_recovery(rows, out, manoeuvres, extra, list(campaign_extra))
    return 0


def _row_md(r: dict) -> str:
    errs = " | ".join(f"{100 * r['relative_error'][k]:+.1f}" for k in _NAMES)
    g, i = r["campaign"], r["identify"]
    return (f"| {r['truth_name']} | {errs} | {'yes' if r['success'] else 'no'} | {g['wall_s']:.0f} / {g['cpu_s']:.0f} "
            f"| {i['wall_s']:.0f} / {i['cpu_s']:.0f} | {i['load'][0]:.1f}-{i['load'][1]:.1f} |")


def _write_recovery(rows: list[dict], out: Path, manoeuvres: int, extra: list[str], campaign_extra: list[str]) -> None:
    from slipsim import jsonio

    jsonio.write(out / "recovery.json", {"manoeuvres": manoeuvres, "identify_options": extra,
                                         "campaign_options": campaign_extra, "rows": rows}, indent=1)
    head = ["| truth | mu % | beta_a % | sigma0 % | sigma_z % | delta % | gamma % | converged "
            "| campaign wall / CPU s | identify wall / CPU s | load (1 min) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    truths = [f"- {r['truth_name']}: " + ", ".join(f"{k} = {r['truth'][k]:g}" for k in _NAMES) for r in rows]
    text = ["# Identification recovery on hidden truths", "",
            f"{manoeuvres} manoeuvres, sensor noise on (campaign options: {' '.join(campaign_extra) or 'defaults'}), "
            f"`slipsim identify` from the data's own initial guess (options: {' '.join(extra) or 'defaults'}). Relative error of the fit per parameter; times of the whole "
            "commands (wall / CPU of the process and its workers, s) and the 1-minute load average before-after "
            "the identify run (2 cores, shared).", "", *head, *(_row_md(r) for r in rows), "", "Truths:", "", *truths, "",
            "Produced by `python benchmarks/bench_identification.py --truths " + ",".join(r["truth_name"] for r in rows)
            + "".join(f" --campaign-option={o}" for o in campaign_extra) + "".join(f" --identify-option={o}" for o in extra)
            + "`; per-truth logs and identify outputs next to this file."]
    readme = out / "README.md"
    # hand-written sections below the marker survive a rerun of the table
    old = readme.read_text(encoding="utf-8") if readme.exists() else ""
    kept = old[old.index(_KEEP):] if _KEEP in old else ""
    readme.write_text("\n".join(text) + "\n" + ("\n" + kept if kept else ""), encoding="utf-8")


#: Marker in the recovery README: what follows it is kept when the table is rewritten.
_KEEP = "<!-- kept when the table above is rewritten -->"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truths", default="", help="recovery table over these of TRUTHS (e.g. A,B,C,D): whole commands")
    ap.add_argument("--identify-option", action="append", default=[], metavar="OPT",
                    help="extra option for slipsim identify in --truths mode (repeatable, e.g. --identify-option=--no-scan)")
    ap.add_argument("--campaign-option", action="append", default=[], metavar="OPT",
                    help="extra option for slipsim campaign in --truths mode (repeatable, e.g. --campaign-option=--twist-fraction=0.3)")
    ap.add_argument("--manoeuvres", type=int, default=1342)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--offset", type=float, default=0.3)
    ap.add_argument("--method", default="least_squares")
    ap.add_argument("--truth", default="", help="e.g. mu=0.6,beta_a=3e8 (the rest Table 1)")
    ap.add_argument("--l", type=float, default=None, help="observer gain of the fit (default the block's)")
    ap.add_argument("--criterion", choices=("friction", "observer"), default="friction",
                    help="friction (default: forward LuGre torque, friction_cost.py) or observer ((32) on omega_hat)")
    ap.add_argument("--prefilter", type=float, default=0.0, help="zero-phase low-pass in Hz (0: none)")
    ap.add_argument("--out", default="bench-identification")
    ap.add_argument("--no-scan", action="store_true")
    ap.add_argument("--fix", action="append", default=[], help="keep a parameter at its (offset) guess")
    args = ap.parse_args(argv)
    if args.truths:
        bad = [t for t in args.truths.split(",") if t not in TRUTHS]
        if bad:
            ap.error(f"--truths: unknown {', '.join(bad)} (known: {', '.join(TRUTHS)})")
        out = Path(args.out if args.out != "bench-identification" else "benchmarks/results/identification_recovery")
        return recovery(args.truths.split(","), out, args.manoeuvres, args.identify_option, args.campaign_option)

    from slipsim.analysis.paper.campaign import save_campaign, synthetic_campaign
    from slipsim.analysis.paper.fig_identification import figure5, profile_figure
    from slipsim.analysis.paper.identification import (
        PARAM_NAMES, ObserverCost, gauss_newton_summary, identify, offset_guess, prefilter, profile_scan,
        stderr_progress,
    )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    truth_kw = {k: float(v) for k, v in (kv.split("=") for kv in args.truth.split(",") if kv)}
    camp = synthetic_campaign(args.manoeuvres, args.seed, truth=truth_kw)
    t_gen = time.perf_counter() - t0
    print(f"campaign: {camp.n_manoeuvres} manoeuvres, {camp.n_samples} samples, generated in {t_gen:.1f} s "
          f"(plant simulation {camp.meta['sim_seconds']:.1f} s, {camp.meta['plant_substeps'] / camp.n_samples:.1f} "
          f"RK4 substeps per sample)")
    save_campaign(camp, out / "campaign.csv")
    truth = {k: camp.meta[f"truth.{k}"] for k in PARAM_NAMES}
    from slipsim.analysis.paper.friction_cost import FrictionCost

    relax = max(args.l, 1000.0) if args.l else None
    if args.criterion == "friction":
        fit_data = camp
        cost = FrictionCost(camp, prefilter_hz=args.prefilter or 20.0, l=args.l, relax_rate=relax)
    else:
        fit_data = prefilter(camp, args.prefilter) if args.prefilter else camp
        cost = ObserverCost(fit_data, l=args.l, relax_rate=relax)
    cost(truth)  # compile outside the timings
    # CPU per evaluation of both criteria, same process (the CoR estimator re-run, as when mu, delta, gamma move)
    other = ObserverCost(camp, l=args.l, relax_rate=relax) if args.criterion == "friction" else FrictionCost(camp)
    cpu = {}
    for c in (cost, other):
        c(truth)
        t_c = time.process_time()
        for i in range(3):
            c(dict(truth, mu=truth["mu"] * (1.0 + 0.01 * (i + 1))))
        cpu[c.criterion] = (time.process_time() - t_c) / 3
    print(f"CPU per evaluation (CoR estimator re-run): friction {cpu['friction']:.3f} s, observer {cpu['observer']:.3f} s "
          f"(observer / friction = {cpu['observer'] / cpu['friction']:.1f})")
    t1 = time.perf_counter()
    rmse_truth = cost.rmse(truth)
    t_eval = time.perf_counter() - t1
    print(f"one cost evaluation: {t_eval:.3f} s ({1e6 * t_eval / camp.n_samples:.2f} us per sample)")
    guess = offset_guess(truth, args.offset)
    free = tuple(k for k in PARAM_NAMES if k not in args.fix)
    res = identify(cost, guess, free=free, method=args.method, progress=stderr_progress)
    print()
    print(f"identification ({args.method}, free: {', '.join(free)}): {res.message}")
    print(f"  time to identify {res.seconds:.1f} s ({res.seconds / 60:.2f} min), {res.n_iterations} iterations, "
          f"{res.n_evals} cost evaluations, {res.eval_seconds / res.n_evals:.3f} s per evaluation")
    print(f"  criterion '{cost.criterion}' RMSE: fitted {res.rmse:.5g} {cost.unit}, with the true parameters "
          f"{rmse_truth:.5g} {cost.unit}, guess {math.sqrt(res.cost_guess):.5g} {cost.unit}")
    print(f"  RMSE of omega_hat (32): fitted {cost.omega_rmse(res.params):.5f} rad/s, true parameters "
          f"{cost.omega_rmse(truth):.5f} rad/s, paper 0.0222 rad/s")
    print(f"  {'param':8s} {'truth':>12s} {'guess':>12s} {'fitted':>12s} {'error':>9s}")
    for k in PARAM_NAMES:
        print(f"  {k:8s} {truth[k]:12.5g} {guess[k]:12.5g} {res.params[k]:12.5g} {100 * (res.params[k] / truth[k] - 1):+8.2f} %")
    if res.at_bound:
        print(f"  at their bounds (guess x/÷ 10): {', '.join(res.at_bound)}")
    report = {"at_bound": res.at_bound, "n_manoeuvres": camp.n_manoeuvres, "n_samples": camp.n_samples, "generate_seconds": t_gen,
              "truth": truth, "guess": guess, "fitted": res.params,
              "relative_error": {k: res.params[k] / truth[k] - 1 for k in PARAM_NAMES},
              "rmse": res.rmse, "rmse_truth": rmse_truth, "rmse_guess": math.sqrt(res.cost_guess), "rmse_paper": 0.0222,
              "seconds": res.seconds, "iterations": res.n_iterations, "cost_evaluations": res.n_evals,
              "seconds_per_evaluation": res.eval_seconds / res.n_evals, "message": res.message, "history": res.history}
    if not args.no_scan:
        t2 = time.perf_counter()
        scan = profile_scan(cost, res.params)
        report["profiles"] = scan
        (out / "identification.json").write_text(json.dumps(report, indent=1))  # before the next step
        gn = gauss_newton_summary(cost, res.params)
        print(f"\nidentifiability ({time.perf_counter() - t2:.1f} s): cost rise at +-30 % (the smaller side), "
              f"Gauss-Newton relative std. error (i.i.d. residuals: optimistic)")
        for k in PARAM_NAMES:
            flag = "  <- flat (< 1 %): poorly identified by these data" if scan["rise_at_span"][k] < 0.01 else ""
            print(f"  {k:8s} rise {100 * scan['rise_at_span'][k]:9.3f} %   se {100 * gn['relative_std_error'][k]:8.3f} %{flag}")
        print(f"  Gauss-Newton condition number {gn['condition_number']:.3g}"
              + (f"; observer diverges at +0.1 % of: {', '.join(gn['diverged'])}" if gn["diverged"] else ""))
        report["profiles"] = scan
        report["gauss_newton"] = gn
        profile_figure(scan, out / "profiles.png", truth=truth, fitted=res.params)
    figure5(fit_data, cost.omega_hat(res.params), out / "figure5.png", rmse=cost.omega_rmse(res.params))
    (out / "identification.json").write_text(json.dumps(report, indent=1))
    print(f"\nwrote {out}/identification.json, figure5.png, profiles.png, campaign.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
