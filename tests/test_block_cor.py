"""CoR estimator: (13)-(15), c = c~ rho, y = tau - c f_t (20); limits, signs, hold."""

import numpy as np
import pytest

from slipsim.blocks.paper.contact import contact_params, contact_radius, estimate_cor
from slipsim.blocks.paper.cor_estimator import cor_estimator, side_band_for_noise
from slipsim.blocks.paper.slider import slider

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
    from slipsim.blocks.paper.slider import slider_terms

    pl = slider(object="small_resin_block")
    est = cor_estimator(object="small_resin_block", c_tilde_max=10.0)  # the plant saturates at 10 (Coulomb)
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


# --- torque dead band (tau_deadband): noise-robust side of the CoR ---------------------

STD_F, STD_TAU = 0.1 / 3, 0.002 / 3  # the sensor block's default noise (blocks/sensor.py)
B5 = 5 * STD_TAU  # the band the docstring recommends for that noise


def _run(b, f_t, tau, f_n):
    """Step the discrete estimator through sample arrays; (c~, c, y) per sample."""
    k = b.kernel
    x = k.x0.copy()
    nxt, y = np.empty(x.size), np.empty(3)
    res = np.empty((len(f_t), 3))
    for i in range(len(f_t)):
        u = np.array([f_t[i], tau[i], f_n[i]])
        k.output(0.0, x, u, k.p, y)
        res[i] = y
        k.step(0.0, x, u, k.p, nxt)
        x[:] = nxt
    return res


def _noisy(f_t, tau, f_n, n, seed=7):
    """The sensor's seeded default noise (blocks.noise, as the sensor block draws it)."""
    from slipsim.blocks.library.noise import gauss

    e = np.array([[gauss(float(seed), float(k), j) for j in range(3)] for k in range(n)])
    return f_t + STD_F * e[:, 0], tau + STD_TAU * e[:, 1], f_n + STD_F * e[:, 2]


@pytest.mark.parametrize("obj, f_t, f_n", [("big_resin_block", 3.4084, 5.0),  # exp. 1
                                           ("aluminum_can", 0.24, 0.42)])     # exp. 4, empty
def test_deadband_keeps_side_under_default_noise(obj, f_t, f_n):
    """A load 0.2 mm off its CoG (the paper's 'almost no torque'), 10 s of the sensor's
    default noise at 500 Hz: without a band c~ changes side and y jumps by about
    2|c~| rho f_t; with 5 sigma_tau the side changes only where that jump is below g (18),
    never for exp. 1's load, and y moves by the noise."""
    n = 5000
    ft, tau, fn = _noisy(f_t, 0.0002 * f_t, f_n, n)
    from slipsim.blocks.paper.contact import nb_g, pack

    T = contact_params(obj)
    rho = float(contact_radius(f_n, T))
    old = _run(cor_estimator(object=obj, tau_deadband=0.0), ft, tau, fn)
    new = _run(cor_estimator(object=obj, tau_deadband=B5), ft, tau, fn)
    assert np.sum(np.diff(np.sign(old[:, 0])) != 0) >= 2  # the problem: side flips
    # with the band a flip is left only where it moves y by 2|c f_t| <= g (18)
    c = new[:, 1]
    pc = pack(T)
    g = np.array([nb_g(fn[i], new[i, 0], pc) for i in range(n)])
    flips = np.nonzero(np.diff(np.sign(new[:, 0])) != 0)[0] + 1
    assert np.all((2 * np.abs(c * ft) <= g)[flips] | (np.abs(tau) > B5)[flips])
    if obj == "big_resin_block":  # exp. 1: S ~ 0.8 near translation, every flip matters
        assert flips.size == 0  # the side of the first sample, kept for 10 s
    else:  # the empty can: the flips left are harmless and far fewer
        assert flips.size < 0.8 * np.sum(np.diff(np.sign(old[:, 0])) != 0)
    # |c~| is (13)-(15) of the measured wrench in both: only the side is held
    np.testing.assert_array_equal(np.abs(new[:, 0]), np.abs(old[:, 0]))
    # y between samples: with the band it moves by the noise only (4.5 sigma of a
    # difference of two samples of tau - c f_t); a flip of the saturated CoR puts
    # 2 c~max rho f_t into one sample (big block: 28 N*mm, 40 g at 5 N)
    dy_new = np.max(np.abs(np.diff(new[:, 2])))
    assert dy_new < 2 * 4.5 * (STD_TAU + 1.5 * rho * STD_F)
    jump = 2 * 1.5 * rho * f_t
    if jump > 5 * dy_new:  # the big block (the can's jump, 1 N*mm, hides in the noise)
        assert np.max(np.abs(np.diff(old[:, 2]))) > 0.9 * jump


