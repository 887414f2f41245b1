"""Lift block: minimum-jerk profile reaches its height, rests at both ends, peak a."""

import math

import numpy as np
import pytest

from slipsim.blocks.paper.lift import lift, min_jerk


def _run(b, t):
    y = np.empty(3)
    out = []
    for tk in t:
        b.kernel.output(float(tk), np.empty(0), np.empty(0), b.kernel.p, y)
        out.append(y.copy())
    return np.array(out)


def test_reaches_height_and_rests_at_both_ends():
    H, T, t0 = 0.12, 1.5, 0.7
    b = lift(height=H, duration=T, t_start=t0)
    t = np.arange(0.0, 3.0, 0.001)
    y = _run(b, t)
    before = t <= t0
    after = t >= t0 + T
    assert np.all(y[before] == 0.0)
    np.testing.assert_allclose(y[after, 0], H, rtol=0, atol=1e-15)
    assert np.all(y[after, 1:] == 0.0)
    # continuity at the ends: v and a -> 0 as tau -> 0 and 1
    for tau in (1e-6, 1 - 1e-6):
        s, ds, dds = min_jerk(tau)
        assert abs(ds) < 1e-9 and abs(dds) < 1e-3
    # monotone rise
    assert np.all(np.diff(y[:, 0]) >= -1e-15)


def test_peak_acceleration_min_jerk_formula():
    H, T = 0.1, 2.0
    b = lift(height=H, duration=T, t_start=0.0)
    t = np.linspace(0.0, T, 200001)
    y = _run(b, t)
    amax = np.max(np.abs(y[:, 2]))
    assert amax == pytest.approx(10 / math.sqrt(3) * H / T**2, rel=1e-6)
    assert 10 / math.sqrt(3) == pytest.approx(5.7735, abs=1e-4)
    # peak at tau = (3 - sqrt 3)/6
    assert t[np.argmax(y[:, 2])] == pytest.approx(T * (3 - math.sqrt(3)) / 6, abs=1e-4)


def test_derivatives_consistent():
    """v and a are the time derivatives of z (central differences)."""
    b = lift(height=0.2, duration=1.0, t_start=0.5)
    t = np.linspace(0.4, 1.6, 12001)
    y = _run(b, t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(y[:, 0], h)[1:-1], y[1:-1, 1], atol=2e-5)
    np.testing.assert_allclose(np.gradient(y[:, 1], h)[1:-1], y[1:-1, 2], atol=1e-3)


def test_python_control_form_and_rate():
    b = lift()
    assert b.dt == 0.001 and b.ninputs == 0 and b.output_labels == ["z", "v", "a"]
    np.testing.assert_allclose(b.output(2.0, [], []), [0.05, 0.09375, 0.0])


@pytest.mark.parametrize("bad", [{"duration": 0.0}, {"height": -0.1}, {"t_start": -1.0}, {"duration": "x"}])
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        lift(**bad)


def test_bad_dt():
    with pytest.raises(ValueError, match="dt"):
        lift(dt=-0.001)
