"""Loads of the paper's four experiments, designed from the contact functions.

The paper (§6) reports, for each experiment, some of: the grasp force the
controller settled at after the lift, the tangential load ``f_t`` and torque ``τ``
measured on one finger, and the estimated normalised CoR ``c~``. It never gives
the objects' masses or the lever arm of their centre of gravity (CoG). This module
turns what it does report into a load for the ``load`` block (mass ``m``, CoG lever
``l_cog``, lever angle ``phi0``) by solving the contact model of
:mod:`blocks.contact` backwards, so the diagrams in ``diagrams/paper/`` carry
numbers with a stated origin instead of tuned ones.

Relations used (one finger carries ``share`` = 1/2 of the weight; the load block's
static map at rest, lever horizontal, ``phi0 = π/2``)::

    f_t = share · m · g,      τ = f_t · l_cog                  (load block)
    σ(c~) = f*(c~)^(γ+1) / τ*(c~) = ζ δ / μ^γ · |f_t|^(γ+1) / |τ|   (13)-(14)
    S(f_n) = |τ − c f_t| / g(f_n, c) = S̄_a = 0.8              (37), (16), (18)

Inside the limit surface σ does not depend on ``f_n`` (see
:mod:`blocks.contact`), so a pair (``c~``, one more number) fixes the load:

* exp. 1 (big resin block above its CoG): "almost no gravitational torque", c~
  saturated at 1.5: a CoG lever of :data:`LEVER_ALMOST_ZERO` = 0.2 mm (τ = 0.68
  N·mm, a third of the sensor's 2 N·mm accuracy; the virtual CoR at c~ = 3.0,
  so the estimator saturates at 1.5) and the lift force f_n = 5 N fix f_t;
* exp. 2 (small resin block off its CoG): c~ = 0.4 and f_n = 5 N fix f_t and τ;
* exp. 3 (plastic bottle): τ = 15 N·mm (reported) and c~ = 0.3 fix f_t; the grasp
  force then *follows* from (37): about 11.3 N, not the reported 16 N. The three
  reported numbers (τ, c~, f_n) are mutually inconsistent under the paper's own
  model; :func:`bottle_consistency` gives the two other ways of pairing them;
* exp. 4 (aluminium can): f_t and τ are reported (full 4 N, 6 N·mm; empty
  0.24 N, "almost zero": the same 0.2 mm lever, τ = 0.048 N·mm); the grasp
  forces follow from (37).

Why not τ = 0 exactly for the "almost zero" torques. τ = 0 is the model's
degenerate point: the CoR is at infinity, saturated at ±1.5, and its side is a
convention. The slider (:mod:`blocks.slider`) takes the side of the load with
sign(0) = +1 (c~ = −1.5 for f_t > 0); the CoR estimator
(:mod:`blocks.cor_estimator`) takes the side of the first loaded *sensed*
sample, whose torque is the slider's inertial torque −J_c ω̇ d_τ (negative
while the load grows), and keeps it while saturated. So with τ = 0 the two sit
on opposite sides for the whole run (y of (20) mirrored, with an error 2τ of
the inertial torque), and a torque disturbance that lets the estimator cross
over leaves y jumping by 2·1.5 ρ f_t (exp. 1: an ω̂ spike of 0.42 rad/s while
the object slides at 0.008 rad/s). A small lever of a definite sign puts both
on the same side from the first sample on.

All numbers are SI (N, N·m, m, kg). Every contact quantity comes from
:mod:`blocks.contact` (``ls_functions``, ``quasi_static_grasp_force``,
``estimate_cor``, ``slippage_indicator_static``); nothing here re-derives them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from scipy.optimize import brentq

from slipsim.blocks.paper import contact as C

__all__ = [
    "GRAVITY",
    "SHARE",
    "S_A",
    "C_TILDE_MAX",
    "LoadDesign",
    "sigma_of_ctilde",
    "torque_for_ctilde",
    "load_for_grasp_force",
    "design_exp1",
    "design_exp2",
    "design_exp3",
    "design_exp4",
    "bottle_consistency",
    "LEVER_ALMOST_ZERO",
    "all_designs",
]

GRAVITY = 9.81  # m/s², as the load block's default
SHARE = 0.5  # two identical fingers carry the weight
S_A = 0.8  # paper §5: reference of the slippage indicator
C_TILDE_MAX = 1.5  # paper §6, exp. 1: saturation of c~
LEVER_ALMOST_ZERO = 2.0e-4  # m: CoG lever of the "almost no torque" grasps (exp. 1, empty can)


@dataclass(frozen=True)
class LoadDesign:
    """One designed hold: the load on one finger and what the model predicts for it.

    Attributes
    ----------
    name : str
        Experiment key (``exp1`` ... ``exp4_empty``).
    obj : str
        Object of Table 2 (:data:`blocks.contact.OBJECTS`).
    f_t, tau : float
        Tangential load (N) and torque (N·m) on one finger at rest after the lift.
    mass : float
        Object mass m = f_t / (share g) (kg).
    l_cog : float
        CoG lever arm τ / f_t (m), with the lever horizontal (``phi0`` = π/2).
    phi0 : float
        Lever angle from the downward vertical (rad).
    f_n : float
        Quasi-static grasp force with S = 0.8 (37) for this load (N).
    c_tilde : float
        |c~| the CoR estimator gives for this load at ``f_n`` (saturated at 1.5).
    how : str
        One line on what fixed the numbers.
    """

    name: str
    obj: str
    f_t: float
    tau: float
    mass: float
    l_cog: float
    phi0: float
    f_n: float
    c_tilde: float
    how: str

    def as_dict(self) -> dict:
        return asdict(self)


def _contact(obj: str) -> C.ContactParams:
    return C.contact_params(obj)


def sigma_of_ctilde(c_tilde: float, contact: C.ContactParams) -> float:
    """σ(c~) = f*(c~)^(γ+1) / τ*(c~), the left side of (13) (dimensionless)."""
    if not (c_tilde > 0.0):
        raise ValueError(f"c_tilde must be > 0, got {c_tilde!r}")
    f, t = C.ls_functions(float(c_tilde), zeta=contact.zeta)
    return f ** (contact.gamma + 1.0) / t


def torque_for_ctilde(f_t: float, c_tilde: float, contact: C.ContactParams) -> float:
    """|τ| (N·m) that puts the virtual CoR of (f_t, τ) at ``c_tilde``, from (14).

    (14) σ = ζδ/μ^γ · |f_t|^(γ+1)/|τ| must equal σ(c~) (inside the LS).
    """
    if not (f_t > 0.0):
        raise ValueError(f"f_t must be > 0, got {f_t!r}")
    s = sigma_of_ctilde(c_tilde, contact)
    return contact.zeta * contact.delta / contact.mu**contact.gamma * f_t ** (contact.gamma + 1.0) / s


def _force_for_ctilde_and_torque(tau: float, c_tilde: float, contact: C.ContactParams) -> float:
    """f_t (N) that, with torque |τ|, has its virtual CoR at ``c_tilde`` (inverse of (14))."""
    s = sigma_of_ctilde(c_tilde, contact)
    return (s * abs(tau) * contact.mu**contact.gamma / (contact.zeta * contact.delta)) ** (
        1.0 / (contact.gamma + 1.0)
    )


def _qs(f_t: float, tau: float, contact: C.ContactParams) -> float:
    # the load block's signs: f_t and τ both positive for a horizontal lever
    return float(C.quasi_static_grasp_force(f_t, tau, contact, s_ref=S_A, c_tilde_max=C_TILDE_MAX))


def _cor(f_t: float, tau: float, f_n: float, contact: C.ContactParams) -> float:
    return abs(float(C.estimate_cor(f_t, tau, f_n, contact, c_tilde_max=C_TILDE_MAX)))


def load_for_grasp_force(
    f_n: float, contact: C.ContactParams, c_tilde: float | None = None, lever: float = 0.0
) -> tuple[float, float]:
    """The load (f_t, τ) whose quasi-static grasp force (37) is ``f_n``.

    Parameters
    ----------
    f_n : float
        Target grasp force (N), > 0.
    contact : ContactParams
    c_tilde : float, optional
        Virtual CoR of the load (> 0): τ follows f_t by :func:`torque_for_ctilde`.
        ``None``: τ = ``lever`` · f_t.
    lever : float
        CoG lever arm (m, >= 0) when ``c_tilde`` is None; 0 = a pure force (c~
        saturated at 1.5 by the estimator).

    Returns
    -------
    (f_t, tau) : tuple of float
        N and N·m, both >= 0.
    """
    if not (f_n > 0.0):
        raise ValueError(f"f_n must be > 0, got {f_n!r}")
    if not (lever >= 0.0):
        raise ValueError(f"lever must be >= 0, got {lever!r}")

    def tau_of(ft: float) -> float:
        return lever * ft if c_tilde is None else torque_for_ctilde(ft, c_tilde, contact)

    # The grasp force grows monotonically with the load scale: bracket in log f_t.
    def resid(lft: float) -> float:
        ft = math.exp(lft)
        return math.log(_qs(ft, tau_of(ft), contact) / f_n)

    lft = brentq(resid, math.log(f_n) - 12.0, math.log(f_n) + 3.0, xtol=1e-13)
    ft = math.exp(lft)
    return ft, tau_of(ft)


def _make(name, obj, f_t, tau, how) -> LoadDesign:
    contact = _contact(obj)
    f_n = _qs(f_t, tau, contact)
    mass = f_t / (SHARE * GRAVITY)
    l_cog = tau / f_t if f_t > 0 else 0.0
    return LoadDesign(
        name=name, obj=obj, f_t=f_t, tau=tau, mass=mass, l_cog=l_cog, phi0=math.pi / 2,
        f_n=f_n, c_tilde=_cor(f_t, tau, f_n, contact), how=how,
    )


def design_exp1() -> LoadDesign:
    """Exp. 1, big resin block grasped above its CoG: lever 0.2 mm, f_n = 5 N after the lift."""
    ft, tau = load_for_grasp_force(5.0, _contact("big_resin_block"), c_tilde=None, lever=LEVER_ALMOST_ZERO)
    return _make("exp1", "big_resin_block", ft, tau,
                 "tau = f_t * 0.2 mm (grasped just beside the CoG, c~ saturates at 1.5); "
                 "f_t solves f_n_qs(f_t, tau) = 5 N")


def design_exp2() -> LoadDesign:
    """Exp. 2, small resin block off its CoG: c~ = 0.4 and f_n = 5 N."""
    ft, tau = load_for_grasp_force(5.0, _contact("small_resin_block"), c_tilde=0.4)
    return _make("exp2", "small_resin_block", ft, tau,
                 "(f_t, tau) solve c~(f_t, tau) = 0.4 (14) and f_n_qs(f_t, tau) = 5 N (37)")


def design_exp3() -> LoadDesign:
    """Exp. 3, plastic bottle far from its CoG: τ = 15 N·mm (reported) and c~ = 0.3."""
    contact = _contact("plastic_bottle")
    tau = 0.015
    ft = _force_for_ctilde_and_torque(tau, 0.3, contact)
    return _make("exp3", "plastic_bottle", ft, tau,
                 "tau = 15 N*mm (reported) and c~ = 0.3 (reported) fix f_t by (14); f_n follows from (37)")


def design_exp4(full: bool) -> LoadDesign:
    """Exp. 4, aluminium can: the paper's f_t and τ (full 4 N, 6 N·mm; empty 0.24 N, 0)."""
    if full:
        return _make("exp4_full", "aluminum_can", 4.0, 0.006, "f_t = 4 N, tau = 6 N*mm (reported)")
    return _make("exp4_empty", "aluminum_can", 0.24, 0.24 * LEVER_ALMOST_ZERO,
                 "f_t = 0.24 N (reported), tau = f_t * 0.2 mm (reported: 'almost zero')")


