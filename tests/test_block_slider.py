"""Slider plant (1)-(2): stick, LuGre slip steady state, friction bound (also when g falls: R3),
wrench identity and the inertial wrench along the CoR's LS point (R2)."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slipsim.blocks.paper.contact import contact_params, estimate_cor, max_friction_torque, viscous_coefficient, \
    contact_radius, slippage_indicator_static, cor_direction, quasi_static_grasp_force
from slipsim.blocks.paper.slider import rotation_share, slider, slider_stiffness, slider_terms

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
    b = slider(c_tilde_max=1.5, **kw)  # the bound at fixed g; 1.5 reaches it within the ramp

    def u(t):
        r = min(t / 0.3, 1.0) if t < 0.9 else max(0.2, 1.0 - (t - 0.9) / 0.3)
        return [0.0, 0.01 * r, FN] if kind == "torque" else [8.0 * r, 0.0, FN]

    ratio, slipped, sol = _ratio_along(b, u, 1.5)
    assert slipped  # the ramp does reach the slip regime
    assert ratio.max() <= 1.0 + 1e-9
    assert ratio.max() > 0.999  # and the bound is reached while sliding


def test_friction_bound_when_g_drops_while_sliding():
    """f_n drops (30 N/s) under a load that slides: sigma0|z| follows the falling bound g with the
    relaxation lag (|dg/dt|/g)/r (R3); the paper's (1) (relax_rate = 0) overshot to 1.148."""
    def u(t):
        fn = 5.0 if t < 0.2 else max(2.0, 5.0 - 30.0 * (t - 0.2))
        return [1.0, 0.004, fn]

    b = slider()
    ratio, slipped, sol = _ratio_along(b, u, 0.6)
    assert slipped
    # relaxation lag bound: the largest relative fall rate of g over the drop, divided by r
    gs = np.array([slider_terms(x, np.array(u(t), float), b.kernel.p)[2] for t, x in zip(sol.t, sol.y.T)])
    fall = np.max(-np.gradient(gs, sol.t) / gs)
    assert ratio.max() <= 1.0 + 1.2 * fall / 1000.0  # measured 1.0098 (lag bound 1.012)
    assert np.all(ratio[sol.t > 0.32] <= 1.0 + 1e-6)  # on the bound 10 relaxation times after the drop
    old, slipped, _ = _ratio_along(slider(relax_rate=0.0), u, 0.6)
    assert 1.1 < old.max() < 1.25  # the paper's (1): the excess the relaxation removes (1.148)


def _rest_then_release(relax_rate, load=(0.5, 0.002), t_end=1.0):
    """At rest (exact equilibrium, sigma0 z = tau_e) under a load at f_n = 5 N (S = 0.55),
    then f_n ramps at -10 N/s to 2 N (S = 1.69: below the slip force 3.07 N) and is held."""
    b = slider(relax_rate=relax_rate)
    k = b.kernel
    f_ext, tau_ext = load

    def fn(t):
        return 5.0 if t < 0.1 else max(2.0, 5.0 - 10.0 * (t - 0.1))

    def u(t):
        return [f_ext, tau_ext, fn(t)]

    te0 = slider_terms(np.zeros(4), np.array(u(0.0)), k.p)[4]
    ts = np.linspace(0.0, t_end, 2001)
    sol = simulate(b, u, t_end, x0=[te0 / CONTACT.sigma0, 0.0, 0.0, 0.0], t_eval=ts)
    assert sol.success
    terms = [slider_terms(x, np.array(u(t), float), k.p) for t, x in zip(sol.t, sol.y.T)]
    ratio = np.array([CONTACT.sigma0 * abs(x[0]) / tm[2] for x, tm in zip(sol.y.T, terms)])
    return sol, ratio, terms


