"""PI regulator of the slippage indicator S: the static grasp-force contribution (paper §5).

``pi_s`` regulates S (37) to the reference S̄_a < 1 in slipping-avoidance mode::

    e     = S − S̄_a                      (S above its reference must raise the force)
    v     = k_p e + x_i                   (unsaturated PI output, N)
    f_pi  = clip(v, 0, f_max)             (a grasp force is never negative)

The integrator ``x_i`` (N) evolves in two regimes, selected by the ``mode`` input:

* slipping avoidance (``mode`` < 0.5): integral action with **back-calculation
  anti-windup** (Åström & Hägglund, *Advanced PID Control*, 2006, §3.5)::

      dx_i/dt = k_i e + (clip(v, 0, f_max) − v) / t_aw

  While the output is clamped the second term pulls ``x_i`` back; in steady
  saturation ``x_i = clamp + (k_i t_aw − k_p) e``, which with the default
  ``t_aw = k_p/k_i`` (the integral time) is exactly the clamp value (0 or f_max),
  so the PI leaves saturation as soon as the error changes sign.

* pivoting (``mode`` >= 0.5): integral action off; the integrator tracks the
  applied static force ``f_track`` (the ``f_ns`` of ``mode_switch``)::

      dx_i/dt = (f_track − k_p e − x_i) / t_track

  so that ``v`` follows ``f_track`` and, when avoidance resumes, ``f_pi`` continues
  from the force the pivoting filter was applying (bumpless transfer).

Share rule (``f_nd_input: true``; a documented deviation, off by default). The
grasp force is f_n = f_ns + f_nd (34), and S (37) is read at the whole f_n. After
a slip burst the dynamic part f_nd = |C_d ω̂| (35)–(36) lifts f_n well above the
hold and decays with the pole p_cd (1/7 s); S is then far below S̄_a, and the
paper's integrator unwinds at up to k_i S̄_a = 8 N/s for force it did not add,
while it can rise at only k_i (1 − S̄_a) = 2 N/s. With a heavy load this is a
stick-slip limit cycle: f_n sweeps between the slip point and the C_d peak for
good, with f_pi near 0 (exp. 2 loop, 1.39 kg bottle held near translation:
7.3–15.1 N from 8 s to 40 s, f_pi 0.3 N, for a hold of 9.57 N; 10 of 240 generated
loads, all 0.7–1.4 kg). With the option the block reads f_nd (input ``f_nd``,
N, the ``mode_switch``'s output; state update only) and a negative error
unwinds only the static part's share of the excess::

    dx_i/dt = k_i e · f_pi/(f_pi + |f_nd|) + (clip(v, 0, f_max) − v)/t_aw,   e < 0

(e >= 0, or f_nd = 0: the paper's law). The steady state is the paper's
(f_nd → 0 at rest, so S = S̄_a at the same force); the same bottle settles at
9.5 N by 16 s. The cost: while f_nd > 0 the PI unwinds more slowly, so after a
push the force returns to the hold more slowly (with sensor noise f_nd is
noise-rectified, |C_d ω̂| > 0, and the hold sits slightly higher; measured in the
closed-loop property test).

Discrete form (dt > 0), at each sample: avoidance by forward Euler (the usual
discrete PI, ``x⁺ = x + dt·dx_i/dt``); tracking by the exact solution over the step
with the inputs held, ``x⁺ = x* + (x − x*) e^{−dt/t_track}``, ``x* = f_track − k_p e``
(``t_track = 0``: ``x⁺ = x*``, deadbeat).

``f_track`` is read only by the state update, so ``f_pi`` has direct feedthrough
from ``S`` only (not from ``f_track``: no algebraic loop through the switch).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT
from slipsim.blocks.paper.static import is_pivoting

if TYPE_CHECKING:  # python-control is imported only where a SlipBlock is made
    from slipsim.blocks.iosystem import SlipBlock

__all__ = ["pi_s", "PI_S"]

# p = [dt, k_p, k_i, S_a, f_max, t_aw, t_track]


@njit(cache=True, error_model="numpy")
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True, error_model="numpy")
def _pi_output(t, x, u, p, y):
    # u = [S, mode, f_track]
    v = p[1] * (u[0] - p[3]) + x[0]
    y[0] = _clip(v, 0.0, p[4])


@njit(cache=True, error_model="numpy")
def _pi_step(t, x, u, p, out):
    dt, k_p, k_i, s_a, f_max, t_aw, t_track = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    e = u[0] - s_a
    if is_pivoting(u[1]):
        target = u[2] - k_p * e  # integrator value that makes v = f_track
        if dt == 0.0:
            out[0] = (target - x[0]) / t_track
        elif t_track == 0.0:
            out[0] = target
        else:
            out[0] = target + (x[0] - target) * math.exp(-dt / t_track)
    else:
        v = k_p * e + x[0]
        f_pi = _clip(v, 0.0, f_max)
        ki_e = k_i * e
        if e < 0.0 and u.size > 3:
            # share rule (module docstring): unwind only the static part's share of the
            # force excess; the dynamic part f_nd carries the rest and decays by itself
            f_nd = abs(u[3])
            tot = f_pi + f_nd
            ki_e = ki_e * (f_pi / tot) if tot > 0.0 else ki_e
        rate = ki_e + (f_pi - v) / t_aw
        if dt == 0.0:
            out[0] = rate
        else:
            out[0] = x[0] + dt * rate


def pi_s(*, name: str | None = None, dt: float = TACTILE_DT, **given: Any) -> SlipBlock:
    """PI on the slippage indicator S with anti-windup and bumpless transfer (paper §5).

    See the module docstring for the equations.

    Parameters
    ----------
    k_p : float
        Proportional gain (N per unit of S), >= 0. Paper: 4.
    k_i : float
        Integral gain (N/s per unit of S), >= 0. Paper: 10.
    S_a : float
        Reference S̄_a of the indicator in slipping avoidance, in (0, 1). Paper: 0.8
        (lower = larger grasp force, more robust).
    f_max : float
        Upper clamp of f_pi (N), > 0. Default 80 N, the WSG50's rated maximum grip
        force (no point asking the gripper for more).
    f_init : float
        Initial integrator value x_i(0) (N), in [0, f_max]. Default 0.
    t_aw : float
        Back-calculation (anti-windup) time constant (s), > 0. Default 0.4 s = k_p/k_i
        for the paper's gains (Åström–Hägglund's rule T_t ≈ T_i for a PI), which
        parks the integrator exactly at the clamp. For dt > 0 it must be >= dt.
    f_nd_input : bool
        Add the input ``f_nd`` (N) and the share rule (module docstring). Default
        False: the paper's PI.
    t_track : float
        Time constant (s) with which the integrator follows f_track while pivoting,
        >= 0. Default 0.002 s (one 500 Hz sample): close to deadbeat in the
        discrete form (lag to a force falling with τ_p = 0.5 s: 0.4 % of the force)
        and not stiff for the continuous form. 0 (deadbeat) only for dt > 0.
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (500 Hz, the tactile rate); 0 = continuous.

    Returns
    -------
    SlipBlock
        Inputs ``S`` (1), ``mode`` (1; 0 avoidance, 1 pivoting), ``f_track`` (N)
        (and ``f_nd`` (N) with ``f_nd_input``); output ``f_pi`` (N, in [0, f_max], feedthrough from S); state ``x_i`` (N).

    Raises
    ------
    ValueError
        A parameter outside its range, ``f_init > f_max``, ``t_aw < dt``, or
        ``t_track = 0`` with dt = 0.
    """
    v = params(PI_S, given)
    dt = check_dt(dt, PI_S)
    if v["f_init"] > v["f_max"]:
        raise param_error(PI_S, "f_init", f"= {v['f_init']:g} N exceeds 'f_max' = {v['f_max']:g} N")
    if dt > 0 and v["t_aw"] < dt:
        raise param_error(
            PI_S, "t_aw", f"= {v['t_aw']:g} s is shorter than dt = {dt:g} s (the discrete back-calculation would overshoot)"
        )
    if dt == 0 and v["t_track"] == 0:
        raise param_error(PI_S, "t_track", "must be > 0 for the continuous form (dt = 0)")
    p = PI_S.pack(dt=dt, **{k: v[k] for k in ("k_p", "k_i", "S_a", "f_max", "t_aw", "t_track")})
    extra = {"inputs": ["S", "mode", "f_track", "f_nd"]} if v["f_nd_input"] else {}
    return build_block(
        PI_S, name=name, dt=dt, p=p, x0=[v["f_init"]], output=_pi_output, step=_pi_step,
        feedthrough={"f_pi": ("S",)}, param_values=v, **extra,
    )


PI_S = declare(
    "pi_s",
    factory=pi_s,
    summary="PI on the slippage indicator S (reference S_a), anti-windup, bumpless transfer",
    inputs=(
        Signal("S", "1", "slippage indicator, eq. (37)"),
        Signal("mode", "1", "0 = slipping avoidance, 1 = pivoting (integrator tracks f_track)"),
        Signal("f_track", "N", "static force actually applied (mode_switch.f_ns); state update only"),
    ),
    outputs=(Signal("f_pi", "N", "static grasp-force contribution, in [0, f_max]"),),
    states=(Signal("x_i", "N", "integrator", init="f_init"),),
    params=(
        Param("k_p", 4.0, "N", "proportional gain (N per unit S), paper §5", low=0.0),
        Param("k_i", 10.0, "N/s", "integral gain (N/s per unit S), paper §5", low=0.0),
        Param("S_a", 0.8, "1", "reference of S in slipping avoidance, paper §5",
              low=0.0, high=1.0, low_open=True, high_open=True),
        Param("f_max", 80.0, "N", "upper clamp (WSG50 max grip force)", low=0.0, low_open=True),
        Param("f_init", 0.0, "N", "initial integrator value", low=0.0),
        Param("t_aw", 0.4, "s", "back-calculation anti-windup time constant (= k_p/k_i)", low=0.0, low_open=True),
        Param("t_track", 0.002, "s", "tracking time constant while pivoting (0 = deadbeat, dt > 0 only)", low=0.0),
        Param("f_nd_input", False, "bool",
              "add an input 'f_nd' (the dynamic part, N): S below S_a unwinds only the static share f_pi/(f_pi + f_nd)",
              kind="bool"),
    ),
    layout=("dt", "k_p", "k_i", "S_a", "f_max", "t_aw", "t_track"),
    default_dt=TACTILE_DT,
    feedthrough=("f_pi",),
    roles={
        roles.OPENING: {"S": "S"},
        roles.SLIP_REGULATOR: {"reference": "S_a", "gains": ("k_p", "k_i")},
        roles.HOLD_FORCE: "f_pi",
    },
)