def bottle_consistency() -> dict:
    """The bottle's reported τ = 15 N·mm, c~ = 0.3, f_n = 16 N taken two at a time.

    Returns a dict with, for each pair, the third quantity the model gives (SI):
    ``tau_c03_fn16`` (τ for c~ = 0.3 and f_n = 16 N), ``ctilde_tau15_fn16`` (c~ for
    τ = 15 N·mm and f_n = 16 N), ``fn_tau15_c03`` (f_n for τ = 15 N·mm and c~ = 0.3).
    Under the model no load has all three; the diagram keeps the reported load τ
    and the c~ that motivates pivoting.
    """
    contact = _contact("plastic_bottle")
    ft_a, tau_a = load_for_grasp_force(16.0, contact, c_tilde=0.3)
    # τ = 15 N·mm, f_n = 16 N: the f_t that gives S = 0.8 at 16 N
    tau = 0.015

    def resid(lft: float) -> float:
        return math.log(_qs(math.exp(lft), tau, contact) / 16.0)

    ft_b = math.exp(brentq(resid, math.log(1e-3), math.log(100.0), xtol=1e-13))
    d3 = design_exp3()
    return {
        "tau_c03_fn16": tau_a,
        "f_t_c03_fn16": ft_a,
        "ctilde_tau15_fn16": _cor(ft_b, tau, 16.0, contact),
        "f_t_tau15_fn16": ft_b,
        "fn_tau15_c03": d3.f_n,
        "f_t_tau15_c03": d3.f_t,
    }


def all_designs() -> dict[str, LoadDesign]:
    """Every hold of the four experiments by key."""
    ds = [design_exp1(), design_exp2(), design_exp3(), design_exp4(True), design_exp4(False)]
    return {d.name: d for d in ds}


def _main() -> None:  # pragma: no cover - a printout for the diagram comments
    for d in all_designs().values():
        print(f"{d.name:11s} {d.obj:18s} f_t {d.f_t:.6g} N  tau {d.tau * 1e3:.6g} N*mm  "
              f"m {d.mass:.6g} kg  share {SHARE * d.mass:.6g} kg  l_cog {d.l_cog * 1e3:.6g} mm  "
              f"f_n {d.f_n:.5g} N  c~ {d.c_tilde:.4g}")
    print({k: round(v, 6) for k, v in bottle_consistency().items()})


if __name__ == "__main__":  # pragma: no cover
    _main()
