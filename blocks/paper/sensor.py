"""Tactile sensor (SUNTouch) sampling the contact wrench (block type ``sensor``).

The SUNTouch finger of the paper (§6) gives the tangential force, the torsional
moment and the normal force at 500 Hz with an accuracy of 0.1 N and 0.002 N·m.
We read those accuracies as 3σ bounds of zero-mean Gaussian noise, so the default
standard deviations are 0.1/3 N (forces) and 0.002/3 N·m (torque): 99.7 % of the
samples lie within the stated accuracy. Set a standard deviation to 0 for a
noiseless channel.

Noise is drawn from the counter-based generator of :mod:`blocks.noise`: sample
``k`` of channel ``j`` (0 = f_t, 1 = tau, 2 = f_n) is ``std_j · gauss(seed, k, j)``,
and ``k`` is part of the block's state, so the same seed gives the same samples in
python-control, in the compiled simulator and in a batch.

Optional first-order low-pass ``cutoff_hz`` (0 = off), applied to the wrench
before the noise is added (the sensor's own filtering; the noise is the
measurement error at its output). Discrete form (dt > 0)::

    α = 1 − exp(−2π f_c dt)
    x_f[k] = x_f[k−1] + α (u[k] − x_f[k−1])    (x_f[0] = u[0]: no start-up transient)
    y[k]   = x_f[k] + std · n[k]

Continuous form (dt = 0): a noiseless pass-through, or with ``cutoff_hz`` > 0 the
low-pass ``ẋ_f = 2π f_c (u − x_f)``, ``y = x_f`` (x_f(0) = 0).

Block ``sensor`` (default dt 0.002 s): inputs ``f_t`` (N), ``tau`` (N·m), ``f_n``
(N); outputs ``f_t_m``, ``tau_m``, ``f_n_m``; states (dt > 0) ``k`` (sample index),
``f_t_f``, ``tau_f``, ``f_n_f`` (filter states); (dt = 0, cutoff > 0) the three
filter states. Outputs have direct feedthrough (a sample reads the input at the
hit) except in the continuous low-pass form.
"""

from __future__ import annotations

import math

from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT
from slipsim.blocks.library.noise import gauss

__all__ = ["SENSOR", "sensor"]

# p: SENSOR.layout (alpha = 0: no filter)


@njit(cache=True, error_model="numpy")
def _filtered(x, u, p, i):
    """Filter value at this hit for channel i (discrete form)."""
    a = p[4]
    if a <= 0.0 or x[0] == 0.0:  # no filter, or first sample: start at the input
        return u[i]
    return x[1 + i] + a * (u[i] - x[1 + i])


@njit(cache=True, error_model="numpy")
def _out_discrete(t, x, u, p, y):
    k = x[0]
    seed = p[3]
    for i in range(3):
        v = _filtered(x, u, p, i)
        if p[i] > 0.0:
            v += p[i] * gauss(seed, k, i)
        y[i] = v


@njit(cache=True, error_model="numpy")
def _step_discrete(t, x, u, p, out):
    for i in range(3):
        out[1 + i] = _filtered(x, u, p, i)
    out[0] = x[0] + 1.0


@njit(cache=True, error_model="numpy")
def _out_pass(t, x, u, p, y):
    for i in range(3):
        y[i] = u[i]


@njit(cache=True, error_model="numpy")
def _out_lp(t, x, u, p, y):
    for i in range(3):
        y[i] = x[i]


@njit(cache=True, error_model="numpy")
def _deriv_lp(t, x, u, p, out):
    for i in range(3):
        out[i] = p[5] * (u[i] - x[i])