def test_grip_released_at_rest_breaks_away_forward():
    """R3: with the object at rest and f_n lowered below the slip force, the plant breaks away in
    the direction of the load torque and S = sigma0|z|/g stays at its bound 1."""
    assert float(quasi_static_grasp_force(0.5, 0.002, CONTACT, s_ref=1.0, c_tilde_max=1.5)) == pytest.approx(
        3.07, abs=0.01)
    sol, ratio, terms = _rest_then_release(1000.0)
    t, w, theta = sol.t, sol.y[1], sol.y[2]
    tau_e = np.array([tm[4] for tm in terms])
    assert np.all(tau_e > 0)
    assert np.all(np.isfinite(sol.y))
    assert ratio.max() <= 1.0 + 0.01  # during the ramp: lag (|dg/dt|/g)/r ~ 0.006
    assert np.all(ratio[t > 0.42] <= 1.0 + 1e-6)  # after the ramp + 20 relaxation times
    # breakaway forward: omega grows with the sign of tau_e, theta advances
    assert w[-1] > 1e-3 and theta[-1] > 1e-3
    assert np.all(w[t > 0.3] > 0)
    # and settles at the LuGre steady slide sigma1 omega = tau_e - g of the final grip
    ct, c, g, s1, te, *_ = terms[-1]
    assert s1 * w[-1] == pytest.approx(te - g, rel=1e-3)


def test_paper_eq1_keeps_the_unphysical_rest_state():
    """relax_rate = 0 is the paper's (1): the same release leaves the object at rest with S = 1.7,
    creeping backwards (the artefact R3 removes)."""
    sol, ratio, _ = _rest_then_release(0.0)
    assert ratio[-1] > 1.6
    assert sol.y[2, -1] < 0 and abs(sol.y[2, -1]) < 1e-5  # a microscopic backward creep, no breakaway


@pytest.mark.parametrize("mass", [0.0, 0.3])
def test_output_wrench_identity_tau_minus_c_ft_is_y(mass):
    contact = contact_params("small_resin_block")
    b = slider(object="small_resin_block", mass=mass)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = np.array([rng.normal(0, 2e-4), rng.normal(0, 0.5), 0.0, 0.0])
        u = np.array([rng.normal(0, 2.0), rng.normal(0, 0.01), rng.uniform(0.2, 16.0)])
        y = outputs(b, x, u)
        c = y[4] * float(contact_radius(u[2], contact))
        assert y[1] - c * y[0] == pytest.approx(y[5], rel=1e-12, abs=1e-15)
        # the inertial wrench J_c omega_dot (d_f, d_tau) along the LS point of the CoR (R2)
        ctl, cc, g, s1, te, zd, wd, yy = slider_terms(x, u, b.kernel.p)
        Jc = 7.4e-4 + mass * cc**2
        df, dtau = cor_direction(u[2], ctl, contact)
        k = rotation_share(ctl, u, b.kernel.p)  # R4: 1 unless the load's CoR is saturated
        if k < 1.0:
            dtau *= k
            df = (dtau - 1.0) / cc
        assert y[0] == pytest.approx(u[0] - Jc * wd * df, rel=1e-12, abs=1e-12)
        assert y[1] == pytest.approx(u[1] - Jc * wd * dtau, rel=1e-12, abs=1e-15)


def test_at_rest_the_sensor_sees_the_load():
    b = slider(mass=0.3)
    u = np.array([1.0, 0.002, FN])
    te = slider_terms(np.zeros(4), u, b.kernel.p)[4]
    y = outputs(b, [te / CONTACT.sigma0, 0.0, 0.0, 0.0], u)
    np.testing.assert_allclose(y[:2], u[:2], rtol=1e-12)


def test_translation_accelerates_as_a_point_mass():
    """R2: a pure force (c~ saturated at 100: translation), J ~ 0, mass m: the contact centre
    (velocity -omega c) accelerates as a point mass, m a = f_ext - f_t, within 1 %. The old
    pure couple made it as heavy as J/c^2. beta_A small, so that the viscous term (17), which grows
    as c~^2, does not hide the inertia (dry friction only)."""
    m, fn = 0.25, 2.0
    b = slider(J=1e-9, mass=m, c_tilde_max=100.0, beta_a=1e3)
    w_load = 1.5 * CONTACT.mu * fn  # 1.5x the Coulomb limit
    u = [w_load, 0.0, fn]
    ts = np.linspace(0.0, 0.3, 301)
    sol = simulate(b, lambda t: u, 0.3, t_eval=ts)
    assert sol.success
    ct0, c, *_ = slider_terms(sol.y[:, 0], np.array(u), b.kernel.p)
    assert ct0 == -100.0
    v = -sol.y[1] * c  # velocity of the contact centre along the load
    a = np.gradient(v, ts)
    f_t = np.array([outputs(b, x, u)[0] for x in sol.y.T])
    sl = slice(5, 295)  # away from the one-sided differences at the ends
    assert np.all(a[sl] > 0)
    np.testing.assert_allclose(m * a[sl], (w_load - f_t)[sl], rtol=0.01)
    # once z sits at g/sigma0 the friction is the Coulomb value mu f_n: a = (W - mu f_n)/m
    assert f_t[-1] == pytest.approx(CONTACT.mu * fn, rel=0.01)
    # (measured 1.06 % low at 0.29 s: z still creeps towards its bound, sigma_z zdot)
    assert a[-10] == pytest.approx((w_load - CONTACT.mu * fn) / m, rel=0.02)


