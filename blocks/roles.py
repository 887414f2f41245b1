"""Roles: what analysis needs to know of a block, declared by the block.

A block type lists its roles in :func:`blocks.declare.declare` (``roles={...}``);
analysis asks for a role (:func:`with_role`), never for a block type name, so a
new block that declares the role is found by every analysis that uses it.

==================  ==========================================================
role                value: meaning
==================  ==========================================================
``OPENING``         ``{opening: input}``: a loop may be opened by that name at
                    this block's input (``analyze --open S``)
``KINK``            ``True``: its non-smooth outputs follow the caller's
                    ``kinks`` rule (both slopes); others are regularised
``CONTACT``         ``True``: takes the contact parameter set (``object``,
                    ``mu``, ...); ``--object`` sets it on every such block
``PLANT``           ``True``: the contact plant (where the contact is read)
``CONTROLLER_MODEL``  ``True``: the controller's own contact model (the hold's
                    quasi-static force is computed with it)
``LOAD``            ``{"mass": p, "lever": p, "f_t": y, "tau": y}``: the object
                    load: its mass and lever parameters, its force/torque outputs
``SLIP_REGULATOR``  ``{"reference": p, "gains": (p, ...)}``: the regulator of S
``COR``             ``{"output": y, "limit": p}``: the CoR estimate and its bound
``SCHEDULE``        ``{"start": p}``: a mode schedule (the hold is sought before
                    its start)
``HOLD_FORCE``      ``y``: at a hold this output equals the grasp force f*
``GRASP_FORCE``     ``y``: this output is the grasp force applied to the object
``HOLD_COORDINATES`` ``(x, ...)``: states along an equilibrium family (held at
                    their guess when solving a hold)
``INIT_FROM_OUTPUT`` ``{y: p}``: start at a hold by setting parameter p to output y
``AT_HOLD``         ``{p: value}``: parameter values that start it at a hold
``DEFERRABLE``      ``p``: a start-time parameter moved past the run's end to
                    keep the block idle (a lift, in a check at a hold)
``TACTILE_RATE``    ``True``: its rate is the tactile (fast) loop rate
``GRIPPER_RATE``    ``{"gain": p}``: its rate is the gripper command rate
``DYNAMIC_FILTER``  ``(p, ...)``: the filter of the dynamic contribution, its
                    parameters swept by ``sweep --cd``
``QUASI_STATIC``    ``{"contact": f(block), "grasp_force": f(block, f_t, tau,
                    s_ref, c_tilde_max), "indicator": f(block, f_t, tau, f_n)}``:
                    the block's own quasi-static contact model (its contact, the
                    grasp force holding a load at S = s_ref, the static S at a
                    force); the hold and the uncertainty study call these
``SLIP``            ``{"rotation": y, "translation": y}``: outputs measuring the
                    object's slip in the hand (rad, m; 0 at the start)
``SLIP_INDICATOR``  ``y``: a slip indicator in [0, 1] (1 = at the friction limit)
==================  ==========================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = [
    "OPENING", "KINK", "CONTACT", "PLANT", "CONTROLLER_MODEL", "LOAD", "SLIP_REGULATOR", "COR", "SCHEDULE",
    "HOLD_FORCE", "GRASP_FORCE", "HOLD_COORDINATES", "INIT_FROM_OUTPUT", "AT_HOLD", "DEFERRABLE", "TACTILE_RATE",
    "GRIPPER_RATE", "DYNAMIC_FILTER", "QUASI_STATIC", "SLIP", "SLIP_INDICATOR", "ROLES", "role_of", "with_role",
    "first_with_role",
]

OPENING = "opening"
KINK = "kink"
CONTACT = "contact"
PLANT = "plant"
CONTROLLER_MODEL = "controller_model"
LOAD = "load"
SLIP_REGULATOR = "slip_regulator"
COR = "cor"
SCHEDULE = "schedule"
HOLD_FORCE = "hold_force"
GRASP_FORCE = "grasp_force"
HOLD_COORDINATES = "hold_coordinates"
INIT_FROM_OUTPUT = "init_from_output"
AT_HOLD = "at_hold"
DEFERRABLE = "deferrable"
TACTILE_RATE = "tactile_rate"
GRIPPER_RATE = "gripper_rate"
DYNAMIC_FILTER = "dynamic_filter"
QUASI_STATIC = "quasi_static"
SLIP = "slip"
SLIP_INDICATOR = "slip_indicator"

ROLES = (OPENING, KINK, CONTACT, PLANT, CONTROLLER_MODEL, LOAD, SLIP_REGULATOR, COR, SCHEDULE, HOLD_FORCE, GRASP_FORCE,
         HOLD_COORDINATES, INIT_FROM_OUTPUT, AT_HOLD, DEFERRABLE, TACTILE_RATE, GRIPPER_RATE, DYNAMIC_FILTER,
         QUASI_STATIC, SLIP, SLIP_INDICATOR)


def role_of(type_or_block: Any, role: str, default: Any = None) -> Any:
    """The value of ``role`` for a block type name, a BlockType or a built block."""
    from slipsim.blocks.core import registry

    if role not in ROLES:
        raise ValueError(f"unknown role {role!r} (roles: {', '.join(ROLES)})")
    t = type_or_block
    if not hasattr(t, "roles"):
        name = getattr(t, "block_type", t)
        t = registry().get(name) if isinstance(name, str) else None
        if t is None:
            return default
    return t.roles.get(role, default)


def with_role(types: Mapping[str, Any], role: str) -> list[str]:
    """Names (in order) whose block type has ``role``; ``types`` maps a block name
    to its type name or BlockType (e.g. ``diagram.block_types``)."""
    return [n for n, t in types.items() if role_of(t, role) is not None]


def first_with_role(types: Mapping[str, Any], role: str) -> str | None:
    """The first block name with ``role``, or None."""
    names = with_role(types, role)
    return names[0] if names else None
