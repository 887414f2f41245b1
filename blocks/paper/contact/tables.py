"""Limit-surface tables (5), (6) by elliptic integrals and tanh–sinh quadrature, and :func:`pack`.

Built once per pressure shape in numpy/scipy (cached); the result is the packed vector ``pc``
the ``nb_*`` kernels read (layout in :mod:`.layout`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from slipsim.blocks._memo import disk_memo
from slipsim.blocks.paper.contact.params import ContactParams
from slipsim.blocks.paper.contact.pressure import _moment
from slipsim.blocks.paper.contact.layout import (
    C_TAB, NGRID, PACK_SIZE, PC_A, PC_A4, PC_B, PC_B3, PC_BETA_A, PC_CTAB, PC_DELTA, PC_DU, PC_GAMMA, PC_K,
    PC_LNSIGK, PC_MU, PC_S0, PC_SIGMA0, PC_SIGMA_Z, PC_WTAB, PC_ZETA, _LN_ZERO, _T_DF, _T_DT, _T_DW, _T_F,
    _T_LC, _T_LE, _T_LW, _T_T, _T_W,
)

def _tanh_sinh(h: float = 1.0 / 24.0, tmax: float = 3.6):
    """Tanh–sinh rule on [0, 1]: distances of the nodes from 0 and from 1, weights."""
    t = np.arange(-tmax, tmax + 0.5 * h, h)
    s = 0.5 * math.pi * np.sinh(t)
    lo = 1.0 / (1.0 + np.exp(-2.0 * s))  # node - 0, accurate near 0
    hi = 1.0 / (1.0 + np.exp(2.0 * s))  # 1 - node, accurate near 1
    w = h * 0.5 * math.pi * np.cosh(t) / np.cosh(s) ** 2 * 0.5
    return lo, hi, w


def _pressure(one_minus_r: np.ndarray, k: float) -> np.ndarray:
    """(1 - r^k)^(1/k) from 1 - r (accurate near the rim)."""
    if math.isinf(k):
        return np.ones_like(one_minus_r)
    # 1 - r^k = -expm1(k log(1 - (1 - r)))
    with np.errstate(divide="ignore"):  # r = 0: log1p(-1) = -inf, expm1 -> -1, fine
        one_minus_rk = -np.expm1(k * np.log1p(-np.clip(one_minus_r, 0.0, 1.0)))
    return np.maximum(one_minus_rk, 0.0) ** (1.0 / k)


def _ring_integrals(c: float, k: float, lo, hi, w):
    """(∫p A_f r dr, ∫p A_tau r dr) over r in [0, 1] for CoR at c > 0 (units of rho)."""
    from scipy.special import ellipe, ellipkm1

    pieces = [(0.0, min(c, 1.0))] if c < 1.0 else [(0.0, 1.0)]
    if c < 1.0:
        pieces.append((c, 1.0))
    nf = 0.0
    nt = 0.0
    for a, b in pieces:
        L = b - a
        r = a + L * lo
        # r - c and 1 - r computed from the end distances (no cancellation)
        if b == c:  # interval [0, c]: r - c = -L*hi
            r_minus_c = -L * hi
        elif a == c:  # interval [c, 1]
            r_minus_c = L * lo
        else:
            r_minus_c = r - c
        one_minus_r = L * hi if b == 1.0 else 1.0 - r
        p = _pressure(one_minus_r, k)
        rpc = r + c
        m1 = (r_minus_c / rpc) ** 2  # 1 - m, m = 4 r c/(r+c)^2
        K = ellipkm1(m1)
        E = ellipe(1.0 - m1)
        rmK = np.where(r_minus_c == 0.0, 0.0, r_minus_c * K)
        af = (2.0 / c) * (rmK - rpc * E)
        at = 2.0 * (rmK + rpc * E)
        ww = w * L
        nf += float(np.sum(ww * p * af * r))
        nt += float(np.sum(ww * p * at * r))
    return nf, nt


def _grid_u() -> np.ndarray:
    return np.linspace(0.0, C_TAB / (1.0 + C_TAB), NGRID)


@disk_memo  # ~0.1 s of quadrature and scipy.interpolate's import (~0.2 s) a warm start does without
def _ls_table(k: float):
    """LS table of one pressure shape: (f, df/du, tau, dtau/du, a, b, s0, du)."""
    from scipy.interpolate import CubicSpline

    m0, m1, m2, m3, _, m5 = (_moment(j, k) for j in range(6))
    a = m3 / (4.0 * m1)
    a4 = 3.0 * m5 / (64.0 * m1)
    b3 = m5 / (16.0 * m2)
    b = m3 / (2.0 * m2)
    s0 = m0 / (2.0 * m1)
    u = _grid_u()
    c = u / (1.0 - u)
    lo, hi, w = _tanh_sinh()
    f = np.empty(NGRID)
    t = np.empty(NGRID)
    f[0], t[0] = 0.0, 1.0
    for i in range(1, NGRID):
        nf, nt = _ring_integrals(float(c[i]), k, lo, hi, w)
        f[i] = abs(nf) / (2.0 * math.pi * m1)
        t[i] = abs(nt) / (2.0 * math.pi * m2)
    cT = c[-1]
    # clamped splines: exact slopes at c~ = 0 and the asymptotic ones at C_TAB
    dfdu_end = (2.0 * a / cT**3 + 4.0 * a4 / cT**5) * (1.0 + cT) ** 2
    dtdu_end = -(b / cT**2 + 3.0 * b3 / cT**4) * (1.0 + cT) ** 2
    sf = CubicSpline(u, f, bc_type=((1, s0), (1, dfdu_end)))
    st = CubicSpline(u, t, bc_type=((1, 0.0), (1, dtdu_end)))
    df = sf(u, 1)
    dt = st(u, 1)
    du = float(u[1] - u[0])
    for arr in (f, df, t, dt):
        arr.setflags(write=False)
    return f, df, t, dt, a, b, a4, b3, s0, du


@functools.lru_cache(maxsize=64)
def _pack_cached(contact: ContactParams) -> np.ndarray:
    f, df, t, dt, a, b, a4, b3, s0, du = _ls_table(contact.k)
    g1 = contact.gamma + 1.0
    # w = sigma^(1/(gamma+1)) = f / tau^(1/(gamma+1)), increasing in c~ (inverse table of (14))
    tq = t ** (1.0 / g1)
    w = f / tq
    dw = df / tq - f * dt / (g1 * t * tq)
    pc = np.zeros(PACK_SIZE)
    pc[PC_MU] = contact.mu
    pc[PC_BETA_A] = contact.beta_a
    pc[PC_SIGMA0] = contact.sigma0
    pc[PC_SIGMA_Z] = contact.sigma_z
    pc[PC_DELTA] = contact.delta
    pc[PC_GAMMA] = contact.gamma
    pc[PC_ZETA] = contact.zeta
    pc[PC_K] = 0.0 if math.isinf(contact.k) else contact.k
    pc[PC_A] = a
    pc[PC_A4] = a4
    pc[PC_B3] = b3
    pc[PC_B] = b
    pc[PC_S0] = s0
    pc[PC_DU] = du
    pc[PC_CTAB] = C_TAB
    pc[PC_WTAB] = w[-1]
    pc[_T_F:_T_F + NGRID] = f
    pc[_T_DF:_T_DF + NGRID] = df
    pc[_T_T:_T_T + NGRID] = t
    pc[_T_DT:_T_DT + NGRID] = dt
    pc[_T_W:_T_W + NGRID] = w
    pc[_T_DW:_T_DW + NGRID] = dw
    u = _grid_u()
    c = u[1:] / (1.0 - u[1:])
    pc[_T_LW] = pc[_T_LC] = _LN_ZERO
    pc[_T_LE] = 1.0
    pc[_T_LW + 1:_T_LW + NGRID] = np.log(w[1:])
    pc[_T_LC + 1:_T_LC + NGRID] = np.log(c)
    # d ln c / d ln w = w (dc/du) / (c dw/du), dc/du = (1 + c)^2
    pc[_T_LE + 1:_T_LE + NGRID] = w[1:] * (1.0 + c) ** 2 / (c * dw[1:])
    pc[PC_LNSIGK] = math.log(contact.zeta * contact.delta) - contact.gamma * math.log(contact.mu)
    # left writable: numba compiles a separate specialisation for read-only arrays
    return pc


def pack(contact: ContactParams) -> np.ndarray:
    """Packed float64 vector ``pc`` of a contact for the ``nb_*`` kernels.

    Layout: ``pc[PC_MU]``, ``pc[PC_BETA_A]``, ``pc[PC_SIGMA0]``, ``pc[PC_SIGMA_Z]``,
    ``pc[PC_DELTA]``, ``pc[PC_GAMMA]``, ``pc[PC_ZETA]``, ``pc[PC_K]`` (0 = uniform),
    then the asymptote coefficients and the LS tables (f*, τ*, their slopes, and the
    inverse table of σ (14)) of that contact's pressure shape. Its length is always
    ``PACK_SIZE``. Blocks append it to their own parameter vector and pass the slice
    ``p[off:off + PACK_SIZE]`` to the kernels.

    Parameters
    ----------
    contact : ContactParams

    Returns
    -------
    numpy.ndarray
        A new, writable 1-D float64 array of length ``PACK_SIZE``.
    """
    if not isinstance(contact, ContactParams):
        raise ValueError(f"contact must be a ContactParams, got {type(contact).__name__}")
    return _pack_cached(contact).copy()

