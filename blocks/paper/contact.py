"""Contact mechanics shared by every block: limit surface, virtual CoR, friction limits.

The soft hemispherical pad touches the object on a disc of radius ``rho = delta *
f_n**gamma`` (paper §2). Its pressure follows the Xydas–Kao family
``p(r) ∝ (1 - (r/rho)**k)**(1/k)`` (``k = 2`` Hertzian, ``k -> inf`` uniform),
characterised by ``zeta = ∫p r dA / (rho ∫p dA)`` (3π/16 ... 2/3).

Equations (paper numbers):

- ``f_tmax = mu f_n`` (3), ``tau_max = mu zeta delta f_n**(gamma+1)`` (4);
- normalised limit surface (LS) (5), (6): for a rotation about a centre of rotation
  (CoR) at ``c = c_tilde * rho`` from the disc centre, with coordinates in units of
  ``rho`` and ``d = sqrt((x - c~)**2 + y**2)``::

      f*(c~)   = |∫ p (x - c~)/d dA| / ∫ p dA
      tau*(c~) = |∫ p (x (x - c~) + y**2)/d dA| / (zeta ∫ p dA)

  (magnitudes; both even in ``c~``). In the paper's (5), (9) and (13) the symbol
  ``f*(c~)`` is the *signed* integral, ``-sign(c~) |f*|``: with that reading (5), (7),
  (9), (13) and the sign rule ``sign(c~) = -sign(f_t) sign(tau)`` agree with each other
  and with the physics (for ``omega > 0`` and ``c > 0`` the friction force on the slider
  is ``+y`` and the torque negative);
- virtual CoR (13)–(15), with ``sigma`` of (14), which inside the LS does not depend on
  ``f_n`` (eliminate ``f_n`` from ``f_t = f* mu f_n``, ``tau = tau* mu zeta delta
  f_n**(gamma+1)``: ``sigma = f***(gamma+1) / tau*``);
- torque about the CoR (16)/(20) ``tau - c f_t``; viscous coefficient
  ``sigma1 = pi rho**4 beta_A (c~**2 + 1/2)`` (17) (so ``beta_A`` is really a viscous
  pressure coefficient in N·s/m³, although Table 1 prints N·s/m); maximum friction
  torque about the CoR ``g = tau* tau_max + |c| f* f_tmax`` (18).

How the LS is computed. For each pressure shape the two disc integrals are reduced
analytically to one radial integral: on the ring of radius ``r`` the angular
integrals are complete elliptic integrals (``m = 4 r c / (r + c)**2``)::

    ∫ (r cos θ - c)/d dθ       = (2/c) [(r - c) K(m) - (r + c) E(m)]
    ∫ (r**2 - c r cos θ)/d dθ  = 2 [(r - c) K(m) + (r + c) E(m)]

and the radial integral is done by tanh–sinh quadrature split at ``r = c``. This is
done once per shape (cached) on ``NGRID`` nodes uniform in ``u = c~/(1 + c~)`` for
``0 <= c~ <= C_TAB``; values and spline slopes are stored and evaluated by cubic
Hermite interpolation (O(1) indexing). Above ``C_TAB`` the exact asymptotes are
used (derived by expanding ``1/d`` in ``1/c~``, moments ``M_j = ∫_0^1 p r**j dr``)::

    f*   -> 1 - a / c~**2 - a4 / c~**4,  a = <r**2>/4 = M3/(4 M1),  a4 = 3 M5/(64 M1)
    tau* -> b / c~ + b3 / c~**3,         b = <r**2>/(2 zeta) = M3/(2 M2),  b3 = M5/(16 M2)

and for small ``c~``: ``f* ≈ s0 c~`` with ``s0 = M0 / (2 M1)``, ``tau*(0) = 1``.
Against the direct disc integrals the table agrees to ~1e-12 (tests).

Virtual CoR. Inside the LS, ``w = sigma**(1/(gamma+1))`` is increasing in ``c~``;
it is inverted without iteration: binary search in the node table of ``ln w``, then
a cubic Hermite of ``ln c~`` against ``ln w`` (round trip ~1e-9 relative). Outside,
(13) second line has a unique root, found by a bracketed Newton/bisection.

Two layers, one formula each:

- a numba layer (``nb_*``): module-level ``@njit(cache=True, error_model="numpy")`` kernels on scalars and
  a packed float64 parameter vector ``pc = pack(contact)`` (fixed length
  ``PACK_SIZE``; index constants ``PC_*``), for block kernels;
- a numpy layer (``ls_functions``, ``estimate_cor``, ``max_friction_torque``, ...),
  vectorised, validating its inputs (``ValueError`` naming the parameter), built on
  the very same kernels.

Normal forces below ``FN_FLOOR`` (1e-3 N) are raised to it inside the kernels so
that nothing divides by zero; ``g`` itself is never floored.

Caveat (numba ``cache=True``): a cached kernel of another module embeds the code of
the ``nb_*`` functions it calls, and numba does not notice when this file changes.
After changing the kernels or the ``pack`` layout here, delete the ``*.nbi``/``*.nbc``
files of the calling modules in their ``__pycache__``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

__all__ = [
    "ContactParams",
    "OBJECTS",
    "contact_params",
    "zeta_from_k",
    "k_from_zeta",
    "ls_functions",
    "contact_radius",
    "max_tangential_force",
    "max_torque",
    "max_friction_torque",
    "viscous_coefficient",
    "estimate_cor",
    "quasi_static_grasp_force",
    "slippage_indicator_static",
    "in_limit_volume",
    "pack",
    "PACK_SIZE",
    "PC_MU",
    "PC_BETA_A",
    "PC_SIGMA0",
    "PC_SIGMA_Z",
    "PC_DELTA",
    "PC_GAMMA",
    "PC_ZETA",
    "PC_K",
    "PC_A",
    "PC_A4",
    "PC_B",
    "PC_B3",
    "PC_S0",
    "FN_FLOOR",
    "CTILDE_INF",
    "EPS_FT",
    "EPS_TAU",
    "nb_ls",
    "nb_ls_d",
    "nb_radius",
    "nb_ftmax",
    "nb_taumax",
    "nb_g",
    "nb_sigma1",
    "nb_bristle_relax",
    "nb_cor_direction",
    "cor_direction",
    "BRISTLE_RELAX_RATE",
    "nb_cor",
    "nb_cor_inside",
    "nb_in_lv",
    "nb_grasp_force",
]

# ---------------------------------------------------------------------------
# Constants
# ---------------------------------------------------------------------------

#: Normal-force floor (N) used by every kernel in place of smaller (or negative)
#: f_n, so that rho, f_tmax and tau_max never vanish (no division by zero).
FN_FLOOR = 1e-3
#: |c~| returned for a pure translation (tau == 0) when no saturation is asked
#: for: large and finite (g and sigma1 stay finite; S tends to the Coulomb value).
CTILDE_INF = 1e6
#: |f_t| (N) at or below which the tangential force counts as zero.
EPS_FT = 1e-12
#: |tau| (N·m) at or below which the torsional moment counts as zero.
EPS_TAU = 1e-15

#: Default relaxation rate (1/s) of a bristle deflection beyond its bound g/σ0
#: (:func:`nb_bristle_relax`): 1/(1 ms), fast against the 500 Hz loop and the
#: 50 Hz gripper, slow enough for RK4 at the observer's 0.2 ms substep (h r = 0.2).
BRISTLE_RELAX_RATE = 1000.0

#: Grid: NGRID nodes uniform in u = c~/(1+c~) on [0, C_TAB/(1+C_TAB)].
NGRID = 2001
C_TAB = 1000.0

# packed-vector layout
PC_MU = 0
PC_BETA_A = 1
PC_SIGMA0 = 2
PC_SIGMA_Z = 3
PC_DELTA = 4
PC_GAMMA = 5
PC_ZETA = 6
PC_K = 7  # pressure exponent k (0.0 stands for the uniform limit k = inf)
PC_A = 8  # asymptote f* -> 1 - a/c~^2
PC_B = 9  # asymptote tau* -> b/c~
PC_S0 = 10  # slope f* ≈ s0 c~ at c~ = 0
PC_DU = 11  # grid step in u
PC_CTAB = 12  # last tabulated c~
PC_WTAB = 13  # w = sigma^(1/(gamma+1)) at the last node (informative)
PC_A4 = 14  # next asymptotic term: f* = 1 - a/c~^2 - a4/c~^4
PC_B3 = 15  # next asymptotic term: tau* = b/c~ + b3/c~^3
PC_LNSIGK = 16  # ln(zeta delta / mu^gamma), the constant of (14)
_HEADER = 20
_T_F = _HEADER
_T_DF = _HEADER + NGRID
_T_T = _HEADER + 2 * NGRID
_T_DT = _HEADER + 3 * NGRID
_T_W = _HEADER + 4 * NGRID
_T_DW = _HEADER + 5 * NGRID
_T_LW = _HEADER + 6 * NGRID  # ln w (node 0: _LN_ZERO)
_T_LC = _HEADER + 7 * NGRID  # ln c~ (node 0: _LN_ZERO)
_T_LE = _HEADER + 8 * NGRID  # d ln c~ / d ln w (node 0: unused)
_LN_ZERO = -745.0  # finite stand-in for ln 0 (the packed vector stays finite)
#: Length of ``pack(contact)`` (the same for every contact).
PACK_SIZE = _HEADER + 9 * NGRID

ZETA_HERTZ = 3.0 * math.pi / 16.0
ZETA_UNIFORM = 2.0 / 3.0


# ---------------------------------------------------------------------------
# Pressure family
# ---------------------------------------------------------------------------


def _moment(j: int, k: float) -> float:
    """M_j = ∫_0^1 (1 - r^k)^(1/k) r^j dr = B((j+1)/k, 1+1/k)/k (substitute u = r^k)."""
    from scipy.special import gammaln

    if math.isinf(k):
        return 1.0 / (j + 1)
    a, b = (j + 1) / k, 1.0 + 1.0 / k
    return math.exp(gammaln(a) + gammaln(b) - gammaln(a + b)) / k


def _check_k(k: Any, name: str = "k") -> float:
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number >= 2 (pressure exponent), got {k!r}")
    k = float(k)
    if math.isnan(k) or k < 2.0:
        raise ValueError(f"{name} = {k!r} must be >= 2 (2 Hertzian, inf uniform)")
    return k


def zeta_from_k(k: float) -> float:
    """ζ of the Xydas–Kao pressure p(r) ∝ (1 - (r/ρ)^k)^(1/k).

    ζ = ∫p r dA / (ρ ∫p dA) = M2/M1 = B(3/k, 1+1/k) / B(2/k, 1+1/k) (exact, via the
    Beta function). ``k = 2`` gives 3π/16 (Hertz), ``k = inf`` gives 2/3 (uniform).

    Parameters
    ----------
    k : float
        Pressure exponent, ``k >= 2`` (``math.inf`` allowed).

    Returns
    -------
    float
        ζ (dimensionless), in [3π/16, 2/3].
    """
    k = _check_k(k)
    return _moment(2, k) / _moment(1, k)


def k_from_zeta(zeta: float) -> float:
    """Inverse of :func:`zeta_from_k` (ζ is increasing in k); 2/3 gives ``inf``.

    Parameters
    ----------
    zeta : float
        Pressure-shape parameter in [3π/16, 2/3].

    Returns
    -------
    float
        k >= 2 (``math.inf`` for the uniform pressure).
    """
    from scipy.optimize import brentq

    z = _check_zeta(zeta)
    if z <= ZETA_HERTZ:
        return 2.0
    k_hi = 1e12
    if z >= ZETA_UNIFORM or z >= zeta_from_k(k_hi):
        return math.inf
    return math.exp(
        brentq(lambda lk: zeta_from_k(math.exp(lk)) - z, math.log(2.0), math.log(k_hi), xtol=1e-14, rtol=1e-14)
    )


def _check_zeta(zeta: Any, name: str = "zeta") -> float:
    if isinstance(zeta, (bool, np.bool_)) or not isinstance(zeta, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number in [3π/16, 2/3], got {zeta!r}")
    z = float(zeta)
    # tiny tolerance so that zeta_from_k(2) and 2/3 round-trip
    if not (ZETA_HERTZ - 1e-12 <= z <= ZETA_UNIFORM + 1e-12):
        raise ValueError(f"{name} = {zeta!r} is outside [3π/16, 2/3] = [{ZETA_HERTZ:.6f}, {ZETA_UNIFORM:.6f}]")
    return min(max(z, ZETA_HERTZ), ZETA_UNIFORM)


# ---------------------------------------------------------------------------
# Contact parameters (Table 1, Table 2)
# ---------------------------------------------------------------------------

_TABLE1_ZETA = 0.6354


@dataclass(frozen=True)
class ContactParams:
    """Parameters of one fingertip/object contact (paper Table 1 defaults).

    Parameters
    ----------
    mu : float
        Coulomb friction coefficient (-), > 0. Table 1: 0.47.
    beta_a : float
        Viscous friction coefficient β_A of (7), (8), (17), >= 0. Table 1 prints
        4.9e9 N·s/m; dimensionally (17) needs N·s/m³ (viscous pressure per speed).
    sigma0 : float
        Micro-asperity stiffness σ0 (N·m/rad), > 0. Table 1: 16.66.
    sigma_z : float
        Micro-asperity damping σ_z (N·m·s/rad), >= 0. Table 1: 2.
    delta : float
        Contact-radius coefficient δ in ρ = δ f_n^γ (m/N^γ), > 0. Table 1: 0.0018.
    gamma : float
        Contact-radius exponent γ (-), 0 < γ < 1/3. Table 1: 0.254.
    k, zeta : float, optional
        Pressure shape: exponent k >= 2 of p ∝ (1-(r/ρ)^k)^(1/k), or ζ in
        [3π/16, 2/3]. Give either (the other is computed) or both (they must agree).
        Default ζ = 0.6354 (paper §2), i.e. k ≈ 4.
    """

    mu: float = 0.47
    beta_a: float = 4.9e9
    sigma0: float = 16.66
    sigma_z: float = 2.0
    delta: float = 0.0018
    gamma: float = 0.254
    k: float | None = None
    zeta: float | None = None

    def __post_init__(self) -> None:
        def num(name: str) -> float:
            v = getattr(self, name)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"ContactParams: {name} must be a number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"ContactParams: {name} must be finite, got {v!r}")
            object.__setattr__(self, name, v)
            return v

        if num("mu") <= 0:
            raise ValueError(f"ContactParams: mu = {self.mu!r} must be > 0")
        if num("beta_a") < 0:
            raise ValueError(f"ContactParams: beta_a = {self.beta_a!r} N·s/m³ must be >= 0")
        if num("sigma0") <= 0:
            raise ValueError(f"ContactParams: sigma0 = {self.sigma0!r} N·m/rad must be > 0")
        if num("sigma_z") < 0:
            raise ValueError(f"ContactParams: sigma_z = {self.sigma_z!r} N·m·s/rad must be >= 0")
        if num("delta") <= 0:
            raise ValueError(f"ContactParams: delta = {self.delta!r} m/N^gamma must be > 0")
        g = num("gamma")
        if not (0.0 < g < 1.0 / 3.0):
            raise ValueError(f"ContactParams: gamma = {g!r} must be in (0, 1/3)")
        k, z = self.k, self.zeta
        if k is None and z is None:
            z = _TABLE1_ZETA
        if k is not None:
            k = _check_k(k, "ContactParams: k")
        if z is not None:
            z = _check_zeta(z, "ContactParams: zeta")
        if k is None:
            k = k_from_zeta(z)
        elif z is None:
            z = zeta_from_k(k)
        elif abs(zeta_from_k(k) - z) > 1e-6:
            raise ValueError(
                f"ContactParams: k = {k!r} and zeta = {z!r} disagree (zeta_from_k(k) = {zeta_from_k(k):.6f}); give one"
            )
        object.__setattr__(self, "k", float(k))
        object.__setattr__(self, "zeta", float(z))


_TABLE2 = {
    # name: (mu, beta_a) from Table 2; the other parameters from Table 1.
    "big_resin_block": (0.85, 1.24e7),
    "small_resin_block": (0.7, 1.825e7),
    "plastic_bottle": (0.85, 1.963e7),
    "aluminum_can": (0.75, 2.121e7),
}

#: The four objects of Table 2 by name (Table 1 values with that object's μ, β_A).
OBJECTS: dict[str, ContactParams] = {
    name: ContactParams(mu=mu, beta_a=beta) for name, (mu, beta) in _TABLE2.items()
}

_FIELDS = tuple(f.name for f in dataclasses.fields(ContactParams))


def contact_params(obj: str | None = None, **overrides: Any) -> ContactParams:
    """Contact parameters of a named object (Table 2) or Table 1, with overrides.

    Parameters
    ----------
    obj : str, optional
        One of ``OBJECTS`` (``big_resin_block``, ``small_resin_block``,
        ``plastic_bottle``, ``aluminum_can``); ``None`` gives Table 1 (cardboard).
    **overrides
        Any :class:`ContactParams` field. Giving ``k`` (or ``zeta``) alone replaces
        the pressure shape.

    Raises
    ------
    ValueError
        Unknown object or parameter (the message lists the valid names), or a value
        out of range.
    """
    if obj is None:
        base = ContactParams()
    else:
        if obj not in OBJECTS:
            raise ValueError(f"unknown object {obj!r} (valid: {', '.join(OBJECTS)})")
        base = OBJECTS[obj]
    bad = [n for n in overrides if n not in _FIELDS]
    if bad:
        raise ValueError(f"unknown contact parameter(s) {', '.join(bad)} (valid: {', '.join(_FIELDS)})")
    if "k" in overrides and "zeta" not in overrides:
        overrides["zeta"] = None
    if "zeta" in overrides and "k" not in overrides:
        overrides["k"] = None
    return dataclasses.replace(base, **overrides)


# ---------------------------------------------------------------------------
# LS tables (built once per pressure shape, in numpy/scipy)
# ---------------------------------------------------------------------------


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


@functools.lru_cache(maxsize=32)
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


# ---------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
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


# vectorised drivers (flat arrays in, flat arrays out) -------------------------


@njit(cache=True, error_model="numpy")
def _v_ls(c, pc, f, t):
    for i in range(c.size):
        f[i], t[i] = nb_ls(c[i], pc)


@njit(cache=True, error_model="numpy")
def _v_in_lv(ft, tau, fn, pc, out):
    for i in range(ft.size):
        out[i] = nb_in_lv(ft[i], tau[i], fn[i], pc)


@njit(cache=True, error_model="numpy")
def _v_radius(fn, pc, out):
    for i in range(fn.size):
        out[i] = nb_radius(fn[i], pc)


@njit(cache=True, error_model="numpy")
def _v_ftmax(fn, pc, out):
    for i in range(fn.size):
        out[i] = nb_ftmax(fn[i], pc)


@njit(cache=True, error_model="numpy")
def _v_taumax(fn, pc, out):
    for i in range(fn.size):
        out[i] = nb_taumax(fn[i], pc)


@njit(cache=True, error_model="numpy")
def _v_g(fn, ct, pc, out):
    for i in range(fn.size):
        out[i] = nb_g(fn[i], ct[i], pc)


@njit(cache=True, error_model="numpy")
def _v_sigma1(fn, ct, pc, out):
    for i in range(fn.size):
        out[i] = nb_sigma1(fn[i], ct[i], pc)


@njit(cache=True, error_model="numpy")
def _v_cor_direction(fn, ct, pc, df, dt):
    for i in range(fn.size):
        df[i], dt[i] = nb_cor_direction(fn[i], ct[i], pc)


@njit(cache=True, error_model="numpy")
def _v_cor(ft, tau, fn, cmax, pc, out):
    for i in range(ft.size):
        out[i] = nb_cor(ft[i], tau[i], fn[i], 0.0, cmax, pc)


@njit(cache=True, error_model="numpy")
def _v_grasp(ft, tau, s_ref, cmax, pc, out):
    for i in range(ft.size):
        out[i] = nb_grasp_force(ft[i], tau[i], s_ref, cmax, pc)


@njit(cache=True, error_model="numpy")
def _v_indicator(ft, tau, fn, cmax, pc, out):
    for i in range(ft.size):
        out[i] = _indicator(ft[i], tau[i], fn[i], cmax, pc)


# ---------------------------------------------------------------------------
# numpy layer
# ---------------------------------------------------------------------------


def _arr(name: str, value: Any, nonneg: bool = False) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number or array, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (got NaN or inf)")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} must be >= 0 (got {a.min()!r})")
    return a


def _broadcast(**named: np.ndarray) -> tuple[list[np.ndarray], tuple]:
    try:
        shape = np.broadcast_shapes(*(a.shape for a in named.values()))
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in named.items())
        raise ValueError(f"shapes do not match: {shapes}") from None
    return [np.ascontiguousarray(np.broadcast_to(a, shape)).ravel() for a in named.values()], shape


def _out(flat: np.ndarray, shape: tuple, scalar: bool):
    return float(flat[0]) if scalar else flat.reshape(shape)


def _contact(contact: Any) -> ContactParams:
    if not isinstance(contact, ContactParams):
        raise ValueError(f"contact must be a ContactParams (see contact_params()), got {type(contact).__name__}")
    return contact


def _cmax(c_tilde_max: Any) -> float:
    if c_tilde_max is None:
        return 0.0
    if isinstance(c_tilde_max, (bool, np.bool_)) or not isinstance(
        c_tilde_max, (int, float, np.integer, np.floating)
    ):
        raise ValueError(f"c_tilde_max must be a positive number or None, got {c_tilde_max!r}")
    v = float(c_tilde_max)
    if math.isnan(v) or v <= 0:
        raise ValueError(f"c_tilde_max must be > 0 (or None for no saturation), got {c_tilde_max!r}")
    return v


def _shape_pc(k: float | None, zeta: float | None) -> np.ndarray:
    if k is not None and zeta is not None:
        raise ValueError("give k or zeta, not both")
    if k is None and zeta is None:
        contact = ContactParams()
    elif k is not None:
        contact = ContactParams(k=_check_k(k))
    else:
        contact = ContactParams(zeta=_check_zeta(zeta))
    return _pack_cached(contact)


def ls_functions(c_tilde: Any, k: float | None = None, zeta: float | None = None):
    """Normalised limit-surface magnitudes f*(c~), τ*(c~) of (5), (6).

    Tabulated once per pressure shape from the disc integrals (module docstring)
    and interpolated; exact at c~ = 0 (f* = 0, τ* = 1), asymptotes f* = 1 - a/c~² - a4/c~⁴,
    τ* = b/c~ + b3/c~³ (coefficients from the pressure moments) beyond c~ = ``C_TAB``;
    even in c~.

    Parameters
    ----------
    c_tilde : float or array_like
        Normalised CoR position c/ρ (-).
    k, zeta : float, optional
        Pressure shape (give at most one); default ζ = 0.6354 (k ≈ 4).

    Returns
    -------
    (f_star, tau_star)
        Floats for a scalar input, else arrays of the input's shape.
    """
    c = _arr("c_tilde", c_tilde)
    pc = _shape_pc(k, zeta)
    flat = np.ascontiguousarray(c).ravel()
    f = np.empty(flat.size)
    t = np.empty(flat.size)
    _v_ls(flat, pc, f, t)
    sc = c.ndim == 0
    return _out(f, c.shape, sc), _out(t, c.shape, sc)


def _map_f_n(kernel, f_n: Any, contact: ContactParams):
    """Apply a vectorised kernel of the normal force (checked >= 0) elementwise."""
    pc = _pack_cached(_contact(contact))
    fn = _arr("f_n", f_n, nonneg=True)
    flat = np.ascontiguousarray(fn).ravel()
    out = np.empty(flat.size)
    kernel(flat, pc, out)
    return _out(out, fn.shape, fn.ndim == 0)


def contact_radius(f_n: Any, contact: ContactParams):
    """Contact radius ρ = δ f_n^γ (m); f_n in N, >= 0 (floored at ``FN_FLOOR``)."""
    return _map_f_n(_v_radius, f_n, contact)


def max_tangential_force(f_n: Any, contact: ContactParams):
    """f_tmax = μ f_n (3) (N); f_n >= 0 (floored at ``FN_FLOOR``)."""
    return _map_f_n(_v_ftmax, f_n, contact)


def max_torque(f_n: Any, contact: ContactParams):
    """τ_max = μ ζ δ f_n^(γ+1) (4) (N·m); f_n >= 0 (floored at ``FN_FLOOR``)."""
    return _map_f_n(_v_taumax, f_n, contact)


def _c_to_ctilde(fn_flat: np.ndarray, c_flat: np.ndarray, pc: np.ndarray) -> np.ndarray:
    rho = np.empty(fn_flat.size)
    _v_radius(fn_flat, pc, rho)
    return c_flat / rho


def _map_f_n_c(kernel, f_n: Any, c: Any, contact: ContactParams):
    """Apply a vectorised kernel of (f_n, c~) to broadcast f_n (>= 0) and c (m)."""
    pc = _pack_cached(_contact(contact))
    (fn, cc), shape = _broadcast(f_n=_arr("f_n", f_n, nonneg=True), c=_arr("c", c))
    ct = _c_to_ctilde(fn, cc, pc)
    out = np.empty(fn.size)
    kernel(fn, ct, pc, out)
    return _out(out, shape, len(shape) == 0)


def max_friction_torque(f_n: Any, c: Any, contact: ContactParams):
    """Maximum friction torque about the CoR, g(f_n, c) of (18) (N·m).

    Parameters
    ----------
    f_n : float or array_like
        Normal force (N), >= 0 (floored at ``FN_FLOOR``).
    c : float or array_like
        CoR position (m), signed; c~ = c/ρ(f_n).
    contact : ContactParams
    """
    return _map_f_n_c(_v_g, f_n, c, contact)


def viscous_coefficient(f_n: Any, c: Any, contact: ContactParams):
    """Viscous coefficient σ1(f_n, c) = π ρ⁴ β_A (c~² + 1/2) of (17) (N·m·s/rad).

    Parameters as :func:`max_friction_torque` (``c`` in metres).
    """
    return _map_f_n_c(_v_sigma1, f_n, c, contact)


def cor_direction(f_n: Any, c_tilde: Any, contact: ContactParams):
    """Direction (d_f, d_τ) of the friction wrench of a rotation about c~, scaled to d_τ − c d_f = 1.

    The LS point of c~ (maximum dissipation) divided by g (18):
    d_τ = τ*(c~) τ_max/g, d_f = −sign(c~) f*(c~) f_tmax/g (:func:`nb_cor_direction`).
    A torque about the CoR T applied along it is the wrench T (d_f, d_τ).

    Parameters
    ----------
    f_n : float or array_like
        Normal force (N), >= 0 (floored at ``FN_FLOOR``).
    c_tilde : float or array_like
        Normalised CoR (-), signed.
    contact : ContactParams

    Returns
    -------
    (d_f, d_tau)
        1/m and -, floats for scalar inputs, else arrays of the broadcast shape.
    """
    pc = _pack_cached(_contact(contact))
    (fn, ct), shape = _broadcast(f_n=_arr("f_n", f_n, nonneg=True), c_tilde=_arr("c_tilde", c_tilde))
    df = np.empty(fn.size)
    dt = np.empty(fn.size)
    _v_cor_direction(fn, ct, pc, df, dt)
    sc = len(shape) == 0
    return _out(df, shape, sc), _out(dt, shape, sc)


def estimate_cor(f_t: Any, tau: Any, f_n: Any, contact: ContactParams, c_tilde_max: float | None = None):
    """Signed normalised (virtual) CoR c~ from the friction wrench, (13)–(15).

    Inside the limit volume (15) the virtual CoR solves σ(c~) = f*^(γ+1)/τ* = σ of
    (14) (table inversion, independent of f_n); outside, (13) second line (viscous
    friction, (9)–(10)). sign(c~) = -sign(f_t)·sign(τ).

    Degenerate cases (no NaN): τ ≈ 0 (|τ| <= ``EPS_TAU``) gives ±c_tilde_max (pure
    translation; ±``CTILDE_INF`` when ``c_tilde_max`` is None); f_t ≈ 0 gives 0;
    both ≈ 0 gives 0.

    Parameters
    ----------
    f_t : float or array_like
        Tangential friction force (N), signed.
    tau : float or array_like
        Torsional friction moment (N·m), signed.
    f_n : float or array_like
        Normal force (N), >= 0 (floored at ``FN_FLOOR``).
    contact : ContactParams
    c_tilde_max : float, optional
        Saturation of |c~| (> 0); ``None`` for none.

    Returns
    -------
    float or ndarray
        c~ (-), broadcast shape of the inputs.
    """
    pc = _pack_cached(_contact(contact))
    cmax = _cmax(c_tilde_max)
    (ft, tq, fn), shape = _broadcast(
        f_t=_arr("f_t", f_t), tau=_arr("tau", tau), f_n=_arr("f_n", f_n, nonneg=True)
    )
    out = np.empty(ft.size)
    _v_cor(ft, tq, fn, cmax, pc, out)
    return _out(out, shape, len(shape) == 0)


def in_limit_volume(f_t: Any, tau: Any, f_n: Any, contact: ContactParams):
    """True where the wrench (f_t, τ) at normal force f_n is strictly inside the LS (15).

    Parameters as :func:`estimate_cor`. Returns a bool or a bool array.
    """
    pc = _pack_cached(_contact(contact))
    (ft, tq, fn), shape = _broadcast(
        f_t=_arr("f_t", f_t), tau=_arr("tau", tau), f_n=_arr("f_n", f_n, nonneg=True)
    )
    out = np.empty(ft.size, dtype=np.bool_)
    _v_in_lv(ft, tq, fn, pc, out)
    return bool(out[0]) if len(shape) == 0 else out.reshape(shape)


def slippage_indicator_static(
    f_t: Any, tau: Any, f_n: Any, contact: ContactParams, c_tilde_max: float | None = None
):
    """S = σ0|z|/g(f_n, c) (37) at a hold, where σ0 z = τ - c f_t (16), c = c~ ρ(f_n).

    c~ is :func:`estimate_cor` at that f_n. S = 1 on the limit surface (unsaturated
    c~), < 1 inside. Parameters as :func:`estimate_cor`.
    """
    pc = _pack_cached(_contact(contact))
    cmax = _cmax(c_tilde_max)
    (ft, tq, fn), shape = _broadcast(
        f_t=_arr("f_t", f_t), tau=_arr("tau", tau), f_n=_arr("f_n", f_n, nonneg=True)
    )
    out = np.empty(ft.size)
    _v_indicator(ft, tq, fn, cmax, pc, out)
    return _out(out, shape, len(shape) == 0)


def quasi_static_grasp_force(
    f_t: Any, tau: Any, contact: ContactParams, s_ref: float = 0.8, c_tilde_max: float | None = None
):
    """Grasp force f_n (N) that holds a static load with slippage indicator ``s_ref``.

    Solves S(f_n) = σ0|z|/g(f_n, c) = s_ref (37) with σ0 z = τ - c f_t (16)/(20),
    c = c~ ρ(f_n), c~ = :func:`estimate_cor` at that f_n (saturated at
    ``c_tilde_max``). This is the force the closed loop of Figure 6 settles at
    (PI on S with S̄_a = s_ref) once the load is constant.

    Parameters
    ----------
    f_t : float or array_like
        Tangential load carried by friction (N), signed.
    tau : float or array_like
        Torsional load (N·m), signed.
    contact : ContactParams
    s_ref : float
        Target slippage indicator, 0 < s_ref <= 1 (paper: 0.8).
    c_tilde_max : float, optional
        Saturation of |c~| (paper's experiments: 1.5).

    Returns
    -------
    float or ndarray
        f_n (N); 0 for zero load.
    """
    pc = _pack_cached(_contact(contact))
    cmax = _cmax(c_tilde_max)
    if isinstance(s_ref, (bool, np.bool_)) or not isinstance(s_ref, (int, float, np.integer, np.floating)):
        raise ValueError(f"s_ref must be a number in (0, 1], got {s_ref!r}")
    if not (0.0 < float(s_ref) <= 1.0):
        raise ValueError(f"s_ref = {s_ref!r} must be in (0, 1]")
    (ft, tq), shape = _broadcast(f_t=_arr("f_t", f_t), tau=_arr("tau", tau))
    out = np.empty(ft.size)
    _v_grasp(ft, tq, float(s_ref), cmax, pc, out)
    return _out(out, shape, len(shape) == 0)
