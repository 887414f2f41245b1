"""The sliding bench's load: one manoeuvre of the paper's data collection (block type ``bench_load``).

Section 4 (Figure 4) of the paper: a robot presses a slider against the
fingertip at a constant normal force ``f_n`` and loads it along a fixed direction
of the normalised limit-surface plane. The load is a scale ``a(t)`` (LS units: a =
1 at the direction's LS crossing for the reduced model's exponent) along the path

    f_ext(t)   = a(t) · f_dir
    tau_ext(t) = sign(a) |a(t)|^(γ+1) · tau_dir + tau_pre · w_pre(t)

with ``f_dir = sign_f cos α f_tmax(f_n)`` and ``tau_dir = sign_τ sin α τ_max(f_n)``
(N, N·m; :func:`slipsim.blocks.paper.contact.nb_ftmax`, ``nb_taumax``), worked out
by the bench design (:mod:`slipsim.analysis.paper.campaign`). A pure twist (α = 90°)
is ``f_dir = 0``; a near-translation a small ``tau_dir``. The exponent γ+1 keeps
the torque on the LS path of (13)-(15) as the force scales.

Kinds (parameter ``kind``, an integer code so a batch can vary it):

* 0 ramp: rest ``T_REST0``, a linear rise to ``a_peak`` over ``t_ramp``, a
  minimum-jerk release to ``A_RESIDUAL`` over ``T_RELEASE``, rest.
* 1 reversal: ``a_peak sin(4π s / t_ramp)`` (two periods), release from 0.
* 2 breakaway: a 0.3 s ramp to ``BREAKAWAY_PRELOAD a_break``, a ``T_STEP``
  minimum-jerk step to ``a_peak`` (just past breakaway), hold, release.
* 3 vibration: inside the LS, mean ``VIB_MEAN a_break`` and amplitude
  ``VIB_AMPLITUDE a_break`` at ``freq_hz``, faded in and out over 0.1 s.

The pre-twist ``tau_pre`` (N·m) fades in over ``T_PRE`` before the load phase and
out early in it (from 20 % to 30 % of ``min(t_ramp, 0.5)``): the CoR then starts
at the centre and moves out on the side of the load's torque.

Block ``bench_load`` (continuous static map, dt 0, no inputs): outputs ``f_ext``
(N), ``tau_ext`` (N·m), ``f_n`` (N, constant). Wire ``f_ext``, ``tau_ext``,
``f_n`` to the slider and ``f_n`` to the sensor (``diagrams/paper/bench.yaml``).
"""

from __future__ import annotations

import math

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks.declare import declare
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS
from slipsim.blocks.paper.lift import min_jerk

__all__ = ["BENCH_LOAD", "bench_load", "KINDS", "load_scale", "pretwist", "bench_wrench", "manoeuvre_duration"]

#: Manoeuvre kinds and their codes (parameter ``kind``).
KINDS = {"ramp": 0, "reversal": 1, "breakaway": 2, "vibration": 3}
_RAMP, _REVERSAL, _BREAKAWAY, _VIBRATION = 0, 1, 2, 3
VIB_MEAN = 0.5  # vibration: mean load and amplitude, fractions of the breakaway load
VIB_AMPLITUDE = 0.4

# Manoeuvre timing (s): rest, load phase (ramp / reversals / breakaway hold), release, rest.
T_REST0 = 0.1
T_RELEASE = 0.15
T_REST1 = 0.25
T_STEP = 0.02  # the breakaway step's rise time
T_BREAK_PRE = 0.3  # the breakaway pre-ramp
BREAKAWAY_PRELOAD = 0.9  # the breakaway step starts from this fraction of the breakaway load
# The release stops at this residual load (LS units of the path, well inside the LS),
# not at zero: a load that vanishes makes the plant's CoR jump to 0 (nb_cor's c_prev),
# g drops below sigma0|z| of the still-deflected bristles, and with sigma_z >> sigma1
# the plant (2) then has a spurious fast instability (ω grows at
# sigma_z (sigma0 |z|/g - 1)/J). The bench never returns to exactly zero load.
A_RESIDUAL = 0.05
T_PRE = 0.05  # pre-twist fade-in before the load phase


def manoeuvre_duration(t_ramp):
    """Length (s) of a manoeuvre whose load phase lasts ``t_ramp`` (s): rest, load, release, rest."""
    return T_REST0 + t_ramp + T_RELEASE + T_REST1


@njit(cache=True)
def _spow(a, g1):
    """sign(a) |a|^g1: the torque of a load scale a along the LS path (negative: reversed)."""
    return a ** g1 if a >= 0.0 else -((-a) ** g1)


@njit(cache=True)
def load_scale(t, kind, a_peak, a_break, t_ramp, freq):
    """Load scale at manoeuvre time t (s; LS units of the path; sign: direction reversed)."""
    if t <= T_REST0:
        return 0.0
    s = t - T_REST0
    if kind == _VIBRATION:
        # inside the LS: a mean load of half the breakaway load and an oscillation of 40 % of it
        # at freq (Hz), faded in and out over 0.1 s: presliding, where ω = ż carries σ0, σ_z
        if s <= t_ramp:
            fade = min_jerk(s / 0.1)[0] * (1.0 - min_jerk((s - t_ramp + 0.1) / 0.1)[0])
            return a_break * (VIB_MEAN * min_jerk(s / 0.1)[0] + VIB_AMPLITUDE * fade * math.sin(2.0 * math.pi * freq * s))
        return a_break * (VIB_MEAN + (A_RESIDUAL / max(a_break, 1e-300) - VIB_MEAN) * min_jerk((s - t_ramp) / T_RELEASE)[0])
    if kind == _REVERSAL:
        if s <= t_ramp:
            return a_peak * math.sin(4.0 * math.pi * s / t_ramp)  # two periods
        return A_RESIDUAL * min_jerk((s - t_ramp) / T_RELEASE)[0]
    if s <= t_ramp:
        if kind == _BREAKAWAY:
            a0 = BREAKAWAY_PRELOAD * a_break
            if s <= T_BREAK_PRE:
                return a0 * s / T_BREAK_PRE
            return a0 + (a_peak - a0) * min_jerk((s - T_BREAK_PRE) / T_STEP)[0]
        return a_peak * s / t_ramp
    return a_peak + (A_RESIDUAL - a_peak) * min_jerk((s - t_ramp) / T_RELEASE)[0]


