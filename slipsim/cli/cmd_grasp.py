"""``slipsim grasp``: the limit-surface table and quasi-static grasp forces.

Prints the normalised limit surface (c~, f*, τ*, σ of (14)) of a pressure shape
and, for the paper's four objects (Table 2), the grasp force f_n at which the
slippage indicator S = σ0|z|/g(f_n, c) (37) of a held load equals S̄_a (0.8), which
is where the closed loop of Figure 6 settles once the load is constant. All the
mechanics come from :mod:`blocks.contact`.
"""

from __future__ import annotations

import argparse
import math

from slipsim.cli._args import number
from slipsim.cli._common import object_option

HELP = "limit-surface table and quasi-static grasp forces of the paper's objects"
DESCRIPTION = """\
Print the normalised limit surface f*(c~), tau*(c~) (paper eqs. 5-6) and the
quasi-static grasp force f_n with slippage indicator S = s_ref (eq. 37) for the
paper's four objects (Table 2) at the loads of its experiments, next to the forces
the paper reports. Exp. 4 (aluminium can) loads are the paper's; for exp. 1-3 the
paper gives no complete load: the loads are those of analysis.design_loads (the
ones the paper diagrams use), and each row says what fixed it. With
--f-t/--tau, compute the force for your own load instead."""

def add_arguments(parser: argparse.ArgumentParser) -> None:
    object_option(parser, "object of Table 2 for --f-t/--tau (default: all four)")
    parser.add_argument("--f-t", type=number(), default=None, metavar="N",
                        help="tangential load f_t for a custom load, in N")
    parser.add_argument("--tau", type=number(), default=None, metavar="N_M",
                        help="torsional load tau for a custom load, in N*m (SI: 6 N*mm is --tau 0.006)")
    parser.add_argument("--s-ref", type=number(0, 1, low_open=True), default=0.8, help="target slippage indicator S_a, dimensionless (default 0.8)")
    parser.add_argument(
        "--c-max", type=number(0), default=1.5, help="saturation of |c~|, dimensionless (paper: 1.5; 0 for none)"
    )
    shape = parser.add_mutually_exclusive_group()
    shape.add_argument("--zeta", type=number(), default=None,
                       help="pressure shape zeta in [3pi/16, 2/3], dimensionless (default 0.6354)")
    shape.add_argument("--k", type=number(), default=None,
                       help="pressure exponent k >= 2, dimensionless (2 Hertz, inf uniform)")
    parser.add_argument("--no-table", action="store_true", help="do not print the limit-surface table")


_TABLE_C = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0)


def run(args: argparse.Namespace) -> int:
    from slipsim.blocks.paper import contact as C

    if args.object is not None and args.object not in C.OBJECTS:
        raise ValueError(f"--object: unknown object {args.object!r} (known: {', '.join(C.OBJECTS)})")
    if args.object is not None and args.f_t is None and args.tau is None:
        raise ValueError("--object chooses the object of a custom load: give --f-t and/or --tau with it")
    cmax = None if (args.c_max is None or args.c_max <= 0 or math.isinf(args.c_max)) else args.c_max
    overrides = {}
    if args.zeta is not None:
        overrides["zeta"] = args.zeta
    if args.k is not None:
        overrides["k"] = args.k
    if not args.no_table:
        _print_limit_surface(C.contact_params(**overrides))
    if args.f_t is not None or args.tau is not None:
        _print_custom_load(args, overrides, cmax)
    else:
        _print_paper_loads(args, overrides, cmax)
    return 0


def _cmax_text(cmax) -> str:
    return "none" if cmax is None else f"{cmax:g}"


