"""blocks.sources: the kernels' values, rates, parameters and python-control use."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from slipsim import blocks
from slipsim.blocks.library import sources


def _out(block, t, x=None, u=None):
    k = block.kernel
    y = np.zeros(k.noutputs)
    x = np.asarray(k.x0 if x is None else x, float)
    u = np.asarray(np.zeros(k.ninputs) if u is None else u, float)
    k.output(float(t), x, u, k.p, y)
    return y


def _step(block, t, x, u):
    k = block.kernel
    out = np.zeros(len(x))
    k.step(float(t), np.asarray(x, float), np.asarray(u, float), k.p, out)
    return out


def test_registered_with_signals_and_default_rate():
    reg = blocks.registry()
    for name in ("constant", "step", "sine", "add", "integrator", "lag"):
        assert name in reg and reg[name].default_dt == 0.0
    assert [s.name for s in reg["add"].inputs] == ["u1", "u2"]
    assert reg["add"].feedthrough == ("y",) and reg["lag"].feedthrough == ()


def test_constant_and_step():
    assert _out(sources.constant(value=-2.5), 3.0)[0] == -2.5
    s = sources.step(t_step=0.5, initial=1.0, final=4.0)
    assert _out(s, 0.4999)[0] == 1.0 and _out(s, 0.5)[0] == 4.0 and _out(s, 9.0)[0] == 4.0


def test_sine_values_start_and_period():
    s = sources.sine(amplitude=2.0, frequency=4.0, phase=0.25, offset=-1.0, start=0.3)
    assert _out(s, 0.2)[0] == -1.0  # offset before the start
    assert _out(s, 0.3)[0] == pytest.approx(-1.0 + 2.0 * math.sin(0.25))
    t = 0.3 + 0.0625  # a quarter period later
    assert _out(s, t)[0] == pytest.approx(-1.0 + 2.0 * math.sin(math.pi / 2 + 0.25))
    assert _out(s, 1.3)[0] == pytest.approx(_out(s, 1.55)[0])  # period 0.25 s


def test_add_weights_and_feedthrough():
    a = sources.add(k1=2.0, k2=-0.5)
    assert _out(a, 0.0, u=[3.0, 4.0])[0] == pytest.approx(4.0)
    assert a.kernel.feedthrough == ((0, 1),)


def test_integrator_continuous_and_discrete():
    c = sources.integrator(k=3.0, x_init=1.0)
    assert _out(c, 0.0)[0] == 1.0 and c.kernel.feedthrough == ((),)
    assert _step(c, 0.0, [1.0], [2.0])[0] == 6.0  # dx/dt = k u
    d = sources.integrator(k=3.0, dt=0.01)
    assert _step(d, 0.0, [1.0], [2.0])[0] == pytest.approx(1.06)  # forward Euler


def test_lag_discrete_is_exact_zoh_of_continuous():
    tau, k, dt = 0.05, 2.0, 0.01
    d = sources.lag(tau=tau, k=k, dt=dt)
    x = 0.0
    for _ in range(7):
        x = _step(d, 0.0, [x], [1.0])[0]
    assert x == pytest.approx(k * (1 - math.exp(-7 * dt / tau)), rel=1e-12)
    c = sources.lag(tau=tau, k=k)
    assert _step(c, 0.0, [0.5], [1.0])[0] == pytest.approx((k - 0.5) / tau)


def test_lag_as_python_control_system_has_the_right_dc_gain_and_pole():
    c = sources.lag(name="g", tau=0.2, k=3.0)
    lin = control.linearize(c, [0.0], [0.0])
    assert np.allclose(lin.A, [[-5.0]]) and complex(lin(0)) == pytest.approx(3.0)
    res = control.input_output_response(c, np.linspace(0, 1, 11), np.ones(11), X0=[0.0])
    assert res.outputs[-1] == pytest.approx(3.0 * (1 - math.exp(-5.0)), rel=1e-3)


@pytest.mark.parametrize(
    "factory, kwargs, name",
    [
        (sources.lag, {"tau": 0.0}, "tau"),
        (sources.lag, {"tau": "slow"}, "tau"),
        (sources.sine, {"frequency": -1.0}, "frequency"),
        (sources.sine, {"amplitude": float("nan")}, "amplitude"),
        (sources.step, {"t_step": -0.1}, "t_step"),
        (sources.add, {"k3": 1.0}, "k3"),
        (sources.integrator, {"dt": -0.01}, "dt"),
    ],
)
def test_bad_parameters_name_the_parameter(factory, kwargs, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        factory(**kwargs)