@njit(cache=True)
def pretwist(t, t_ramp):
    """Weight (0..1) of the pre-twist torque: in over T_PRE before the load phase, out early in it."""
    if t < T_REST0 - T_PRE:
        return 0.0
    if t < T_REST0:
        return min_jerk((t - T_REST0 + T_PRE) / T_PRE)[0]
    t1 = T_REST0 + 0.2 * min(t_ramp, 0.5)
    return 1.0 - min_jerk((t - t1) / (0.1 * min(t_ramp, 0.5)))[0]


@njit(cache=True)
def bench_wrench(t, kind, a_peak, a_break, t_ramp, freq, fdir, tdir, g1, tpre, u):
    """Load wrench at manoeuvre time t into u[0] (f_ext, N), u[1] (tau_ext, N·m)."""
    a = load_scale(t, kind, a_peak, a_break, t_ramp, freq)
    u[0] = a * fdir
    u[1] = _spow(a, g1) * tdir + tpre * pretwist(t, t_ramp)


# p: BENCH_LOAD.layout
@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, y):
    bench_wrench(t, int(p[0]), p[5], p[6], p[7], p[8], p[2], p[3], p[4], p[9], y)
    y[2] = p[1]


def bench_load(*, name=None, dt=None, **given):
    """The bench's load for one sliding manoeuvre (block ``bench_load``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = the default 0 (continuous static map).
    kind : int
        Manoeuvre kind: 0 ramp, 1 reversal, 2 breakaway, 3 vibration (:data:`KINDS`).
    f_n : float
        Normal force pressing the slider (N), > 0.
    f_dir, tau_dir : float
        Force (N) and torque (N·m) of the path at load scale 1 (see the module).
    gamma : float
        The contact's LS exponent γ (the torque follows a^(γ+1)).
    a_peak, a_break : float
        Peak load scale and the breakaway load scale (LS units), >= 0.
    t_ramp : float
        Length of the load phase (s), > 0.
    freq_hz : float
        Vibration frequency (Hz), >= 0 (other kinds: unused).
    tau_pre : float
        Pre-twist torque (N·m).

    Returns
    -------
    SlipBlock
        No inputs; outputs ``f_ext``, ``tau_ext``, ``f_n``.
    """
    v = params(BENCH_LOAD, given)
    dt = check_dt(BENCH_LOAD.default_dt if dt is None else dt, BENCH_LOAD)
    p = BENCH_LOAD.pack(kind=float(v["kind"]), f_n=v["f_n"], f_dir=v["f_dir"], tau_dir=v["tau_dir"],
                        g1=v["gamma"] + 1.0, a_peak=v["a_peak"], a_break=v["a_break"], t_ramp=v["t_ramp"],
                        freq_hz=v["freq_hz"], tau_pre=v["tau_pre"])
    return build_block(BENCH_LOAD, name=name, dt=dt, p=p, x0=[], output=_output, step=None,
                       feedthrough={}, param_values=v)


_GAMMA = next(p for p in CONTACT_PARAMS if p.name == "gamma")

BENCH_LOAD = declare(
    "bench_load",
    factory=bench_load,
    summary="sliding-bench manoeuvre (paper §4): ramp, reversal, breakaway or vibration load at a constant f_n",
    inputs=(),
    outputs=(
        Signal("f_ext", "N", "tangential load on the slider"),
        Signal("tau_ext", "N*m", "load torque about the contact normal"),
        Signal("f_n", "N", "normal force (constant)"),
    ),
    states=(),
    params=(
        Param("kind", 0, "1", "manoeuvre: 0 ramp, 1 reversal, 2 breakaway, 3 vibration", low=0, high=3, kind="int"),
        Param("f_n", 2.0, "N", "normal force", low=0.0, low_open=True),
        Param("f_dir", 0.5, "N", "tangential force of the path at load scale 1"),
        Param("tau_dir", 0.001, "N*m", "torque of the path at load scale 1"),
        Param("gamma", _GAMMA.default, "1", "LS exponent gamma of the contact (torque ~ a^(gamma+1))",
              low=_GAMMA.low, high=_GAMMA.high, low_open=True),
        Param("a_peak", 1.2, "1", "peak load scale (LS units)", low=0.0),
        Param("a_break", 1.0, "1", "breakaway load scale (LS units)", low=0.0),
        Param("t_ramp", 0.7, "s", "length of the load phase", low=0.0, low_open=True),
        Param("freq_hz", 10.0, "Hz", "vibration frequency", low=0.0),
        Param("tau_pre", 0.0, "N*m", "pre-twist torque"),
    ),
    layout=("kind", "f_n", "f_dir", "tau_dir", "g1", "a_peak", "a_break", "t_ramp", "freq_hz", "tau_pre"),
    default_dt=0.0,
)
