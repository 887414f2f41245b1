"""``slipsim analyze``: linearise a diagram at a hold and report its loop margins.

Writes, per loop opening, ``bode_<open>.png``, ``nyquist_<open>.png``,
``sensitivity_<open>.png``, and one ``margins.json`` with the operating point, the
margins of the sampled-data loop (exact multi-rate lifting), of the Simulink-style
d2d conversion and of the continuous idealisation, and the non-smooth points met.
"""

from __future__ import annotations

import argparse

from slipsim.cli._args import number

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
slopes +1/-1 (--kinks all, the default), the worse is flagged."""


def add_op_arguments(parser: argparse.ArgumentParser) -> None:
    """Options that choose the operating point (shared with ``slipsim sweep``)."""
    parser.add_argument("file", metavar="FILE", help="diagram YAML file (or a shipped name)")
    parser.add_argument("--f-n", type=number(0, low_open=True), default=None, help="grasp force at the hold (N): the load's mass is solved for it")
    parser.add_argument("--object", default=None, help="contact preset for every contact block (e.g. aluminum_can)")
    parser.add_argument("--mass", type=number(0, low_open=True), default=None, help="object mass (kg)")
    parser.add_argument("--l-cog", type=number(0), default=None, help="CoG distance from the grasp axis (m)")
    parser.add_argument("--t", type=number(0, 1e9), default=None, help="time (s) at which sources are evaluated (default: end of the run, or just before a scheduled pivot)")
    parser.add_argument("--set", action="append", default=[], metavar="BLOCK.PARAM=VALUE",
                        help="change a block parameter (repeatable), e.g. pi.k_p=2")
    parser.add_argument("--from-sim", action="store_true", help="operating point from the end of a noiseless run")
    parser.add_argument("-o", "--out", default="slipsim-analysis", help="output directory (default slipsim-analysis)")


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
    import math

    import numpy as np

    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else ("inf" if f > 0 else "-inf") if math.isinf(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def run(args: argparse.Namespace) -> int:
    import warnings

    from slipsim.cli._output import check_out_dir, staged_dir

    warnings.simplefilter("ignore")
    forces = _envelope_forces(args.envelope)  # every option checked before any work
    out = check_out_dir(args.out)
    d, op = operating_point_from_args(args)
    with staged_dir(out) as tmp:
        return _analyze(args, d, op, tmp, out, forces)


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


def _analyze(args, d, op, out, final, forces) -> int:
    import json
    import re
    from pathlib import Path

    from slipsim.analysis.linear import fig_analysis as fa
    from slipsim.analysis.linear.linearize import linearize_diagram
    from slipsim.analysis.linear.loops import analyze_loop, loop_table
    from slipsim.analysis.linear.robustness import types_of

    types = types_of(d)
    rules = ("regularized", "plus", "minus") if args.kinks == "all" else (args.kinks,)
    openings = args.open or ["f_ref"]
    lds = {k: (linearize_diagram(d, op, kinks=k), linearize_diagram(d, op, continuous=True, kinks=k)) for k in rules}
    report = {"file": str(args.file), "operating_point": op.as_dict(),
              "sign_convention": "L = -dv/dw at the opening src.out -> dst.in (negative feedback: w = -L w)",
              "removed_states": lds[rules[0]][0].removed_states,
              "nonsmooth": [e.as_dict() for e in lds[rules[0]][0].nonsmooth], "loops": {}}
    jumps = sorted({f"{e.block}.{e.row}/{e.col}" for e in lds[rules[0]][0].nonsmooth if e.kind == "jump"})
    if jumps:
        report["warnings"] = [
            "the hold sits on a discontinuity (a sign that flips with the perturbation, e.g. the CoR sign "
            "of (13) at zero torque): the linear model holds only for perturbations that keep that sign; "
            "jumps at " + ", ".join(jumps)]
    all_results = []
    for o in openings:
        per = {}
        for k in rules:
            ld, ldc = lds[k]
            rs = [analyze_loop(ld, o, types=types, kinks=k), analyze_loop(ld, o, types=types, kind="d2d", kinks=k),
                  analyze_loop(ldc, o, types=types, kind="continuous", kinks=k)]
            if "note" in rs[0].info:  # a fast opening: add the exact fundamental-harmonic loop
                rs.insert(1, analyze_loop(ld, o, types=types, kind="harmonic", kinks=k))
            k_low, k_high = ld.gain_margin_exact(rs[0].opening)
            rs[0].info["gm_exact_high"] = k_high
            rs[0].info["gm_exact_low"] = k_low
            per[k] = rs
            all_results += rs
        worst = min((r for k in rules for r in per[k] if r.kind == "sampled"),
                    key=lambda r: (r.margins["stable"], r.margins["disk_alpha"]))
        report["loops"][o] = {"opening": per[rules[0]][0].opening,
                              "by_rule": {k: [r.as_dict() for r in per[k]] for k in rules},
                              "worst_rule": worst.kinks}
        tag = re.sub(r"[^A-Za-z0-9_]+", "_", o).strip("_")
        main = per[rules[0]]
        title = (f"{Path(args.file).stem}: opening {main[0].opening}, hold f_n = "
                 f"{_fn(op):.3g} N, |.| slope: {rules[0]}")
        fa.bode_figure(main, out / f"bode_{tag}.png", title=title)
        fa.nyquist_figure(main, out / f"nyquist_{tag}.png", title=title)
        fa.sensitivity_figure(main, out / f"sensitivity_{tag}.png", title=title)
    from slipsim.analysis.linear.robustness import envelope, rate_comparison, uncertainty

    report["rates"] = rate_comparison(d, op, openings=[o for o in openings if o != "omega_hat"] or ["f_ref"])
    if forces:
        rows = envelope(d, forces=forces, l_cog=args.l_cog, t=op.t, openings=[openings[0]])
        (out / "envelope.json").write_text(json.dumps(_clean(rows), indent=2))
        fa.envelope_figure(rows, out / "envelope.png", opening=openings[0])
    if args.uncertainty:
        u = uncertainty(d, obj=args.object, f_n=float(_fn(op)), l_cog=args.l_cog, t=op.t,
                        opening=openings[0])
        (out / "uncertainty.json").write_text(json.dumps(_clean(u), indent=2))
        w = u["worst"]
        print(f"uncertainty ({len(u['rows'])} corners): worst PM {w['pm']:.1f} deg, GM {w['gm_db']:.1f} dB, "
              f"disk alpha {w['disk_alpha']:.2f}, Ms {w['Ms']:.2f}, all stable {w['all_stable']}, "
              f"true S up to {w['S_true_max']:.2f}")
    (out / "margins.json").write_text(json.dumps(_clean(report), indent=2))
    print(f"hold: f_n = {_fn(op):.4g} N (residual {op.residual:.1e}); "
          f"removed decoupled states: {', '.join(report['removed_states']) or 'none'}")
    print(loop_table(all_results))
    for w in report.get("warnings", []):
        print(f"warning: {w}")
    print(f"wrote {final}/margins.json and Bode/Nyquist/sensitivity PNGs")
    return 0


def _fn(op) -> float:
    """Grasp force (N) at the hold: the finger's output, else the quasi-static force."""
    if "f_n" in op.info:
        return float(op.info["f_n"])
    for blk, nm in op.names.items():
        if "f_n" in nm["outputs"] and "v_cmd" in nm["inputs"]:
            return float(op[f"{blk}.f_n"])
    return float(op.info.get("f_star", float("nan")))