def _print_limit_surface(shape) -> None:
    """The normalised limit surface (5)-(6) at the table's c~ and its asymptotes."""
    import numpy as np

    from slipsim.blocks.paper import contact as C

    ct = np.array(_TABLE_C)
    f, t = C.ls_functions(ct, zeta=shape.zeta)
    with np.errstate(divide="ignore"):
        sig = f ** (shape.gamma + 1.0) / t
    print(f"Normalised limit surface (5)-(6): zeta = {shape.zeta:.4f} (k = {shape.k:.4g}), gamma = {shape.gamma}")
    print("  sigma = f*^(gamma+1)/tau* is the quantity (14) inverts inside the LS")
    print(f"  {'c~':>8s} {'f*':>10s} {'tau*':>10s} {'sigma':>11s}")
    for i in range(ct.size):
        print(f"  {ct[i]:8.3g} {f[i]:10.6f} {t[i]:10.6f} {sig[i]:11.5g}")
    a_b = C.pack(shape)
    print(
        f"  asymptotes: f* = 1 - {a_b[C.PC_A]:.5f}/c~^2 - {a_b[C.PC_A4]:.5f}/c~^4, "
        f"tau* = {a_b[C.PC_B]:.5f}/c~ + {a_b[C.PC_B3]:.5f}/c~^3 (c~ -> inf); "
        f"f* = {a_b[C.PC_S0]:.5f} c~ (c~ -> 0)"
    )
    print()


def _print_custom_load(args: argparse.Namespace, overrides: dict, cmax) -> None:
    """Quasi-static grasp force (37) of the load --f-t/--tau for --object (or every object)."""
    from slipsim.blocks.paper import contact as C

    names = [args.object] if args.object else list(C.OBJECTS)
    ft = 0.0 if args.f_t is None else args.f_t
    tau = 0.0 if args.tau is None else args.tau
    # echo the load in the unit it was given (N, N*m), so a unit slip shows
    print(f"Quasi-static grasp force, S = {args.s_ref:g}, |c~| saturation {_cmax_text(cmax)}, "
          f"load f_t = {ft:g} N, tau = {tau:g} N*m")
    print(f"  {'object':18s} {'f_n (N)':>9s} {'c~':>8s} {'g (N*m)':>10s}")
    for name in names:
        c = C.contact_params(name, **overrides)
        fn = C.quasi_static_grasp_force(ft, tau, c, s_ref=args.s_ref, c_tilde_max=cmax)
        ctv = C.estimate_cor(ft, tau, fn, c, c_tilde_max=cmax)
        g = C.max_friction_torque(fn, ctv * C.contact_radius(fn, c), c)
        print(f"  {name:18s} {fn:9.4g} {ctv:8.3f} {g:10.4g}")


def _print_paper_loads(args: argparse.Namespace, overrides: dict, cmax) -> None:
    """Quasi-static grasp force (37) of the loads of the paper's experiments, against its f_n."""
    from slipsim.analysis.paper.design_loads import all_designs
    from slipsim.blocks.paper import contact as C

    # Loads of exp. 1-3 as the paper's diagrams use them (analysis.design_loads: the
    # paper reports no masses; each load is fixed by what it does report).
    paper_fn = {"exp1": "5", "exp2": "5", "exp3": "16", "exp4_full": "8", "exp4_empty": "0.32"}
    labels = {"exp1": "1 big_resin_block", "exp2": "2 small_resin_block", "exp3": "3 plastic_bottle",
              "exp4_full": "4 aluminum_can full", "exp4_empty": "4 aluminum_can empty"}
    by_construction = {"exp1", "exp2"}  # loads solved from the paper's f_n = 5 N
    print(f"Quasi-static grasp force: S = sigma0|z|/g = {args.s_ref:g} (37), sigma0 z = tau - c f_t, "
          f"|c~| saturation {_cmax_text(cmax)}")
    print(f"  {'exp. / object':22s} {'f_t (N)':>8s} {'tau (N*m)':>10s} {'c~':>7s} {'f_n (N)':>8s} {'paper':>6s}  load")
    for key, d in all_designs().items():
        note = d.how + (" [f_n = paper by construction]" if key in by_construction else "")
        c = C.contact_params(d.obj, **overrides)
        fn = C.quasi_static_grasp_force(d.f_t, d.tau, c, s_ref=args.s_ref, c_tilde_max=cmax)
        ctv = C.estimate_cor(d.f_t, d.tau, fn, c, c_tilde_max=cmax)
        print(f"  {labels.get(key, key):22s} {d.f_t:8.3f} {d.tau:10.6f} {ctv:7.3f} {fn:8.3f} "
              f"{paper_fn.get(key, '?'):>6s}  {note}")
    print("  c~ is signed: -sign(f_t) sign(tau), here f_t > 0, tau >= 0; f_t, tau, f_n at the sensed fingertip")