def test_deadband_hysteresis_by_hand():
    """Schmitt trigger on tau: the side changes only when |tau| > b with the other sign."""
    b = 0.002
    est = cor_estimator(object="big_resin_block", tau_deadband=b)
    taus = np.array([0.0005, -0.0015, 0.001, -0.0019, -0.0021, 0.0015, -0.001, 0.0025, 0.0, -0.002])
    ft = np.full(len(taus), 3.4)
    fn = np.full(len(taus), 5.0)
    res = _run(est, ft, taus, fn)
    rule = -np.sign(ft) * np.sign(taus)  # the paper's sign rule (13)
    # first sample: sign rule; then held until -0.0021 (unsaturated at 3.4 N, 5 N), held, +0.0025
    expect = np.array([rule[0]] * 4 + [rule[4]] * 3 + [rule[7]] * 3)
    np.testing.assert_array_equal(np.sign(res[:, 0]), expect)
    T = contact_params("big_resin_block")
    mag = np.abs([float(estimate_cor(3.4, t, 5.0, T, c_tilde_max=1.5)) for t in taus])
    np.testing.assert_allclose(np.abs(res[:, 0]), mag, rtol=0, atol=0)
    rho = float(contact_radius(5.0, T))
    np.testing.assert_allclose(res[:, 2], taus - res[:, 0] * rho * ft, rtol=1e-13, atol=1e-16)
    # from no load (c~_prev = 0) the side is free: the sign rule, even inside the band
    assert np.sign(out(est, 3.4, -0.001, 5.0, c_prev=0.0)[0]) == 1.0
    # a genuine reversal (pivot through the vertical): the side follows once |tau| > b
    sweep = np.linspace(0.01, -0.01, 201)
    r = _run(est, np.full(201, 3.4), sweep, np.full(201, 5.0))
    switch = np.nonzero(np.sign(r[:, 0]) != np.sign(r[0, 0]))[0]
    assert sweep[switch[0]] < -b and sweep[switch[0] - 1] >= -b
    assert np.all(np.diff(switch) == 1)  # switched once, stays


def _paper_sides(ft, tau, fn, b):
    """The paper's (13) sequence by hand: nb_cor's |c~|, the side -sign(f_t) sign(tau);
    at tau = 0 exactly (no side in (13)) the previous side where a flip would matter."""
    from slipsim.blocks.paper.contact import nb_cor, nb_g, nb_radius

    from slipsim.blocks.paper.cor_estimator import COR_ESTIMATOR

    pc = b.kernel.p[COR_ESTIMATOR.layout.index("contact"):]
    cmax = b.kernel.p[0]
    out = np.empty(len(ft))
    c_prev = 0.0
    for i in range(len(ft)):
        ct = nb_cor(ft[i], tau[i], fn[i], c_prev, cmax, pc)
        if ct != 0.0 and tau[i] != 0.0 and ft[i] != 0.0:
            ct = -np.sign(ft[i]) * np.sign(tau[i]) * abs(ct)
        elif ct != 0.0 and c_prev != 0.0 and np.sign(ct) != np.sign(c_prev):
            if 2 * abs(ct) * nb_radius(fn[i], pc) * abs(ft[i]) > nb_g(fn[i], ct, pc):
                ct = -ct
        out[i] = c_prev = ct
    return out