def test_rotation_inertia_is_a_pure_couple():
    """R2: a pure torque (c~ = 0): the inertial wrench is a couple J omega_dot (mass plays no role)."""
    b = slider(mass=0.5)
    u = [0.0, 0.01, FN]
    ts = np.linspace(0.0, 0.05, 51)
    sol = simulate(b, lambda t: u, 0.05, t_eval=ts)
    assert sol.y[1, -1] > 5e-3  # sliding, still accelerating
    assert slider_terms(sol.y[:, -1], np.array(u), b.kernel.p)[6] > 0.01
    for x in sol.y.T:
        y = outputs(b, x, u)
        wd = slider_terms(x, np.array(u), b.kernel.p)[6]
        assert y[4] == 0.0 and y[0] == 0.0
        assert y[1] == pytest.approx(0.01 - 7.4e-4 * wd, rel=1e-12, abs=1e-16)


@pytest.mark.parametrize("load", [(2.0, 0.012), (3.0, 0.008)])
def test_sensed_cor_tracks_the_plant_during_a_slip_transient(load):
    """R2: the CoR estimated from the output wrench (13)-(15) during a fast slip onset (load ramped
    in 5 ms beyond g) stays close to the plant's c~; the old output (f_ext, tau_ext - J omega_dot)
    moved it by up to 0.16 / 0.38 (measured new: 0.011 / 0.035)."""
    b = slider()
    k = b.kernel

    def u(t):
        r = min(t / 0.005, 1.0)
        return [load[0] * r, load[1] * r, FN]

    ts = np.linspace(0.0, 0.5, 1001)
    sol = simulate(b, u, 0.5, t_eval=ts)
    new, old, ct = [], [], []
    for t, x in zip(sol.t, sol.y.T):
        uu = np.array(u(t), float)
        tm = slider_terms(x, uu, k.p)
        new.append(outputs(b, x, uu)[:2])
        old.append([uu[0], uu[1] - (tm[4] - tm[7])])
        ct.append(tm[0])
    new, old, ct = np.array(new), np.array(old), np.array(ct)
    assert sol.y[1, -1] > 0.005  # it slides
    err_new = np.abs(estimate_cor(new[:, 0], new[:, 1], FN, CONTACT, c_tilde_max=1.5) - ct).max()
    err_old = np.abs(estimate_cor(old[:, 0], old[:, 1], FN, CONTACT, c_tilde_max=1.5) - ct).max()
    assert err_new < 0.05
    assert err_old > 8 * err_new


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


