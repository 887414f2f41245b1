"""Observer (21)-(22): convergence to the plant's omega at 500 Hz, RK4 vs fine integration,
stability warning and check."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slipsim.blocks.paper.contact import contact_params, max_friction_torque, viscous_coefficient, contact_radius
from slipsim.blocks.paper.observer import (
    ObserverStepWarning,
    check_observer_step,
    observer,
    observer_deriv,
    observer_rk4,
    observer_substeps,
    rk4_amplification,
)
from slipsim.blocks.paper.slider import slider
from slipsim.blocks.paper.slider import slider_terms as _slider_terms

FN = 5.0
DT = 0.002
T1 = contact_params()


def plant_samples(load, t_end, fn=FN, **kw):
    """Simulate the slider (Radau, tight tolerances); sample y, c~, omega at 500 Hz."""
    b = slider(**kw)
    k = b.kernel
    d = np.empty(4)

    def u(t):
        f, tq = load(t)
        return np.array([f, tq, fn])

    def f(t, x):
        k.step(t, x, u(t), k.p, d)
        return d.copy()

    sol = solve_ivp(f, (0, t_end), k.x0, method="Radau", rtol=1e-9, atol=1e-13, dense_output=True,
                    max_step=DT)
    ts = np.arange(0, t_end + 1e-12, DT)
    y = np.empty(8)
    out = []
    for t in ts:
        k.output(t, sol.sol(t), u(t), k.p, y)
        out.append(y.copy())
    return ts, np.array(out)


def run_observer(ob, ts, y, fn, ct):
    k = ob.kernel
    x = k.x0.copy()
    nxt = np.empty(2)
    xs = []
    for i in range(ts.size):
        xs.append(x.copy())  # outputs at hit i are the state (no feedthrough)
        k.step(ts[i], x, np.array([y[i], fn, ct[i]]), k.p, nxt)
        x = nxt.copy()
    return np.array(xs)


def ramp(f, tq, t_r=0.2):
    return lambda t: (f * min(t / t_r, 1.0), tq * min(t / t_r, 1.0))


def test_converges_in_stick_at_500hz():
    ts, P = plant_samples(ramp(1.0, 0.002), 1.0)
    ob = observer(omega0=0.05, z0=-1e-4)  # start wrong
    X = run_observer(ob, ts, P[:, 5], FN, P[:, 4])
    err = np.abs(X[:, 1] - P[:, 2])
    assert np.max(np.abs(P[ts > 0.5, 2])) < 1e-3  # the plant sticks
    # initial error 0.05 rad/s; below 1e-3 rad/s within 0.1 s and 1e-5 rad/s at the end
    assert err[0] == pytest.approx(0.05)
    assert np.all(err[ts >= 0.1] < 1e-3)
    assert np.all(err[ts >= 0.9] < 1e-5)
    # z_hat converges to the plant's z (sigma0 z -> load torque about the CoR)
    # z_hat follows at the slow stick root sigma0 b/(sigma1 + sigma_z b), b = 1 - sigma0|z|/g (~4 1/s)
    assert X[-1, 0] == pytest.approx(P[-1, 3], rel=5e-3)


@pytest.mark.parametrize("w0", [0.01, -0.01])
def test_converges_in_slip_at_500hz(w0):
    """Load ramped (0.2 s) beyond g: the plant slides; the observer starts with a wrong omega_hat."""
    ts, P = plant_samples(ramp(1.0, 0.006), 1.0)
    X = run_observer(observer(omega0=w0), ts, P[:, 5], FN, P[:, 4])
    w = P[:, 2]
    w_end = w[-1]
    err = np.abs(X[:, 1] - w)
    assert w_end > 5e-3 and np.ptp(w[-50:]) < 1e-3 * w_end  # steady slide at the end
    assert err[0] == pytest.approx(abs(w0))  # starts 2x the final slip velocity off
    assert np.all(err[ts >= 0.01] < 0.1 * w_end)  # within 10 % of omega after 10 ms
    assert np.all(err[ts >= 0.25] < 0.01 * w_end)  # 1 % once the ramp is over (lag ~1.5 % on it)
    assert np.all(err[ts >= 0.6] < 1e-3 * w_end)
    assert X[-1, 0] == pytest.approx(P[-1, 3], rel=1e-4)  # z_hat at the LuGre bound g/sigma0


def test_late_start_in_slip_needs_z_hat_to_reach_its_bound():
    """Started from rest in the middle of a slide, omega_hat is within 1 % of omega only once
    z_hat has climbed to g/sigma0 (it integrates omega_hat): about 0.35 s here."""
    ts, P = plant_samples(ramp(1.0, 0.006), 1.0)
    i0 = int(0.3 / DT)
    X = run_observer(observer(), ts[i0:], P[i0:, 5], FN, P[i0:, 4])
    w = P[i0:, 2]
    err = np.abs(X[:, 1] - w)
    t = ts[i0:] - ts[i0]
    assert err[0] == pytest.approx(w[0])
    assert np.all(err[t >= 0.4] < 0.01 * w[-1])
    assert np.any(err[t <= 0.3] > 0.01 * w[-1])


def test_slip_convergence_rate_is_l_sigma1():
    """The omega error decays at l sigma1 once z_hat sits at its bound (slip linearisation)."""
    g = float(max_friction_torque(FN, 0.0, T1))
    s1 = float(viscous_coefficient(FN, 0.0, T1))
    l = 1 / 7.4e-4
    w_true = 0.05
    y = g + s1 * w_true  # steady sliding about the contact centre
    zh, wh = g / T1.sigma0, 0.04
    errs = []
    for _ in range(5):
        zh, wh = observer_rk4(zh, wh, y, g, s1, T1.sigma0, T1.sigma_z, l, DT, 10)
        errs.append(abs(wh - w_true))
    rate = math.log(errs[0] / errs[-1]) / (4 * DT)
    assert rate == pytest.approx(l * s1, rel=0.02)  # 560 1/s with Table 1 at 5 N


@pytest.mark.parametrize("case", ["stick", "slip"])
def test_rk4_matches_fine_integration_of_continuous_form(case):
    load = ramp(1.0, 0.002) if case == "stick" else ramp(1.0, 0.006)
    ts, P = plant_samples(load, 0.3)
    ts, P = ts[::3][:40], P[::3][:40]  # 40 samples from the first 0.24 s, kept at 500 Hz below
    ts = np.arange(ts.size) * DT
    ob_d = observer(omega0=0.02)
    ob_c = observer(dt=0, omega0=0.02)
    Xd = run_observer(ob_d, ts, P[:, 5], FN, P[:, 4])
    kc = ob_c.kernel
    d = np.empty(2)
    x = kc.x0.copy()
    Xc = [x.copy()]
    for i in range(ts.size - 1):  # the continuous ODE with the same zero-order-held inputs
        u = np.array([P[i, 5], FN, P[i, 4]])

        def f(t, xx):
            kc.step(t, xx, u, kc.p, d)
            return d.copy()

        s = solve_ivp(f, (ts[i], ts[i + 1]), x, method="DOP853", rtol=1e-12, atol=1e-15)
        x = s.y[:, -1]
        Xc.append(x.copy())
    Xc = np.array(Xc)
    scale = np.max(np.abs(Xc), axis=0)
    err = np.abs(Xd - Xc) / scale
    assert np.all(err.max(axis=0) < 1e-4)  # the fast initial transient (h*lambda ~ 0.7 per substep)
    assert np.all(err[ts >= 0.01].max(axis=0) < 1e-5)


def test_deriv_hand_values_and_odd_symmetry():
    dz, dw = observer_deriv(1e-4, 0.01, 0.003, 0.004, 0.4, 16.66, 2.0, 1000.0)
    dz_ref = 0.01 - 16.66 * 1e-4 * 0.01 / 0.004
    assert dz == pytest.approx(dz_ref)
    assert dw == pytest.approx(1000.0 * (0.003 - 16.66 * 1e-4 - 0.4 * 0.01 - 2.0 * dz_ref))
    dz2, dw2 = observer_deriv(-1e-4, -0.01, -0.003, 0.004, 0.4, 16.66, 2.0, 1000.0)
    assert (dz2, dw2) == pytest.approx((-dz, -dw))
    # the continuous block's dynamics are this function with g, sigma1 from the contact
    ob = observer(dt=0)
    x, u = np.array([1e-4, 0.01]), np.array([0.003, FN, 0.0])
    g = float(max_friction_torque(FN, 0.0, T1))
    s1 = float(viscous_coefficient(FN, 0.0, T1))
    np.testing.assert_allclose(ob.dynamics(0, x, u), observer_deriv(1e-4, 0.01, 0.003, g, s1, 16.66, 2.0,
                                                                    1 / 7.4e-4), rtol=1e-12)
    assert ob.kernel.feedthrough == ((), ())


def test_default_has_no_warning_and_small_substeps_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        observer()
    with pytest.warns(ObserverStepWarning, match="substeps >= "):
        observer(substeps=2)
    with pytest.warns(ObserverStepWarning):
        observer(l=5000.0)


def test_check_predicts_rk4_divergence():
    """check_observer_step says unstable exactly where plain RK4 blows up (stick point)."""
    g = float(max_friction_torque(FN, 0.0, T1))
    s1 = float(viscous_coefficient(FN, 0.0, T1))
    l = 1 / 7.4e-4
    for n, expect in ((1, False), (2, False), (3, True), (10, True)):
        chk = check_observer_step(DT, n, f_n=FN, c_tilde=0.0, l=l)
        assert chk.stable is expect
        zh, wh = 1e-5, 1e-3
        for _ in range(200):
            zh, wh = observer_rk4(zh, wh, 0.0, g, s1, T1.sigma0, T1.sigma_z, l, DT, n)
        assert (abs(wh) < 1e-3) is expect
    chk = check_observer_step(DT, 1, f_n=FN, l=l)
    assert chk.substeps_needed == 3
    lam = np.roots([1, l * (s1 + 2.0), l * 16.66])
    np.testing.assert_allclose(np.sort(chk.eigenvalues.real), np.sort(lam.real), rtol=1e-9)
    # a slipping point adds the z_hat rate sigma0 |omega| / g
    fast = check_observer_step(DT, 10, f_n=0.32, c_tilde=1.5, z_hat=1e-6, omega_hat=2.0, l=l)
    assert not fast.stable
    assert rk4_amplification(-2.785293563405282) == pytest.approx(1.0, abs=1e-9)


def test_refinement_only_for_fast_slip():
    g = 0.004
    assert observer_substeps(0.0, g, 16.66, DT, 10, 1000) == 10
    assert observer_substeps(3.0, g, 16.66, DT, 10, 1000) == 10  # 3 rad/s at 5 N: plain RK4
    n = observer_substeps(30.0, g, 16.66, DT, 10, 1000)
    assert n == math.ceil(DT * 16.66 * 30.0 / g / 2.5)
    assert observer_substeps(1e6, g, 16.66, DT, 10, 1000) == 1000


def test_fingers_open_stays_finite():
    """f_n = 0 with a noisy y: g -> g_min, refinement keeps RK4 finite."""
    ob = observer()
    k = ob.kernel
    rng = np.random.default_rng(1)
    x = k.x0.copy()
    nxt = np.empty(2)
    for i in range(500):
        k.step(i * DT, x, np.array([rng.normal(0, 7e-4), 0.0, 0.0]), k.p, nxt)
        x = nxt.copy()
    assert np.all(np.isfinite(x))
    assert 16.66 * abs(x[0]) <= 1e-5 * (1 + 1e-6)


@pytest.mark.parametrize(
    "bad", [{"l": 0.0}, {"substeps": 0}, {"substeps": 2.5}, {"g_min": 0.0}, {"max_substeps": 5},
            {"f_n_max": 0.0}, {"mu": 0.0}, {"relax_rate": -1.0}]
)
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        observer(**bad)


def test_check_bad_args():
    with pytest.raises(ValueError, match="dt"):
        check_observer_step(0.0, f_n=1.0)
    with pytest.raises(ValueError, match="substeps"):
        check_observer_step(0.002, 0, f_n=1.0)


# --- R3: z_hat beyond its bound g/sigma0 relaxes to it (the grip falls at rest) ---------------------


def _falling_grip(t):
    return 5.0 if t < 0.1 else max(2.0, 5.0 - 10.0 * (t - 0.1))


def test_deriv_relaxes_z_hat_beyond_its_bound():
    g, s0 = 0.004, 16.66
    zmax = g / s0
    for zh in (1.5 * zmax, -1.5 * zmax):
        dz, dw = observer_deriv(zh, 0.0, s0 * zh, g, 0.4, s0, 2.0, 1000.0)
        assert dz == pytest.approx(-1000.0 * (zh - math.copysign(zmax, zh)), rel=1e-12)
        assert dw == pytest.approx(1000.0 * (0.0 - 2.0 * dz), rel=1e-12)
        # r = 0 is the paper's (21): z_hat frozen at omega_hat = 0
        assert observer_deriv(zh, 0.0, s0 * zh, g, 0.4, s0, 2.0, 1000.0, 0.0) == (0.0, 0.0)
    # inside the bound the relaxation is inactive
    assert observer_deriv(0.9 * zmax, 0.01, 0.003, g, 0.4, s0, 2.0, 1000.0) == \
        observer_deriv(0.9 * zmax, 0.01, 0.003, g, 0.4, s0, 2.0, 1000.0, 0.0)


@pytest.mark.parametrize("relax_rate", [1000.0, 0.0])
def test_grip_falls_under_a_held_load(relax_rate):
    """A pure torque held at S = 0.55 (y = sigma0 z0, c~ = 0) while f_n falls 5 -> 2 N: with the
    relaxation S stays at its bound 1 and the observer infers the slide (y - g)/sigma1; the paper's
    (21) (r = 0) keeps omega_hat = 0 with S = 1.73 (the artefact)."""
    pc_g = lambda fn: float(max_friction_torque(fn, 0.0, T1))  # noqa: E731
    z0 = 0.55 * pc_g(5.0) / T1.sigma0
    y = T1.sigma0 * z0
    ob = observer(z0=z0, relax_rate=relax_rate)
    k = ob.kernel
    x = k.x0.copy()
    nxt = np.empty(2)
    ts = np.arange(0, 1.0, DT)
    S, W = [], []
    for t in ts:
        fn = _falling_grip(t)
        k.step(t, x, np.array([y, fn, 0.0]), k.p, nxt)
        x = nxt.copy()
        S.append(T1.sigma0 * abs(x[0]) / pc_g(_falling_grip(t + DT)))
        W.append(x[1])
    S, W = np.array(S), np.array(W)
    assert np.all(np.isfinite(S)) and np.all(np.isfinite(W))
    if relax_rate == 0.0:
        assert S[-1] == pytest.approx(0.55 * pc_g(5.0) / pc_g(2.0), rel=1e-9)  # 1.73
        assert np.all(W == 0.0)
        return
    # S as the indicator forms it (z_hat from the inputs up to the previous sample, g at this one):
    # one sample of g's fall (|dg/dt|/g DT ~ 1.3 %) plus the relaxation lag (~0.6 %) on the ramp
    assert S.max() <= 1.0 + 0.02  # measured 1.014
    assert np.all(S[ts > 0.42] <= 1.0 + 1e-6)
    s1 = float(viscous_coefficient(2.0, 0.0, T1))
    assert W[-1] == pytest.approx((y - pc_g(2.0)) / s1, rel=1e-6)  # breakaway, forward (y > 0)


def test_grip_released_plant_and_observer_break_away_together():
    """The plant at rest under a load, f_n lowered below the slip force (R3 in both): the observer's
    S stays <= 1 + the relaxation lag, no NaN, and omega_hat follows the plant's breakaway."""
    b = slider()
    kp = b.kernel
    f_ext, tau_ext = 0.5, 0.002
    te0 = _slider_terms(np.zeros(4), np.array([f_ext, tau_ext, 5.0]), kp.p)[4]
    d = np.empty(4)

    def u(t):
        return np.array([f_ext, tau_ext, _falling_grip(t)])

    def f(t, x):
        kp.step(t, x, u(t), kp.p, d)
        return d.copy()

    sol = solve_ivp(f, (0, 1.0), [te0 / T1.sigma0, 0, 0, 0], method="Radau", rtol=1e-9, atol=1e-13,
                    dense_output=True, max_step=DT)
    ts = np.arange(0, 1.0, DT)
    P = []
    yy = np.empty(8)
    for t in ts:
        kp.output(t, sol.sol(t), u(t), kp.p, yy)
        P.append(yy.copy())
    P = np.array(P)
    fn = np.array([_falling_grip(t) for t in ts])
    ob = observer(z0=te0 / T1.sigma0)
    k = ob.kernel
    x = k.x0.copy()
    nxt = np.empty(2)
    X = []
    for i in range(ts.size):
        X.append(x.copy())
        k.step(ts[i], x, np.array([P[i, 5], fn[i], P[i, 4]]), k.p, nxt)
        x = nxt.copy()
    X = np.array(X)
    g = np.array([float(max_friction_torque(fn[i], P[i, 4] * float(contact_radius(fn[i], T1)), T1))
                  for i in range(ts.size)])
    S = T1.sigma0 * np.abs(X[:, 0]) / g
    assert np.all(np.isfinite(X))
    assert S.max() <= 1.0 + 0.02  # lag of one sample plus the relaxation lag on the ramp
    assert np.all(S[ts > 0.45] <= 1.0 + 1e-6)
    w = P[:, 2]
    assert w[-1] > 1e-3  # the plant slides forward
    assert X[-1, 1] == pytest.approx(w[-1], rel=0.01)


