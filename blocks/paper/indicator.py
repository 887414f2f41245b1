"""Slippage indicator S = σ0|ẑ| / g(f_n, c) (block type ``slip_indicator``).

Eq. (37) with the observer's ẑ: the fraction of the maximum dry friction torque
about the CoR (g of (18), from :func:`blocks.contact.nb_g`) that the bristles
carry. S ≤ 1 for the LuGre state (|σ0 z| ≤ g); S = 1 means the contact can slide.
The PI of Figure 6b regulates S to S̄_a = 0.8.

Block ``slip_indicator`` (default dt 0.002 s, static): inputs ``z_hat`` (rad),
``f_n`` (N), ``c_tilde`` (-); output ``S`` (-), with direct feedthrough from all
three. f_n below the contact module's floor (1e-3 N) is raised to it there, so S
stays finite (large) when the fingers open.
"""

from __future__ import annotations

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, QUASI_STATIC_CONTACT, MODEL_SIDE, PACK_SIZE, contact_pack
from slipsim.blocks.paper.contact import PC_SIGMA0, nb_g
from slipsim.blocks.core import Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT

__all__ = ["SLIP_INDICATOR", "slip_indicator", "indicator_value"]


@njit(cache=True, error_model="numpy")
def indicator_value(z_hat, f_n, c_tilde, pc):
    """S = σ0 |ẑ| / g(f_n, c~) (37)."""
    return pc[PC_SIGMA0] * abs(z_hat) / nb_g(f_n, c_tilde, pc)


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, y):
    y[0] = indicator_value(u[0], u[1], u[2], p)


def slip_indicator(*, name=None, dt=None, **given):
    """Slippage indicator (37) (block type ``slip_indicator``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = 0.002 (500 Hz); 0 = continuous static map.
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters, default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``z_hat``, ``f_n``, ``c_tilde``; output ``S``.
    """
    v = params(SLIP_INDICATOR, given)
    dt = check_dt(SLIP_INDICATOR.default_dt if dt is None else dt, SLIP_INDICATOR)
    return build_block(
        SLIP_INDICATOR, name=name, dt=dt, p=SLIP_INDICATOR.pack(contact=contact_pack(v, given)), x0=[], output=_output,
        step=None, feedthrough={"S": ("z_hat", "f_n", "c_tilde")}, param_values=v, given=given,
    )


SLIP_INDICATOR = declare(
    "slip_indicator",
    factory=slip_indicator,
    summary="slippage indicator S = sigma0 |z_hat| / g(f_n, c) (37)",
    inputs=(
        Signal("z_hat", "rad", "estimated bristle deflection (observer)"),
        Signal("f_n", "N", "measured normal force"),
        Signal("c_tilde", "1", "estimated normalised CoR"),
    ),
    outputs=(Signal("S", "1", "slippage indicator (1 = at the friction limit)"),),
    states=(),
    params=CONTACT_PARAMS,
    layout=(("contact", PACK_SIZE),),
    default_dt=TACTILE_DT,
    feedthrough=("S",),
    consistent=MODEL_SIDE,  # one contact model per diagram (diagrams check it)
    roles={roles.CONTACT: True, roles.CONTROLLER_MODEL: True, roles.QUASI_STATIC: QUASI_STATIC_CONTACT,
           roles.SLIP_INDICATOR: "S"},
)