def test_side_tol_zero_is_the_papers_sign_rule_exactly():
    """side_tol 0, band 0 and no side filter give the paper's (13) sample by sample on
    random wrench sequences with sign changes, saturated and unsaturated CoRs and
    near-zero torques: in particular a saturated c~ follows the torque's sign (issue #10:
    it used to keep its side for ever). A band changes these outputs (the test can fail)."""
    rng = np.random.default_rng(11)
    n = 3000
    scale = rng.choice([1e-6, 1e-4, 1e-3, 1e-2], size=n)
    ft = rng.normal(0.5, 1.5, n) * rng.choice([1.0, 1e-13], size=n, p=[0.97, 0.03])
    tau = rng.normal(0.0, 1.0, n) * scale * rng.choice([1.0, 0.0], size=n, p=[0.95, 0.05])
    fn = rng.uniform(0.2, 20.0, n)
    for kw in ({}, {"tau_deadband": 0.0, "tau_side": 0.0}, {"c_tilde_max": 100.0}):
        b = cor_estimator(object="small_resin_block", side_tol=0.0, **kw)
        got = _run(b, ft, tau, fn)
        np.testing.assert_array_equal(got[:, 0], _paper_sides(ft, tau, fn, b))
        sat = np.abs(got[:, 0]) >= b.kernel.p[0]
        assert np.any(sat[1:] & (np.sign(got[1:, 0]) != np.sign(got[:-1, 0])))  # saturated flips
        other = _run(cor_estimator(object="small_resin_block", tau_deadband=0.002, side_tol=0.0, **{
            k: v for k, v in kw.items() if k != "tau_deadband"}), ft, tau, fn)
        assert not np.array_equal(other, got)
    assert cor_estimator().param_values["tau_deadband"] == 0.0
    assert cor_estimator().param_values["tau_side"] == 0.0
    assert cor_estimator().param_values["side_tol"] == 0.005


