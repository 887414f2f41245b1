"""Signal sources and small utility blocks: constant, step, sine, add, integrator, lag.

These are the generic building blocks of a test diagram: a set-point, a step
input, a test sinusoid injected at a loop opening (``add`` placed on a
connection, ``sine`` on its second input), an integrator and a first-order lag.
None of them is in the paper; they follow the block contract of
:mod:`blocks.core` like every Figure-6 block.

Units: every signal of these blocks has the unit ``"="``, one unit per block
instance, taken from what it is connected to (a source takes the unit of the
signal it drives, ``add`` and ``lag`` pass their input's unit on); validation
propagates and checks them (:mod:`blocks.units`).

================  =======================  =========================================
type              inputs -> outputs        equation
================  =======================  =========================================
``constant``      – -> ``y``               y = value
``step``          – -> ``y``               y = initial (t < t_step), final (t >= t_step)
``sine``          – -> ``y``               y = offset + A sin(2π f (t − t0) + φ)
                                           for t >= t0, y = offset before t0
``add``           ``u1``, ``u2`` -> ``y``  y = k1 u1 + k2 u2 (direct feedthrough)
``integrator``    ``u`` -> ``y``           dx/dt = k u (dt = 0), x⁺ = x + dt k u
                                           (dt > 0, forward Euler); y = x
``lag``           ``u`` -> ``y``           τ dx/dt = k u − x (dt = 0);
                                           x⁺ = a x + (1 − a) k u, a = exp(−dt/τ)
                                           (dt > 0, exact ZOH); y = x
================  =======================  =========================================

Every type's default rate is continuous (``dt = 0``): the simulator evaluates it at
every base step and inside the continuous integration. Give ``dt > 0`` to sample
a source and hold it (a discrete source).
"""

from __future__ import annotations

import math

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks.declare import declare, param_error

__all__ = ["constant", "step", "sine", "add", "integrator", "lag"]

_Y = (Signal("y", "=", "output, in the unit of the signal it drives"),)

# ---------------------------------------------------------------------------
# constant
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _constant_output(t, x, u, p, y):
    y[0] = p[0]


def constant(*, name=None, dt=0.0, **given):
    """A constant signal ``y = value``.

    """
    v = params(CONSTANT, given)
    return build_block(
        CONSTANT, name=name, dt=dt, p=CONSTANT.pack(value=v["value"]), x0=[],
        output=_constant_output, step=None, feedthrough=None, param_values=v,
    )


CONSTANT = declare(
    "constant",
    factory=constant,
    summary="constant signal y = value",
    inputs=(),
    outputs=_Y,
    states=(),
    params=(Param("value", 0.0, "=", "output value"),),
    layout=("value",),
    default_dt=0.0,
)

# ---------------------------------------------------------------------------
# step
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _step_output(t, x, u, p, y):
    # p = [t_step, initial, final]
    y[0] = p[2] if t >= p[0] else p[1]


def step(*, name=None, dt=0.0, **given):
    """A step ``y = initial`` for ``t < t_step``, ``y = final`` from ``t_step`` on.

    """
    v = params(STEP, given)
    return build_block(
        STEP, name=name, dt=dt, p=STEP.pack(t_step=v["t_step"], initial=v["initial"], final=v["final"]), x0=[],
        output=_step_output, step=None, feedthrough=None, param_values=v,
    )


STEP = declare(
    "step",
    factory=step,
    summary="step from 'initial' to 'final' at t_step",
    inputs=(),
    outputs=_Y,
    states=(),
    params=(
        Param("t_step", 1.0, "s", "step time", low=0.0),
        Param("initial", 0.0, "=", "output before t_step"),
        Param("final", 1.0, "=", "output from t_step on"),
    ),
    layout=("t_step", "initial", "final"),
    default_dt=0.0,
)

# ---------------------------------------------------------------------------
# sine
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _sine_output(t, x, u, p, y):
    # p = [amplitude, frequency (Hz), phase (rad), offset, start (s)]
    if t < p[4]:
        y[0] = p[3]
    else:
        y[0] = p[3] + p[0] * math.sin(2.0 * math.pi * p[1] * (t - p[4]) + p[2])


def sine(*, name=None, dt=0.0, **given):
    """A sinusoid ``y = offset + amplitude sin(2π frequency (t − start) + phase)``.

    Before ``start`` the output is ``offset``. Used to inject test signals at a
    loop opening (through an ``add`` block placed on a connection).

    """
    v = params(SINE, given)
    p = SINE.pack(**{k: v[k] for k in ("amplitude", "frequency", "phase", "offset", "start")})
    return build_block(
        SINE, name=name, dt=dt, p=p, x0=[],
        output=_sine_output, step=None, feedthrough=None, param_values=v,
    )


