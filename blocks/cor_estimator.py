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

Block ``cor_estimator`` (default dt 0.002 s, 500 Hz): inputs ``f_t`` (N), ``tau``
(N·m), ``f_n`` (N); outputs ``c_tilde`` (-), ``c`` (m), ``y`` (N·m), all with
direct feedthrough; state ``c_prev`` (dt > 0). With dt = 0 it is a static map
(c~_prev = 0).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._build import build_block, check_dt, params
from ._contact_params import CONTACT_PARAMS, contact_pack
from .contact import nb_cor, nb_radius
from .core import BlockType, Param, Signal, register

__all__ = ["COR_ESTIMATOR", "cor_estimator", "cor_outputs"]

# p = [c_tilde_max, 0] + pack(contact)
_OFF = 2


@njit(cache=True)
def cor_outputs(f_t, tau, f_n, c_prev, p):
    """(c~, c, y) of (13)–(15), c = c~ρ and (20) for one sample."""
    pc = p[_OFF:]
    ct = nb_cor(f_t, tau, f_n, c_prev, p[0], pc)
    if abs(ct) >= p[0] and c_prev != 0.0 and (ct > 0.0) != (c_prev > 0.0):
        ct = -ct  # saturated: keep the CoR's side (see the module docstring)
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
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters, default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``f_t``, ``tau``, ``f_n``; outputs ``c_tilde``, ``c``, ``y``.
    """
    v = params(COR_ESTIMATOR, given)
    dt = check_dt(COR_ESTIMATOR.default_dt if dt is None else dt, COR_ESTIMATOR)
    p = np.concatenate([[v["c_tilde_max"], 0.0], contact_pack(v, given)])
    ft = {n: ("f_t", "tau", "f_n") for n in ("c_tilde", "c", "y")}
    if dt:
        return build_block(COR_ESTIMATOR, name=name, dt=dt, p=p, x0=[0.0], output=_output_d,
                           step=_step_d, feedthrough=ft, param_values=v)
    return build_block(COR_ESTIMATOR, name=name, dt=0.0, p=p, x0=[], output=_output_c, step=None,
                       feedthrough=ft, param_values=v, states=[])


COR_ESTIMATOR = register(
    BlockType(
        name="cor_estimator",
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
        ) + CONTACT_PARAMS,
        default_dt=0.002,
        feedthrough=("c_tilde", "c", "y"),
    )
)
