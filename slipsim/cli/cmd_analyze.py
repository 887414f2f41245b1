"""``slipsim analyze``: linearise a diagram at a hold and report its loop margins.

Writes first one ``margins.json`` with the operating point, the margins of the
sampled-data loop (exact multi-rate lifting), of the Simulink-style d2d conversion
and of the continuous idealisation, and the non-smooth points met; then, per loop
opening, ``bode_<open>.png``, ``nyquist_<open>.png``, ``sensitivity_<open>.png``
(the worst kink rule); with ``--envelope`` / ``--uncertainty`` their JSON, PNG and
table, corners without a hold included as such.
"""

from __future__ import annotations

import argparse

from slipsim.cli._args import number
from slipsim.cli._common import input_argument, out_option, object_option

HELP = "linearise a diagram at a hold: Bode/Nyquist figures and margins.json"
DESCRIPTION = """\
Find the hold of FILE (the steady state with the object sticking and S = S_a; solved
directly from the quasi-static grasp force, or with --from-sim from the end of a
noiseless run), linearise every block there and open the loop at SIGNAL: a named
opening (f_ref = grasp-force reference into the gripper, S = slippage indicator
into the PI, omega_hat = estimated sliding velocity into C_d) or any connection
'src.out -> dst.in'. Reports gain, phase, delay and disk margins, peak sensitivity
and crossover of the sampled-data loop (each block at its rate), of the Simulink-
style rate conversion and of the continuous idealisation. Sign convention: L is the
negative-feedback loop transfer (-1 is the critical point). At the hold the |.| of
eq. (35) sits on its kink: margins are given for the regularised slope (0) and for
slopes +1/-1 (--kinks all, the default); the figures draw the worst rule, with the
gain and phase margins marked. margins.json is written before any figure; JSON is
strict (a margin that does not exist is null, listed under "infinite" when it is
infinite). A hold that does not exist (e.g. a plant past breakaway at the force the
controller settles at) is a result: reported as "no hold" in the table, the JSON
and the uncertainty figure, never an abort."""


def add_op_arguments(parser: argparse.ArgumentParser, default_out: str = "slipsim-analysis") -> None:
    """Options that choose the operating point (shared with ``slipsim sweep``)."""
    input_argument(parser, "diagram YAML file, or a shipped diagram name")
    parser.add_argument("--f-n", type=number(0, low_open=True), default=None, help="grasp force at the hold (N): the load's mass is solved for it")
    object_option(parser, "contact preset for every contact block (e.g. aluminum_can)")
    parser.add_argument("--mass", type=number(0, low_open=True), default=None, help="object mass (kg)")
    parser.add_argument("--l-cog", type=number(0), default=None, help="CoG distance from the grasp axis (m)")
    parser.add_argument("--t", type=number(0, 1e9), default=None, help="time (s) at which sources are evaluated (default: end of the run, or just before a scheduled pivot)")
    parser.add_argument("--set", action="append", default=[], metavar="BLOCK.PARAM=VALUE",
                        help="change a block parameter (repeatable), e.g. pi.k_p=2")
    parser.add_argument("--from-sim", action="store_true", help="operating point from the end of a noiseless run")
    out_option(parser, f"output directory (default {default_out})", default=default_out)


def parse_sets(items) -> dict:
    out = {}
    for s in items:
        if "=" not in s or "." not in s.split("=", 1)[0]:
            raise ValueError(f"--set expects BLOCK.PARAM=VALUE, got {s!r}")
        k, v = s.split("=", 1)
        try:
            val = float(v)
        except ValueError:
            val = {"true": True, "false": False}.get(v.strip().lower(), v.strip())
        out[k.strip()] = val
    return out


