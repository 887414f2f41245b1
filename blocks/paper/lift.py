"""Robot lift trajectory: the gripper's vertical motion (block type ``lift``).

The paper's robot (LBR iiwa, commanded through FRI at 1 kHz, §6) lifts the grasped
object off the desk. The exact trajectory is not given; we use the minimum-jerk
profile (Flash & Hogan 1985), the usual smooth point-to-point motion: position,
velocity and acceleration are continuous and velocity and acceleration are zero at
both ends, so the load on the fingers appears without a jump::

    s(τ) = 10 τ³ − 15 τ⁴ + 6 τ⁵,   τ = (t − t_start) / duration ∈ [0, 1]
    z = height · s,  v = height/duration · s',  a = height/duration² · s''

Peak acceleration ``|a|max = 10/√3 · height/duration² ≈ 5.7735 · H/T²`` at
τ = (3 ∓ √3)/6.

Block ``lift`` (default dt 0.001 s, the iiwa's 1 kHz): no inputs; outputs
``z`` (m), ``v`` (m/s), ``a`` (m/s²); no states. With dt = 0 it is a continuous
(static-in-time) source with the same outputs.
"""

from __future__ import annotations

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import ROBOT_DT

__all__ = ["LIFT", "lift", "min_jerk"]


@njit(cache=True, error_model="numpy")
def min_jerk(tau):
    """Minimum-jerk unit step and its first two derivatives w.r.t. ``tau``.

    Returns ``(s, ds, dds)`` of s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, with τ clipped to [0, 1]
    (s = 0 before, 1 after, derivatives 0 outside).
    """
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    s = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau)
    dds = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau))
    return s, ds, dds


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, y):
    t0, h, T = p[0], p[1], p[2]
    s, ds, dds = min_jerk((t - t0) / T)
    y[0] = h * s
    y[1] = h / T * ds
    y[2] = h / (T * T) * dds


def lift(*, name=None, dt=None, **given):
    """Minimum-jerk lift of the gripper (block type ``lift``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float
        Sample time (s); None = the default 0.001 (the iiwa's 1 kHz FRI rate); 0 = continuous.
    t_start : float
        Start of the lift (s), default 1.0 (paper exp. 1).
    height : float
        Lift height H (m), default 0.1.
    duration : float
        Lift duration T (s), > 0, default 2.0.

    Returns
    -------
    SlipBlock
        Outputs ``z`` (m), ``v`` (m/s), ``a`` (m/s²); no inputs, no states.
    """
    v = params(LIFT, given)
    dt = check_dt(LIFT.default_dt if dt is None else dt, LIFT)
    return build_block(
        LIFT, name=name, dt=dt, p=LIFT.pack(t_start=v["t_start"], height=v["height"], duration=v["duration"]), x0=[],
        output=_output, step=None, feedthrough=None, param_values=v,
    )


LIFT = declare(
    "lift",
    factory=lift,
    summary="robot lift: minimum-jerk vertical motion of the gripper (iiwa, 1 kHz)",
    inputs=(),
    outputs=(
        Signal("z", "m", "gripper height above its start"),
        Signal("v", "m/s", "gripper vertical velocity (up > 0)"),
        Signal("a", "m/s^2", "gripper vertical acceleration (up > 0)"),
    ),
    states=(),
    params=(
        Param("t_start", 1.0, "s", "time the lift starts (paper exp. 1: t = 1 s)", low=0.0),
        Param("height", 0.1, "m", "lift height (not given in the paper; 10 cm)", low=0.0),
        Param("duration", 2.0, "s", "lift duration (not given in the paper)", low=0.0, low_open=True),
    ),
    layout=("t_start", "height", "duration"),
    default_dt=ROBOT_DT,
    roles={roles.DEFERRABLE: "t_start"},
)
