"""Xydas–Kao pressure family p(r) ∝ (1 - (r/ρ)^k)^(1/k): moments, ζ(k) and k(ζ) (paper §2, (4))."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slipsim.blocks._memo import disk_memo

ZETA_HERTZ = 3.0 * math.pi / 16.0
ZETA_UNIFORM = 2.0 / 3.0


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
    return _zeta_memo(_check_k(k))


def _zeta(k: float) -> float:
    return _moment(2, k) / _moment(1, k)


# a warm start then does not import scipy.special (~0.1 s) for the check of a preset's (k, ζ)
_zeta_memo = disk_memo(_zeta)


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
    z = _check_zeta(zeta)
    if z <= ZETA_HERTZ:
        return 2.0
    if z >= ZETA_UNIFORM:
        return math.inf
    return _k_root(z)


_K_HI = 1e12  # past this the pressure is uniform to double precision


@disk_memo  # a warm start then needs neither the root finder nor scipy.optimize's import (~0.25 s)
def _k_root(z: float) -> float:
    """k with ζ(k) = z for 3π/16 < z < 2/3 (Brent on ln k; ``inf`` past ``_K_HI``)."""
    from scipy.optimize import brentq

    if z >= _zeta(_K_HI):
        return math.inf
    return math.exp(
        brentq(lambda lk: _zeta(math.exp(lk)) - z, math.log(2.0), math.log(_K_HI), xtol=1e-14, rtol=1e-14)
    )


def _check_zeta(zeta: Any, name: str = "zeta") -> float:
    if isinstance(zeta, (bool, np.bool_)) or not isinstance(zeta, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number in [3π/16, 2/3], got {zeta!r}")
    z = float(zeta)
    # tiny tolerance so that zeta_from_k(2) and 2/3 round-trip
    if not (ZETA_HERTZ - 1e-12 <= z <= ZETA_UNIFORM + 1e-12):
        raise ValueError(f"{name} = {zeta!r} is outside [3π/16, 2/3] = [{ZETA_HERTZ:.6f}, {ZETA_UNIFORM:.6f}]")
    return min(max(z, ZETA_HERTZ), ZETA_UNIFORM)

