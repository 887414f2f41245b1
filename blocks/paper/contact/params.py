"""Contact parameters: :class:`ContactParams` (paper Table 1) and the objects of Table 2."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipsim.blocks.paper.contact.pressure import _check_k, _check_zeta, k_from_zeta, zeta_from_k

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