@pytest.mark.parametrize("tau_side, band", [(0.0, 0.0), (0.0, 5 * STD_TAU), (0.1, None)])
def test_static_load_brings_the_side_back(tau_side, band):
    """Issue #10, part 1: a saturated CoR on the wrong side (after a twist that flipped
    the sensed torque) returns to the load's side once the load is static, for every
    setting of the side rule (paper's, band, band + filter) whose band is below the
    load's torque; the side of a static load is then -sign(f_t) sign(tau)."""
    b = band if band is not None else side_band_for_noise(STD_TAU, tau_side=tau_side)
    est = cor_estimator(object="small_resin_block", tau_deadband=b, tau_side=tau_side)
    n0, n1, n2 = 200, 150, 1500
    f_t = np.full(n0 + n1 + n2, 2.94)  # 0.6 kg on two fingers
    tau_l = max(1.2e-3, 2.0 * b)  # the static load's torque, beyond the band
    tau = np.r_[np.full(n0, tau_l), np.full(n1, -3e-3 - 2 * b), np.full(n2, tau_l)]
    res = _run(est, f_t, tau, np.full(f_t.size, 5.2))
    load_side = -np.sign(2.94) * np.sign(tau_l)
    assert np.sign(res[n0 + n1 - 1, 0]) == -load_side  # the twist did flip it
    assert np.all(np.sign(res[-n2 // 2:, 0]) == load_side)  # and the static load undid it


def test_side_filter_by_hand():
    """tau_s is the first-order low-pass of tau: alpha = dt/(T + dt), tau_s of a step."""
    dt, T = 0.002, 0.1
    est = cor_estimator(object="big_resin_block", tau_side=T, dt=dt)
    a = dt / (T + dt)
    assert est.kernel.p[2] == pytest.approx(a)
    k = est.kernel
    x, nxt = k.x0.copy(), np.empty(2)
    for i in range(50):
        k.step(0.0, x, np.array([3.0, 0.002, 5.0]), k.p, nxt)
        x[:] = nxt
    assert x[1] == pytest.approx(0.002 * (1 - (1 - a) ** 50), rel=1e-12)
    # sigma of tau_s for white noise, against a sample
    from slipsim.blocks.library.noise import gauss

    e = np.array([gauss(3.0, float(i), 1) for i in range(40000)])
    tf, s = 0.0, []
    for v in e:
        tf += a * (v - tf)
        s.append(tf)
    assert np.std(s[500:]) == pytest.approx(side_band_for_noise(1.0, tau_side=T, n_sigma=1.0), rel=0.05)
    assert cor_estimator().nstates == 1 and est.nstates == 2


@pytest.mark.parametrize("bad", [-1e-4, float("nan"), float("inf"), "0.002", True])
@pytest.mark.parametrize("name", ["tau_deadband", "tau_side", "side_tol", "tau_cor"])
def test_bad_deadband(bad, name):
    with pytest.raises(ValueError, match=name):
        cor_estimator(**{name: bad})


def test_cor_filter_against_scipy_lfilter():
    """tau_cor: |c~| is (13)-(15) of the first-order low-pass of (f_t, tau) (scipy's lfilter
    of the same difference equation, then the numpy layer of the contact module), y (20)
    is tau - c f_t of the sample; generated wrench sequences (loads, both torque signs,
    noise), the side rule off so that the sign is the paper's on tau itself."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(33)
    cp = contact_params("plastic_bottle")
    for case in range(4):
        n = 400
        f_t = rng.uniform(0.5, 5.0) * (1.0 + 0.05 * np.sin(np.arange(n) / 40.0)) + rng.normal(0, STD_F, n)
        tau = rng.choice([-1, 1]) * rng.uniform(0.2e-3, 3e-3) + rng.normal(0, STD_TAU, n)
        f_n = np.full(n, rng.uniform(3.0, 12.0))
        T = rng.uniform(0.05, 1.0)
        b = cor_estimator(object="plastic_bottle", tau_cor=T, side_tol=0.0, c_tilde_max=10.0)
        a = 0.002 / (T + 0.002)
        assert b.nstates == 3 and b.kernel.p[4] == pytest.approx(a)
        fc = lfilter([a], [1.0, a - 1.0], f_t)
        tc = lfilter([a], [1.0, a - 1.0], tau)
        got = _run(b, f_t, tau, f_n)
        mag = np.abs(estimate_cor(fc, tc, f_n, cp, c_tilde_max=10.0))
        side = -np.sign(f_t) * np.sign(tau)
        np.testing.assert_allclose(got[:, 0], side * mag, rtol=1e-9, atol=1e-12)
        rho = contact_radius(f_n, cp)
        np.testing.assert_allclose(got[:, 2], tau - got[:, 0] * rho * f_t, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_cor_filter_keeps_y_of_a_noisy_near_translation(seed):
    """Issue #10: near-translations (c~ 2-8 with the saturation at 10, torques 0.4-1 N*mm,
    beyond the side band) under the sensor's default noise, the side rule as in a noisy
    diagram (tau_side 0.1 s, band 5 sigma of tau_s). Without the filter the sample-to-
    sample change of y (20), what the observer (21)-(22) reads as slip, is many times that
    of y with the load's exact c (dy/dtau grows as c~^2); with tau_cor = 0.5 s it is within
    10 % of it, and the mean |c~| is the noiseless one within 5 %."""
    rng = np.random.default_rng(seed)
    cp = contact_params("big_resin_block")
    side = {"tau_side": 0.1, "tau_deadband": side_band_for_noise(STD_TAU, tau_side=0.1)}
    n, done = 5000, 0
    while done < 3:
        ft0 = rng.uniform(1.5, 5.0)
        tau0 = rng.choice([-1, 1]) * rng.uniform(0.4e-3, 1.0e-3)
        fn0 = rng.uniform(3.0, 8.0)
        ct0 = float(estimate_cor(ft0, tau0, fn0, cp, c_tilde_max=10.0))
        if not 2.0 < abs(ct0) < 8.0:
            continue
        done += 1
        c0 = ct0 * float(contact_radius(fn0, cp))
        f_t, tau, f_n = _noisy(np.full(n, ft0), np.full(n, tau0), np.full(n, fn0), n, seed=seed + 10 * done)
        dy_exact = np.std(np.diff(tau - c0 * f_t)[n // 2:])  # y's own noise with the load's CoR
        raw = _run(cor_estimator(object="big_resin_block", c_tilde_max=10.0, **side), f_t, tau, f_n)
        filt = _run(cor_estimator(object="big_resin_block", c_tilde_max=10.0, tau_cor=0.5, **side), f_t, tau, f_n)
        k = n // 2  # well after the filter's start (3 T = 750 samples)
        assert np.std(np.diff(raw[k:, 2])) > 3.0 * dy_exact
        assert np.std(np.diff(filt[k:, 2])) < 1.1 * dy_exact
        assert abs(np.mean(np.abs(filt[k:, 0])) - abs(ct0)) < 0.05 * abs(ct0)
