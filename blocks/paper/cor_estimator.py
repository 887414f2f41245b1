"""CoR estimator: c~, c and the friction torque about the CoR (block ``cor_estimator``).

From the measured friction wrench (f_t, τ) and normal force f_n, each sample
(paper §2–3)::

    c~ = nb_cor(f_t, τ, f_n, c~_prev, c~_max)     (13)–(15), saturated at c~_max
    c  = c~ ρ(f_n)                                 (m), ρ = δ f_n^γ
    y  = τ − c f_t                                 (20)

The formulas live in :mod:`blocks.contact`; this block only samples them. The
saturation ``c_tilde_max`` defaults to 1.5, the paper's experiments (§6, exp. 1:
"we saturated the normalized CoR to an upper limit of 1.5"). Its state is the
last c~, returned when both f_t and τ vanish (no load: CoR undefined).

The side of the CoR: the rule and why. (13) fixes the side by the sign rule
sign(c~) = −sign(f_t)·sign(τ), "and τ ≠ 0". This block follows it, except that
a torque too small to matter keeps the previous side: |τ| <= κ g(f_n, c) (18),
κ = ``side_tol`` = 0.005 (with ``side_tol`` = 0, ``tau_deadband`` = 0 and
``tau_side`` = 0 it is (13) exactly; at τ = 0, where (13) gives no side, the
previous side is kept). Why: with a load near pure translation the sensed
torque is the slider's inertial torque −J_c ω̇ d_τ (R2 of
:mod:`blocks.paper.slider`), whose sign changes with every small stick-slip
event; each change of side moves y = τ − c f_t by 2|c f_t| (the whole friction
margin), and the loop built on (13) alone dropped a 77 g can held with τ = 0
(f_n 0.20 N for 0.60 N) and a 0.32 kg small resin block (1.06 N for 2.63 N, 62 mm
of slip); κ = 0.0025 still dropped the block, 0.005 holds both (and 0.01 left
a 0.14 N·mm torque on the wrong side, f_n 1.5 % low). Keeping the side of a
torque below κg costs at most 2κg in |y| = |c f_t| ± |τ|, S off by
<= 2κ = 0.01. A static load with
|τ| > κg therefore always gives the load's side, which is the plant's
(:mod:`blocks.paper.slider` takes the load's side by the same rule), whatever
the history: a transient that flips the sensed torque (a stick-slip
burst during the lift, the slider's inertial wrench, a twist by hand) moves the
side only while it lasts. Before issue #10 a *saturated* CoR (|c~| at
``c_tilde_max``) kept its side for ever ("the torque of a near translation is
noise"): after such a transient the estimator sat on the wrong side, y of (20)
was 1.5ρ|f_t| − |τ| instead of + |τ|, and the grasp force settled low with the
plant near slipping (0.6 kg on a 0.4 mm lever after a −3 N·mm twist: f_n 18 %
low, the plant's own S 0.98 while the indicator read 0.80).

Sensor noise (``tau_deadband`` = b, N·m; ``tau_side`` = T, s). On a load whose
torque is near zero (exp. 1 "grasped above its CoG", the empty can) the noise
of the sensed τ (σ_τ = 0.002/3 N·m by default, :mod:`blocks.paper.sensor`)
changes its sign every few samples, and each change of side moves
y = τ − c f_t by 2|c~|ρ|f_t| (28 N·mm for exp. 1's load, about twice g), which
the observer (21)–(22) reads as slip. Two documented deviations, both off by
default, stop that:

* the side is read on a side torque τ_s, the first-order low-pass of τ with time
  constant T (τ_s⁺ = τ_s + α(τ − τ_s), α = dt/(T + dt)): the noise on τ_s is
  σ_τ √(α/(2 − α)) (T = 0.1 s at 500 Hz: 0.0995 σ_τ), while a static load's
  τ_s converges to its torque, so the side of any static load with |τ| above a
  few σ of τ_s is the plant's;
* a Schmitt trigger on τ_s: while |τ_s| <= b the previous side is kept, and it
  changes only when |τ_s| > b with the other sign, or from no load (c~_prev = 0).
  The hold applies only where a flip matters, when it would move y by
  2|c f_t| > g(f_n, c) (18) (S = σ0|z|/g (37) would jump by more than 1), so a
  side taken from noise before the load arrives is not locked in. Only the
  *sign* is held: |c~| is (13)–(15) of the measured wrench, so inside the band
  c~, c and y stay continuous across τ = 0 and y moves by the noise only.

The cost of both: a static load with |τ| <= b keeps the side it had, and y is
then off by at most 2|τ| <= 2b (|y| is |c f_t| ± |τ|); a genuine torque
reversal moves the side once τ_s has crossed −b, about T·ln(…) later. Choose
b = 5σ of τ_s (:func:`side_band_for_noise`): a false change needs τ_s beyond b
on the far side, for white noise a rate well below one per hour. Without the
filter (T = 0) b = 5σ_τ = 3.3 N·mm, and a static load with a torque below that
keeps a wrong side it took during the lift (0.685 kg on a 0.063 mm lever,
0.2 N·mm, with the sensor's noise: f_n 2.0 % low); with T = 0.1 s the band is
0.33 N·mm and the side error 2|τ| of a load below it is at most 0.66 N·mm. The
shipped diagram with a noisy sensor (``diagrams/slip_avoidance.yaml``) and
``slipsim reproduce --sensor-noise`` use T = 0.1 s and b = 5σ of τ_s. The
defaults stay the paper's algorithm exactly: the paper's diagrams run
noiseless, and the identification fits use the paper's estimator.

The CoR of a noisy near-translation (``tau_cor`` = T_c, s; a third documented
deviation, off by default). Inside the LS, (13)–(14) give |c~| ∝ |f_t|^(γ+1)/|τ|
for a large c~, so y = τ − c~ρ f_t of (20) is K/τ-like and its sensitivity
dy/dτ = 1 − ρ f_t dc~/dτ grows as c~²: 79 for a 0.395 kg big resin block on a
0.124 mm lever (c~ 4.2), 276 for a 1.03 kg bottle on 0.13 mm (c~ 7.8), with the
estimator's saturation at 10. The sensor's torque noise (σ_τ = 0.67 N·mm,
larger than these loads' torques) then swings y by 1.7e-2 N·m (std) for
6.7e-4 N·m on τ; the observer (21)–(22) reads each swing as slip and |C_d ω̂|
(35) rectifies it into force: before this option 14 of the 56 noisy generated
holds of ``tests/test_closed_loop_properties.py`` settled more than 3 % above the
quasi-static force, up to 2.59x. With T_c > 0, |c~| of (13)–(15) is computed
from the first-order low-pass (f_t,c, τ_c) of the sampled (f_t, τ) (gain
α_c = dt/(T_c + dt), as the side filter), while y (20) keeps the sample's τ
and f_t (the observer must see a slip's torque at once; only c moves slowly):
the noise on τ_c is σ_τ √(α_c/(2 − α_c)) (T_c = 0.5 s at 500 Hz: 0.045 σ_τ,
0.030 N·mm). Measured on the 56 noisy holds (f_n / quasi-static force over the
last 2 s): T_c = 0 (the paper's (13)): 0.995–2.59, 39 within 1 %; T_c = 0.1 s:
up to 1.35, 53 within 1 %; 0.3 s: 0.991–1.021, 54; 0.5 s: 0.991–1.012, 55
(the 56th, 136, at 1.2 %); 1 s left a 1.03 kg bottle (case 62) 1.5 % low. The
2 s mean of a noisy hold itself wanders by 0.4–0.8 % (std over noise seeds), so
0.5 s is where the c~ noise stops mattering. The cost: a genuine change of the
load's CoR reaches c~ with the filter's lag (63 % after T_c, 95 % after 3 T_c);
during a twist shorter than that the estimator uses a CoR between the old and
the new one (none of the generated pushes and twists of 0.2–0.5 s dropped a
load). The noisy closed-loop cases (``tests/closed_loop_cases.py``) use
T_c = 0.5 s; the default 0 keeps the paper's (13) sample by sample.

Block ``cor_estimator`` (default dt 0.002 s, 500 Hz): inputs ``f_t`` (N), ``tau``
(N·m), ``f_n`` (N); outputs ``c_tilde`` (-), ``c`` (m), ``y`` (N·m), all with
direct feedthrough; states ``c_prev``, when ``tau_side`` > 0 ``tau_f`` (the side
torque τ_s of the last sample), and when ``tau_cor`` > 0 ``f_t_c``, ``tau_c``
(the CoR wrench of the last sample) (dt > 0). With dt = 0 it is a static
map (c~_prev = 0, τ_s = τ, no CoR filter).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, MODEL_SIDE, PACK_SIZE, contact_pack
from slipsim.blocks.paper.contact import nb_cor, nb_g, nb_radius
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT

__all__ = ["COR_ESTIMATOR", "cor_estimator", "cor_outputs", "side_band_for_noise", "side_filter_alpha"]

# p: COR_ESTIMATOR.layout = [c_tilde_max, tau_deadband, alpha (side filter: 1 = none), side_tol,
#     alpha_c (CoR filter: 1 = none)] + pack(contact)
_OFF = 5


@njit(cache=True, error_model="numpy")
def cor_outputs(f_t, tau, f_n, c_prev, tau_f, f_t_c, tau_c, p):
    """(c~, c, y, τ_s, f_t,c, τ_c) of (13)–(15), c = c~ρ and (20) for one sample.

    ``τ_s = tau_f + α (τ − tau_f)`` is the torque that decides the CoR's side
    (α = p[2]; α = 1: τ itself). The side is the sign rule of (13) with τ_s,
    −sign(f_t)·sign(τ_s); it is kept from ``c_prev`` only while |τ_s| <= p[1]
    (``tau_deadband``) or |τ_s| <= p[3]·g (``side_tol``) and a flip would move y
    by 2|c f_t| > g (18). |c~| is that of (13)–(15) of the CoR wrench
    (f_t,c, τ_c) = previous + α_c ((f_t, τ) − previous) (α_c = p[4]; 1: the
    sample itself, the paper's (13)); y (20) is always τ − c f_t of the sample.
    """
    pc = p[_OFF:]
    ts = tau_f + p[2] * (tau - tau_f)
    fc = f_t_c + p[4] * (f_t - f_t_c)
    tc = tau_c + p[4] * (tau - tau_c)
    ct = nb_cor(fc, tc, f_n, c_prev, p[0], pc)
    if ct != 0.0 and abs(ts) > 0.0 and abs(f_t) > 0.0:
        # the side of (13) read on the side torque (the same as tau's when alpha = 1)
        side = -1.0 if ((f_t >= 0.0) == (ts >= 0.0)) else 1.0
        ct = side * abs(ct)
    if c_prev != 0.0 and ct != 0.0 and (ct > 0.0) != (c_prev > 0.0):
        g = nb_g(f_n, ct, pc)
        # |tau_s| within the band: its sign carries no side (noise, or a torque whose
        # side moves |y| by 2|tau| <= 2 side_tol g only); keep the side (not |c~|) if
        # flipping it would move y by more than the friction margin g
        if abs(ts) <= max(p[1], p[3] * g) and 2.0 * abs(ct) * nb_radius(f_n, pc) * abs(f_t) > g:
            ct = -ct
    c = ct * nb_radius(f_n, pc)
    return ct, c, tau - c * f_t, ts, fc, tc


@njit(cache=True, error_model="numpy")
def _sample(x, u, p):
    # the filters' states exist only when they are on (alpha < 1): [c_prev, tau_f?, f_t_c?, tau_c?]
    k = 2 if p[2] < 1.0 else 1
    tau_f = x[1] if p[2] < 1.0 else u[1]
    if p[4] < 1.0:
        return cor_outputs(u[0], u[1], u[2], x[0], tau_f, x[k], x[k + 1], p)
    return cor_outputs(u[0], u[1], u[2], x[0], tau_f, u[0], u[1], p)


@njit(cache=True, error_model="numpy")
def _output_d(t, x, u, p, y):
    ct, c, yy, ts, fc, tc = _sample(x, u, p)
    y[0] = ct
    y[1] = c
    y[2] = yy


@njit(cache=True, error_model="numpy")
def _step_d(t, x, u, p, out):
    ct, c, yy, ts, fc, tc = _sample(x, u, p)
    out[0] = ct
    k = 1
    if p[2] < 1.0:
        out[1] = ts
        k = 2
    if p[4] < 1.0:
        out[k] = fc
        out[k + 1] = tc


@njit(cache=True, error_model="numpy")
def _output_c(t, x, u, p, y):
    ct, c, yy, ts, fc, tc = cor_outputs(u[0], u[1], u[2], 0.0, u[1], u[0], u[1], p)
    y[0] = ct
    y[1] = c
    y[2] = yy


#: Default ``side_tol``: a torque below 0.5 % of g (18) does not move the CoR's side;
#: holding a wrong side then costs at most 2 x 0.5 % of g in |y| (S off by <= 0.01).
SIDE_TOL = 0.005


def side_filter_alpha(tau_side: float, dt: float) -> float:
    """Gain α = dt/(T + dt) of the side filter τ_f⁺ = τ_f + α(τ − τ_f); 1 for T = 0."""
    return 1.0 if tau_side <= 0.0 or dt <= 0.0 else dt / (tau_side + dt)


def side_band_for_noise(std_tau: float, *, dt: float = 0.002, tau_side: float = 0.0,
                        n_sigma: float = 5.0) -> float:
    """``tau_deadband`` (N·m) of ``n_sigma`` standard deviations of the side torque τ_s.

    White torque noise of standard deviation ``std_tau`` (N·m) through the side
    filter (gain α) has σ_s = std_tau·√(α/(2 − α)); without a filter σ_s = std_tau.
    """
    a = side_filter_alpha(tau_side, dt)
    return float(n_sigma * std_tau * np.sqrt(a / (2.0 - a)))


def cor_estimator(*, name=None, dt=None, **given):
    """CoR estimator (13)–(15), (20) (block type ``cor_estimator``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = 0.002 (500 Hz); 0 = static map.
    c_tilde_max : float
        Saturation of |c~| (> 0), default 1.5 (the paper's experiments).
    tau_deadband : float
        Dead band b (N·m, >= 0) of the side torque τ_s: while |τ_s| <= b the
        side of c~ is kept from the previous sample if flipping it would move y
        (20) by 2|c f_t| > g (18) (|c~| is still (13)–(15)); it changes only when
        |τ_s| > b with the other sign. Default 0: the paper's (13) exactly (the
        side is kept only at τ_s = 0). With a noisy sensor about 5 σ of τ_s
        (:func:`side_band_for_noise`; module docstring: reasoning, numbers).
    side_tol : float
        κ in [0, 0.5]: a side torque |τ_s| <= κ g(f_n, c) (18) keeps the previous
        side (a wrong side then moves |y| by at most 2κg: S off by <= 2κ).
        Default 0.005; 0 gives the paper's (13) exactly (module docstring).
    tau_side : float
        Time constant T (s, >= 0) of the first-order low-pass of τ that decides
        the side (τ_s). Default 0: τ_s = τ, the paper's (13).
    tau_cor : float
        Time constant T_c (s, >= 0) of the first-order low-pass of (f_t, τ)
        from which |c~| (13)–(15) is computed; y (20) still uses the sample.
        Default 0: the sample, the paper's (13). With a noisy sensor 0.5 s
        (module docstring: the near-translation over-grip it removes, numbers).
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters, default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``f_t``, ``tau``, ``f_n``; outputs ``c_tilde``, ``c``, ``y``.
    """
    v = params(COR_ESTIMATOR, given)
    dt = check_dt(COR_ESTIMATOR.default_dt if dt is None else dt, COR_ESTIMATOR)
    alpha = side_filter_alpha(v["tau_side"], dt)
    alpha_c = side_filter_alpha(v["tau_cor"], dt)
    p = COR_ESTIMATOR.pack(c_tilde_max=v["c_tilde_max"], tau_deadband=v["tau_deadband"], alpha=alpha,
                           side_tol=v["side_tol"], alpha_c=alpha_c, contact=contact_pack(v, given))
    ft = {n: ("f_t", "tau", "f_n") for n in ("c_tilde", "c", "y")}
    if dt:
        states = ["c_prev"] + (["tau_f"] if alpha < 1.0 else []) + (["f_t_c", "tau_c"] if alpha_c < 1.0 else [])
        return build_block(COR_ESTIMATOR, name=name, dt=dt, p=p, x0=[0.0] * len(states), output=_output_d,
                           step=_step_d, feedthrough=ft, param_values=v, states=states, given=given)
    return build_block(COR_ESTIMATOR, name=name, dt=0.0, p=p, x0=[], output=_output_c, step=None,
                       feedthrough=ft, param_values=v, states=[], given=given)


COR_ESTIMATOR = declare(
    "cor_estimator",
    factory=cor_estimator,
    summary="CoR estimator: signed c~ (13)-(15), c = c~ rho, y = tau - c f_t (20)",
    inputs=(
        Signal("f_t", "N", "measured tangential force"),
        Signal("tau", "N*m", "measured torsional moment"),
        Signal("f_n", "N", "measured normal force"),
    ),
    outputs=(
        Signal("c_tilde", "1", "normalised CoR position (signed)"),
        Signal("c", "m", "CoR position c~ rho(f_n)"),
        Signal("y", "N*m", "friction torque about the CoR, tau - c f_t (20)"),
    ),
    states=(Signal("c_prev", "1", "last c~ (held when f_t and tau vanish)"),
            Signal("tau_f", "N*m", "side torque tau_s of the last sample (low-passed tau; = tau when tau_side = 0)"),
            Signal("f_t_c", "N", "low-passed f_t the CoR is computed from (tau_cor > 0)"),
            Signal("tau_c", "N*m", "low-passed tau the CoR is computed from (tau_cor > 0)")),
    params=(
        Param("c_tilde_max", 1.5, "1", "saturation of |c~| (paper's experiments: 1.5)", low=0.0,
              low_open=True),
        Param("tau_deadband", 0.0, "N*m",
              "band of the side torque tau_s keeping the CoR's side (0 = the paper's (13); ~5 sigma of tau_s with noise)",
              low=0.0),
        Param("side_tol", SIDE_TOL, "1",
              "torque, as a fraction of g (18), below which the CoR keeps its side (0 = the paper's (13))",
              low=0.0, high=0.5),
        Param("tau_side", 0.0, "s",
              "time constant of the low-pass of tau that decides the CoR's side (0 = tau itself, the paper's (13))",
              low=0.0),
        Param("tau_cor", 0.0, "s",
              "time constant of the low-pass of (f_t, tau) that |c~| (13)-(15) is computed from (0 = the sample, "
              "the paper's (13))", low=0.0),
    ) + CONTACT_PARAMS,
    layout=("c_tilde_max", "tau_deadband", "alpha", "side_tol", "alpha_c", ("contact", PACK_SIZE)),
    default_dt=TACTILE_DT,
    feedthrough=("c_tilde", "c", "y"),
    consistent=MODEL_SIDE,  # one contact model per diagram (diagrams check it)
    roles={roles.CONTACT: True, roles.COR: {"output": "c_tilde", "limit": "c_tilde_max"}},
)