SINE = declare(
    "sine",
    factory=sine,
    summary="sinusoid offset + amplitude sin(2π f (t - start) + phase) from t = start",
    inputs=(),
    outputs=_Y,
    states=(),
    params=(
        Param("amplitude", 1.0, "=", "peak amplitude", low=0.0),
        Param("frequency", 1.0, "Hz", "frequency", low=0.0),
        Param("phase", 0.0, "rad", "phase at t = start"),
        Param("offset", 0.0, "=", "constant offset"),
        Param("start", 0.0, "s", "start time (output = offset before)", low=0.0),
    ),
    layout=("amplitude", "frequency", "phase", "offset", "start"),
    default_dt=0.0,
)

# ---------------------------------------------------------------------------
# add
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _add_output(t, x, u, p, y):
    y[0] = p[0] * u[0] + p[1] * u[1]


def add(*, name=None, dt=0.0, **given):
    """Weighted sum ``y = k1 u1 + k2 u2`` (direct feedthrough from both inputs).

    Placed on a connection (``Diagram.insert``) it injects ``u2`` at a loop
    opening; ``k2 = -1`` makes it a subtraction.

    """
    v = params(ADD, given)
    return build_block(
        ADD, name=name, dt=dt, p=ADD.pack(k1=v["k1"], k2=v["k2"]), x0=[],
        output=_add_output, step=None, feedthrough={"y": ("u1", "u2")}, param_values=v,
    )


ADD = declare(
    "add",
    factory=add,
    summary="weighted sum y = k1 u1 + k2 u2",
    inputs=(Signal("u1", "=", "first input"), Signal("u2", "=", "second input")),
    outputs=_Y,
    states=(),
    params=(
        Param("k1", 1.0, "1", "weight of u1"),
        Param("k2", 1.0, "1", "weight of u2"),
    ),
    layout=("k1", "k2"),
    default_dt=0.0,
    feedthrough=("y",),
)

# ---------------------------------------------------------------------------
# integrator
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _state_output(t, x, u, p, y):
    y[0] = x[0]


@njit(cache=True, error_model="numpy")
def _integrator_step(t, x, u, p, out):
    # p = [k, dt]; dt == 0: out = dx/dt, dt > 0: forward Euler x[k+1]
    if p[1] == 0.0:
        out[0] = p[0] * u[0]
    else:
        out[0] = x[0] + p[1] * p[0] * u[0]


def integrator(*, name=None, dt=0.0, **given):
    """Integrator ``dx/dt = k u``, ``y = x`` (no direct feedthrough).

    Continuous (``dt = 0``) or forward Euler ``x⁺ = x + dt k u`` (``dt > 0``).

    """
    v = params(INTEGRATOR, given)
    dtv = check_dt(dt, INTEGRATOR)
    return build_block(
        INTEGRATOR, name=name, dt=dtv, p=INTEGRATOR.pack(k=v["k"], dt=dtv), x0=[v["x_init"]],
        output=_state_output, step=_integrator_step, feedthrough=None, param_values=v,
    )


INTEGRATOR = declare(
    "integrator",
    factory=integrator,
    summary="integrator dx/dt = k u, y = x",
    inputs=(Signal("u", "=", "input"),),
    outputs=(Signal("y", "=", "integral of k u (k in 1/s: the unit of u)"),),
    states=(Signal("x", "=", "integral of k u", init="x_init"),),
    params=(
        Param("k", 1.0, "1/s", "gain"),
        Param("x_init", 0.0, "=", "initial state"),
    ),
    layout=("k", "dt"),
    default_dt=0.0,
)

# ---------------------------------------------------------------------------
# lag
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _lag_step(t, x, u, p, out):
    # p = [k, tau, dt, a = exp(-dt/tau)]
    if p[2] == 0.0:
        out[0] = (p[0] * u[0] - x[0]) / p[1]
    else:
        out[0] = p[3] * x[0] + (1.0 - p[3]) * p[0] * u[0]


def lag(*, name=None, dt=0.0, **given):
    """First-order lag ``tau dx/dt = k u − x``, ``y = x`` (transfer k / (tau s + 1)).

    Discrete (``dt > 0``): the exact zero-order-hold discretisation
    ``x⁺ = a x + (1 − a) k u`` with ``a = exp(−dt/tau)``, so its step response
    equals the continuous one at the sample instants.

    """
    v = params(LAG, given)
    dtv = check_dt(dt, LAG)
    a = math.exp(-dtv / v["tau"]) if dtv > 0 else 0.0
    return build_block(
        LAG, name=name, dt=dtv, p=LAG.pack(k=v["k"], tau=v["tau"], dt=dtv, a=a), x0=[v["x_init"]],
        output=_state_output, step=_lag_step, feedthrough=None, param_values=v,
    )


LAG = declare(
    "lag",
    factory=lag,
    summary="first-order lag k / (tau s + 1)",
    inputs=(Signal("u", "=", "input"),),
    outputs=(Signal("y", "=", "lagged input"),),
    states=(Signal("x", "=", "lag state", init="x_init"),),
    params=(
        Param("k", 1.0, "1", "DC gain"),
        Param("tau", 0.1, "s", "time constant", low=0.0, low_open=True),
        Param("x_init", 0.0, "=", "initial state"),
    ),
    layout=("k", "tau", "dt", "a"),
    default_dt=0.0,
)

