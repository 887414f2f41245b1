"""CoR estimator: (13)-(15), c = c~ rho, y = tau - c f_t (20); limits, signs, hold."""

import numpy as np
import pytest

from blocks.contact import contact_params, contact_radius, estimate_cor
from blocks.cor_estimator import cor_estimator
from blocks.slider import slider

FN = 5.0
T1 = contact_params()
RHO = float(contact_radius(FN, T1))


def out(b, ft, tau, fn=FN, c_prev=0.0):
    x = [c_prev] if b.nstates else []
    return b.output(0.0, x, [ft, tau, fn])


def test_hand_values_and_limits():
    b = cor_estimator()
    # pure torque: CoR at the contact centre, y = tau
    np.testing.assert_allclose(out(b, 0.0, 0.003), [0.0, 0.0, 0.003])
    # pure force: saturated translation c~ = -sign(f_t) sign(0+) c~max, y = -c f_t
    ct, c, y = out(b, 2.0, 0.0)
    assert ct == -1.5 and c == pytest.approx(-1.5 * RHO) and y == pytest.approx(1.5 * RHO * 2.0)
    assert RHO == pytest.approx(0.0018 * 5.0**0.254)
    # general: the numpy layer of the contact module, and (20)
    for ft, tau in ((1.0, 0.002), (0.3, -0.004), (-2.0, 0.001), (0.5, 0.02)):
        ct, c, y = out(b, ft, tau)
        assert ct == pytest.approx(float(estimate_cor(ft, tau, FN, T1, c_tilde_max=1.5)), abs=1e-14)
        assert c == pytest.approx(ct * RHO, rel=1e-14)
        assert y == pytest.approx(tau - c * ft, rel=1e-14)
        assert abs(ct) <= 1.5


def test_sign_symmetries():
    b = cor_estimator()
    for ft, tau in ((1.0, 0.002), (0.4, 0.006), (2.0, 0.0005)):
        ct, c, y = out(b, ft, tau)
        assert np.sign(ct) == -np.sign(ft) * np.sign(tau)  # load-motion inequality
        ct2, c2, y2 = out(b, -ft, tau)  # mirror the force: CoR mirrors, y unchanged
        assert (ct2, y2) == pytest.approx((-ct, y))
        ct3, c3, y3 = out(b, -ft, -tau)  # reverse the whole wrench: same CoR, y reversed
        assert (ct3, y3) == pytest.approx((ct, -y))
        # |y| = |tau| + |c f_t|: the two contributions add (sign rule)
        assert abs(y) == pytest.approx(abs(tau) + abs(c * ft))


def test_saturation_parameter():
    b = cor_estimator(c_tilde_max=100.0)
    ct, _, _ = out(b, 2.0, 1e-7)
    assert 1.5 < abs(ct) <= 100.0


def test_holds_last_value_when_unloaded():
    b = cor_estimator()
    k = b.kernel
    x = k.x0.copy()
    nxt = np.empty(1)
    y = np.empty(3)
    k.step(0.0, x, np.array([1.0, 0.002, FN]), k.p, nxt)
    held = nxt[0]
    assert held == pytest.approx(float(estimate_cor(1.0, 0.002, FN, T1, c_tilde_max=1.5)))
    k.output(0.002, nxt, np.array([0.0, 0.0, FN]), k.p, y)
    assert y[0] == held and y[1] == pytest.approx(held * RHO) and y[2] == 0.0
    assert np.all(np.isfinite(y))
    # continuous form is a static map (no state) and returns 0 when unloaded
    c = cor_estimator(dt=0)
    assert c.nstates == 0
    np.testing.assert_array_equal(c.output(0, [], [0.0, 0.0, FN]), [0.0, 0.0, 0.0])


def test_recovers_the_plant_friction_torque():
    """Noiseless sensor on the slider at equilibrium (omega_dot = 0: stick, or steady slip):
    the estimator's c~ is the plant's and its y the plant's friction torque about the CoR."""
    from blocks.slider import slider_terms

    pl = slider(object="small_resin_block")
    est = cor_estimator(object="small_resin_block")
    s0 = contact_params("small_resin_block").sigma0
    rng = np.random.default_rng(3)
    for _ in range(40):
        u = np.array([rng.normal(0, 2), rng.normal(0, 0.01), rng.uniform(0.3, 16)])
        ct, c, g, s1, te, *_ = slider_terms(np.zeros(4), u, pl.kernel.p)
        if abs(te) <= g:  # stick equilibrium
            x = np.array([te / s0, 0.0, 0, 0])
        else:  # steady slip: z at the bound, sigma1 omega = tau_e - g sign
            sg = np.sign(te)
            x = np.array([sg * g / s0, (te - sg * g) / s1, 0, 0])
        yp = pl.output(0, x, u)
        assert yp[1] == pytest.approx(u[1], rel=1e-9, abs=1e-15)  # omega_dot = 0
        ye = est.output(0, [0.0], [yp[0], yp[1], u[2]])
        assert ye[0] == pytest.approx(yp[4], rel=1e-9)
        assert ye[2] == pytest.approx(yp[5], rel=1e-9, abs=1e-15)


def test_feedthrough_and_rate():
    b = cor_estimator()
    assert b.dt == 0.002
    assert b.kernel.feedthrough == ((0, 1, 2),) * 3


@pytest.mark.parametrize("bad", [{"c_tilde_max": 0.0}, {"c_tilde_max": -1.0}, {"delta": 0.0},
                                 {"object": 3}, {"zeta": 0.5}])
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        cor_estimator(**bad)