@pytest.mark.parametrize("mass", [0.0, 0.4])
def test_stiffness_matches_numerical_jacobian(mass):
    b = slider(mass=mass)
    k = b.kernel
    # the last two points lie beyond the bound g/sigma0 (relaxation r active, R3)
    for x, u in (([2.4e-4, 0.3, 0, 0], [1.0, 0.006, FN]), ([-3e-4, -2.0, 0, 0], [-1.0, -0.01, 2.0]),
                 ([1e-4, 0.0, 0, 0], [1.0, 0.002, FN]), ([6e-4, 0.3, 0, 0], [1.0, 0.006, FN]),
                 ([-6e-4, 0.0, 0, 0], [1.0, 0.002, FN])):
        x = np.array(x, float)
        u = np.array(u, float)
        if x[1] == 0.0:
            # at the |omega| kink the stick rule (sign(0) = 0) is the mean of both one-sided slopes
            J = 0.5 * (_jacobian(k, x, u, +1.0) + _jacobian(k, x, u, -1.0))
        else:
            J = _jacobian(k, x, u)
        rate = float(np.max(np.abs(np.linalg.eigvals(J))))
        assert slider_stiffness(x, u, k.p) == pytest.approx(rate, rel=1e-4)
    # stick at z = 0: fast root ~ (sigma1 + sigma_z)/J_c, J_c = J + m c^2
    ctl, c, g, s1, *_ = slider_terms(np.zeros(4), np.array([1.0, 0.002, FN]), k.p)
    assert slider_stiffness(np.zeros(4), np.array([1.0, 0.002, FN]), k.p) == pytest.approx(
        (s1 + 2.0) / (7.4e-4 + mass * c**2), rel=0.01)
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
    "bad", [{"J": 0.0}, {"mass": -0.1}, {"relax_rate": -1.0}, {"c_tilde_max": 0.0}, {"mu": -0.1}, {"gamma": 0.34}, {"zeta": 0.9},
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
    from slipsim.blocks.paper.contact import PC_BETA_A, PC_MU
    p = b.kernel.p[4:]
    assert p[PC_MU] == 0.5 and p[PC_BETA_A] == 1.963e7


def test_coulomb_limit_of_a_pure_tangential_load_by_2():
    """Issue #10 part 2, eq. (3), over generated objects and forces: a pure tangential
    load admits a steady slide of (2) (bristles at their bound, tau_e > g) iff it
    exceeds mu f_n, within 1 %: 0.99 mu f_n none, 1.01 mu f_n one. With the
    estimator's saturation 1.5 the plant's limit was 1.052 mu f_n."""
    from slipsim.blocks.paper.contact import OBJECTS, contact_params

    rng = np.random.default_rng(10)
    for _ in range(60):
        obj = rng.choice((None,) + tuple(OBJECTS))
        f_n = float(np.exp(rng.uniform(np.log(0.2), np.log(16.0))))
        cp = contact_params(obj)
        for kw, lo, hi in (({}, 0.99, 1.01), ({"c_tilde_max": 1.5}, 1.04, 1.06)):
            k = slider(**({} if obj is None else {"object": obj}), **kw).kernel
            for frac, slides in ((lo, False), (hi, True)):
                u = np.array([frac * cp.mu * f_n, 0.0, f_n])
                ct, c, g, s1, te, *_ = slider_terms(np.zeros(4), u, k.p)
                assert (te > g) == slides, (obj, f_n, kw, frac)


@pytest.mark.parametrize("obj, f_n", [(None, 1.0), pytest.param("aluminum_can", 0.4, marks=pytest.mark.slow)])
def test_coulomb_limit_in_time(obj, f_n):
    """The same in time, scipy's Radau on the block's kernel (not our simulator): 0.95
    mu f_n comes to rest, 1.05 mu f_n slides at the steady rate (tau_e - g)/sigma1 of (2).
    Within 1 % of the limit the reduced model creeps for tens of seconds either way
    (blocks/paper/slider.py, "Coulomb's limit")."""
    from scipy.integrate import solve_ivp

    from slipsim.blocks.paper.contact import contact_params

    cp = contact_params(obj)
    T = 20.0

    def run(frac):
        k = slider(**({} if obj is None else {"object": obj})).kernel
        u = np.array([frac * cp.mu * f_n, 0.0, f_n])
        out = np.empty(4)

        def f(t, x):
            k.step(t, x, np.array([u[0] * min(t / 0.2, 1.0), 0.0, f_n]), k.p, out)
            return out.copy()

        s = solve_ivp(f, (0.0, T), np.zeros(4), method="Radau", rtol=1e-8, atol=1e-12)
        assert s.success
        ct, c, g, s1, te, *_ = slider_terms(np.zeros(4), u, k.p)
        return np.abs(s.y[1]), s.t, (te - g) / s1

    w, t, _ = run(0.95)
    assert w[-1] < 0.05 * w.max() and w[-1] <= w[-10]  # coming to rest
    hold = w[-1]
    w, t, w_ss = run(1.05)
    # sliding, settling from above on (2)'s rate (the bristles reach their bound at the
    # slow rate sigma0 |omega| / g), well above the decaying hold
    assert 0.95 * w_ss < w[-1] < 2.0 * w_ss and w[-1] > 2.0 * hold


def _deriv(b, x, u):
    out = np.empty(4)
    b.kernel.step(0.0, np.asarray(x, float), np.asarray(u, float), b.kernel.p, out)
    return out


@pytest.mark.parametrize("obj", ["small_resin_block", "aluminum_can", None])
def test_object_turns_about_the_true_cor(obj):
    """R4 over generated loads (both signs, torques from 0 to beyond the LS): the object's
    rotation rate theta' is omega c~_sat / c~_true (c~ of (13)-(15) unsaturated), the slip rate
    omega c is unchanged; unsaturated loads give theta' = omega exactly; a pure force does not
    turn the object; tau - c f_t = y holds (the sensed inertial torque shrinks by the same share)."""
    kw = {} if obj is None else {"object": obj}
    contact = contact_params(obj) if obj else CONTACT
    b = slider(mass=0.3, **kw)
    rng = np.random.default_rng(4)
    n_sat = 0
    for _ in range(300):
        fn = float(np.exp(rng.uniform(np.log(0.2), np.log(20.0))))
        f = float(rng.choice([-1, 1]) * rng.uniform(0.0, 1.2) * contact.mu * fn)
        tau = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-9, -2))
        x = np.array([rng.normal(0, 2e-4), rng.normal(0, 0.3), 0.0, 0.0])
        u = np.array([f, tau, fn])
        ct_sat, c = slider_terms(x, u, b.kernel.p)[:2]
        ct_true = estimate_cor(f, tau, fn, contact, c_tilde_max=np.inf)
        d = _deriv(b, x, u)
        assert d[3] == pytest.approx(x[1] * c, rel=1e-12, abs=1e-300)
        if abs(ct_true) < 10.0:
            assert d[2] == x[1]
        else:
            n_sat += 1
            assert d[2] == pytest.approx(x[1] * ct_sat / ct_true, rel=1e-9, abs=1e-300)
            assert 0.0 <= d[2] / x[1] <= 1.0
        y = outputs(b, x, u)
        assert y[1] - c * y[0] == pytest.approx(y[5], rel=1e-10, abs=1e-15)
    assert 50 < n_sat < 250  # both regimes were drawn
    d = _deriv(b, [1e-4, 0.2, 0.0, 0.0], [3.0, 0.0, 5.0])  # pure force: slides, does not turn
    # tau = 0 is c~_true = CTILDE_INF (1e6, the contact module's finite "infinity"): 10/1e6 of omega
    assert abs(d[2]) <= 1.0001e-5 * 0.2 and d[3] != 0.0