def sensor(*, name=None, dt=None, **given):
    """SUNTouch tactile sensor: sampling, seeded Gaussian noise, optional low-pass.

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = the default 0.002 (500 Hz); 0 = continuous
        (noiseless; low-pass only if ``cutoff_hz`` > 0).
    std_f_t, std_f_n : float
        Noise standard deviation of the tangential and normal force (N), >= 0;
        default 0.1/3 (the 0.1 N accuracy as a 3σ bound).
    std_tau : float
        Noise standard deviation of the torque (N·m), >= 0; default 0.002/3.
    seed : int
        Noise seed, 0 ≤ seed < 2**53.
    cutoff_hz : float
        First-order low-pass cut-off (Hz), >= 0 (0 = off); must be below the
        Nyquist frequency 1/(2 dt) when dt > 0.

    Returns
    -------
    SlipBlock
        Inputs ``f_t``, ``tau``, ``f_n``; outputs ``f_t_m``, ``tau_m``, ``f_n_m``.
    """
    v = params(SENSOR, given)
    dt = check_dt(SENSOR.default_dt if dt is None else dt, SENSOR)
    fc = v["cutoff_hz"]
    if dt and fc and fc >= 0.5 / float(dt):
        raise param_error(SENSOR, "cutoff_hz", f"= {fc!r} must be below the Nyquist frequency {0.5 / float(dt):g} Hz")
    wc = 2.0 * math.pi * fc
    alpha = 1.0 - math.exp(-wc * float(dt)) if (dt and fc) else 0.0
    p = SENSOR.pack(std_f_t=v["std_f_t"], std_tau=v["std_tau"], std_f_n=v["std_f_n"], seed=float(v["seed"]),
                    alpha=alpha, omega_c=wc)
    ft = {"f_t_m": ("f_t",), "tau_m": ("tau",), "f_n_m": ("f_n",)}
    if dt:
        return build_block(SENSOR, name=name, dt=dt, p=p, x0=[0.0, 0.0, 0.0, 0.0],
                           output=_out_discrete, step=_step_discrete, feedthrough=ft, param_values=v)
    if fc:
        # Continuous low-pass: the outputs are states, so no feedthrough.
        return build_block(SENSOR, name=name, dt=0.0, p=p, x0=[0.0, 0.0, 0.0],
                           output=_out_lp, step=_deriv_lp, feedthrough=None, param_values=v,
                           states=["f_t_f", "tau_f", "f_n_f"])
    return build_block(SENSOR, name=name, dt=0.0, p=p, x0=[], output=_out_pass, step=None,
                       feedthrough=ft, param_values=v, states=[])


SENSOR = declare(
    "sensor",
    factory=sensor,
    summary="SUNTouch tactile sensor: 500 Hz sampling, seeded Gaussian noise, optional low-pass",
    inputs=(
        Signal("f_t", "N", "tangential friction force at the contact"),
        Signal("tau", "N*m", "torsional friction moment at the contact"),
        Signal("f_n", "N", "normal (grasp) force"),
    ),
    outputs=(
        Signal("f_t_m", "N", "measured tangential force"),
        Signal("tau_m", "N*m", "measured torsional moment"),
        Signal("f_n_m", "N", "measured normal force"),
    ),
    states=(
        Signal("k", "1", "sample index (noise counter)"),
        Signal("f_t_f", "N", "low-pass state of f_t"),
        Signal("tau_f", "N*m", "low-pass state of tau"),
        Signal("f_n_f", "N", "low-pass state of f_n"),
    ),
    params=(
        Param("std_f_t", 0.1 / 3, "N", "noise std of f_t (0.1 N accuracy read as 3 sigma)", low=0.0),
        Param("std_tau", 0.002 / 3, "N*m", "noise std of tau (0.002 N*m accuracy read as 3 sigma)", low=0.0),
        Param("std_f_n", 0.1 / 3, "N", "noise std of f_n (0.1 N accuracy read as 3 sigma)", low=0.0),
        Param("seed", 0, "1", "noise seed", low=0, high=2**53 - 1, kind="int"),
        Param("cutoff_hz", 0.0, "Hz", "first-order low-pass cut-off (0 = off)", low=0.0),
    ),
    layout=("std_f_t", "std_tau", "std_f_n", "seed", "alpha", "omega_c"),
    default_dt=TACTILE_DT,
    roles={roles.TACTILE_RATE: True},
    feedthrough=("f_t_m", "tau_m", "f_n_m"),
)
