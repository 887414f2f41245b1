"""The contact parameter set every contact-dependent block accepts.

The slider, CoR estimator, observer and slippage indicator all need the same
fingertip/object contact (:class:`blocks.contact.ContactParams`). They take it as
the same keyword parameters, so a YAML diagram can write the set once with an
anchor and reuse it (``contact: &contact {mu: 0.85, ...}`` then ``<<: *contact``)::

    object   one of cardboard (Table 1), big_resin_block, small_resin_block,
             plastic_bottle, aluminum_can (Table 2: that object's μ, β_A)
    mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
             explicit values override the object's

Defaults are Table 1 (the cardboard slider the paper identified its model on),
taken from :class:`~blocks.contact.ContactParams` itself so there is one source.
Only parameters the user actually gives override the named object; a default
never does.

One contact set per diagram. Write it once under the diagram's ``common:`` key
(every block declaring these parameters inherits it); the plant may be given
another set on purpose (its own ``params`` win, or ``inherit: false``). The
estimator-side blocks declare the contact values ``consistent``, so a diagram
whose model blocks disagree (e.g. one left on the default cardboard) fails
validation naming the file and line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from slipsim.blocks.paper.contact import (OBJECTS, PACK_SIZE, ContactParams, contact_params, pack,
                                          quasi_static_grasp_force, slippage_indicator_static)
from slipsim.blocks.core import Param

__all__ = ["CONTACT_PARAMS", "CONTACT_NAMES", "MODEL_SIDE", "contact_from", "contact_pack", "PACK_SIZE",
           "block_contact", "QUASI_STATIC_CONTACT"]

_T1 = ContactParams()

#: Names of the contact parameters (without ``object``), in ContactParams order.
CONTACT_NAMES = ("mu", "beta_a", "sigma0", "sigma_z", "delta", "gamma", "zeta")

#: The contact parameters a *model-side* block (estimator, observer, indicator)
#: declares ``consistent``: one diagram's model blocks must share one contact set
#: (the plant, the truth, does not declare them and may differ on purpose).
MODEL_SIDE = ("object",) + CONTACT_NAMES

CONTACT_PARAMS: tuple[Param, ...] = (
    Param("object", "cardboard", "-", "contact preset: cardboard = Table 1; the Table 2 objects set mu, beta_a",
          kind="choice", choices=("cardboard",) + tuple(OBJECTS)),
    Param("mu", _T1.mu, "1", "Coulomb friction coefficient (3)", low=0.0, low_open=True),
    Param("beta_a", _T1.beta_a, "N*s/m^3", "viscous friction coefficient beta_A (17) (Table 1 prints N*s/m)",
          low=0.0),
    Param("sigma0", _T1.sigma0, "N*m/rad", "micro-asperity stiffness sigma_0 (1), (2)", low=0.0, low_open=True),
    Param("sigma_z", _T1.sigma_z, "N*m*s/rad", "micro-asperity damping sigma_z (2)", low=0.0),
    Param("delta", _T1.delta, "m/N^gamma", "contact radius rho = delta f_n^gamma", low=0.0, low_open=True),
    Param("gamma", _T1.gamma, "1", "contact radius exponent", low=0.0, high=1.0 / 3.0, low_open=True,
          high_open=True),
    Param("zeta", _T1.zeta, "1", "pressure-distribution factor of (4) (3pi/16 Hertz .. 2/3 uniform)",
          low=3.0 * math.pi / 16.0, high=2.0 / 3.0),
)


def contact_from(values: Mapping[str, Any], given: Mapping[str, Any]) -> ContactParams:
    """The :class:`ContactParams` of checked block parameters.

    Parameters
    ----------
    values : mapping
        Checked parameters of the block (defaults filled in), with ``object`` and
        the names of :data:`CONTACT_NAMES`.
    given : mapping
        What the user passed; only these contact names override the object.
    """
    obj = values["object"]
    overrides = {k: values[k] for k in CONTACT_NAMES if k in given}
    return contact_params(None if obj == "cardboard" else obj, **overrides)


def contact_pack(values: dict[str, Any], given: Mapping[str, Any]) -> np.ndarray:
    """``pack(contact_from(values, given))``: the vector the ``nb_*`` kernels read.

    Also writes the resolved contact values into ``values`` (the block's
    ``param_values``), so that what a block reports (``param_values``, a run's
    ``meta.json``) is what its kernels use: a Table 2 ``object`` shows its own μ
    and β_A, not Table 1's defaults (issue #10).
    """
    cp = contact_from(values, given)
    pc = pack(cp)
    assert pc.size == PACK_SIZE
    values.update({k: float(getattr(cp, k)) for k in CONTACT_NAMES})
    return pc


def block_contact(block: Any) -> ContactParams:
    """The :class:`ContactParams` a built contact block's kernels use.

    :func:`contact_pack` wrote the resolved values (a Table 2 object's μ, β_A
    included) into the block's ``param_values``, so they are read back from there.
    """
    pv = block.param_values
    missing = [k for k in CONTACT_NAMES if k not in pv]
    if missing:
        raise ValueError(f"block {block.name!r} has no contact parameters ({', '.join(missing)} missing)")
    return ContactParams(**{k: float(pv[k]) for k in CONTACT_NAMES})


def _hold_force(block: Any, f_t: float, tau: float, s_ref: float, c_tilde_max: float | None) -> float:
    """Grasp force (N) holding the load (f_t N, tau N·m) at S = s_ref with this
    block's contact (:func:`~slipsim.blocks.paper.contact.quasi_static_grasp_force`)."""
    return float(quasi_static_grasp_force(f_t, tau, block_contact(block), s_ref=s_ref, c_tilde_max=c_tilde_max))


def _static_indicator(block: Any, f_t: float, tau: float, f_n: float) -> float:
    """S = σ0|z|/g (37) of the load at rest under ``f_n`` (N), with this block's
    contact and its own c~ bound (``c_tilde_max``, when it has one)."""
    cmax = block.param_values.get("c_tilde_max")
    return float(slippage_indicator_static(f_t, tau, f_n, block_contact(block), cmax))


#: Value of the role ``roles.QUASI_STATIC`` for a block taking ``CONTACT_PARAMS``:
#: the hold and the uncertainty analysis ask the block, not the contact module.
QUASI_STATIC_CONTACT = {"contact": block_contact, "grasp_force": _hold_force, "indicator": _static_indicator}
