"""Memoryless elements of the slippage controller (Figure 6b): |·| (35), the sum (34)
and the avoidance/pivoting switches.

================  =====================================  ==========================================
type              inputs -> outputs                      equation
================  =====================================  ==========================================
``abs``           ``u`` -> ``y``                         y = |u|  (35)
``grasp_sum``     ``f_ns``, ``f_nd`` -> ``f_ref``        f_ref = max(f_ns + f_nd, f_min)  (34)
``mode_switch``   ``mode``, ``f_pi``, ``f_pivot``,       mode = 0 (slipping avoidance):
                  ``f_cd`` -> ``f_ns``, ``f_nd``           f_ns = f_pi, f_nd = |f_cd|  (35)
                                                         mode = 1 (pivoting):
                                                           f_ns = f_pivot, f_nd = 0
================  =====================================  ==========================================

Every output has direct feedthrough. The default rate is the controller's 500 Hz
(dt = 0.002 s, the tactile rate of paper §6); dt = 0 evaluates them continuously.

Where the absolute value lives: (35) puts |·| after C_d. ``mode_switch`` applies it
to its ``f_cd`` input itself, through the same function as the ``abs`` block
(:func:`abs_value`), so a diagram can wire ``cd_filter.f_cd`` straight into it;
wiring it through an ``abs`` block first (Figure 6b drawn literally) gives the same
result since |·| is idempotent.

A mode signal is read as pivoting when ``mode >= 0.5`` (it is produced as exactly 0
or 1 by the ``supervisor`` of :mod:`blocks.pivot`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numba import njit

from slipsim.blocks._build import build_block, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT

if TYPE_CHECKING:  # python-control is imported only where a SlipBlock is made
    from slipsim.blocks.iosystem import SlipBlock

__all__ = ["abs_value", "is_pivoting", "abs_block", "grasp_sum", "mode_switch", "ABS", "GRASP_SUM", "MODE_SWITCH"]

_DT = TACTILE_DT  # controller rate, 500 Hz (paper §6)


@njit(cache=True, error_model="numpy")
def abs_value(u):
    """|u|, eq. (35)."""
    return u if u >= 0.0 else -u


@njit(cache=True, error_model="numpy")
def is_pivoting(mode):
    """True when a mode signal selects pivoting (mode >= 0.5; 0 = slipping avoidance)."""
    return mode >= 0.5


# ---------------------------------------------------------------------------
# abs
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _abs_output(t, x, u, p, y):
    y[0] = abs_value(u[0])


def abs_block(*, name: str | None = None, dt: float = _DT, **given: Any) -> SlipBlock:
    """Absolute value ``y = |u|``, eq. (35) (``f_nd = |C_d ω̂|``).

    Parameters
    ----------
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (500 Hz); 0 = continuous.

    Returns
    -------
    SlipBlock
        Input ``u``, output ``y`` (same unit, direct feedthrough), no state.
    """
    v = params(ABS, given)
    return build_block(
        ABS, name=name, dt=dt, p=ABS.pack(unused=0.0), x0=[], output=_abs_output, step=None,
        feedthrough={"y": ("u",)}, param_values=v,
    )


ABS = declare(
    "abs",
    factory=abs_block,
    summary="absolute value y = |u|, eq. (35)",
    inputs=(Signal("u", "=", "any signal (e.g. f_cd in N)"),),
    outputs=(Signal("y", "=", "|u|, unit of u"),),
    states=(),
    params=(),
    layout=("unused",),
    default_dt=_DT,
    feedthrough=("y",),
    roles={roles.KINK: True},
)

# ---------------------------------------------------------------------------
# grasp_sum
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _grasp_sum_output(t, x, u, p, y):
    f = u[0] + u[1]
    y[0] = f if f > p[0] else p[0]


def grasp_sum(*, name: str | None = None, dt: float = _DT, **given: Any) -> SlipBlock:
    """Grasp force reference ``f_ref = max(f_ns + f_nd, f_min)``, eq. (34).

    The floor ``f_min`` keeps the fingers in contact (the tactile estimates (13)–(20)
    divide by f_n) when both contributions vanish, e.g. before any load.

    Parameters
    ----------
    f_min : float
        Minimum grasp force (N), >= 0. Default 0.03 N: the f_n floor of the
        authors' public ROS code (DESIGN §4.6); not in the paper.
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (500 Hz); 0 = continuous.

    Returns
    -------
    SlipBlock
        Inputs ``f_ns`` (N, static contribution), ``f_nd`` (N, dynamic
        contribution); output ``f_ref`` (N, direct feedthrough from both).
    """
    v = params(GRASP_SUM, given)
    return build_block(
        GRASP_SUM, name=name, dt=dt, p=GRASP_SUM.pack(f_min=v["f_min"]), x0=[], output=_grasp_sum_output, step=None,
        feedthrough={"f_ref": ("f_ns", "f_nd")}, param_values=v,
    )


GRASP_SUM = declare(
    "grasp_sum",
    factory=grasp_sum,
    summary="grasp force reference f_ref = max(f_ns + f_nd, f_min), eq. (34)",
    inputs=(
        Signal("f_ns", "N", "static contribution (PI on S, or the pivoting filter)"),
        Signal("f_nd", "N", "dynamic contribution |C_d ω̂|"),
    ),
    outputs=(Signal("f_ref", "N", "grasp force reference for the gripper"),),
    states=(),
    params=(
        Param("f_min", 0.03, "N", "minimum grasp force (authors' ROS code floor)", low=0.0),
    ),
    layout=("f_min",),
    default_dt=_DT,
    feedthrough=("f_ref",),
)

# ---------------------------------------------------------------------------
# mode_switch
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _mode_switch_output(t, x, u, p, y):
    # u = [mode, f_pi, f_pivot, f_cd]; y = [f_ns, f_nd]
    if is_pivoting(u[0]):
        y[0] = u[2]
        y[1] = 0.0  # dynamic contribution off while pivoting (paper §5)
    else:
        y[0] = u[1]
        y[1] = abs_value(u[3])


def mode_switch(*, name: str | None = None, dt: float = _DT, **given: Any) -> SlipBlock:
    """The switches of Figure 6b between slipping avoidance and pivoting.

    ``mode = 0`` (slipping avoidance): ``f_ns = f_pi``, ``f_nd = |f_cd|`` (35).
    ``mode = 1`` (pivoting): ``f_ns = f_pivot``, ``f_nd = 0`` (paper §5: the
    dynamic contribution is deactivated, the static law becomes the pivoting
    filter). ``mode >= 0.5`` counts as pivoting.

    Feed ``f_ns`` back to the ``f_track`` inputs of ``pi_s`` and ``pivot_filter``
    so the inactive law follows the applied force (bumpless transfer).

    Parameters
    ----------
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (500 Hz); 0 = continuous.

    Returns
    -------
    SlipBlock
        Inputs ``mode`` (1), ``f_pi`` (N), ``f_pivot`` (N), ``f_cd`` (N, signed C_d
        ω̂); outputs ``f_ns`` (N; feedthrough from mode, f_pi, f_pivot) and
        ``f_nd`` (N, >= 0; feedthrough from mode, f_cd).
    """
    v = params(MODE_SWITCH, given)
    return build_block(
        MODE_SWITCH, name=name, dt=dt, p=MODE_SWITCH.pack(unused=0.0), x0=[], output=_mode_switch_output, step=None,
        feedthrough={"f_ns": ("mode", "f_pi", "f_pivot"), "f_nd": ("mode", "f_cd")},
        param_values=v,
    )


MODE_SWITCH = declare(
    "mode_switch",
    factory=mode_switch,
    summary="Figure 6b switches: avoidance (f_ns = f_pi, f_nd = |f_cd|) / pivoting (f_ns = f_pivot, f_nd = 0)",
    inputs=(
        Signal("mode", "1", "0 = slipping avoidance, 1 = pivoting"),
        Signal("f_pi", "N", "PI on S output (avoidance law)"),
        Signal("f_pivot", "N", "pivoting filter output"),
        Signal("f_cd", "N", "C_d ω̂ (signed; |·| applied here, eq. (35))"),
    ),
    outputs=(
        Signal("f_ns", "N", "static contribution"),
        Signal("f_nd", "N", "dynamic contribution, >= 0"),
    ),
    states=(),
    params=(),
    layout=("unused",),
    default_dt=_DT,
    feedthrough=("f_ns", "f_nd"),
    roles={roles.KINK: True},
)
