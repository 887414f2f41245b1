"""Slider plant (1)-(2): stick, LuGre slip steady state, friction bound, wrench identity."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from blocks.contact import contact_params, estimate_cor, max_friction_torque, viscous_coefficient, \
    contact_radius, slippage_indicator_static
from blocks.slider import slider, slider_stiffness, slider_terms

CONTACT = contact_params()  # Table 1 (the slider's defaults)
FN = 5.0


def simulate(b, u_of_t, t_end, method="Radau", x0=None, t_eval=None):
    k = b.kernel
    out = np.empty(4)

    def f(t, x):
        k.step(t, x, np.asarray(u_of_t(t), dtype=float), k.p, out)
        return out.copy()

    x0 = k.x0 if x0 is None else np.asarray(x0, float)
    return solve_ivp(f, (0.0, t_end), x0, method=method, rtol=1e-9, atol=1e-13, t_eval=t_eval,
                     dense_output=t_eval is None)


def outputs(b, x, u):
    y = np.empty(8)
    b.kernel.output(0.0, np.asarray(x, float), np.asarray(u, float), b.kernel.p, y)
    return y


@pytest.mark.parametrize("sf,st", [(1, 1), (-1, 1), (1, -1), (-1, -1)])
def test_load_inside_ls_sticks(sf, st):
    f_ext, tau_ext = sf * 1.0, st * 0.002
    s_static = float(slippage_indicator_static(f_ext, tau_ext, FN, CONTACT, c_tilde_max=1.5))
    assert s_static < 0.8  # strictly inside the limit surface
    b = slider()
    u = [f_ext, tau_ext, FN]
    sol = simulate(b, lambda t: u, 6.0, method="LSODA")
    assert sol.success
    x = sol.y[:, -1]
    y = outputs(b, x, u)
    ctl = float(estimate_cor(f_ext, tau_ext, FN, CONTACT, c_tilde_max=1.5))
    c = ctl * float(contact_radius(FN, CONTACT))
    tau_e = tau_ext - c * f_ext  # load torque about the CoR (16)
    assert y[4] == pytest.approx(ctl, abs=1e-12)
    # omega -> 0; the stick approach rate is sigma0 b/(sigma1 + sigma_z b), b = 1 - sigma0|z|/g
    # (~4/s here), so 6 s leave ~1e-10 of the transient
    assert abs(x[1]) < 1e-9
    assert CONTACT.sigma0 * x[0] == pytest.approx(tau_e, rel=1e-6)
    assert y[5] == pytest.approx(tau_e, rel=1e-6)  # friction torque balances the load
    np.testing.assert_allclose(y[:2], [f_ext, tau_ext], rtol=1e-6)  # at rest the sensor sees the load
    # pre-sliding only: the rotation stays microscopic (a few g/sigma0) and has stopped
    assert 0 < abs(x[2]) < 3 * abs(x[0])
    # symmetry: the state is odd in the sign of tau_e
    assert np.sign(x[0]) == np.sign(tau_e)


def test_load_above_g_slides_at_lugre_steady_state():
    f_ext, tau_ext = 1.0, 0.006
    b = slider()
    u = [f_ext, tau_ext, FN]
    sol = simulate(b, lambda t: u, 2.0)  # z relaxes at sigma0 omega/g ~ 20/s here
    x = sol.y[:, -1]
    ctl, c, g, s1, tau_e, zd, wd, yy = slider_terms(x, np.array(u), b.kernel.p)
    assert g == pytest.approx(float(max_friction_torque(FN, c, CONTACT)), rel=1e-12)
    assert s1 == pytest.approx(float(viscous_coefficient(FN, c, CONTACT)), rel=1e-12)
    assert tau_e > g  # load above the friction limit about the CoR
    w = x[1]
    assert w > 0
    assert x[0] == pytest.approx(g / CONTACT.sigma0, rel=1e-6)  # z = g sign(omega)/sigma0
    assert s1 * w == pytest.approx(tau_e - g, rel=1e-5)  # sigma1 omega = tau_e - g
    # theta and slip grow at omega and omega c
    d = sol.sol(2.0) - sol.sol(1.95)
    assert d[2] / 0.05 == pytest.approx(w, rel=1e-4)
    assert d[3] / 0.05 == pytest.approx(w * c, rel=1e-4)
    # mirrored load slides the other way at the same speed
    sol2 = simulate(b, lambda t: [-f_ext, -tau_ext, FN], 2.0)
    np.testing.assert_allclose(sol2.y[:2, -1], -x[:2], rtol=1e-5)


def _ratio_along(b, u, t_end, n=4001):
    ts = np.linspace(0.0, t_end, n)
    sol = simulate(b, u, t_end, t_eval=ts)
    assert sol.success
    ratio, slipped = [], False
    s0 = b.kernel.p[4 + 2]  # PC_SIGMA0 in the packed contact
    for t, x in zip(sol.t, sol.y.T):
        ctl, c, g, s1, te, zd, wd, yy = slider_terms(x, np.array(u(t), float), b.kernel.p)
        ratio.append(s0 * abs(x[0]) / g)
        slipped |= abs(te) > g
    return np.array(ratio), slipped, sol


@pytest.mark.parametrize("obj", [None, "plastic_bottle"])
@pytest.mark.parametrize("kind", ["torque", "force"])
def test_friction_bounded_by_g_at_all_times(obj, kind):
    """|sigma0 z| <= g along a load ramp from rest into sliding and back (g held fixed).

    A pure torque (c~ = 0) or a pure force (c~ = c~max) keeps the CoR, hence g, constant;
    the load ramps up beyond g, slides, and ramps down to a stick.
    """
    kw = {} if obj is None else {"object": obj}
    b = slider(**kw)

    def u(t):
        r = min(t / 0.3, 1.0) if t < 0.9 else max(0.2, 1.0 - (t - 0.9) / 0.3)
        return [0.0, 0.01 * r, FN] if kind == "torque" else [8.0 * r, 0.0, FN]

    ratio, slipped, sol = _ratio_along(b, u, 1.5)
    assert slipped  # the ramp does reach the slip regime
    assert ratio.max() <= 1.0 + 1e-9
    assert ratio.max() > 0.999  # and the bound is reached while sliding


def test_friction_bound_when_g_drops_is_restored_by_sliding():
    """If g falls (f_n drops) faster than z relaxes, sigma0|z| may exceed g briefly; sliding
    restores the bound at the rate sigma0|omega|/g of (1)."""
    b = slider()

    def u(t):
        fn = 5.0 if t < 0.2 else max(2.0, 5.0 - 30.0 * (t - 0.2))
        return [1.0, 0.004, fn]

    ratio, slipped, sol = _ratio_along(b, u, 0.6)
    assert slipped
    assert 1.0 < ratio.max() < 1.25  # a bounded excess during the drop (measured 1.148)
    assert np.all(ratio[sol.t > 0.4] <= 1.0 + 1e-6)  # restored once the load slides


def test_output_wrench_identity_tau_minus_c_ft_is_y():
    b = slider(object="small_resin_block")
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = np.array([rng.normal(0, 2e-4), rng.normal(0, 0.5), 0.0, 0.0])
        u = np.array([rng.normal(0, 2.0), rng.normal(0, 0.01), rng.uniform(0.2, 16.0)])
        y = outputs(b, x, u)
        c = y[4] * float(contact_radius(u[2], contact_params("small_resin_block")))
        assert y[1] - c * y[0] == pytest.approx(y[5], rel=1e-12, abs=1e-15)
        assert y[0] == u[0]
        # the inertial couple: tau = tau_ext - J omega_dot
        ctl, cc, g, s1, te, zd, wd, yy = slider_terms(x, u, b.kernel.p)
        assert y[1] == pytest.approx(u[1] - 7.4e-4 * wd, rel=1e-12, abs=1e-15)


def _jacobian(k, x, u, side=0.0):
    """Finite-difference Jacobian of (zdot, omegadot) in (z, omega); side=+-1 one-sided in omega."""
    f0 = np.empty(4)
    f1 = np.empty(4)
    J = np.empty((2, 2))
    for j, h in ((0, 1e-10), (1, 1e-8)):
        xp = x.copy()
        xm = x.copy()
        if j == 1 and side:
            xp[1] += side * h
            k.step(0, xp, u, k.p, f1)
            k.step(0, xm, u, k.p, f0)
            J[:, 1] = (f1[:2] - f0[:2]) / (side * h)
            continue
        xp[j] += h
        xm[j] -= h
        k.step(0, xp, u, k.p, f1)
        k.step(0, xm, u, k.p, f0)
        J[:, j] = (f1[:2] - f0[:2]) / (2 * h)
    return J


def test_stiffness_matches_numerical_jacobian():
    b = slider()
    k = b.kernel
    for x, u in (([2.4e-4, 0.3, 0, 0], [1.0, 0.006, FN]), ([-3e-4, -2.0, 0, 0], [-1.0, -0.01, 2.0]),
                 ([1e-4, 0.0, 0, 0], [1.0, 0.002, FN])):
        x = np.array(x, float)
        u = np.array(u, float)
        if x[1] == 0.0:
            # at the |omega| kink the stick rule (sign(0) = 0) is the mean of both one-sided slopes
            J = 0.5 * (_jacobian(k, x, u, +1.0) + _jacobian(k, x, u, -1.0))
        else:
            J = _jacobian(k, x, u)
        rate = float(np.max(np.abs(np.linalg.eigvals(J))))
        assert slider_stiffness(x, u, k.p) == pytest.approx(rate, rel=1e-4)
    # stick at z = 0: fast root ~ (sigma1 + sigma_z)/J
    ctl, c, g, s1, *_ = slider_terms(np.zeros(4), np.array([1.0, 0.002, FN]), k.p)
    assert slider_stiffness(np.zeros(4), np.array([1.0, 0.002, FN]), k.p) == pytest.approx(
        (s1 + 2.0) / 7.4e-4, rel=0.01)
    # slipping: the z relaxation sigma0 |omega| / g dominates
    x = np.array([g / 16.66, 5.0, 0, 0])
    ctl, c, g, s1, *_ = slider_terms(x, np.array([1.0, 0.002, FN]), k.p)
    assert slider_stiffness(x, np.array([1.0, 0.002, FN]), k.p) == pytest.approx(16.66 * 5.0 / g, rel=0.01)


def test_python_control_response_matches_scipy():
    b = slider()
    T = np.linspace(0, 0.2, 201)
    U = np.tile(np.array([[1.0], [0.006], [FN]]), (1, T.size))
    r = ct.input_output_response(b, T, U, X0=b.x0, solve_ivp_method="LSODA",
                                 solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-13})
    sol = simulate(b, lambda t: [1.0, 0.006, FN], 0.2, t_eval=T)
    np.testing.assert_allclose(r.states[1], sol.y[1], rtol=1e-4, atol=1e-7)
    assert r.output_labels == ["f_t", "tau", "omega", "z", "c_tilde", "y", "theta", "slip"]
    assert b.kernel.feedthrough[:2] == ((0, 1, 2), (0, 1, 2))
    assert b.kernel.feedthrough[2] == () and b.kernel.feedthrough[3] == ()


@pytest.mark.parametrize(
    "bad", [{"J": 0.0}, {"c_tilde_max": 0.0}, {"mu": -0.1}, {"gamma": 0.34}, {"zeta": 0.9},
            {"object": "brick"}, {"sigma0": 0.0}, {"beta_a": -1.0}]
)
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        slider(**bad)


def test_dt_must_be_zero():
    with pytest.raises(ValueError, match="dt"):
        slider(dt=0.001)


def test_object_preset_and_override():
    b = slider(object="plastic_bottle", mu=0.5)
    from blocks.contact import PC_BETA_A, PC_MU
    p = b.kernel.p[4:]
    assert p[PC_MU] == 0.5 and p[PC_BETA_A] == 1.963e7
