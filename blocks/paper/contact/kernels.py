"""numba kernels of the contact mechanics on scalars and the packed vector ``pc`` (paper (3)-(18)).

Module-level ``@njit(cache=True, error_model="numpy")`` functions; block kernels call them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipsim.blocks.paper.contact.layout import (
    CTILDE_INF, EPS_FT, EPS_TAU, FN_FLOOR, NGRID, PC_A, PC_A4, PC_B, PC_B3, PC_BETA_A, PC_CTAB, PC_DELTA,
    PC_DU, PC_GAMMA, PC_LNSIGK, PC_MU, PC_ZETA, _LN_ZERO, _T_DF, _T_DT, _T_DW, _T_F, _T_LC, _T_LE, _T_LW,
    _T_T, _T_W,
)


# inlined: called with constant table offsets, a separate function would be
# compiled once per pair of constants (numba specialises on literal arguments)
@njit(cache=True, inline="always", error_model="numpy")
def _hermite(pc, x, base_v, base_d):
    """Cubic Hermite value and d/du at c~ = x (0 <= x < C_TAB) from the u-grid tables."""
    du = pc[PC_DU]
    u = x / (1.0 + x)
    s = u / du
    i = int(s)
    if i > NGRID - 2:
        i = NGRID - 2
    s -= i
    v0 = pc[base_v + i]
    v1 = pc[base_v + i + 1]
    d0 = pc[base_d + i] * du
    d1 = pc[base_d + i + 1] * du
    s2 = s * s
    s3 = s2 * s
    val = (2 * s3 - 3 * s2 + 1) * v0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * v1 + (s3 - s2) * d1
    der = ((6 * s2 - 6 * s) * v0 + (3 * s2 - 4 * s + 1) * d0 + (-6 * s2 + 6 * s) * v1 + (3 * s2 - 2 * s) * d1) / du
    return val, der


@njit(cache=True, error_model="numpy")
def nb_ls(c_tilde, pc):
    """Normalised LS magnitudes (f*, τ*) of (5), (6) at c~ (even in c~).

    Parameters
    ----------
    c_tilde : float
        Normalised CoR position c/ρ (any sign).
    pc : ndarray
        ``pack(contact)``.

    Returns
    -------
    (float, float)
        f* in [0, 1), τ* in (0, 1]; f*(0) = 0, τ*(0) = 1.
    """
    x = abs(c_tilde)
    if not (x < pc[PC_CTAB]):
        if x != x:  # NaN in, NaN out (never an out-of-range table read)
            return np.nan, np.nan
        x2 = x * x
        return 1.0 - (pc[PC_A] + pc[PC_A4] / x2) / x2, (pc[PC_B] + pc[PC_B3] / x2) / x
    f, _ = _hermite(pc, x, _T_F, _T_DF)
    t, _ = _hermite(pc, x, _T_T, _T_DT)
    return f, t


@njit(cache=True, error_model="numpy")
def nb_ls_d(c_tilde, pc):
    """(f*, τ*, df*/d|c~|, dτ*/d|c~|) at c~ (derivatives w.r.t. |c~|)."""
    x = abs(c_tilde)
    if not (x < pc[PC_CTAB]):
        if x != x:
            return np.nan, np.nan, np.nan, np.nan
        a = pc[PC_A]
        b = pc[PC_B]
        a4 = pc[PC_A4]
        b3 = pc[PC_B3]
        x2 = x * x
        return (
            1.0 - (a + a4 / x2) / x2,
            (b + b3 / x2) / x,
            (2.0 * a + 4.0 * a4 / x2) / (x2 * x),
            -(b + 3.0 * b3 / x2) / x2,
        )
    f, dfu = _hermite(pc, x, _T_F, _T_DF)
    t, dtu = _hermite(pc, x, _T_T, _T_DT)
    dudx = 1.0 / ((1.0 + x) * (1.0 + x))
    return f, t, dfu * dudx, dtu * dudx


@njit(cache=True, error_model="numpy")
def nb_radius(f_n, pc):
    """Contact radius ρ = δ f_n^γ (m); f_n below ``FN_FLOOR`` is raised to it."""
    fn = f_n if f_n > FN_FLOOR else FN_FLOOR
    return pc[PC_DELTA] * fn ** pc[PC_GAMMA]


@njit(cache=True, error_model="numpy")
def nb_ftmax(f_n, pc):
    """f_tmax = μ f_n (3) (N); f_n floored at ``FN_FLOOR``."""
    fn = f_n if f_n > FN_FLOOR else FN_FLOOR
    return pc[PC_MU] * fn


@njit(cache=True, error_model="numpy")
def nb_taumax(f_n, pc):
    """τ_max = μ ζ δ f_n^(γ+1) (4) (N·m); f_n floored at ``FN_FLOOR``."""
    fn = f_n if f_n > FN_FLOOR else FN_FLOOR
    return pc[PC_MU] * pc[PC_ZETA] * pc[PC_DELTA] * fn ** (pc[PC_GAMMA] + 1.0)


@njit(cache=True, error_model="numpy")
def nb_g(f_n, c_tilde, pc):
    """Maximum friction torque about the CoR, g of (18) (N·m), c = c~ ρ(f_n).

    g = τ*(c~) τ_max(f_n) + |c| f*(c~) f_tmax(f_n). f_n floored at ``FN_FLOOR``;
    g itself is not floored.
    """
    f, t = nb_ls(c_tilde, pc)
    rho = nb_radius(f_n, pc)
    return t * nb_taumax(f_n, pc) + abs(c_tilde) * rho * f * nb_ftmax(f_n, pc)


@njit(cache=True, error_model="numpy")
def nb_sigma1(f_n, c_tilde, pc):
    """Viscous coefficient σ1 = π ρ⁴ β_A (c~² + 1/2) of (17) (N·m·s/rad)."""
    rho = nb_radius(f_n, pc)
    return math.pi * rho**4 * pc[PC_BETA_A] * (c_tilde * c_tilde + 0.5)


@njit(cache=True, error_model="numpy")
def nb_bristle_relax(z, z_max, rate):
    """Relaxation of a bristle deflection beyond its bound, −r (z − clip(z, −z_max, z_max)) (rad/s).

    Added to the LuGre rate ż of (1) (plant) and (21) (observer) with
    ``z_max = g(f_n, c)/σ0``. The paper states that "it always holds that
    σ0|z| ≤ g(f_n, c)" (§3) and its pivoting mode relies on S = σ0|ẑ|/g
    saturating at 1 (§3, §5). For LuGre that holds only at constant g: (1)
    freezes z at ω = 0, so when f_n (hence g) falls with the object at rest
    σ0|z| stays above g, the rest state with S > 1 is an (unphysical) equilibrium
    and the object never breaks away. This term lets the excess relax to the bound
    at ``rate`` (1/s); it is zero whenever |z| ≤ z_max (so (1), (21) are unchanged
    inside the bound, in particular in steady slip). Continuous in z (kink at
    |z| = z_max in the slope only).

    Parameters
    ----------
    z : float
        Bristle deflection (rad).
    z_max : float
        Its bound g/σ0 (rad), >= 0.
    rate : float
        Relaxation rate r (1/s), >= 0 (default ``BRISTLE_RELAX_RATE``); 0 gives
        the paper's (1), (21).
    """
    if z > z_max:
        return -rate * (z - z_max)
    if z < -z_max:
        return -rate * (z + z_max)
    return 0.0


@njit(cache=True, error_model="numpy")
def nb_bristle_rate(z, omega, g, sigma0, rate):
    """The LuGre bristle rate ż (rad/s) of (1) (plant) and (21) (observer, at ẑ, ω̂).

    ż = ω − σ0 |ω| z / g + :func:`nb_bristle_relax` (z, g/σ0, rate): the one
    definition the slider, the observer and the identification's friction
    criterion call. ``g`` (N·m) of (18), ``sigma0`` (N·m/rad), ``rate`` (1/s; 0
    gives the paper's (1), (21)).
    """
    return omega - sigma0 * z * abs(omega) / g + nb_bristle_relax(z, g / sigma0, rate)


@njit(cache=True, error_model="numpy")
def nb_cor_direction(f_n, c_tilde, pc):
    """Unit-torque direction (d_f, d_τ) of the friction wrench of a rotation about c~.

    The friction wrench of a contact rotating about the CoR at c = c~ρ(f_n) lies on
    the LS point of c~ (maximum dissipation, (5)–(7)):
    (f_t, τ) ∝ (−sign(c~) f*(c~) f_tmax, τ*(c~) τ_max). Scaled so that its torque
    about the CoR, τ − c f_t of (16), is 1::

        d_τ = τ*(c~) τ_max(f_n) / g,   d_f = −sign(c~) f*(c~) f_tmax(f_n) / g

    with g of (18), i.e. d_τ − c d_f = 1 (g > 0 for any f_n: f_n floored at
    ``FN_FLOOR``). Signs as :func:`nb_cor` (sign(c~) = −sign(f_t) sign(τ));
    c~ = 0 gives (0, 1) (a couple), |c~| → ∞ gives (∓1/c, ≈ 0) (a force).

    Returns
    -------
    (float, float)
        d_f (1/m), d_τ (-).
    """
    f, t = nb_ls(c_tilde, pc)
    g = nb_g(f_n, c_tilde, pc)
    sg = 1.0 if c_tilde > 0.0 else (-1.0 if c_tilde < 0.0 else 0.0)
    return -sg * f * nb_ftmax(f_n, pc) / g, t * nb_taumax(f_n, pc) / g


@njit(cache=True, error_model="numpy")
def _inv_lnw(lw, pc):
    """|c~| >= 0 with ln σ(c~)^(1/(γ+1)) = lw (inverse table of (14), no iteration)."""
    if lw <= _LN_ZERO:
        return 0.0
    if lw >= pc[_T_LW + NGRID - 1]:
        # c~ > C_TAB: sigma = (c/b) (1 - a/c^2)^(g+1) / (1 + b3/(b c^2))
        #                  ≈ (c - K/c)/b,  K = (g+1) a + b3/b  (relative error O(c~^-4))
        sig = math.exp((pc[PC_GAMMA] + 1.0) * lw)
        a = pc[PC_A]
        b = pc[PC_B]
        bs = b * sig
        kk = (pc[PC_GAMMA] + 1.0) * a + pc[PC_B3] / b
        return 0.5 * (bs + math.sqrt(bs * bs + 4.0 * kk))
    lo = 0
    hi = NGRID - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if pc[_T_LW + mid] <= lw:
            lo = mid
        else:
            hi = mid
    if lo == 0:
        # first interval (c~ -> 0, w ≈ s0 c~): cubic Hermite of u(w), du/dw = 1/(dw/du)
        du = pc[PC_DU]
        w = math.exp(lw)
        h = pc[_T_W + 1]
        s = w / h
        d0 = h / pc[_T_DW]
        d1 = h / pc[_T_DW + 1]
        s2 = s * s
        s3 = s2 * s
        u = (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * du + (s3 - s2) * d1
        if u < 0.0:
            u = 0.0
        elif u > du:
            u = du
        return u / (1.0 - u)
    # elsewhere: cubic Hermite of ln c~ against ln w. Both ends are nearly linear in
    # these variables (w ∝ c~ near 0, w ∝ c~^(1/(γ+1)) far away), where u(w) is not.
    l0 = pc[_T_LW + lo]
    h = pc[_T_LW + lo + 1] - l0
    s = (lw - l0) / h
    e0 = pc[_T_LE + lo] * h
    e1 = pc[_T_LE + lo + 1] * h
    L0 = pc[_T_LC + lo]
    L1 = pc[_T_LC + lo + 1]
    s2 = s * s
    s3 = s2 * s
    L = (2 * s3 - 3 * s2 + 1) * L0 + (s3 - 2 * s2 + s) * e0 + (-2 * s3 + 3 * s2) * L1 + (s3 - s2) * e1
    if L < L0:
        L = L0
    elif L > L1:
        L = L1
    return math.exp(L)


@njit(cache=True, error_model="numpy")
def nb_cor_inside(f_t, tau, pc):
    """|c~| of the virtual CoR inside the LS, (13) first line with σ of (14).

    σ = ζ δ |f_t|^(γ+1) / (μ^γ |τ|) does not depend on f_n; |c~| solves
    f*(c~)^(γ+1)/τ*(c~) = σ (table inversion). Needs |τ| > 0 (τ = 0 gives ``CTILDE_INF``).
    """
    atau = abs(tau)
    aft = abs(f_t)
    if atau == 0.0:
        return CTILDE_INF
    if aft == 0.0:
        return 0.0
    # ln w = ln σ / (γ+1), σ = ζδ/μ^γ |f_t|^(γ+1)/|τ|, in logs (no overflow)
    lw = math.log(aft) + (pc[PC_LNSIGK] - math.log(atau)) / (pc[PC_GAMMA] + 1.0)
    x = _inv_lnw(lw, pc)
    return x if x < CTILDE_INF else CTILDE_INF  # also catches overflow to inf


@njit(cache=True, error_model="numpy")
def _cor_outside(ft_n, tau_n, x_start, xmax, pc):
    """|c~| outside the LS: (13) second line in magnitudes.

    From (9), (10) with the physical signs, |f~| = f*(x) + 2ζ x (|τ~| - τ*(x)), a
    root of h(x) = f*(x) + 2ζ x (|τ~| - τ*(x)) - |f~| that is unique on x >= 0
    (h(0) = -|f~| < 0, h increasing where τ*(x) <= |τ~|, h < 0 before). Bracketed
    Newton with bisection fallback; returns ``xmax`` if the root lies beyond.
    """
    zeta = pc[PC_ZETA]
    lo = 0.0
    hi = x_start if x_start > 1.0 else 1.0
    if hi > xmax:
        hi = xmax
    while True:
        f, t = nb_ls(hi, pc)
        h = f + 2.0 * zeta * hi * (tau_n - t) - ft_n
        if h >= 0.0:
            break
        lo = hi
        if hi >= xmax:
            return xmax
        hi = min(4.0 * hi, xmax)
    x = x_start if (x_start > lo and x_start < hi) else 0.5 * (lo + hi)
    for _ in range(100):
        f, t, df, dt = nb_ls_d(x, pc)
        h = f + 2.0 * zeta * x * (tau_n - t) - ft_n
        if h == 0.0:
            return x
        if h < 0.0:
            lo = x
        else:
            hi = x
        dh = df + 2.0 * zeta * (tau_n - t) - 2.0 * zeta * x * dt
        xn = x - h / dh if dh > 0.0 else 0.5 * (lo + hi)
        if not (xn > lo and xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 1e-12 * x or hi - lo <= 1e-12 * x:
            return xn
        x = xn
    return x


@njit(cache=True, error_model="numpy")
def _classify(f_t, tau, f_n, pc):
    """(|c~| inside, |f~|, |tau~|, inside?) by (11), (12), (14), (15); needs tau != 0."""
    x = nb_cor_inside(f_t, tau, pc)
    ft_n = abs(f_t) / nb_ftmax(f_n, pc)
    tau_n = abs(tau) / nb_taumax(f_n, pc)
    f, t = nb_ls(x, pc)
    return x, ft_n, tau_n, ft_n * ft_n + tau_n * tau_n < f * f + t * t


@njit(cache=True, error_model="numpy")
def nb_in_lv(f_t, tau, f_n, pc):
    """True when the wrench (f_t, τ) at normal force f_n lies inside the limit volume.

    Criterion (15): f~² + τ~² < f*(c~)² + τ*(c~)² with c~ the virtual CoR of (14)
    (the LS point that (f~, τ~) reaches when f_n is lowered). The wrench with
    τ = 0 is inside iff |f_t| < f_tmax; no load is inside.
    """
    aft = abs(f_t)
    if abs(tau) <= EPS_TAU:
        return aft < nb_ftmax(f_n, pc)
    _, _, _, inside = _classify(f_t, tau, f_n, pc)
    return inside


@njit(cache=True, error_model="numpy")
def nb_cor(f_t, tau, f_n, c_prev, c_tilde_max, pc):
    """Signed normalised (virtual) CoR c~ from the friction wrench, (13)–(15).

    Parameters
    ----------
    f_t : float
        Tangential friction force (N), signed.
    tau : float
        Torsional friction moment (N·m), signed.
    f_n : float
        Normal force (N); floored at ``FN_FLOOR``.
    c_prev : float
        Returned when both |f_t| <= ``EPS_FT`` and |τ| <= ``EPS_TAU`` (no load: the
        CoR is undefined; a block passes its last value).
    c_tilde_max : float
        Saturation of |c~| (the paper uses 1.5). ``<= 0`` or ``inf`` means no
        saturation, in which case a pure translation returns ±``CTILDE_INF``.
    pc : ndarray
        ``pack(contact)``.

    Returns
    -------
    float
        c~ with sign(c~) = -sign(f_t)·sign(τ) (sign(0) taken as +1). Inside the LS by
        (15): σ inversion (14), independent of f_n; outside: (13) second line.
        τ ≈ 0 gives ±c_max (pure translation), f_t ≈ 0 gives 0. Never NaN for
        finite inputs (a NaN input gives NaN).
    """
    if f_t != f_t or tau != tau or f_n != f_n:
        return np.nan  # propagate, so the simulator can name the bad signal
    aft = abs(f_t)
    atau = abs(tau)
    if aft <= EPS_FT and atau <= EPS_TAU:
        return c_prev
    cmax = c_tilde_max if (c_tilde_max > 0.0 and c_tilde_max < np.inf) else CTILDE_INF
    if aft <= EPS_FT:
        return 0.0
    sgn = -1.0 if ((f_t >= 0.0) == (tau >= 0.0)) else 1.0
    if atau <= EPS_TAU:
        return sgn * cmax
    x, ft_n, tau_n, inside = _classify(f_t, tau, f_n, pc)
    if not inside:
        x = _cor_outside(ft_n, tau_n, x, CTILDE_INF, pc)
    if x > cmax:
        x = cmax
    return sgn * x


@njit(cache=True, error_model="numpy")
def _indicator(f_t, tau, f_n, c_tilde_max, pc):
    """Static slippage indicator S = |τ - c f_t| / g(f_n, c) with the estimated c~ (37)."""
    ct = nb_cor(f_t, tau, f_n, 0.0, c_tilde_max, pc)
    c = ct * nb_radius(f_n, pc)
    return abs(tau - c * f_t) / nb_g(f_n, ct, pc)


@njit(cache=True, error_model="numpy")
def nb_grasp_force(f_t, tau, s_ref, c_tilde_max, pc):
    """Quasi-static grasp force: f_n with S = σ0|z|/g(f_n, c) = s_ref (37).

    At a hold (ω = 0) the dry friction carries the load, σ0 z = τ - c f_t (16)/(20),
    with c = c~ ρ(f_n) and c~ = ``nb_cor`` at that f_n. S decreases with f_n, so the
    root is unique; found by bracketing and the Illinois method in log f_n.
    Returns 0 for no load; ``FN_FLOOR`` if even that force gives S <= s_ref.
    """
    if abs(f_t) <= EPS_FT and abs(tau) <= EPS_TAU:
        return 0.0
    mu = pc[PC_MU]
    g1 = pc[PC_GAMMA] + 1.0
    f0 = abs(f_t) / mu
    f1 = (abs(tau) / (mu * pc[PC_ZETA] * pc[PC_DELTA])) ** (1.0 / g1)
    guess = (f0 if f0 > f1 else f1) / s_ref
    if guess < FN_FLOOR:
        guess = FN_FLOOR
    ls = math.log(s_ref)
    a = math.log(guess)
    fa = math.log(_indicator(f_t, tau, guess, c_tilde_max, pc)) - ls
    b = a
    fb = fa
    step = 0.7
    for _ in range(200):
        b = a + step if fa > 0.0 else a - step
        if b < math.log(FN_FLOOR):
            b = math.log(FN_FLOOR)
        fb = math.log(_indicator(f_t, tau, math.exp(b), c_tilde_max, pc)) - ls
        if (fa > 0.0) != (fb > 0.0) or fb == 0.0:
            break
        if b == math.log(FN_FLOOR) and fb <= 0.0:
            return FN_FLOOR
        a = b
        fa = fb
        step *= 1.5
    # Illinois regula falsi on [a, b]
    side = 0
    x = b
    for _ in range(200):
        x = (a * fb - b * fa) / (fb - fa)
        fx = math.log(_indicator(f_t, tau, math.exp(x), c_tilde_max, pc)) - ls
        if fx == 0.0 or abs(b - a) < 1e-14:
            break
        if (fx > 0.0) == (fb > 0.0):
            b = x
            fb = fx
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a = x
            fa = fx
            if side == 1:
                fb *= 0.5
            side = 1
        if abs(fx) < 1e-13:
            break
    return math.exp(x)
