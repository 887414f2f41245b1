"""WSG50 parallel gripper as the authors drove it (paper §6, DESIGN §4.7).

The WSG50 is speed-commanded at 50 Hz. Its finger pads are soft: the pad force
grows with the square of the compression x (m), ``f = k2 x²`` for x > 0 (0 when the
finger is off the object). The authors closed a force loop on it by commanding a
finger speed proportional to the compression error,

    v_cmd = k_f (√(f_ref/k2) − √(f_meas/k2)),    |v_cmd| <= v_max,

which, since √(f/k2) = x, is a proportional loop on the compression: with a
perfect force measurement ``dx/dt = k_f (x_ref − x)``, a first-order response of
time constant 1/k_f. Sign convention here: a positive speed closes the fingers
(raises the force); the WSG50 driver's sign is the opposite (DESIGN §4.7 writes
v = −k(…)).

``gripper_controller`` (50 Hz)
    inputs ``f_ref`` (N), ``f_meas`` (N) -> output ``v_cmd`` (m/s); no state.
``finger`` (continuous)
    input ``v_cmd`` (m/s) -> output ``f_n`` (N); state ``x`` (m, pad compression)
    and, with an actuator lag ``tau_a > 0``, ``v`` (m/s, finger speed).

Force-reference low-pass: DESIGN §4.7 says the authors low-passed the force
reference at 50 Hz. A 50 Hz filter cannot run inside a 50 Hz block (its pole
would be e^{−2π·50·0.02} ≈ 0.002: no filtering, and it would come after the
aliasing), so it is not part of ``gripper_controller``: place a first-order lag of
τ = 1/(2π·50 Hz) = 3.18 ms at 500 Hz between ``grasp_sum.f_ref`` and
``gripper_controller.f_ref`` (the ``lag`` block of :mod:`blocks.sources`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import GRIPPER_DT

if TYPE_CHECKING:  # python-control is imported only where a SlipBlock is made
    from slipsim.blocks.iosystem import SlipBlock

__all__ = ["gripper_controller", "finger", "pad_force", "pad_compression", "GRIPPER_CONTROLLER", "FINGER"]

K2 = 4.8445e6  # N/m^2, pad stiffness of the authors' WSG50 driver (DESIGN §4.7)
V_MAX = 0.42  # m/s, WSG50 finger speed limit (DESIGN §4.7)
F_MAX = 80.0  # N, WSG50 rated maximum grip force


@njit(cache=True, error_model="numpy")
def pad_force(x, k2):
    """Pad force f = k2 x² for compression x > 0, 0 otherwise (N)."""
    return k2 * x * x if x > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def pad_compression(f, k2):
    """Compression x = √(f/k2) giving pad force f (m); 0 for f <= 0."""
    return math.sqrt(f / k2) if f > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


# ---------------------------------------------------------------------------
# gripper_controller
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _controller_output(t, x, u, p, y):
    k_f, k2, v_max = p[0], p[1], p[2]
    v = k_f * (pad_compression(u[0], k2) - pad_compression(u[1], k2))
    y[0] = _clip(v, -v_max, v_max)


def gripper_controller(*, name: str | None = None, dt: float = GRIPPER_DT, **given: Any) -> SlipBlock:
    """Force loop of the WSG50: ``v_cmd = k_f (√(f_ref/k2) − √(f_meas/k2))``, clipped to ±v_max.

    Negative inputs are read as 0 N (a noisy force reading can dip below 0).

    Parameters
    ----------
    k_f : float
        Loop gain (1/s), > 0: with an ideal finger and measurement the compression
        follows its reference with time constant 1/k_f. The authors used 5 to 20
        1/s (DESIGN §4.7); default 10 1/s: 0.1 s, and at 50 Hz the sampled loop's
        pole 1 − k_f dt = 0.8 stays real (no force overshoot) even with one extra
        sample of measurement delay (poles 0.72 and 0.28), which 20 1/s would not
        (complex, |z| = 0.63) — overshoot of the grasp force is what crushes an
        empty can. For dt > 0, k_f dt must be < 2 (else the sampled loop diverges).
    k2 : float
        Pad stiffness (N/m²), > 0: f = k2 x². Default 4.8445e6 (authors' driver).
    v_max : float
        Finger speed limit (m/s), > 0. Default 0.42 (WSG50).
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.02 (the 50 Hz WSG50 command rate, paper §6);
        0 = continuous.

    Returns
    -------
    SlipBlock
        Inputs ``f_ref`` (N), ``f_meas`` (N); output ``v_cmd`` (m/s, positive
        closes; feedthrough from both); no state.

    Notes
    -----
    √ has an infinite slope at 0: linearise about a force > 0.
    """
    v = params(GRIPPER_CONTROLLER, given)
    dt = check_dt(dt, GRIPPER_CONTROLLER)
    if dt > 0 and v["k_f"] * dt >= 2.0:
        raise param_error(
            GRIPPER_CONTROLLER, "k_f",
            f"= {v['k_f']:g} 1/s with dt = {dt:g} s gives k_f*dt = {v['k_f'] * dt:g} >= 2: the sampled force loop diverges",
        )
    return build_block(
        GRIPPER_CONTROLLER, name=name, dt=dt, p=GRIPPER_CONTROLLER.pack(k_f=v["k_f"], k2=v["k2"], v_max=v["v_max"]), x0=[],
        output=_controller_output, step=None, feedthrough={"v_cmd": ("f_ref", "f_meas")},
        param_values=v,
    )


GRIPPER_CONTROLLER = declare(
    "gripper_controller",
    factory=gripper_controller,
    summary="WSG50 force loop v_cmd = k_f (sqrt(f_ref/k2) - sqrt(f_meas/k2)), speed-limited, 50 Hz",
    inputs=(
        Signal("f_ref", "N", "grasp force reference"),
        Signal("f_meas", "N", "measured grasp force"),
    ),
    outputs=(Signal("v_cmd", "m/s", "finger speed command, positive closes"),),
    states=(),
    params=(
        Param("k_f", 10.0, "1/s", "force-loop gain (authors: 5 to 20)", low=0.0, low_open=True),
        Param("k2", K2, "N/m^2", "pad stiffness, f = k2 x^2", low=0.0, low_open=True),
        Param("v_max", V_MAX, "m/s", "finger speed limit (WSG50)", low=0.0, low_open=True),
    ),
    layout=("k_f", "k2", "v_max"),
    default_dt=GRIPPER_DT,
    feedthrough=("v_cmd",),
    roles={roles.OPENING: {"f_ref": "f_ref"}, roles.GRIPPER_RATE: {"gain": "k_f"}},
)

# ---------------------------------------------------------------------------
# finger; x = [x] or [x, v]
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _finger_output(t, x, u, p, y):
    k2, f_max = p[1], p[3]
    x_max = math.sqrt(f_max / k2)
    y[0] = pad_force(x[0] if x[0] < x_max else x_max, k2)


@njit(cache=True, error_model="numpy")
def _finger_step(t, x, u, p, out):
    dt, k2, v_max, f_max, tau_a = p[0], p[1], p[2], p[3], p[4]
    x_max = math.sqrt(f_max / k2)
    vc = _clip(u[0], -v_max, v_max)
    if dt == 0.0:
        speed = x[1] if tau_a > 0.0 else vc
        if x[0] >= x_max and speed > 0.0:
            speed = 0.0  # the motor stalls at the force limit
        out[0] = speed
        if tau_a > 0.0:
            out[1] = (vc - x[1]) / tau_a
    else:
        # exact over the step with v_cmd held (ZOH)
        if tau_a > 0.0:
            a = math.exp(-dt / tau_a)
            xn = x[0] + dt * vc + (x[1] - vc) * tau_a * (1.0 - a)
            out[1] = vc + (x[1] - vc) * a
        else:
            xn = x[0] + dt * vc
        if xn > x[0] and xn > x_max:
            xn = x[0] if x[0] > x_max else x_max
        out[0] = xn


def finger(*, name: str | None = None, dt: float = 0.0, **given: Any) -> SlipBlock:
    """Speed-commanded WSG50 finger with a quadratic pad: ``f_n = k2 x²`` (x > 0).

    ``dx/dt = clip(v_cmd, ±v_max)``, or with an actuator lag ``tau_a > 0``
    ``dx/dt = v``, ``τ_a dv/dt = clip(v_cmd, ±v_max) − v``. At the force limit
    (x = √(f_max/k2)) the finger stalls: it can open but not close further, and
    the force never exceeds f_max. x < 0 is a gap (finger off the object, f_n = 0).

    Parameters
    ----------
    k2 : float
        Pad stiffness (N/m²), > 0. Default 4.8445e6 (DESIGN §4.7).
    v_max : float
        Finger speed limit (m/s), > 0. Default 0.42 (WSG50).
    f_max : float
        Force limit (N), > 0. Default 80 N (WSG50 rated maximum grip force).
    tau_a : float
        Actuator lag (s), >= 0. Default 0: the WSG50's internal speed loop is taken
        as much faster than its 50 Hz command (not identified in the paper).
    f0 : float
        Initial pad force (N), in [0, f_max]; x(0) = √(f0/k2). Default 0.03 N, the
        minimum grasp force of ``grasp_sum``, so a diagram starts at rest.
    name : str, optional
        Block name.
    dt : float
        0 (default) = continuous. dt > 0 gives the exact discretisation for a
        command held over the step (ZOH).

    Returns
    -------
    SlipBlock
        Input ``v_cmd`` (m/s); output ``f_n`` (N, in [0, f_max], no feedthrough);
        state ``x`` (m) and, when ``tau_a > 0``, ``v`` (m/s).
    """
    v = params(FINGER, given)
    dt = check_dt(dt, FINGER)
    if v["f0"] > v["f_max"]:
        raise param_error(FINGER, "f0", f"= {v['f0']:g} N exceeds 'f_max' = {v['f_max']:g} N")
    x0 = math.sqrt(v["f0"] / v["k2"])
    lag = v["tau_a"] > 0.0
    p = FINGER.pack(dt=dt, k2=v["k2"], v_max=v["v_max"], f_max=v["f_max"], tau_a=v["tau_a"])
    return build_block(
        FINGER, name=name, dt=dt, p=p, x0=[x0, 0.0] if lag else [x0],
        output=_finger_output, step=_finger_step, feedthrough=None, param_values=v,
        states=["x", "v"] if lag else ["x"],
    )


FINGER = declare(
    "finger",
    factory=finger,
    summary="speed-commanded WSG50 finger, pad force f_n = k2 x^2, speed and force limits",
    inputs=(Signal("v_cmd", "m/s", "finger speed command, positive closes"),),
    outputs=(Signal("f_n", "N", "pad (grasp) force, >= 0"),),
    states=(
        Signal("x", "m", "pad compression (negative = gap)"),
        Signal("v", "m/s", "finger speed (only with tau_a > 0)"),
    ),
    params=(
        Param("k2", K2, "N/m^2", "pad stiffness, f = k2 x^2", low=0.0, low_open=True),
        Param("v_max", V_MAX, "m/s", "finger speed limit (WSG50)", low=0.0, low_open=True),
        Param("f_max", F_MAX, "N", "force limit (WSG50 max grip force)", low=0.0, low_open=True),
        Param("tau_a", 0.0, "s", "actuator lag (0 = none)", low=0.0),
        Param("f0", 0.03, "N", "initial pad force", low=0.0),
    ),
    layout=("dt", "k2", "v_max", "f_max", "tau_a"),
    default_dt=0.0,
    feedthrough=(),
    roles={roles.HOLD_FORCE: "f_n", roles.GRASP_FORCE: "f_n", roles.INIT_FROM_OUTPUT: {"f_n": "f0"}},
)