def operating_point_from_args(args):
    """(diagram, op) from the shared options."""
    from slipsim import diagrams

    from slipsim.analysis.linear import operating_point as opm

    d = diagrams.load(args.file)
    sets = parse_sets(args.set)
    if args.from_sim:
        if args.f_n is not None:
            raise ValueError("--from-sim takes the load of the file; --f-n needs the direct solve")
        d = opm.noiseless(d)
        if sets:
            d = d.with_params(sets)
        if args.object:
            d = opm.with_object(d, args.object)
        if args.mass is not None or args.l_cog is not None:
            load = next(n for n, s in d.specs.items() if s.type == "load")
            ch = {}
            if args.mass is not None:
                ch[f"{load}.mass"] = args.mass
            if args.l_cog is not None:
                ch[f"{load}.l_cog"] = args.l_cog
            d = d.with_params(ch)
        op = opm.from_simulation(d, duration=args.t)
        return opm.noiseless(d), op
    return opm.hold_point(d, obj=args.object, mass=args.mass, l_cog=args.l_cog, f_n=args.f_n, t=args.t,
                          params=sets or None)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_op_arguments(parser)
    parser.add_argument("--open", action="append", default=None, metavar="SIGNAL",
                        help="loop opening (repeatable): f_ref, S, omega_hat or 'src.out -> dst.in' (default f_ref)")
    parser.add_argument("--kinks", choices=("all", "regularized", "plus", "minus"), default="all",
                        help="slope of |.| of (35) at the hold (default all three)")
    parser.add_argument("--envelope", default=None, metavar="F1,F2,...",
                        help="also margins at holds with these grasp forces (N) for the four Table 2 objects "
                             "(envelope.json, envelope.png), e.g. 0.2,0.5,1,2,5,10,16")
    parser.add_argument("--uncertainty", action="store_true",
                        help="also worst-case margins with the real object off the model: mu +-20%%, "
                             "beta_A x/÷2, mass +-20%% (uncertainty.json)")


def _clean(v):
    """JSON-ready copy (strict JSON: see :mod:`slipsim.analysis.linear.report`)."""
    from slipsim.analysis.linear.report import json_ready

    return json_ready(v)


def _worst(results):
    """The worst kink rule's sampled result: an unstable one first, else the
    smallest disk margin (an identically zero loop has an infinite one)."""
    import math

    def key(r):
        a = r.margins.get("disk_alpha", math.nan)
        return (bool(r.margins["stable"]), a if not math.isnan(a) else -math.inf)

    return min((r for r in results if r.kind == "sampled"), key=key)


def _loops(d, op, openings, rules, types):
    """Per opening and kink rule, the loop results; the report's ``loops``."""
    from slipsim.analysis.linear.linearize import linearize_diagram
    from slipsim.analysis.linear.loops import analyze_loop

    lds = {k: (linearize_diagram(d, op, kinks=k), linearize_diagram(d, op, continuous=True, kinks=k)) for k in rules}
    per_open, loops = {}, {}
    for o in openings:
        per = {}
        for k in rules:
            ld, ldc = lds[k]
            rs = [analyze_loop(ld, o, types=types, kinks=k), analyze_loop(ld, o, types=types, kind="d2d", kinks=k),
                  analyze_loop(ldc, o, types=types, kind="continuous", kinks=k)]
            if "note" in rs[0].info:  # a fast opening: add the fundamental-harmonic loop
                rs.insert(1, analyze_loop(ld, o, types=types, kind="harmonic", kinks=k))
            k_low, k_high = ld.gain_margin_exact(rs[0].opening)
            rs[0].info["gm_exact_high"] = k_high
            rs[0].info["gm_exact_low"] = k_low
            per[k] = rs
        worst = _worst([r for k in rules for r in per[k]])
        per_open[o] = (per, worst)
        loops[o] = {"opening": per[rules[0]][0].opening, "by_rule": {k: [r.as_dict() for r in per[k]] for k in rules},
                    "worst_rule": worst.kinks}
    return lds, per_open, loops


