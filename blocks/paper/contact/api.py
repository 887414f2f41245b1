"""numpy layer of the contact mechanics: vectorised, validating, built on the ``nb_*`` kernels."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from slipsim.blocks.paper.contact.params import ContactParams
from slipsim.blocks.paper.contact.pressure import _check_k, _check_zeta
from slipsim.blocks.paper.contact.tables import _pack_cached
from slipsim.blocks.paper.contact.kernels import (
    _indicator, nb_cor, nb_cor_direction, nb_ftmax, nb_g, nb_grasp_force, nb_in_lv, nb_ls, nb_radius,
    nb_sigma1, nb_taumax,
)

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