def test_relaxation_enters_the_rk4_checks():
    # refinement counts the relaxation rate (block passes relax_rate)
    assert observer_substeps(0.0, 0.004, 16.66, DT, 1, 1000, 1e4) == 8
    assert observer_substeps(0.0, 0.004, 16.66, DT, 1, 1000) == 1
    # a point beyond the bound adds r to the z_hat rate
    chk = check_observer_step(DT, 10, f_n=FN, z_hat=1e-3, relax_rate=2e5)
    assert not chk.stable
    assert check_observer_step(DT, 10, f_n=FN, z_hat=1e-3).stable
    with pytest.warns(ObserverStepWarning):
        observer(relax_rate=1e4)


def test_stiffness_is_the_jacobian_spectral_radius():
    from slipsim.blocks.paper.observer import observer_jacobian, observer_stiffness
    rng = np.random.default_rng(7)
    l = 1 / 7.4e-4
    for _ in range(300):
        g = float(10 ** rng.uniform(-6, -2))
        zh = float(rng.normal(0, 5 * g / T1.sigma0))  # inside and far beyond the bound
        wh = float(rng.choice([0.0, rng.normal(0, 1.0)]))
        s1 = float(10 ** rng.uniform(-8, 1))
        lam = np.linalg.eigvals(observer_jacobian(zh, wh, g, s1, T1.sigma0, T1.sigma_z, l))
        assert observer_stiffness(zh, wh, g, s1, T1.sigma0, T1.sigma_z, l) == pytest.approx(
            np.max(np.abs(lam)), rel=1e-6)