def run(args: argparse.Namespace) -> int:
    import warnings

    from slipsim.cli._output import check_out_dir, staged_dir

    warnings.simplefilter("ignore")
    forces = _envelope_forces(args.envelope)  # every option checked before any work
    final = check_out_dir(args.out)
    # all or nothing: moved into place when complete; the margins survive a failed figure, aside
    with staged_dir(final, keep_partial=True) as out:
        return _analyze(args, out, final, forces)


def _envelope_forces(text):
    if not text:
        return None
    try:
        forces = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--envelope expects forces in N separated by commas, got {text!r}") from None
    if not forces or not all(0 < f < float("inf") for f in forces):
        raise ValueError(f"--envelope expects positive finite forces in N, got {text!r}")
    return forces


def _analyze(args, out, final, forces) -> int:
    from slipsim.analysis.linear.loops import loop_table
    from slipsim.analysis.linear.operating_point import NoHoldError
    from slipsim.analysis.linear.report import write_json
    from slipsim.analysis.linear.robustness import rate_comparison, types_of

    try:
        d, op = operating_point_from_args(args)
    except NoHoldError as e:  # a finding: the diagram's object cannot be held
        write_json(out / "margins.json", {"file": str(args.file), "hold": False, "reason": str(e)})
        print(f"no hold: {e}; nothing to linearise (wrote {final}/margins.json)")
        return 0
    rules = ("regularized", "plus", "minus") if args.kinks == "all" else (args.kinks,)
    openings = args.open or ["f_ref"]
    lds, per_open, loops = _loops(d, op, openings, rules, types_of(d))
    report = _report(args, op, lds[rules[0]][0], loops)
    write_json(out / "margins.json", report)  # the results first; figures and extras follow
    print(f"hold: f_n = {_fn(op):.4g} N (residual {op.residual:.1e}); "
          f"removed decoupled states: {', '.join(report['removed_states']) or 'none'}")
    print(loop_table([r for o in openings for k in rules for r in per_open[o][0][k]]))
    _loop_figures(args, op, openings, rules, per_open, out)
    report["rates"] = rate_comparison(d, op, openings=[o for o in openings if o != "omega_hat"] or ["f_ref"])
    write_json(out / "margins.json", report)
    _extras(args, d, op, forces, openings[0], per_open[openings[0]][1].kinks, out)
    report["figures"] = sorted(p.name for p in out.glob("*.png"))
    write_json(out / "margins.json", report)
    neutral = max((r.margins.get("neutral_modes", 0) for o in openings for k in rules for r in per_open[o][0][k]),
                  default=0)
    if neutral:
        print(f"note: {neutral} neutral closed-loop mode(s) at z = 1 (a family of holds, e.g. the object's angle: "
              f"any angle is a hold); not counted as instability")
    for w in report.get("warnings", []):
        print(f"warning: {w}")
    print(f"wrote {final}/margins.json and Bode/Nyquist/sensitivity PNGs")
    return 0


def _report(args, op, ld0, loops) -> dict:
    """margins.json before the figures: the hold, the loops, the non-smooth points met."""
    report = {"file": str(args.file), "hold": True, "operating_point": op.as_dict(),
              "sign_convention": "L = -dv/dw at the opening src.out -> dst.in (negative feedback: w = -L w)",
              "removed_states": ld0.removed_states, "nonsmooth": [e.as_dict() for e in ld0.nonsmooth],
              "loops": loops}
    jumps = sorted({f"{e.block}.{e.row}/{e.col}" for e in ld0.nonsmooth if e.kind == "jump"})
    if jumps:
        report["warnings"] = [
            "the hold sits on a discontinuity (a sign that flips with the perturbation, e.g. the CoR sign "
            "of (13) at zero torque): the linear model holds only for perturbations that keep that sign; "
            "jumps at " + ", ".join(jumps)]
    return report