def test_sliding_pendulum_settles_at_the_vertical():
    """R4 regression (issue #10): a load sliding down with its CoG lever near the vertical.
    Before R4 the saturated CoR (10) made it turn at omega (0.025 rad/s) while translating,
    the torque crossed 0, the plant's c~ flipped between +-10 and the run stopped with more than
    100000 substeps (exp. 2 loop, 0.80 kg small resin block on a 6.2 mm lever). Now the
    rotation slows as the torque vanishes: phi -> 0 from one side, no sign chatter."""
    w, lever, fn = 3.9, 6.2e-3, 5.2  # N per finger, m, N: S about 0.99 (slides slowly)
    contact = contact_params("small_resin_block")
    b = slider(object="small_resin_block", mass=0.4)

    def f(t, x):
        phi = 0.02 - x[2]
        return _deriv(b, x, [w, w * lever * math.sin(phi), 0.97 * w / contact.mu])

    sol = solve_ivp(f, (0.0, 3.0), np.zeros(4), method="Radau", rtol=1e-8, atol=1e-12)
    assert sol.success and sol.nfev < 20000
    phi = 0.02 - sol.y[2]
    assert np.all(phi > 0.0)  # approaches the vertical, never crosses it
    assert sol.y[3, -1] < -1e-4  # while the object keeps sliding down (m)
