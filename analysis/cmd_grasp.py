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

HELP = "limit-surface table and quasi-static grasp forces of the paper's objects"
DESCRIPTION = """\
Print the normalised limit surface f*(c~), tau*(c~) (paper eqs. 5-6) and the
quasi-static grasp force f_n with slippage indicator S = s_ref (eq. 37) for the
paper's four objects (Table 2) at the loads of its experiments, next to the forces
the paper reports. Exp. 4 (aluminium can) loads are the paper's; for exp. 1-3 the
paper gives no complete load, so the load used is stated on each row. With
--f-t/--tau, compute the force for your own load instead."""

# Authors' public ROS code used an object mass of 0.35 kg (DESIGN §4.6); the paper
# gives no mass for the resin blocks.
_M_ASSUMED = 0.35
_G = 9.81


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--object", default=None, help="object of Table 2 for --f-t/--tau (default: all four)")
    parser.add_argument("--f-t", type=float, default=None, help="tangential load f_t (N) for a custom load")
    parser.add_argument("--tau", type=float, default=None, help="torsional load tau (N·m) for a custom load")
    parser.add_argument("--s-ref", type=float, default=0.8, help="target slippage indicator S_a (default 0.8)")
    parser.add_argument(
        "--c-max", type=float, default=1.5, help="saturation of |c~| (paper: 1.5; 0 for none)"
    )
    shape = parser.add_mutually_exclusive_group()
    shape.add_argument("--zeta", type=float, default=None, help="pressure shape zeta in [3pi/16, 2/3] (default 0.6354)")
    shape.add_argument("--k", type=float, default=None, help="pressure exponent k >= 2 (2 Hertz, inf uniform)")
    parser.add_argument("--no-table", action="store_true", help="do not print the limit-surface table")


_TABLE_C = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0)


def _implied_load(C, contact, ct: float, fn: float, s_ref: float, cmax):
    """(f_t, τ) on the σ-curve of c~ that gives S = s_ref at f_n (inverse problem)."""
    from scipy.optimize import brentq

    f, t = C.ls_functions(ct, zeta=contact.zeta)

    def load(fn_slip):
        return f * C.max_tangential_force(fn_slip, contact), -t * C.max_torque(fn_slip, contact)

    def resid(lf):
        ft, tau = load(math.exp(lf))
        return C.slippage_indicator_static(ft, tau, fn, contact, cmax) - s_ref

    lf = brentq(resid, math.log(fn) - 12.0, math.log(fn), xtol=1e-14)
    return load(math.exp(lf))


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from blocks import contact as C

    cmax = None if (args.c_max is None or args.c_max <= 0 or math.isinf(args.c_max)) else args.c_max
    overrides = {}
    if args.zeta is not None:
        overrides["zeta"] = args.zeta
    if args.k is not None:
        overrides["k"] = args.k
    shape = C.contact_params(**overrides)

    if not args.no_table:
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
            f"  asymptotes: f* = 1 - {a_b[C.PC_A]:.5f}/c~^2, tau* = {a_b[C.PC_B]:.5f}/c~ (c~ -> inf); "
            f"f* = {a_b[C.PC_S0]:.5f} c~ (c~ -> 0)"
        )
        print()

    cm = "none" if cmax is None else f"{cmax:g}"
    if args.f_t is not None or args.tau is not None:
        names = [args.object] if args.object else list(C.OBJECTS)
        ft = 0.0 if args.f_t is None else args.f_t
        tau = 0.0 if args.tau is None else args.tau
        print(f"Quasi-static grasp force, S = {args.s_ref:g}, |c~| saturation {cm}, load f_t = {ft:g} N, tau = {1e3 * tau:g} N·mm")
        print(f"  {'object':18s} {'f_n (N)':>9s} {'c~':>8s} {'g (N·mm)':>9s}")
        for name in names:
            c = C.contact_params(name, **overrides)
            fn = C.quasi_static_grasp_force(ft, tau, c, s_ref=args.s_ref, c_tilde_max=cmax)
            ctv = C.estimate_cor(ft, tau, fn, c, c_tilde_max=cmax)
            g = C.max_friction_torque(fn, ctv * C.contact_radius(fn, c), c)
            print(f"  {name:18s} {fn:9.4g} {ctv:8.3f} {1e3 * g:9.4g}")
        return 0

    w = _M_ASSUMED * _G
    rows = []
    # exp. 1: big resin block grasped above its CoG (tau ≈ 0), assumed mass
    rows.append(("1 big_resin_block", "big_resin_block", w, 0.0, "5",
                 f"f_t = M g, M = {_M_ASSUMED} kg assumed (authors' code); tau = 0 (above CoG)"))
    # exp. 3: bottle, tau = 15 N·mm and c~ = 0.3 reported: f_t from (14)
    bottle = C.contact_params("plastic_bottle", **overrides)
    f3, t3 = C.ls_functions(0.3, zeta=bottle.zeta)
    sig3 = f3 ** (bottle.gamma + 1) / t3
    ft3 = (sig3 * bottle.mu**bottle.gamma * 0.015 / (bottle.zeta * bottle.delta)) ** (1 / (bottle.gamma + 1))
    # exp. 2: small block, f_n = 5 N and c~ = 0.4 reported, load not given: implied load
    small = C.contact_params("small_resin_block", **overrides)
    ft2, tau2 = _implied_load(C, small, 0.4, 5.0, args.s_ref, cmax)
    rows.append(("2 small_resin_block", "small_resin_block", ft2, abs(tau2), "5",
                 "load implied by the paper's f_n = 5 N and c~ = 0.4 (so f_n = 5 N by construction)"))
    rows.append(("3 plastic_bottle", "plastic_bottle", ft3, 0.015, "16",
                 "tau = 15 N·mm and c~ = 0.3 (paper), f_t from (14)"))
    rows.append(("4 aluminum_can full", "aluminum_can", 4.0, 0.006, "8", "paper's load"))
    rows.append(("4 aluminum_can empty", "aluminum_can", 0.24, 0.0, "0.32", "paper's load (tau ≈ 0)"))

    print(f"Quasi-static grasp force: S = sigma0|z|/g = {args.s_ref:g} (37), sigma0 z = tau - c f_t, |c~| saturation {cm}")
    print(f"  {'exp. / object':22s} {'f_t (N)':>8s} {'tau (N·mm)':>10s} {'c~':>7s} {'f_n (N)':>8s} {'paper':>6s}  load")
    for label, name, ft, tau, paper, note in rows:
        c = C.contact_params(name, **overrides)
        fn = C.quasi_static_grasp_force(ft, tau, c, s_ref=args.s_ref, c_tilde_max=cmax)
        ctv = C.estimate_cor(ft, tau, fn, c, c_tilde_max=cmax)
        print(f"  {label:22s} {ft:8.3f} {1e3 * tau:10.3f} {ctv:7.3f} {fn:8.3f} {paper:>6s}  {note}")
    print("  c~ is signed: -sign(f_t) sign(tau), here f_t > 0, tau >= 0; f_t, tau, f_n at the sensed fingertip")
    return 0