def _loop_figures(args, op, openings, rules, per_open, out) -> None:
    """Bode, Nyquist and sensitivity figures per opening, for its worst kink rule."""
    import re
    from pathlib import Path

    from slipsim.analysis.linear import fig_analysis as fa

    for o in openings:
        per, worst = per_open[o]
        tag = re.sub(r"[^A-Za-z0-9_]+", "_", o).strip("_")
        shown = per[worst.kinks]
        title = (f"{Path(args.file).stem}: opening {shown[0].opening}, hold f_n = {_fn(op):.3g} N, "
                 f"|.| slope: {worst.kinks}" + (" (the worst rule)" if len(rules) > 1 else ""))
        fa.bode_figure(shown, out / f"bode_{tag}.png", title=title)
        fa.nyquist_figure(shown, out / f"nyquist_{tag}.png", title=title)
        fa.sensitivity_figure(shown, out / f"sensitivity_{tag}.png", title=title)


def _extras(args, d, op, forces, opening, kinks, out) -> None:
    """--envelope and --uncertainty: their JSON, figure and table."""
    from slipsim.analysis.linear import fig_analysis as fa
    from slipsim.analysis.linear.report import write_json
    from slipsim.analysis.linear.robustness import envelope, uncertainty

    if forces:
        rows = envelope(d, forces=forces, l_cog=args.l_cog, t=op.t, openings=[opening], kinks=kinks)
        write_json(out / "envelope.json", rows)
        fa.envelope_figure(rows, out / "envelope.png", opening=opening)
        missing = [r for r in rows if not r["hold"]]
        print(f"envelope: {len(rows)} holds sought, {len(missing)} without a hold"
              + "".join(f"\n  no hold: {r['object']} at {r['f_n']:g} N ({r['reason']})" for r in missing))
    if args.uncertainty:
        u = uncertainty(d, obj=args.object, f_n=float(_fn(op)), l_cog=args.l_cog, t=op.t, opening=opening,
                        kinks=kinks)
        write_json(out / "uncertainty.json", u)
        fa.uncertainty_figure(u, out / "uncertainty.png")
        print(uncertainty_table(u))


def uncertainty_table(u) -> str:
    """Plain-text table of the uncertainty corners; a corner without a hold says so."""
    import math

    rows = [f"uncertainty: real object off the model ({len(u['rows'])} corners, opening {u['opening']}, "
            f"|.| slope {u.get('kinks', 'regularized')})",
            f"{'mu x':>5s} {'beta x':>6s} {'mass x':>6s} {'f_n N':>7s} {'S_true':>7s} {'GM dB':>7s} {'PM deg':>7s} "
            f"{'disk a':>7s} {'Ms':>6s}  result"]
    for r in u["rows"]:
        def f(v, fmt):
            return format(v, fmt) if isinstance(v, float) and not math.isnan(v) else "-"
        res = ("stable" if r["stable"] else "UNSTABLE") if r["hold"] else r["reason"]
        rows.append(f"{r['mu_factor']:5.2f} {r['beta_a_factor']:6.2f} {r['mass_factor']:6.2f} {r['f_n']:7.3f} "
                    f"{r['S_true']:7.3f} {f(r['gm_db'], '7.2f'):>7s} {f(r['pm'], '7.1f'):>7s} "
                    f"{f(r['disk_alpha'], '7.3f'):>7s} {f(r['Ms'], '6.2f'):>6s}  {res}")
    w = u["worst"]
    rows.append(f"worst over the {len(u['rows']) - len(w['no_hold'])} corners that hold: PM {w['pm']:.1f} deg, "
                f"GM {w['gm_db']:.1f} dB, disk alpha {w['disk_alpha']:.2f}, Ms {w['Ms']:.2f}, "
                f"all stable {w['all_stable']}; {len(w['no_hold'])} corners without a hold")
    return "\n".join(rows)


def _fn(op) -> float:
    """Grasp force (N) at the hold: the finger's output, else the quasi-static force."""
    if "f_n" in op.info:
        return float(op.info["f_n"])
    for blk, nm in op.names.items():
        if "f_n" in nm["outputs"] and "v_cmd" in nm["inputs"]:
            return float(op[f"{blk}.f_n"])
    return float(op.info.get("f_star", float("nan")))
