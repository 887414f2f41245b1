"""Contact mechanics (blocks/contact.py): pressure family, limit surface, virtual CoR,
friction limits, quasi-static grasp force. Paper §2, equations (3)–(18), (37)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

from slipsim.blocks.paper import contact as C

K_CASES = (2.0, 4.0, 50.0)  # Hertzian, paper's ζ ≈ 0.6354, near-uniform
C_CASES = (0.0, 0.1, 0.5, 1.0, 1.5, 3.0, 10.0, 100.0)


# ---------------------------------------------------------------------------
# independent reference: direct disc integrals, done here without the module's code
# ---------------------------------------------------------------------------


def _p(r2: float, k: float) -> float:
    if math.isinf(k):
        return 1.0
    return max(0.0, 1.0 - r2 ** (k / 2.0)) ** (1.0 / k)


def _moments(k: float, n: int = 4) -> tuple[float, ...]:
    """M_j = ∫_0^1 p(r) r^j dr, j < n, by adaptive quadrature."""
    return tuple(integrate.quad(lambda r: _p(r * r, k) * r**j, 0.0, 1.0, epsabs=1e-13)[0] for j in range(n))


def _direct_ls(ct: float, k: float) -> tuple[float, float]:
    """f*, τ* from the disc integrals of DESIGN §3, in polar coordinates about the CoR.

    x = c~ + s cos φ, y = s sin φ, so (x - c~)/d = cos φ and (x(x - c~) + y²)/d =
    c~ cos φ + s: the integrands are smooth (no 1/d singularity) and dblquad
    converges to ~1e-10.
    """
    _, m1, m2, _ = _moments(k)
    zeta = m2 / m1
    area_p = 2.0 * math.pi * m1  # ∫ p dA

    def s_bounds(phi: float) -> tuple[float, float]:
        disc = 1.0 - (ct * math.sin(phi)) ** 2
        if disc <= 0.0:
            return 0.0, 0.0
        sq = math.sqrt(disc)
        b = -ct * math.cos(phi)
        return max(0.0, b - sq), max(0.0, b + sq)

    if ct < 1.0:
        phi0, phi1 = 0.0, 2.0 * math.pi
    else:
        half = math.asin(1.0 / ct)
        phi0, phi1 = math.pi - half, math.pi + half

    def fint(s, phi):
        x, y = ct + s * math.cos(phi), s * math.sin(phi)
        return _p(x * x + y * y, k) * math.cos(phi) * s

    def tint(s, phi):
        x, y = ct + s * math.cos(phi), s * math.sin(phi)
        return _p(x * x + y * y, k) * (ct * math.cos(phi) + s) * s

    lo = lambda phi: s_bounds(phi)[0]  # noqa: E731
    hi = lambda phi: s_bounds(phi)[1]  # noqa: E731
    F = integrate.dblquad(fint, phi0, phi1, lo, hi, epsabs=1e-11, epsrel=1e-10)[0]
    T = integrate.dblquad(tint, phi0, phi1, lo, hi, epsabs=1e-11, epsrel=1e-10)[0]
    return abs(F) / area_p, abs(T) / (zeta * area_p)


# ---------------------------------------------------------------------------
# pressure family
# ---------------------------------------------------------------------------


def test_zeta_limits():
    assert C.zeta_from_k(2) == pytest.approx(3 * math.pi / 16, abs=1e-12)
    assert abs(C.zeta_from_k(1e6) - 2 / 3) < 1e-4
    assert C.zeta_from_k(math.inf) == 2 / 3
    assert C.k_from_zeta(0.6354) == pytest.approx(4.0, abs=0.01)
    assert C.k_from_zeta(3 * math.pi / 16) == 2.0
    assert C.k_from_zeta(2 / 3) == math.inf


def test_zeta_matches_quadrature_and_is_monotone():
    ks = [2.0, 3.0, 4.0, 8.0, 20.0, 100.0]
    zs = [C.zeta_from_k(k) for k in ks]
    for k, z in zip(ks, zs):
        _, m1, m2, _ = _moments(k)
        assert z == pytest.approx(m2 / m1, abs=1e-9)
        assert C.k_from_zeta(z) == pytest.approx(k, rel=1e-8)
    assert np.all(np.diff(zs) > 0)


def test_contact_params_defaults_and_objects():
    c = C.ContactParams()
    assert (c.mu, c.beta_a, c.sigma0, c.sigma_z, c.delta, c.gamma) == (0.47, 4.9e9, 16.66, 2.0, 0.0018, 0.254)
    assert c.zeta == 0.6354 and c.k == pytest.approx(4.0, abs=0.01)
    table2 = {
        "big_resin_block": (0.85, 1.24e7),
        "small_resin_block": (0.7, 1.825e7),
        "plastic_bottle": (0.85, 1.963e7),
        "aluminum_can": (0.75, 2.121e7),
    }
    assert set(C.OBJECTS) == set(table2)
    for name, (mu, beta) in table2.items():
        o = C.contact_params(name)
        assert (o.mu, o.beta_a) == (mu, beta)
        assert (o.sigma0, o.delta, o.gamma, o.zeta) == (16.66, 0.0018, 0.254, 0.6354)
    h = C.contact_params("aluminum_can", k=2)
    assert h.zeta == pytest.approx(3 * math.pi / 16) and h.mu == 0.75
    assert C.contact_params(zeta=2 / 3).k == math.inf
    assert C.ContactParams(k=4, zeta=C.zeta_from_k(4)).k == 4.0


# ---------------------------------------------------------------------------
# limit surface
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("k", K_CASES)
def test_ls_matches_direct_integration(k):
    f, t = C.ls_functions(np.array(C_CASES), k=k)
    worst = 0.0
    for i, ct in enumerate(C_CASES):
        fd, td = _direct_ls(ct, k)
        worst = max(worst, abs(f[i] - fd), abs(t[i] - td))
    # brief asks 1e-3; the table is far better (about 1e-11 here)
    assert worst < 1e-6, worst


def test_ls_exact_at_zero_even_and_bounded():
    for k in (2.0, 4.0, math.inf):
        f0, t0 = C.ls_functions(0.0, k=k)
        assert f0 == 0.0 and t0 == 1.0
        c = np.linspace(-50, 50, 1001)
        f, t = C.ls_functions(c, k=k)
        fm, tm = C.ls_functions(-c, k=k)
        np.testing.assert_array_equal(f, fm)
        np.testing.assert_array_equal(t, tm)
        assert np.all((f >= 0) & (f < 1)) and np.all((t > 0) & (t <= 1))


@pytest.mark.parametrize("k", (2.0, 4.0, 50.0, math.inf))
def test_ls_monotone(k):
    c = np.concatenate([np.linspace(0, 3, 3001), np.logspace(0.5, 7, 3000)])
    f, t = C.ls_functions(c, k=k)
    assert np.all(np.diff(f) >= 0) and np.all(np.diff(f[c < 1e6]) > 0)
    assert np.all(np.diff(t) < 0)


@pytest.mark.parametrize("k", (2.0, 4.0, math.inf))
def test_ls_convex_and_normal_is_the_twist(k):
    """The LS curve is convex; its normal is the motion (maximum dissipation).

    In normalised coordinates the twist of a rotation about c~ is ∝ (c~, ζ), so the
    LS tangent slope is dτ*/df* = -c~/ζ: decreasing in c~, hence convex.
    """
    zeta = C.zeta_from_k(k)
    c = np.logspace(-3, 2.5, 60)
    h = 1e-5 * c
    f1, t1 = C.ls_functions(c + h, k=k)
    f0, t0 = C.ls_functions(c - h, k=k)
    slope = (t1 - t0) / (f1 - f0)
    np.testing.assert_allclose(slope, -c / zeta, rtol=1e-4)
    # discrete convexity of the polygon through LS points, in all four quadrants
    cc = np.concatenate([np.linspace(0, 3, 200), np.logspace(0.5, 4, 200)])
    f, t = C.ls_functions(cc, k=k)
    x = np.concatenate([f, f[::-1], -f, -f[::-1]])
    y = np.concatenate([t, -t[::-1], -t, t[::-1]])
    dx, dy = np.diff(x), np.diff(y)
    cross = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]
    assert np.all(cross <= 1e-15)  # clockwise turning only


@pytest.mark.parametrize("k", (2.0, 4.0, math.inf))
def test_ls_asymptote_from_moments(k):
    """f* -> 1 - a/c~² - a4/c~⁴, τ* -> b/c~ + b3/c~³ with moments by quadrature.

    Expanding 1/d in 1/c~ (<r^n> = ∫p r^(n+1) dr / ∫p r dr): a = <r²>/4,
    a4 = 3<r⁴>/64, b = <r²>/(2ζ), b3 = <r⁴>/(16ζ).
    """
    m0, m1, m2, m3, m4, m5 = _moments(k, 6)
    a, a4 = m3 / (4 * m1), 3 * m5 / (64 * m1)
    b, b3 = m3 / (2 * m2), m5 / (16 * m2)
    for ct in (200.0, 900.0, 999.0, 1000.0, 1001.0, 1e4, 1e8):  # inside and beyond the table
        f, t = C.ls_functions(ct, k=k)
        assert f == pytest.approx(1 - a / ct**2 - a4 / ct**4, abs=1e-14)
        assert t == pytest.approx(b / ct + b3 / ct**3, rel=1e-10)
    # the direct integration confirms the b3 term: at c~ = 10 it removes > 99 % of
    # the error of b/c~ alone (what is left is the O(c~^-5) term)
    _, td = _direct_ls(10.0, k)
    assert abs(td - (b / 10 + b3 / 1e3)) < 1e-2 * abs(td - b / 10)
    if math.isinf(k):
        assert (a, b, b3) == (pytest.approx(1 / 8), pytest.approx(3 / 8), pytest.approx(1 / 32))
    # the paper's k ≈ 4: τ* ≈ 0.36/c~
    if k == 4.0:
        assert b == pytest.approx(0.36, abs=0.005)


# ---------------------------------------------------------------------------
# friction limits, g (18), σ1 (17)
# ---------------------------------------------------------------------------


def test_limits_hand_values():
    c = C.contact_params("aluminum_can")
    fn = np.array([0.3, 1.0, 8.0])
    rho = 0.0018 * fn**0.254
    np.testing.assert_allclose(C.contact_radius(fn, c), rho, rtol=1e-14)
    np.testing.assert_allclose(C.max_tangential_force(fn, c), 0.75 * fn, rtol=1e-14)
    np.testing.assert_allclose(C.max_torque(fn, c), 0.75 * 0.6354 * rho * fn, rtol=1e-14)
    # g(c=0) is τ_max (pure rotation); g ~ |c| f_tmax far away (translation)
    np.testing.assert_allclose(C.max_friction_torque(fn, 0.0, c), C.max_torque(fn, c), rtol=1e-14)
    far = 1e4 * rho
    np.testing.assert_allclose(C.max_friction_torque(fn, far, c), far * 0.75 * fn, rtol=1e-6)
    # (18) by hand at c~ = 0.7
    ct = 0.7
    f, t = C.ls_functions(ct)
    g = t * 0.75 * 0.6354 * rho * fn + ct * rho * f * 0.75 * fn
    np.testing.assert_allclose(C.max_friction_torque(fn, ct * rho, c), g, rtol=1e-13)
    np.testing.assert_allclose(C.max_friction_torque(fn, -ct * rho, c), g, rtol=1e-13)
    # (17) by hand
    s1 = math.pi * rho**4 * 2.121e7 * (ct**2 + 0.5)
    np.testing.assert_allclose(C.viscous_coefficient(fn, ct * rho, c), s1, rtol=1e-13)
    # the empty can needs g ≈ 5e-4 N·m: g must not be floored at 1e-3 N·m
    assert 1e-4 < C.max_friction_torque(0.32, 1.5 * C.contact_radius(0.32, c), c) < 1e-3


def test_force_floor_no_division_by_zero():
    c = C.ContactParams()
    rho0 = C.contact_radius(0.0, c)
    assert rho0 == pytest.approx(0.0018 * C.FN_FLOOR**0.254)
    assert C.max_friction_torque(0.0, 0.0, c) > 0
    assert np.isfinite(C.viscous_coefficient(0.0, 0.0, c))
    assert np.isfinite(C.estimate_cor(1.0, 1e-3, 0.0, c))


# ---------------------------------------------------------------------------
# virtual CoR (13)–(15)
# ---------------------------------------------------------------------------


def _random_cases(rng, n, c_lo=-2, c_hi=2):
    ct = 10 ** rng.uniform(c_lo, c_hi, n)
    fn = 10 ** rng.uniform(-0.7, 1.3, n)  # 0.2 N ... 20 N
    s_f = rng.choice([-1.0, 1.0], n)
    s_t = rng.choice([-1.0, 1.0], n)
    return ct, fn, s_f, s_t


@pytest.mark.parametrize("obj", (None, "aluminum_can"))
def test_cor_round_trip_on_ls(obj):
    c = C.contact_params(obj)
    rng = np.random.default_rng(1)
    ct, fn, s_f, s_t = _random_cases(rng, 4000)
    f, t = C.ls_functions(ct)
    ft = s_f * f * C.max_tangential_force(fn, c)
    tau = s_t * t * C.max_torque(fn, c)
    est = C.estimate_cor(ft, tau, fn, c)
    expect = -s_f * s_t * ct  # sign rule
    np.testing.assert_allclose(est, expect, rtol=1e-3)
    assert np.max(np.abs(est / expect - 1)) < 1e-8
    # far CoRs, across the end of the table (c~ = 1000) into the asymptotes
    ct, fn, s_f, s_t = _random_cases(rng, 2000, 2.5, 5.0)
    f, t = C.ls_functions(ct)
    est = C.estimate_cor(s_f * f * C.max_tangential_force(fn, c), s_t * t * C.max_torque(fn, c), fn, c)
    assert np.max(np.abs(est / (-s_f * s_t * ct) - 1)) < 1e-8


def test_cor_inside_independent_of_fn_and_classified_inside():
    """A wrench that is on the LS at f_n' is inside at any f_n > f_n' with the same c~."""
    c = C.ContactParams()
    rng = np.random.default_rng(2)
    ct, fn, s_f, s_t = _random_cases(rng, 3000)
    lam = rng.uniform(0.2, 0.99, ct.size)  # f_n' = lam f_n: slip would start there
    f, t = C.ls_functions(ct)
    ft = s_f * f * C.max_tangential_force(lam * fn, c)
    tau = s_t * t * C.max_torque(lam * fn, c)
    assert np.all(C.in_limit_volume(ft, tau, fn, c))
    est = C.estimate_cor(ft, tau, fn, c)
    np.testing.assert_allclose(est, -s_f * s_t * ct, rtol=1e-3)
    # and at the slip force itself, the same c~
    np.testing.assert_allclose(C.estimate_cor(ft, tau, lam * fn, c), est, rtol=1e-9)
    # σ of (14) equals f*^(γ+1)/τ*
    sigma = c.zeta * c.delta * np.abs(ft) ** (c.gamma + 1) / (c.mu**c.gamma * np.abs(tau))
    np.testing.assert_allclose(sigma, f ** (c.gamma + 1) / t, rtol=1e-12)


@pytest.mark.parametrize("obj", (None, "aluminum_can", "big_resin_block"))
def test_cor_round_trip_outside_from_viscous_model(obj):
    """Wrenches built dimensionally from (5)–(8) with ω ≠ 0 (dry + viscous friction).

    With the paper's sign reading (module docstring): f_tLS = sign(ω) sign(c~) f*
    f_tmax, τ_LS = -sign(ω) τ* τ_max, f_tv = π β_A δ² f_n^(2γ) ω c (7),
    τ_v = -(π/2) β_A δ⁴ f_n^(4γ) ω (8).
    """
    c = C.contact_params(obj)
    rng = np.random.default_rng(3)
    n = 3000
    ct = 10 ** rng.uniform(-2, 2, n) * rng.choice([-1.0, 1.0], n)
    fn = 10 ** rng.uniform(-0.7, 1.3, n)
    omega = 10 ** rng.uniform(-3, 1, n) * rng.choice([-1.0, 1.0], n)
    rho = c.delta * fn**c.gamma
    f, t = C.ls_functions(ct)
    ft = np.sign(omega) * np.sign(ct) * f * c.mu * fn + math.pi * c.beta_a * c.delta**2 * fn ** (2 * c.gamma) * omega * ct * rho
    tau = -np.sign(omega) * t * c.mu * c.zeta * c.delta * fn ** (c.gamma + 1) - 0.5 * math.pi * c.beta_a * c.delta**4 * fn ** (4 * c.gamma) * omega
    assert not np.any(C.in_limit_volume(ft, tau, fn, c))
    est = C.estimate_cor(ft, tau, fn, c)
    np.testing.assert_allclose(est, ct, rtol=1e-3)
    assert np.max(np.abs(est / ct - 1)) < 1e-6
    # the sign rule holds on this branch too
    np.testing.assert_array_equal(np.sign(est), -np.sign(ft) * np.sign(tau))


def test_cor_continuous_across_the_ls():
    c = C.contact_params("plastic_bottle")
    ct, fn0 = 0.4, 5.0
    f, t = C.ls_functions(ct)
    ft = f * C.max_tangential_force(fn0, c)
    tau = -t * C.max_torque(fn0, c)
    fns = fn0 * (1 + np.linspace(-1e-3, 1e-3, 201))
    est = C.estimate_cor(ft, tau, fns, c)
    inside = C.in_limit_volume(ft, tau, fns, c)
    assert inside[-1] and not inside[0]
    np.testing.assert_allclose(est, ct, rtol=1e-3)


def test_cor_degenerate_cases():
    c = C.ContactParams()
    # pure translation: ±c_max, sign by the rule with sign(0) = +1
    assert C.estimate_cor(1.0, 0.0, 2.0, c, c_tilde_max=1.5) == -1.5
    assert C.estimate_cor(-1.0, 0.0, 2.0, c, c_tilde_max=1.5) == 1.5
    assert C.estimate_cor(1.0, 0.0, 2.0, c) == -C.CTILDE_INF
    # pure torsion and no load
    assert C.estimate_cor(0.0, 1e-3, 2.0, c) == 0.0
    assert C.estimate_cor(0.0, 0.0, 2.0, c) == 0.0
    # continuity: a tiny torque gives a large c~ of the same sign as τ = 0+
    big = C.estimate_cor(1.0, 1e-12, 2.0, c)
    assert -C.CTILDE_INF <= big < -1e6 * 0.1
    # saturation
    est = C.estimate_cor(np.array([1.0, 1.0]), np.array([-1e-5, 1e-5]), 2.0, c, c_tilde_max=1.5)
    np.testing.assert_array_equal(est, [1.5, -1.5])
    # numba layer: c_prev for no load; c_tilde_max <= 0 or inf = no saturation
    pc = C.pack(c)
    assert C.nb_cor(0.0, 0.0, 2.0, 0.37, 1.5, pc) == 0.37
    assert C.nb_cor(1.0, 0.0, 2.0, 0.0, 0.0, pc) == -C.CTILDE_INF
    assert C.nb_cor(1.0, 0.0, 2.0, 0.0, math.inf, pc) == -C.CTILDE_INF
    assert C.nb_cor(1.0, 0.0, 2.0, 0.0, 1.5, pc) == -1.5


@settings(max_examples=300, deadline=None)
@given(
    ft=st.one_of(st.just(0.0), st.floats(-1e3, 1e3)),
    tau=st.one_of(st.just(0.0), st.floats(-10.0, 10.0)),
    fn=st.one_of(st.just(0.0), st.floats(0.0, 1e3)),
    cmax=st.one_of(st.none(), st.floats(0.01, 100.0)),
)
def test_cor_never_nan(ft, tau, fn, cmax):
    c = C.contact_params("aluminum_can")
    est = C.estimate_cor(ft, tau, fn, c, c_tilde_max=cmax)
    assert math.isfinite(est)
    assert abs(est) <= (cmax if cmax is not None else C.CTILDE_INF)
    if est != 0.0:
        assert np.sign(est) == -np.sign(ft) * (1.0 if tau >= 0 else -1.0)
    g = C.max_friction_torque(fn, est * C.contact_radius(fn, c), c)
    assert math.isfinite(g) and g > 0


# ---------------------------------------------------------------------------
# quasi-static grasp force (S of (37) = 0.8)
# ---------------------------------------------------------------------------


def _s_by_hand(ft, tau, fn, c, cmax):
    """S = (|τ| + |c||f_t|)/(τ* τ_max + |c| f* f_tmax), c = c~ ρ (σ0 z = τ - c f_t)."""
    ct = C.estimate_cor(ft, tau, fn, c, c_tilde_max=cmax)
    rho = c.delta * fn**c.gamma
    f, t = C.ls_functions(ct, zeta=c.zeta)
    cc = ct * rho
    sz = tau - cc * ft
    assert abs(abs(sz) - (abs(tau) + abs(cc) * abs(ft))) < 1e-12  # sign rule makes them add
    return abs(sz) / (t * c.mu * c.zeta * c.delta * fn ** (c.gamma + 1) + abs(cc) * f * c.mu * fn)


def test_grasp_force_exp4_full_can():
    can = C.contact_params("aluminum_can")
    fn = C.quasi_static_grasp_force(4.0, 6e-3, can, s_ref=0.8, c_tilde_max=1.5)
    assert _s_by_hand(4.0, 6e-3, fn, can, 1.5) == pytest.approx(0.8, abs=1e-9)
    assert C.slippage_indicator_static(4.0, 6e-3, fn, can, 1.5) == pytest.approx(0.8, abs=1e-9)
    # paper: 8 N (closed-loop measurement); the quasi-static model gives ≈ 8.9 N
    assert 7.0 < fn < 10.0
    assert C.quasi_static_grasp_force(-4.0, -6e-3, can, c_tilde_max=1.5) == pytest.approx(fn, rel=1e-12)


def test_grasp_force_exp4_empty_can():
    can = C.contact_params("aluminum_can")
    fn = C.quasi_static_grasp_force(0.24, 0.0, can, s_ref=0.8, c_tilde_max=1.5)
    assert _s_by_hand(0.24, 0.0, fn, can, 1.5) == pytest.approx(0.8, abs=1e-9)
    # hand: τ = 0 so c~ = 1.5, S = 1.5 f_t / (μ f_n (ζ τ*(1.5) + 1.5 f*(1.5)))
    f, t = C.ls_functions(1.5)
    assert fn == pytest.approx(1.5 * 0.24 / (0.75 * 0.8 * (0.6354 * t + 1.5 * f)), rel=1e-9)
    # paper: 0.32 N; the model gives ≈ 0.38 N
    assert 0.25 < fn < 0.45
    full = C.quasi_static_grasp_force(4.0, 6e-3, can, c_tilde_max=1.5)
    assert 15 < full / fn < 40  # paper: 8/0.32 = 25


def test_grasp_force_limits_by_hand():
    c = C.contact_params("big_resin_block")
    # pure translation, no saturation: Coulomb, f_n = |f_t|/(μ S̄)
    assert C.quasi_static_grasp_force(3.0, 0.0, c) == pytest.approx(3.0 / (0.85 * 0.8), rel=1e-9)
    # pure torsion: c~ = 0, S = |τ|/τ_max
    tau = 0.01
    expect = (tau / (0.85 * 0.6354 * 0.0018 * 0.8)) ** (1 / 1.254)
    assert C.quasi_static_grasp_force(0.0, tau, c) == pytest.approx(expect, rel=1e-9)
    assert C.quasi_static_grasp_force(0.0, 0.0, c) == 0.0


def test_grasp_force_vectorised_monotone_and_s_decreasing():
    c = C.contact_params("small_resin_block")
    ft = np.linspace(0.1, 10.0, 40)
    for tau in (0.0, 2e-3, 2e-2):
        fn = C.quasi_static_grasp_force(ft, tau, c, c_tilde_max=1.5)
        assert np.all(np.diff(fn) > 0)
        np.testing.assert_allclose(C.slippage_indicator_static(ft, tau, fn, c, 1.5), 0.8, atol=1e-9)
    # S decreases with f_n through the LS (unique root)
    fns = np.logspace(-1, 2, 400)
    for load in ((2.0, 5e-3), (0.3, 0.0), (0.0, 4e-3), (5.0, 3e-2)):
        s = C.slippage_indicator_static(load[0], load[1], fns, c, 1.5)
        assert np.all(np.diff(s) < 0)
    # a lower target needs a larger force
    assert C.quasi_static_grasp_force(2.0, 5e-3, c, s_ref=0.5) > C.quasi_static_grasp_force(2.0, 5e-3, c, s_ref=0.8)


def test_unsaturated_s_is_one_on_the_ls():
    c = C.ContactParams()
    ct, fn = 0.6, 4.0
    f, t = C.ls_functions(ct)
    ft, tau = f * C.max_tangential_force(fn, c), -t * C.max_torque(fn, c)
    assert C.slippage_indicator_static(ft, tau, fn, c) == pytest.approx(1.0, abs=1e-6)
    assert C.quasi_static_grasp_force(ft, tau, c, s_ref=1.0) == pytest.approx(fn, rel=1e-5)


# ---------------------------------------------------------------------------
# numba layer
# ---------------------------------------------------------------------------


def test_pack_layout_and_kernels_match_numpy_layer():
    c = C.contact_params("plastic_bottle")
    pc = C.pack(c)
    assert pc.dtype == np.float64 and pc.ndim == 1 and pc.size == C.PACK_SIZE
    assert pc.flags.writeable  # a copy the caller may embed
    assert [pc[i] for i in (C.PC_MU, C.PC_BETA_A, C.PC_SIGMA0, C.PC_SIGMA_Z, C.PC_DELTA, C.PC_GAMMA, C.PC_ZETA)] == [
        0.85, 1.963e7, 16.66, 2.0, 0.0018, 0.254, 0.6354,
    ]
    assert C.pack(C.contact_params(k=2.0)).size == C.PACK_SIZE
    # embedded at an offset, as blocks do
    p = np.concatenate([np.arange(5.0), pc])
    sl = p[5:]
    fn, ct = 3.0, -0.8
    assert C.nb_ls(ct, sl) == C.ls_functions(ct)
    assert C.nb_radius(fn, sl) == C.contact_radius(fn, c)
    rho = C.nb_radius(fn, sl)
    assert C.nb_g(fn, ct, sl) == C.max_friction_torque(fn, ct * rho, c)
    assert C.nb_sigma1(fn, ct, sl) == pytest.approx(C.viscous_coefficient(fn, ct * rho, c), rel=1e-15)
    assert C.nb_cor(1.0, -2e-3, fn, 0.0, 1.5, sl) == C.estimate_cor(1.0, -2e-3, fn, c, 1.5)
    assert C.nb_grasp_force(1.0, -2e-3, 0.8, 1.5, sl) == C.quasi_static_grasp_force(1.0, -2e-3, c, 0.8, 1.5)
    f, t, df, dt = C.nb_ls_d(0.8, sl)
    h = 1e-6
    assert df == pytest.approx((C.nb_ls(0.8 + h, sl)[0] - C.nb_ls(0.8 - h, sl)[0]) / (2 * h), rel=1e-5)
    assert dt == pytest.approx((C.nb_ls(0.8 + h, sl)[1] - C.nb_ls(0.8 - h, sl)[1]) / (2 * h), rel=1e-5)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(gamma=0.4), "gamma"),
        (dict(gamma=0.0), "gamma"),
        (dict(mu=0.0), "mu"),
        (dict(mu=-0.1), "mu"),
        (dict(delta=0.0), "delta"),
        (dict(beta_a=-1.0), "beta_a"),
        (dict(sigma0=0.0), "sigma0"),
        (dict(sigma_z=-1.0), "sigma_z"),
        (dict(zeta=0.5), "zeta"),
        (dict(zeta=0.7), "zeta"),
        (dict(k=1.5), "k"),
        (dict(k=2.0, zeta=0.6354), "disagree"),
        (dict(mu=float("nan")), "mu"),
        (dict(mu=True), "mu"),
        (dict(delta="0.0018"), "delta"),
    ],
)
def test_bad_params(kwargs, word):
    with pytest.raises(ValueError, match=word):
        C.ContactParams(**kwargs)


def test_bad_inputs_name_the_parameter():
    c = C.ContactParams()
    with pytest.raises(ValueError, match="unknown object.*aluminum_can"):
        C.contact_params("tin_can")
    with pytest.raises(ValueError, match="unknown contact parameter.*mu"):
        C.contact_params(friction=0.3)
    with pytest.raises(ValueError, match="f_n"):
        C.estimate_cor(1.0, 1e-3, -1.0, c)
    with pytest.raises(ValueError, match="f_n"):
        C.contact_radius(-0.5, c)
    with pytest.raises(ValueError, match="f_n"):
        C.max_friction_torque([1.0, -2.0], 0.0, c)
    with pytest.raises(ValueError, match="f_t"):
        C.estimate_cor(float("nan"), 1e-3, 1.0, c)
    with pytest.raises(ValueError, match="tau"):
        C.estimate_cor(1.0, [1e-3, float("nan")], 1.0, c)
    with pytest.raises(ValueError, match="tau"):
        C.quasi_static_grasp_force(1.0, float("inf"), c)
    with pytest.raises(ValueError, match="c_tilde"):
        C.ls_functions([0.1, float("nan")])
    with pytest.raises(ValueError, match=r"f_t \(3,\).*tau \(2,\)"):
        C.estimate_cor(np.ones(3), np.ones(2), 1.0, c)
    with pytest.raises(ValueError, match="shapes"):
        C.max_friction_torque(np.ones(3), np.ones(4), c)
    with pytest.raises(ValueError, match="c_tilde_max"):
        C.estimate_cor(1.0, 1e-3, 1.0, c, c_tilde_max=-1.5)
    with pytest.raises(ValueError, match="s_ref"):
        C.quasi_static_grasp_force(1.0, 1e-3, c, s_ref=0.0)
    with pytest.raises(ValueError, match="s_ref"):
        C.quasi_static_grasp_force(1.0, 1e-3, c, s_ref=1.5)
    with pytest.raises(ValueError, match="contact"):
        C.estimate_cor(1.0, 1e-3, 1.0, {"mu": 0.5})
    with pytest.raises(ValueError, match="k"):
        C.ls_functions(0.5, k=1.0)
    with pytest.raises(ValueError, match="zeta"):
        C.ls_functions(0.5, zeta=0.9)
    with pytest.raises(ValueError, match="f_t"):
        C.estimate_cor("abc", 1e-3, 1.0, c)


@settings(max_examples=200, deadline=None)
@given(
    ft=st.floats(-1e200, 1e200),
    tau=st.floats(-1e200, 1e200),
    fn=st.floats(0.0, 1e200),
)
def test_cor_and_grasp_force_finite_for_extreme_magnitudes(ft, tau, fn):
    c = C.ContactParams()
    est = C.estimate_cor(ft, tau, fn, c)
    assert math.isfinite(est) and abs(est) <= C.CTILDE_INF
    assert math.isfinite(C.estimate_cor(ft, tau, fn, c, c_tilde_max=1.5))
    if abs(ft) < 1e6 and abs(tau) < 1e6:
        fq = C.quasi_static_grasp_force(ft, tau, c, c_tilde_max=1.5)
        assert math.isfinite(fq) and fq >= 0


def test_kernels_propagate_nan_without_table_reads():
    pc = C.pack(C.ContactParams())
    assert all(math.isnan(v) for v in C.nb_ls(float("nan"), pc))
    assert all(math.isnan(v) for v in C.nb_ls_d(float("nan"), pc))
    assert math.isnan(C.nb_cor(float("nan"), 1e-3, 1.0, 0.0, 1.5, pc))
    assert math.isnan(C.nb_cor(1.0, float("nan"), 1.0, 0.0, 1.5, pc))
    assert math.isnan(C.nb_g(1.0, float("nan"), pc))


# --- direction of the friction wrench of a rotation about c~ (slider's inertial wrench, R2) ---------


@pytest.mark.parametrize("obj", [None, "plastic_bottle"])
def test_cor_direction_unit_torque_about_the_cor_and_on_the_ls(obj):
    contact = C.contact_params(obj)
    ct = np.array([0.0, 0.05, -0.3, 0.8, -1.5, 4.0, -100.0, 1e4])
    for fn in (0.2, 5.0, 16.0):
        df, dt = C.cor_direction(fn, ct, contact)
        c = ct * C.contact_radius(fn, contact)
        np.testing.assert_allclose(dt - c * df, 1.0, rtol=0, atol=1e-12)  # tau - c f_t = 1
        g = C.max_friction_torque(fn, c, contact)
        # g (d_f, d_tau) is the LS point of c~ (5), (6): its CoR is c~ again, with the sign rule
        f, t = C.ls_functions(ct, zeta=contact.zeta)
        np.testing.assert_allclose(np.abs(g * df), f * C.max_tangential_force(fn, contact), rtol=1e-12)
        np.testing.assert_allclose(g * dt, t * C.max_torque(fn, contact), rtol=1e-12)
        back = C.estimate_cor((g * df)[1:6], (g * dt)[1:6], fn, contact)
        np.testing.assert_allclose(back, ct[1:6], rtol=1e-6)
    # limits: a rotation about the centre is a couple, a far CoR is a force of torque c f_t = -1
    df, dt = C.cor_direction(5.0, [0.0, 1e6], contact)
    assert df[0] == 0.0 and dt[0] == 1.0
    c_far = 1e6 * float(C.contact_radius(5.0, contact))
    assert df[1] == pytest.approx(-1.0 / c_far, rel=1e-9) and dt[1] < 1e-9
    # odd d_f, even d_tau in c~; finite at f_n = 0 (force floor)
    a, b = C.cor_direction(2.0, [0.7, -0.7], contact)
    assert a[0] == -a[1] and b[0] == b[1]
    assert np.all(np.isfinite(C.cor_direction(0.0, [0.0, 0.5, 1e6], contact)))
    with pytest.raises(ValueError, match="f_n"):
        C.cor_direction(-1.0, 0.0, contact)
    with pytest.raises(ValueError, match="c_tilde"):
        C.cor_direction(1.0, np.nan, contact)


def test_bristle_relax_zero_inside_and_linear_beyond():
    assert C.BRISTLE_RELAX_RATE == 1000.0
    for z in (0.0, 1e-4, -1e-4, 2e-4, -2e-4):
        assert C.nb_bristle_relax(z, 2e-4, 1000.0) == 0.0
    assert C.nb_bristle_relax(3e-4, 2e-4, 1000.0) == pytest.approx(-0.1, rel=1e-12)
    assert C.nb_bristle_relax(-3e-4, 2e-4, 1000.0) == pytest.approx(0.1, rel=1e-12)
    assert C.nb_bristle_relax(3e-4, 2e-4, 0.0) == 0.0
    assert C.nb_bristle_relax(3e-4, 0.0, 10.0) == pytest.approx(-3e-3, rel=1e-12)