@pytest.mark.parametrize("obj", ["small_resin_block", "plastic_bottle", None])
def test_no_contact_and_open_fingers_under_noise_stay_finite(obj):
    """Issue #10: fingers at 0.03 N with the sensor's default noise (f_n std 0.033 N, so the
    measured f_n is often <= 0; y std about 0.7 N*mm against g ~ 1e-5 N*m) made the observer NaN
    (the RK4 refinement ignored the coupling l sigma_z (1 + S) beyond the bristle bound).
    Stated behaviour: measured f_n <= 0 -> no contact, z_hat = omega_hat = 0; otherwise finite."""
    kw = {} if obj is None else {"object": obj}
    b = observer(**kw)
    k = b.kernel
    rng = np.random.default_rng(123)
    x = np.zeros(2)
    out = np.empty(2)
    zeros = 0
    for i in range(3000):
        fn = 0.03 + rng.normal(0, 0.1 / 3)
        y = rng.normal(0, 0.002 / 3) + (2e-3 if i > 2000 else 0.0)  # then a load the open grip cannot hold
        k.step(0.0, x, np.array([y, fn, rng.normal(0, 1.0)]), k.p, out)
        assert np.all(np.isfinite(out)), (i, x, fn, y)
        if fn <= 0.0:
            assert out[0] == 0.0 and out[1] == 0.0
            zeros += 1
        x = out.copy()
    assert 300 < zeros < 1000  # about 18 % of the samples have no contact
    # the continuous form relaxes to 0 without contact
    d = np.empty(2)
    k_c = observer(dt=0, **kw).kernel
    k_c.step(0.0, np.array([1e-4, 0.5]), np.array([1e-3, 0.0, 0.3]), k_c.p, d)
    assert d[0] < 0 and d[1] < 0
