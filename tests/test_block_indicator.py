"""Slippage indicator S = sigma0 |z_hat| / g(f_n, c) (37)."""

import numpy as np
import pytest

from slipsim.blocks.paper.contact import contact_params, contact_radius, estimate_cor, max_friction_torque, \
    slippage_indicator_static
from slipsim.blocks.paper.indicator import slip_indicator

T1 = contact_params()


def S(b, zh, fn, ct):
    return float(b.output(0.0, [], [zh, fn, ct])[0])


def test_hand_value_and_limit():
    b = slip_indicator()
    fn = 5.0
    g0 = 0.47 * 0.6354 * 0.0018 * fn ** 1.254  # tau_max (4): at c~ = 0, g = tau_max
    assert float(max_friction_torque(fn, 0.0, T1)) == pytest.approx(g0, rel=1e-6)
    assert S(b, 1e-4, fn, 0.0) == pytest.approx(16.66 * 1e-4 / g0, rel=1e-6)
    assert S(b, g0 / 16.66, fn, 0.0) == pytest.approx(1.0, rel=1e-6)  # at the friction limit
    assert S(b, 0.0, fn, 0.7) == 0.0


def test_symmetries_and_monotone_in_force():
    b = slip_indicator()
    for ct in (0.0, 0.4, 1.5):
        assert S(b, -2e-4, 5.0, ct) == S(b, 2e-4, 5.0, ct)  # even in z_hat
        assert S(b, 2e-4, 5.0, -ct) == S(b, 2e-4, 5.0, ct)  # g even in c~
    fns = np.geomspace(0.2, 16, 30)
    s = [S(b, 2e-4, f, 0.4) for f in fns]
    assert np.all(np.diff(s) < 0)  # more grip -> lower S


def test_matches_static_indicator_at_a_hold():
    """At a hold sigma0 z = tau - c f_t, so (37) with that z is the contact's static S."""
    b = slip_indicator(object="aluminum_can")
    can = contact_params("aluminum_can")
    for ft, tau, fn in ((4.0, 0.006, 8.0), (0.24, 1e-5, 0.32), (1.0, -0.003, 3.0)):
        ct = float(estimate_cor(ft, tau, fn, can, c_tilde_max=1.5))
        c = ct * float(contact_radius(fn, can))
        z = (tau - c * ft) / can.sigma0
        assert S(b, z, fn, ct) == pytest.approx(
            float(slippage_indicator_static(ft, tau, fn, can, c_tilde_max=1.5)), rel=1e-9)


def test_finite_when_fingers_open():
    b = slip_indicator()
    assert np.isfinite(S(b, 1e-5, 0.0, 0.0)) and S(b, 1e-5, 0.0, 0.0) > 1


def test_rate_and_feedthrough():
    b = slip_indicator()
    assert b.dt == 0.002 and b.nstates == 0
    assert b.kernel.feedthrough == ((0, 1, 2),)


@pytest.mark.parametrize("bad", [{"sigma0": -1.0}, {"gamma": 0.0}, {"object": "can"}, {"mu": "high"}])
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        slip_indicator(**bad)
