"""Object / gravity load on one finger (block type ``load``).

The grasped object hangs between two fingers. Its weight (plus the inertial load
of the robot's vertical acceleration) pulls tangentially on the contact, and its
centre of gravity, at distance ``l_cog`` from the grasp axis, makes a gravitational
torque about the contact normal. When the object rotates in the fingers (pivoting,
the slider's ``theta``) it swings as a pendulum toward the vertical::

    φ       = φ0 − θ                                   (CoG lever angle from the
                                                        downward vertical)
    w(t)    = weight transfer from the table (1 when hanging, see below)
    f_ext   = w · share · m · (g + a_lift)                + Σ pulse forces
    tau_ext = w · share · m · (g + a_lift) · l_cog · sin φ + Σ pulse torques

``φ0 = π/2`` is a horizontal lever (largest torque); θ > 0 (the slider's positive
rotation, driven by a positive ``tau_ext``) brings the CoG toward the vertical and
the torque to zero: a pendulum. ``share`` is the fraction of the load carried by
this finger (two identical fingers: 0.5).

Support by the table. With ``supported_until_lift = true`` the desk carries the
object until ``t_lift`` and its weight moves onto the fingers over
``transfer_time`` with the minimum-jerk profile of :func:`blocks.lift.min_jerk`
(w goes 0 → 1 smoothly); give ``t_lift`` the lift's ``t_start`` (a YAML anchor) so
the load appears as the lift starts, as in the paper's experiments. With the
default ``false`` the object hangs from t = 0 (w = 1).

Disturbances. Each row ``[t0, duration, force, torque]`` of ``pulses`` adds a
half-sine pulse ``force · sin(π (t − t0)/duration)`` (and the same for the torque)
on ``t0 ≤ t ≤ t0 + duration``, like the operator's pushes in the paper's
experiments 1–2 (from t = 14 s and t = 17 s). Pulses are applied whether or not the
object is supported.

Signs: ``f_ext`` is along the contact y axis (positive = the weight's direction),
``tau_ext`` about the contact normal; the slider's friction wrench balances them
with the same sign.

Block ``load`` (continuous, static map, dt 0): inputs ``a_lift`` (m/s², the
gripper's upward acceleration) and ``theta`` (rad, object rotation relative to the
finger); outputs ``f_ext`` (N), ``tau_ext`` (N·m), ``phi`` (rad). Every output has
direct feedthrough (``phi`` reads only ``theta``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.paper.lift import min_jerk

__all__ = ["LOAD", "load"]

# p: LOAD.layout; the pulses tail holds (t0, duration, force, torque) * npulses
_NFIX = 9


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, y):
    a_lift, theta = u[0], u[1]
    m, l_cog, phi0, share, grav = p[0], p[1], p[2], p[3], p[4]
    w = 1.0
    if p[5] != 0.0:
        if p[7] > 0.0:
            w = min_jerk((t - p[6]) / p[7])[0]
        else:
            w = 1.0 if t >= p[6] else 0.0
    phi = phi0 - theta
    weight = w * share * m * (grav + a_lift)
    f = weight
    tq = weight * l_cog * math.sin(phi)
    n = int(p[8])
    for i in range(n):
        k = _NFIX + 4 * i
        t0, d = p[k], p[k + 1]
        if t0 <= t <= t0 + d:
            s = math.sin(math.pi * (t - t0) / d)
            f += p[k + 2] * s
            tq += p[k + 3] * s
    y[0] = f
    y[1] = tq
    y[2] = phi


def load(*, name=None, dt=None, **given):
    """Gravity / inertial load of the grasped object on one finger (block ``load``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = the default 0 (continuous static map).
    mass : float
        Object mass m (kg), > 0; default 0.35 (M_o of the authors' ROS code).
    l_cog : float
        Distance of the CoG from the grasp axis (m), >= 0; default 0 (grasped at the
        CoG: no torque).
    phi0 : float
        Initial lever angle from the downward vertical (rad), default π/2.
    share : float
        Fraction of the load on this finger, in (0, 1]; default 0.5 (two fingers).
    gravity : float
        Gravitational acceleration (m/s²), default 9.81.
    supported_until_lift : bool
        The desk carries the object until ``t_lift`` (default false: hanging).
    t_lift : float
        Time the weight starts to move onto the fingers (s), default 1.0.
    transfer_time : float
        Duration of the weight transfer (s), >= 0, default 0.1 (0 = a step).
    pulses : table
        Disturbance rows ``[t0, duration, force, torque]`` (s, s, N, N·m), half-sine.

    Returns
    -------
    SlipBlock
        Inputs ``a_lift``, ``theta``; outputs ``f_ext``, ``tau_ext``, ``phi``.

    Raises
    ------
    ValueError
        A parameter out of range (named), or a pulse row with duration <= 0 or
        t0 < 0.
    """
    v = params(LOAD, given)
    dt = check_dt(LOAD.default_dt if dt is None else dt, LOAD)
    pulses = np.asarray(v["pulses"], dtype=float).reshape(-1, 4)
    for i, (t0, d, _f, _tq) in enumerate(pulses):
        if d <= 0.0:
            raise param_error(LOAD, "pulses", f"row {i}: duration must be > 0, got {d!r}")
        if t0 < 0.0:
            raise param_error(LOAD, "pulses", f"row {i}: t0 must be >= 0, got {t0!r}")
    p = LOAD.pack(
        mass=v["mass"], l_cog=v["l_cog"], phi0=v["phi0"], share=v["share"], gravity=v["gravity"],
        supported=1.0 if v["supported_until_lift"] else 0.0, t_lift=v["t_lift"],
        transfer_time=v["transfer_time"], npulses=float(len(pulses)), pulses=pulses.reshape(-1),
    )
    return build_block(
        LOAD, name=name, dt=dt, p=p, x0=[], output=_output, step=None,
        feedthrough={"f_ext": ("a_lift", "theta"), "tau_ext": ("a_lift", "theta"), "phi": ("theta",)},
        param_values=v,
    )


LOAD = declare(
    "load",
    factory=load,
    summary="object weight + inertial load and CoG torque on one finger, pendulum, disturbance pulses",
    inputs=(
        Signal("a_lift", "m/s^2", "gripper upward acceleration (from lift.a)"),
        Signal("theta", "rad", "object rotation relative to the finger (from slider.theta)"),
    ),
    outputs=(
        Signal("f_ext", "N", "tangential load on this finger (contact y axis)"),
        Signal("tau_ext", "N*m", "load torque about the contact normal"),
        Signal("phi", "rad", "CoG lever angle from the downward vertical, phi0 - theta"),
    ),
    states=(),
    params=(
        Param("mass", 0.35, "kg", "object mass (M_o of the authors' ROS code)", low=0.0, low_open=True),
        Param("l_cog", 0.0, "m", "distance of the CoG from the grasp axis", low=0.0),
        Param("phi0", math.pi / 2, "rad", "initial CoG lever angle from the downward vertical (pi/2 = horizontal)",
              low=-math.pi, high=math.pi),
        Param("share", 0.5, "1", "fraction of the load carried by this finger", low=0.0, high=1.0, low_open=True),
        Param("gravity", 9.81, "m/s^2", "gravitational acceleration", low=0.0),
        Param("supported_until_lift", False, "bool", "the desk carries the object until t_lift", kind="bool"),
        Param("t_lift", 1.0, "s", "start of the weight transfer to the fingers (= lift.t_start)", low=0.0),
        Param("transfer_time", 0.1, "s", "duration of the minimum-jerk weight transfer (0 = step)", low=0.0),
        Param("pulses", [], "s, s, N, N*m", "disturbance half-sine pulses", kind="table",
              columns=("t0", "duration", "force", "torque")),
    ),
    layout=("mass", "l_cog", "phi0", "share", "gravity", "supported", "t_lift", "transfer_time", "npulses",
            ("pulses", "*")),
    default_dt=0.0,
    roles={
        roles.LOAD: {"mass": "mass", "lever": "l_cog", "f_t": "f_ext", "tau": "tau_ext"},
        roles.AT_HOLD: {"supported_until_lift": False, "pulses": []},
    },
    feedthrough=("f_ext", "tau_ext", "phi"),
)
