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

Side of a saturated CoR. Near a pure translation (|c~| at ``c_tilde_max``) the
torque is ≈ 0 and the sign rule sign(c~) = −sign(f_t)·sign(τ) follows the sign
of whatever small torque is measured (the slider's inertial couple −Jω̇, noise),
while y = τ − c f_t jumps by 2 c~_max ρ f_t when the side flips, so the observer
(21)–(22) loses the slip. While saturated, c~ therefore keeps the side of the
previous sample; it changes side only through an unsaturated value (a torque
large enough to place the CoR inside ±c~_max) or from no load (c~_prev = 0).

Torque dead band (``tau_deadband`` = b, N·m, default 0). Sensor noise (σ_τ =
0.002/3 N·m by default, :mod:`blocks.sensor`) on a load whose torque is near
zero (exp. 1 "grasped above its CoG", the empty can) makes the measured τ
change sign every few samples, and a noisy τ of 1–3 σ_τ is often large enough
to *unsaturate* c~ (the big resin block at 5 N: |c~| = 1.2 at 2 N·mm), so the
rule above does not stop the flips and y jumps by 2|c~|ρ|f_t| each time (28 N·mm
for exp. 1's 3.4 N load, about twice g). With b > 0 the side is a Schmitt
trigger on τ: while |τ| <= b the previous side is kept whatever the sign of τ,
and it changes only when |τ| > b with the other sign (and, as above, c~ is
unsaturated), or from no load (c~_prev = 0). Only the *sign* is held: |c~| is
still (13)–(15) of the measured wrench (|c~| depends on |f_t|, |τ|, f_n only),
so inside the band c~, c and y stay continuous across τ = 0 (|c~| → c~_max as
τ → 0, the pure-translation case of DESIGN §3) and y moves by the noise only.

The hold applies only where a flip matters: when it would move y = τ − c f_t
(20) by 2|c f_t| > g(f_n, c) (18), the whole friction margin (S = σ0|z|/g (37)
would jump by more than 1). Below that the flip is left to the paper's rule:
without load (f_t at noise level before a lift) and for a light load the side
stays free, so a CoR side taken from noise before the load arrives is not
locked in (with a plain band, exp. 2's 4 N·mm load kept a wrong side from the
unloaded samples: f_n 2.3 N instead of 5 N). No band is needed on f_t: near
f_t = 0 the sign rule flips c~ too, but |c~| → 0 there (pure torque, CoR at the
contact centre), so c f_t is continuous through the flip.

Choosing b: a false side change needs a noise sample beyond b on the other side
of the load's torque τ_l, a rate f_s·Q((b + |τ_l|)/σ_τ) at f_s = 500 Hz (Q the
normal tail). b = 3σ_τ = 0.002 N·m (the sensor's stated accuracy) still gives
up to 0.7 false changes per second at τ_l = 0 (exp. 1 with the sensor's default
noise still fails, at 10.4 s instead of 6.4 s); b = 5σ_τ = 0.0033 N·m gives one per
~2 h (exp. 1 holds: f_n 4.92 N, S 0.83). The cost of a band is that a genuine
torque reversal (a pivot through the vertical, a reversed twist) moves the CoR
to the new side only once |τ| > b. The default stays 0, the paper's algorithm
exactly (bit-identical outputs): the noise is the sensor block's property, the
paper's diagrams run noiseless, and the identification fits and the
paper-experiment tests use the paper's estimator. A diagram with a noisy sensor
should set b to about 5 σ_τ of its sensor (0.0033 N·m for the default noise).

Block ``cor_estimator`` (default dt 0.002 s, 500 Hz): inputs ``f_t`` (N), ``tau``
(N·m), ``f_n`` (N); outputs ``c_tilde`` (-), ``c`` (m), ``y`` (N·m), all with
direct feedthrough; state ``c_prev`` (dt > 0). With dt = 0 it is a static map
(c~_prev = 0).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, PACK_SIZE, contact_pack
from slipsim.blocks.paper.contact import nb_cor, nb_g, nb_radius
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT

__all__ = ["COR_ESTIMATOR", "cor_estimator", "cor_outputs"]

# p: COR_ESTIMATOR.layout = [c_tilde_max, tau_deadband] + pack(contact)
_OFF = 2


@njit(cache=True)
def cor_outputs(f_t, tau, f_n, c_prev, p):
    """(c~, c, y) of (13)–(15), c = c~ρ and (20) for one sample.

    The side of c~ is kept from ``c_prev`` while c~ is saturated, or while
    |τ| <= p[1] (``tau_deadband``) and a flip would move y by 2|c f_t| > g (18);
    |c~| is always that of (13)–(15) (module docstring).
    """
    pc = p[_OFF:]
    ct = nb_cor(f_t, tau, f_n, c_prev, p[0], pc)
    if c_prev != 0.0 and ct != 0.0 and (ct > 0.0) != (c_prev > 0.0):
        if abs(ct) >= p[0]:
            ct = -ct  # saturated: keep the CoR's side (see the module docstring)
        elif p[1] > 0.0 and abs(tau) <= p[1]:
            # |tau| within the noise band: keep the side (not |c~|) if flipping it
            # would move y by more than the friction margin g (18)
            if 2.0 * abs(ct) * nb_radius(f_n, pc) * abs(f_t) > nb_g(f_n, ct, pc):
                ct = -ct
    c = ct * nb_radius(f_n, pc)
    return ct, c, tau - c * f_t


@njit(cache=True)
def _output_d(t, x, u, p, y):
    ct, c, yy = cor_outputs(u[0], u[1], u[2], x[0], p)
    y[0] = ct
    y[1] = c
    y[2] = yy


@njit(cache=True)
def _step_d(t, x, u, p, out):
    out[0] = cor_outputs(u[0], u[1], u[2], x[0], p)[0]


@njit(cache=True)
def _output_c(t, x, u, p, y):
    ct, c, yy = cor_outputs(u[0], u[1], u[2], 0.0, p)
    y[0] = ct
    y[1] = c
    y[2] = yy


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
        Torque dead band b (N·m, >= 0) of the CoR's side: while |τ| <= b the side
        of c~ is kept from the previous sample if flipping it would move y (20)
        by 2|c f_t| > g (18) (|c~| is still (13)–(15)); it changes only when
        |τ| > b with the other sign. Default 0: the paper's algorithm exactly.
        About 5 σ_τ of the sensor noise (0.0033 N·m for the sensor's default
        σ_τ = 0.002/3 N·m) stops noise-driven side flips near τ = 0 (module
        docstring: the reasoning and the measurements).
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters, default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``f_t``, ``tau``, ``f_n``; outputs ``c_tilde``, ``c``, ``y``.
    """
    v = params(COR_ESTIMATOR, given)
    dt = check_dt(COR_ESTIMATOR.default_dt if dt is None else dt, COR_ESTIMATOR)
    p = COR_ESTIMATOR.pack(c_tilde_max=v["c_tilde_max"], tau_deadband=v["tau_deadband"], contact=contact_pack(v, given))
    ft = {n: ("f_t", "tau", "f_n") for n in ("c_tilde", "c", "y")}
    if dt:
        return build_block(COR_ESTIMATOR, name=name, dt=dt, p=p, x0=[0.0], output=_output_d,
                           step=_step_d, feedthrough=ft, param_values=v, given=given)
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
    states=(Signal("c_prev", "1", "last c~ (held when f_t and tau vanish)"),),
    params=(
        Param("c_tilde_max", 1.5, "1", "saturation of |c~| (paper's experiments: 1.5)", low=0.0,
              low_open=True),
        Param("tau_deadband", 0.0, "N*m",
              "torque band keeping the CoR's side (0 = the paper's algorithm; ~5 sigma_tau with noise)",
              low=0.0),
    ) + CONTACT_PARAMS,
    layout=("c_tilde_max", "tau_deadband", ("contact", PACK_SIZE)),
    default_dt=TACTILE_DT,
    feedthrough=("c_tilde", "c", "y"),
    roles={roles.CONTACT: True, roles.COR: {"output": "c_tilde", "limit": "c_tilde_max"}},
)
