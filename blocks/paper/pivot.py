"""Pivoting mode (paper §5): the pivoting filter and the avoidance/pivoting supervisor.

``pivot_filter``
    The static law that replaces the PI while pivoting. The paper asks for "a
    first-order filter with a time constant τ_p" driven by the error between S and
    a reference S̄_p > 1, such that once S has reached its maximum 1 "the constant
    error S̄_p − 1 will cause an exponential decrease in f_ns governed by τ_p".
    A force that decays exponentially under a *constant* error is a first-order
    filter in log f (the error sets the decay *rate*)::

        d(ln f)/dt = −(S̄_p − S̃) / ((S̄_p − 1) τ_p),   S̃ = clip(S, 0, 1)

    i.e. ``df/dt = −(S̄_p − S̃)/(S̄_p − 1) · f/τ_p``. At S = 1 this is exactly
    ``f = f_0 e^{−t/τ_p}``; while the grasp still holds (S < 1) the force falls
    faster, by the factor (S̄_p − S)/(S̄_p − 1) (3× at S = 0.8 with S̄_p = 1.1), down
    to where S = 1 as the paper describes. S is clipped at 1 (the LuGre bound
    under (37)) so an observer overshoot S > 1 cannot raise the force: the paper's
    force "has to be continuously decreased". The force stays positive (the law
    is multiplicative). Discrete form: the exact solution over a step with S held,
    ``f⁺ = f · exp(−dt (S̄_p − S̃)/((S̄_p − 1) τ_p))``.

    While not pivoting the state tracks ``f_track`` (the applied ``f_ns``), so
    pivoting starts from the force being applied (bumpless):
    ``df/dt = (f_track − f)/t_track``; discrete: exact over the step
    (``t_track = 0``: ``f⁺ = f_track``).

``supervisor``
    A discrete latch that produces ``mode`` (0 slipping avoidance, 1 pivoting):
    switches to pivoting at the first sample at or after ``t_pivot`` and back to
    avoidance when ``|c̃| > c_end`` (paper: c̃ > 1 marks the end of the pivoting,
    the object then tends to translate, Figure 7), but not before pivoting has run
    for ``t_min``. Pivoting happens once.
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

__all__ = ["pivot_filter", "supervisor", "PIVOT_FILTER", "SUPERVISOR"]

_DT = TACTILE_DT  # controller rate, 500 Hz (paper §6)

# ---------------------------------------------------------------------------
# pivot_filter, p = [dt, tau_p, S_p, t_track]
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _pivot_output(t, x, u, p, y):
    y[0] = x[0] if x[0] > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _pivot_step(t, x, u, p, out):
    # u = [S, mode, f_track]
    dt, tau_p, s_p, t_track = p[0], p[1], p[2], p[3]
    if is_pivoting(u[1]):
        s = u[0]
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        rate = (s_p - s) / ((s_p - 1.0) * tau_p)  # 1/s, >= 1/tau_p
        if dt == 0.0:
            out[0] = -rate * x[0]
        else:
            out[0] = x[0] * math.exp(-rate * dt)
    else:
        target = u[2] if u[2] > 0.0 else 0.0
        if dt == 0.0:
            out[0] = (target - x[0]) / t_track
        elif t_track == 0.0:
            out[0] = target
        else:
            out[0] = target + (x[0] - target) * math.exp(-dt / t_track)


def pivot_filter(*, name: str | None = None, dt: float = _DT, **given: Any) -> SlipBlock:
    """Static grasp-force law of the pivoting mode: exponential release (paper §5).

    See the module docstring for the law ``df/dt = −(S̄_p − S̃)/(S̄_p − 1) · f/τ_p``.

    Parameters
    ----------
    tau_p : float
        Time constant τ_p of the release at S = 1 (s), > 0. Not in the paper;
        default 0.5 s, the time constant of the authors' public ROS code
        (DESIGN §4.6), consistent with exp. 3 (16 N released over ~4.5 s).
    S_p : float
        Reference S̄_p of the indicator while pivoting, > 1 (paper §5). Not given in
        the paper; default 1.1: the release at S = 1 runs at 1/τ_p whatever S̄_p is,
        and S̄_p sets how much faster the force falls while the grasp still holds,
        (S̄_p − S)/(S̄_p − 1): 3× at S = 0.8, so the phase before sliding is short.
    t_track : float
        Time constant (s) with which the state follows ``f_track`` while not
        pivoting, >= 0. Default 0.002 s (one 500 Hz sample); 0 (deadbeat) only for
        dt > 0.
    f_init : float
        Initial state (N), >= 0. Default 0 (it tracks f_track from the start).
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (500 Hz); 0 = continuous.

    Returns
    -------
    SlipBlock
        Inputs ``S`` (1), ``mode`` (1), ``f_track`` (N, applied f_ns); output
        ``f_pivot`` (N, >= 0, no direct feedthrough); state ``f`` (N).
    """
    v = params(PIVOT_FILTER, given)
    dt = check_dt(dt, PIVOT_FILTER)
    if dt == 0 and v["t_track"] == 0:
        raise param_error(PIVOT_FILTER, "t_track", "must be > 0 for the continuous form (dt = 0)")
    p = PIVOT_FILTER.pack(dt=dt, tau_p=v["tau_p"], S_p=v["S_p"], t_track=v["t_track"])
    return build_block(
        PIVOT_FILTER, name=name, dt=dt, p=p, x0=[v["f_init"]], output=_pivot_output, step=_pivot_step,
        feedthrough=None, param_values=v,
    )


PIVOT_FILTER = declare(
    "pivot_filter",
    factory=pivot_filter,
    summary="pivoting static law: f decays as exp(-t/tau_p) at S = 1 (reference S_p > 1)",
    inputs=(
        Signal("S", "1", "slippage indicator, eq. (37) (clipped to [0, 1])"),
        Signal("mode", "1", "0 = slipping avoidance (track f_track), 1 = pivoting (release)"),
        Signal("f_track", "N", "static force actually applied (mode_switch.f_ns)"),
    ),
    outputs=(Signal("f_pivot", "N", "static contribution while pivoting, >= 0"),),
    states=(Signal("f", "N", "filter state", init="f_init"),),
    params=(
        Param("tau_p", 0.5, "s", "release time constant at S = 1 (authors' ROS code)", low=0.0, low_open=True),
        Param("S_p", 1.1, "1", "reference of S while pivoting, > 1 (paper §5)", low=1.0, low_open=True),
        Param("t_track", 0.002, "s", "tracking time constant while not pivoting (0 = deadbeat, dt > 0 only)", low=0.0),
        Param("f_init", 0.0, "N", "initial state", low=0.0),
    ),
    layout=("dt", "tau_p", "S_p", "t_track"),
    default_dt=_DT,
    feedthrough=(),
)

# ---------------------------------------------------------------------------
# supervisor; x = [mode, t_start, t_end, t_above]
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _supervisor_output(t, x, u, p, y):
    y[0] = x[0]
    y[1] = x[2]


@njit(cache=True, error_model="numpy")
def _supervisor_step(t, x, u, p, out):
    dt, t_pivot, c_end, t_min, t_confirm = p[0], p[1], p[2], p[3], p[4]
    eps = 1e-6 * dt  # sample times accumulate rounding
    t_next = t + dt
    out[0] = x[0]
    out[1] = x[1]
    out[2] = x[2]
    out[3] = x[3]
    if x[0] < 0.5:
        if x[2] < 0.0 and t_pivot >= 0.0 and t_next >= t_pivot - eps:
            out[0] = 1.0
            out[1] = t_next
    else:
        c = u[0] if u[0] >= 0.0 else -u[0]
        if c > c_end:
            t_above = x[3] if x[3] >= 0.0 else t  # first sample of this run above c_end
            out[3] = t_above
            if t - x[1] >= t_min - eps and t - t_above >= t_confirm - eps:
                out[0] = 0.0
                out[2] = t_next
        else:
            out[3] = -1.0


def supervisor(*, name: str | None = None, dt: float = _DT, **given: Any) -> SlipBlock:
    """Mode supervisor: slipping avoidance -> pivoting at ``t_pivot``, back when |c̃| > c_end.

    Discrete latch (Figure 6b's switch positions; paper §5 and exp. 3). At each
    sample ``t_k`` it reads c̃ and sets the mode of the next sample: pivoting from the
    first sample ``t >= t_pivot``; avoidance again from the sample after the first
    ``t_k`` with ``|c̃| > c_end`` over ``[t_k − t_confirm, t_k]`` and
    ``t_k − t_start >= t_min``. One pivoting manoeuvre per run.

    Parameters
    ----------
    t_pivot : float
        Time at which pivoting starts (s). Negative = never (default -1). Paper
        exp. 3: 11.5 s.
    c_end : float
        Threshold on |c̃| that ends pivoting (1), > 0. Paper: 1.
    t_min : float
        Minimum pivoting duration before c̃ may end it (s), >= 0. Not in the paper;
        default 0.1 s: 50 samples, long enough to ignore a c̃ spike as the object
        starts to slide (the estimator divides small forces when the release
        begins), short against a pivoting manoeuvre (4.5 s in exp. 3).
    t_confirm : float
        How long |c̃| must stay above ``c_end`` before pivoting ends (s), >= 0.
        Default 0: the paper's rule, "as soon as c̃ > 1". With a noisy sensor a
        single sample can cross the threshold long before the object's CoR does;
        a few tens of ms (e.g. 0.05 s) reject such samples.
    name : str, optional
        Block name.
    dt : float
        Sample time (s), > 0 (a latch has no continuous form); default 0.002.

    Returns
    -------
    SlipBlock
        Input ``c_tilde`` (1, signed normalised CoR); outputs ``mode`` (1: 0 or 1)
        and ``t_end`` (s; first sample back in avoidance, -1 before); states
        ``latched_mode``, ``t_start`` (s, first pivoting sample, -1 before),
        ``t_ended`` (= t_end), ``t_above`` (s, first sample of the current run of
        |c̃| > c_end, -1 when below). No direct feedthrough.
    """
    v = params(SUPERVISOR, given)
    dt = check_dt(dt, SUPERVISOR)
    if dt == 0:
        raise param_error(SUPERVISOR, "dt", "must be > 0 (the mode latch is discrete)")
    starts_now = v["t_pivot"] == 0.0
    x0 = [1.0, 0.0, -1.0, -1.0] if starts_now else [0.0, -1.0, -1.0, -1.0]
    p = SUPERVISOR.pack(dt=dt, t_pivot=v["t_pivot"], c_end=v["c_end"], t_min=v["t_min"], t_confirm=v["t_confirm"])
    return build_block(
        SUPERVISOR, name=name, dt=dt, p=p, x0=x0, output=_supervisor_output, step=_supervisor_step,
        feedthrough=None, param_values=v,
    )


SUPERVISOR = declare(
    "supervisor",
    factory=supervisor,
    summary="mode latch: pivoting from t_pivot until |c_tilde| > c_end (after t_min)",
    inputs=(Signal("c_tilde", "1", "normalised CoR estimate c̃ (signed)"),),
    outputs=(
        Signal("mode", "1", "0 = slipping avoidance, 1 = pivoting"),
        Signal("t_end", "s", "time pivoting ended (first avoidance sample), -1 before"),
    ),
    states=(
        Signal("latched_mode", "1", "latched mode"),
        Signal("t_start", "s", "first pivoting sample, -1 before"),
        Signal("t_ended", "s", "first sample back in avoidance, -1 before"),
        Signal("t_above", "s", "first sample of the current run of |c_tilde| > c_end, -1 below"),
    ),
    params=(
        Param("t_pivot", -1.0, "s", "pivoting start time; negative = never"),
        Param("c_end", 1.0, "1", "|c_tilde| threshold ending the pivoting (paper: 1)", low=0.0, low_open=True),
        Param("t_min", 0.1, "s", "minimum pivoting duration before c_tilde may end it", low=0.0),
        Param("t_confirm", 0.0, "s", "|c_tilde| must stay above c_end this long to end pivoting "
              "(0 = the paper's immediate rule)", low=0.0),
    ),
    layout=("dt", "t_pivot", "c_end", "t_min", "t_confirm"),
    default_dt=_DT,
    feedthrough=(),
    roles={roles.SCHEDULE: {"start": "t_pivot"}},
)
