"""Sliding-velocity observer (21)–(22) (block type ``observer``).

The observer is the slider model (1)–(2) driven by the measured friction torque
about the CoR, ``y = τ − c f_t`` (20), with the inertia replaced by the gain
``l`` (paper §3)::

    dẑ/dt = ω̂ − σ0 ẑ |ω̂| / g(f_n, c) − r (ẑ − clip(ẑ, ±g/σ0))         (21) + R3
    dω̂/dt = l (y − σ0 ẑ − σ1(f_n, c) ω̂ − σ_z dẑ/dt),   l > 0            (22)

(22) with σ_z·dẑ/dt, as in (2): DESIGN §4 erratum 2 (the paper prints σ_z ẑ).
g (18) and σ1 (17) come from :mod:`blocks.contact` at the sample's f_n and c~.

Deviation R3 (the relaxation term r). The paper states that "it always holds
that σ0|z| ≤ g(f_n, c)", hence S ≤ 1 (§3), and its pivoting mode relies on S
saturating at 1 (§3, §5). (21) keeps ẑ fixed when ω̂ = 0, so when f_n (hence g)
falls with the object at rest σ0|ẑ| stays above g and S > 1 (seen in pivoting:
S reached 5 and the observer then returned NaN). As in the plant
(:mod:`blocks.slider`), a deflection beyond the current bound g/σ0 relaxes to it
at ``relax_rate`` r (:func:`blocks.contact.nb_bristle_relax`, one definition for
both); default 1000 1/s (1 ms). Inside the bound, in particular in steady slip,
(21) is unchanged; ``relax_rate = 0`` is the paper's (21). With the default
r h = 0.2 per 0.2 ms RK4 substep (RK4's real limit is 2.785), and the stick
linearisation beyond the bound, s² + (r + l(σ1+σ_z)) s + l(rσ1 + σ0), stays
inside RK4's region at 500 Hz with 10 substeps over the default envelope
(worst hλ ≈ −2.6 at 16 N, c~ = 1.5; the construction-time check includes r).

Discretisation. The paper integrates the observer with RK4 ("it was not possible
to adopt the classical Euler discretization", §4). At a sample of period ``dt``
the block holds y, f_n, c~ (hence g, σ1) and takes ``substeps`` RK4 steps of
``dt/substeps`` (:func:`observer_rk4`, the one definition the identification
code also uses). With dt = 0 the block is the continuous ODE.

Stability of RK4 (|R(hλ)| ≤ 1, R(q) = 1 + q + q²/2 + q³/6 + q⁴/24; real-axis
limit hλ ≈ −2.785):

- stick (ω̂ = 0) linearisation: s² + l(σ1 + σ_z)s + lσ0, fast root
  ≈ −l(σ1 + σ_z) for the defaults (real roots since (σ1+σ_z)² > 4σ0/l);
- slip: ẑ relaxes at σ0|ω̂|/g; the ω̂ error decays at lσ1.

Defaults and why.

- ``l = 1/J = 1/7.4e-4 ≈ 1351 rad/(N·m·s²)``: the observer (22) is (2) with
  1/J → l, so l = 1/J makes it a copy of the plant's dynamics with the inertia of
  the authors' ROS code; it is also about the largest gain RK4 handles at 500 Hz
  with 10 substeps over the whole envelope of the cardboard contact (Table 1):
  at f_n = 16 N, c~ = 1.5, σ1 = 7.4 and hλ = −l(σ1+σ_z)·dt/10 = −2.5. In stick
  the error decays with the slow root ≈ σ0/(σ1+σ_z) (≈ 6.9 1/s with Table 1 at
  5 N; independent of l for large l) after a fast transient at l(σ1+σ_z); in slip
  at lσ1 (≈ 560 1/s with Table 1 at 5 N, only ≈ 2–10 1/s with the Table 2 objects,
  whose β_A is 250× smaller: the observer sees their slip mostly through ẑ).
  Started from ẑ = 0 in the middle of a slide, ω̂ is right only once ẑ has
  climbed to g/σ0 by integrating ω̂ (≈ 0.35 s with Table 1 at 5 N).
- ``substeps = 10`` (RK4 step 0.2 ms at 500 Hz): stable in stick for the above,
  and in slip for σ0|ω̂|/g < 2.785/0.2 ms ≈ 1.4e4 1/s, i.e. |ω̂| < 3.4 rad/s at
  5 N (g = 4.0e-3 N·m, c~ = 0) and < 0.35 rad/s at 0.32 N (the empty can).
- Beyond that (fast slip at small f_n, or fingers open, where g → 0 makes (21)
  arbitrarily stiff) the block *refines* the sample into more RK4 substeps so
  that the ẑ rate σ0|ω̂|/g times the substep stays below 2.5
  (:func:`observer_substeps`, at most ``max_substeps``), and uses
  g ≥ ``g_min`` = 1e-5 N·m (below g(0.2 N) ≈ 7e-5 N·m, the smallest force of the
  paper's range, so inactive in it). The count also covers the spectral radius
  of the Jacobian (:func:`observer_stiffness`): beyond the bristle bound the
  coupling l σ_z (1 + S) grows with S = σ0|ẑ|/g (fingers open under sensor
  noise: S ≈ 12, hλ ≈ −6 and NaN before issue #10), at the start of the sample
  and at its end (a sample whose end state needs more substeps, or is not
  finite, is redone with at least twice as many, up to ``max_substeps``). With the defaults at the
  paper's loads the refinement is inactive and the block is plain fixed-step RK4.
- No contact: a sample whose measured f_n is <= 0 (fingers open, or noise on a
  0.03 N touch) has no friction to observe; the block resets ẑ = ω̂ = 0 there
  (the LuGre bristles are unloaded, the CoR and g undefined), so C_d (35) and
  S (37) read no slip. The continuous form (dt = 0) relaxes both at ``relax_rate``.

A warning (``warnings.warn``, :class:`ObserverStepWarning`) is issued at
construction when the RK4 substep is outside RK4's stability region for the stick
linearisation anywhere on f_n ∈ [0.2 N, ``f_n_max``], |c~| ≤ ``c_tilde_max``;
:func:`check_observer_step` checks any operating point (stick or slip).

Block ``observer`` (default dt 0.002 s, 500 Hz): inputs ``y`` (N·m), ``f_n``
(N), ``c_tilde`` (-); outputs ``z_hat`` (rad), ``omega_hat`` (rad/s), no direct
feedthrough; states ``z_hat``, ``omega_hat``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks._compiled_only import interpreted
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, MODEL_SIDE, PACK_SIZE, contact_from, contact_pack
from slipsim.blocks.paper.contact import (
    BRISTLE_RELAX_RATE,
    PC_SIGMA0,
    PC_SIGMA_Z,
    ContactParams,
    nb_bristle_rate,
    nb_g,
    nb_sigma1,
    pack,
)
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.rates import TACTILE_DT

__all__ = [
    "OBSERVER",
    "observer",
    "observer_deriv",
    "observer_rk4",
    "observer_substeps",
    "observer_stiffness",
    "observer_jacobian",
    "rk4_amplification",
    "check_observer_step",
    "ObserverStepWarning",
    "ObserverStepCheck",
    "RK4_REAL_LIMIT",
]

#: RK4's stability limit on the negative real axis (|R(q)| = 1 at q ≈ −2.7853).
RK4_REAL_LIMIT = 2.785293563405282
_SAFE = 2.5  # refinement keeps the ẑ rate times the substep below this

# p: OBSERVER.layout = [l, substeps, dt, g_min, max_substeps, relax_rate] + pack(contact)
_OFF = 6


class ObserverStepWarning(UserWarning):
    """The observer's RK4 substep is outside RK4's stability region."""


@njit(cache=True, error_model="numpy")
def observer_deriv(zh, wh, y, g, sigma1, sigma0, sigma_z, l, r=BRISTLE_RELAX_RATE):
    """Right-hand side of (21)–(22): returns (dẑ/dt, dω̂/dt).

    (21) with the relaxation of ẑ beyond g/σ0 at rate ``r`` (module docstring, R3).

    Parameters
    ----------
    zh, wh : float
        ẑ (rad), ω̂ (rad/s).
    y : float
        Measured friction torque about the CoR (N·m), (20).
    g, sigma1 : float
        g(f_n, c) (N·m) of (18) and σ1(f_n, c) (N·m·s/rad) of (17).
    sigma0, sigma_z : float
        σ0 (N·m/rad), σ_z (N·m·s/rad).
    l : float
        Observer gain (rad/(N·m·s²)).
    r : float, optional
        Relaxation rate (1/s) of ẑ beyond g/σ0; default ``BRISTLE_RELAX_RATE``
        (1000); 0 is the paper's (21).
    """
    dz = nb_bristle_rate(zh, wh, g, sigma0, r)
    dw = l * (y - sigma0 * zh - sigma1 * wh - sigma_z * dz)
    return dz, dw


@njit(cache=True, error_model="numpy")
def observer_rk4(zh, wh, y, g, sigma1, sigma0, sigma_z, l, h, substeps, r=BRISTLE_RELAX_RATE):
    """Advance (21)–(22) over one sample of length ``h`` (s) by ``substeps`` RK4 steps.

    y, g, σ1 are held over the sample (zero-order hold of the sensor sample).
    Each RK4 step has length ``h / substeps``; ``r`` as :func:`observer_deriv`.
    Returns (ẑ, ω̂) at the end.
    """
    n = int(substeps)
    if n < 1:
        n = 1
    hs = h / n
    for _ in range(n):
        k1z, k1w = observer_deriv(zh, wh, y, g, sigma1, sigma0, sigma_z, l, r)
        k2z, k2w = observer_deriv(zh + 0.5 * hs * k1z, wh + 0.5 * hs * k1w, y, g, sigma1, sigma0, sigma_z, l, r)
        k3z, k3w = observer_deriv(zh + 0.5 * hs * k2z, wh + 0.5 * hs * k2w, y, g, sigma1, sigma0, sigma_z, l, r)
        k4z, k4w = observer_deriv(zh + hs * k3z, wh + hs * k3w, y, g, sigma1, sigma0, sigma_z, l, r)
        zh = zh + hs / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
        wh = wh + hs / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
    return zh, wh


@njit(cache=True, error_model="numpy")
def observer_substeps(wh, g, sigma0, h, substeps, max_substeps, r=0.0):
    """RK4 substeps the block uses for a sample: ``substeps``, refined for fast ẑ.

    n = max(substeps, ceil(h (σ0 |ω̂| / g + r) / 2.5)), at most ``max_substeps``:
    keeps the ẑ relaxation rate σ0|ω̂|/g of (21), plus the bound relaxation r
    (R3; the block passes its ``relax_rate``), times the substep below 2.5
    (inside RK4's real stability interval, 2.785).
    """
    n = int(substeps)
    rate = sigma0 * abs(wh) / g + r
    need = h * rate / _SAFE
    if need > n:
        m = int(math.ceil(need))
        n = m if m < max_substeps else int(max_substeps)
    return n


@njit(cache=True, error_model="numpy")
def observer_stiffness(zh, wh, g, sigma1, sigma0, sigma_z, l, r=BRISTLE_RELAX_RATE):
    """Spectral radius (1/s) of the Jacobian of (21)–(22) at (ẑ, ω̂) (:func:`observer_jacobian`).

    Beyond the bristle bound the coupling l σ_z ∂ẑ'/∂ω̂ = l σ_z (1 − σ0 ẑ sign(ω̂)/g)
    grows with S = σ0|ẑ|/g; a rule on σ0|ω̂|/g + r alone misses it (fingers
    open: g ≈ 1e-5 N·m, noise y ≈ 1e-3 N·m, S ≈ 12 gave hλ ≈ −6 and NaN).
    """
    sgn = 1.0 if wh > 0.0 else (-1.0 if wh < 0.0 else 0.0)
    a = sigma0 * abs(wh) / g
    if abs(zh) > g / sigma0:
        a += r
    b = 1.0 - sigma0 * zh * sgn / g
    a21 = l * (-sigma0 + sigma_z * a)
    a22 = -l * (sigma1 + sigma_z * b)
    tr = -a + a22
    det = -a * a22 - b * a21
    disc = 0.25 * tr * tr - det
    if disc >= 0.0:
        q = math.sqrt(disc)
        return max(abs(0.5 * tr + q), abs(0.5 * tr - q))
    return math.sqrt(det)  # complex pair: |λ|² = det


@njit(cache=True, error_model="numpy")
def _terms(u, p):
    pc = p[_OFF:]
    g = nb_g(u[1], u[2], pc)
    if g < p[3]:
        g = p[3]
    s1 = nb_sigma1(u[1], u[2], pc)
    return g, s1, pc[PC_SIGMA0], pc[PC_SIGMA_Z]


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, y):
    y[0] = x[0]
    y[1] = x[1]


@njit(cache=True, error_model="numpy")
def _step_d(t, x, u, p, out):
    if not u[1] > 0.0:
        # no contact (measured f_n <= 0): no bristle to deflect, no slip to observe
        out[0] = 0.0
        out[1] = 0.0
        return
    g, s1, s0, sz = _terms(u, p)
    h = p[2]
    n = observer_substeps(x[1], g, s0, h, p[1], p[4], p[5])
    nmax = int(p[4])
    n = max(n, min(nmax, int(math.ceil(h * observer_stiffness(x[0], x[1], g, s1, s0, sz, p[0], p[5]) / _SAFE))))
    while True:
        zh, wh = observer_rk4(x[0], x[1], u[0], g, s1, s0, sz, p[0], h, n, p[5])
        # the rate can grow inside the sample (|ω̂| rises): check it at the end too
        need = h * observer_stiffness(zh, wh, g, s1, s0, sz, p[0], p[5]) / _SAFE
        if n >= nmax or (zh == zh and wh == wh and need <= n):
            break
        n = min(nmax, max(2 * n, int(math.ceil(need))))
    out[0] = zh
    out[1] = wh


@njit(cache=True, error_model="numpy")
def _deriv_c(t, x, u, p, out):
    if not u[1] > 0.0:  # no contact: both relax to 0 at relax_rate (the sampled block resets)
        out[0] = -p[5] * x[0]
        out[1] = -p[5] * x[1]
        return
    g, s1, s0, sz = _terms(u, p)
    dz, dw = observer_deriv(x[0], x[1], u[0], g, s1, s0, sz, p[0], p[5])
    out[0] = dz
    out[1] = dw


def rk4_amplification(q):
    """|R(q)| of RK4, R(q) = 1 + q + q²/2 + q³/6 + q⁴/24 (q = hλ, complex allowed)."""
    q = np.asarray(q, dtype=complex)
    return np.abs(1 + q + q**2 / 2 + q**3 / 6 + q**4 / 24)


def observer_jacobian(z_hat, omega_hat, g, sigma1, sigma0, sigma_z, l, r=BRISTLE_RELAX_RATE):
    """Jacobian of (21)–(22) in (ẑ, ω̂) (2×2 ndarray).

    With a = σ0|ω̂|/g (+ r where |ẑ| > g/σ0, the relaxation of R3) and
    b = 1 − σ0 ẑ sign(ω̂)/g (sign(0) = 0, the stick linearisation: a = 0, b = 1)::

        [[−a,               b               ],
         [l(−σ0 + σ_z a),  −l(σ1 + σ_z b)   ]]
    """
    sgn = float(np.sign(omega_hat))
    a = sigma0 * abs(omega_hat) / g
    if abs(z_hat) > g / sigma0:
        a += r
    b = 1.0 - sigma0 * z_hat * sgn / g
    return np.array([[-a, b], [l * (-sigma0 + sigma_z * a), -l * (sigma1 + sigma_z * b)]])


@dataclass(frozen=True)
class ObserverStepCheck:
    """Result of :func:`check_observer_step`."""

    stable: bool  # every |R(h_sub λ)| <= 1
    eigenvalues: np.ndarray  # of the Jacobian (1/s)
    amplification: float  # max |R(h_sub λ)|
    h_sub: float  # RK4 step (s)
    substeps_needed: int  # smallest substep count that is stable at this point
    g: float
    sigma1: float


def check_observer_step(
    dt: float,
    substeps: int = 10,
    *,
    f_n: float,
    c_tilde: float = 0.0,
    z_hat: float = 0.0,
    omega_hat: float = 0.0,
    l: float = 1.0 / 7.4e-4,
    contact: ContactParams | None = None,
    relax_rate: float = BRISTLE_RELAX_RATE,
) -> ObserverStepCheck:
    """Is the observer's RK4 substep stable at this operating point?

    Linearises (21)–(22) at (ẑ, ω̂) with g and σ1 at (f_n, c~) and checks the
    eigenvalues λ against RK4's stability region: |R((dt/substeps) λ)| ≤ 1.
    ``omega_hat = 0`` is the stick linearisation s² + l(σ1+σ_z)s + lσ0; a
    slipping point (|σ0 ẑ| ≈ g, ω̂ ≠ 0) adds the ẑ rate σ0|ω̂|/g; a point beyond
    the bound (|σ0 ẑ| > g) adds ``relax_rate`` (R3).

    Raises
    ------
    ValueError
        dt <= 0, substeps < 1, f_n < 0, l <= 0.
    """
    if not (isinstance(dt, (int, float)) and dt > 0 and math.isfinite(dt)):
        raise ValueError(f"check_observer_step: parameter 'dt' must be > 0, got {dt!r}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"check_observer_step: parameter 'substeps' must be an integer >= 1, got {substeps!r}")
    if not f_n >= 0:
        raise ValueError(f"check_observer_step: parameter 'f_n' must be >= 0, got {f_n!r}")
    if not l > 0:
        raise ValueError(f"check_observer_step: parameter 'l' must be > 0, got {l!r}")
    contact = ContactParams() if contact is None else contact
    pc = pack(contact)
    g = float(nb_g(float(f_n), float(c_tilde), pc))
    s1 = float(nb_sigma1(float(f_n), float(c_tilde), pc))
    A = observer_jacobian(z_hat, omega_hat, g, s1, contact.sigma0, contact.sigma_z, l, relax_rate)
    lam = np.linalg.eigvals(A)
    h = dt / int(substeps)
    amp = float(np.max(rk4_amplification(h * lam)))
    n = int(substeps)
    need = 1
    while float(np.max(rk4_amplification(dt / need * lam))) > 1.0 + 1e-12 and need < 10**7:
        need = max(need + 1, int(need * 1.2))
    # refine downward to the smallest stable count
    while need > 1 and float(np.max(rk4_amplification(dt / (need - 1) * lam))) <= 1.0 + 1e-12:
        need -= 1
    return ObserverStepCheck(amp <= 1.0 + 1e-12, lam, amp, h, need if need >= 1 else n, g, s1)


def _stick_envelope_check(dt, substeps, l, contact, f_n_max, c_tilde_max, r=0.0):
    """Worst stick-linearisation amplification over the force / CoR envelope.

    With ẑ beyond its bound (relaxation r, R3) the stick polynomial is
    s² + (r + l(σ1+σ_z)) s + l(rσ1 + σ0); r = 0 is the paper's.
    """
    pc = pack(contact)
    h = dt / substeps
    worst = (0.0, 0.0, 0.0, None)
    sigma1 = interpreted(nb_sigma1)  # 175 calls at build time: not worth a compile (see interpreted)
    for fn in np.geomspace(0.2, max(f_n_max, 0.2), 25):
        for ct in np.linspace(0.0, c_tilde_max, 7):
            s1 = float(sigma1(float(fn), float(ct), pc))
            lam = np.roots([1.0, r + l * (s1 + contact.sigma_z), l * (r * s1 + contact.sigma0)])
            amp = float(np.max(rk4_amplification(h * lam)))
            if amp > worst[0]:
                worst = (amp, fn, ct, lam)
    return worst


def observer(*, name=None, dt=None, **given):
    """Sliding-velocity observer (21)–(22), RK4 at its rate (block type ``observer``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Sample time (s); None = 0.002 (500 Hz); 0 = continuous ODE.
    l : float
        Observer gain (rad/(N·m·s²)), > 0; default 1/7.4e-4 (see module docstring).
    substeps : int
        RK4 steps per sample, >= 1; default 10.
    max_substeps : int
        Cap of the adaptive refinement for fast slip at small g, default 1000.
    g_min : float
        Floor of g used by the observer (N·m), > 0; default 1e-5.
    relax_rate : float
        Relaxation rate r (1/s) of ẑ beyond g/σ0, >= 0; default 1000 (1 ms), as the
        plant's; 0 is the paper's (21) (module docstring, R3).
    f_n_max, c_tilde_max : float
        Envelope of the construction-time stick stability check (N, -); default
        16 N (exp. 3) and 1.5.
    z0, omega0 : float
        Initial ẑ (rad) and ω̂ (rad/s), default 0.
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters, default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``y``, ``f_n``, ``c_tilde``; outputs ``z_hat``, ``omega_hat``;
        states ``z_hat``, ``omega_hat``.

    Warns
    -----
    ObserverStepWarning
        When ``dt/substeps`` is outside RK4's stability region for the stick
        linearisation somewhere on the envelope.
    """
    v = params(OBSERVER, given)
    dt = check_dt(OBSERVER.default_dt if dt is None else dt, OBSERVER)
    if v["max_substeps"] < v["substeps"]:
        raise param_error(OBSERVER, "max_substeps", f"= {v['max_substeps']} must be >= substeps = {v['substeps']}")
    contact = contact_from(v, given)
    pc = contact_pack(v, given)
    p = OBSERVER.pack(l=v["l"], substeps=float(v["substeps"]), dt=float(dt or 0.0), g_min=v["g_min"],
                      max_substeps=float(v["max_substeps"]), relax_rate=v["relax_rate"], contact=pc)
    if dt:
        amp, fn, ct, lam = _stick_envelope_check(float(dt), v["substeps"], v["l"], contact,
                                                 v["f_n_max"], v["c_tilde_max"], v["relax_rate"])
        if amp > 1.0 + 1e-12:
            fast = float(np.max(np.abs(lam)))
            need = int(math.ceil(float(dt) * fast / RK4_REAL_LIMIT))
            warnings.warn(
                f"observer: RK4 step dt/substeps = {float(dt) / v['substeps']:.3g} s is outside RK4's "
                f"stability region for the stick linearisation at f_n = {fn:.3g} N, c~ = {ct:.3g} "
                f"(fastest root {fast:.4g} 1/s, |R| = {amp:.3g}); use substeps >= {need} or a smaller 'l'",
                ObserverStepWarning,
                stacklevel=2,
            )
        return build_block(OBSERVER, name=name, dt=dt, p=p, x0=[v["z0"], v["omega0"]], output=_output,
                           step=_step_d, feedthrough=None, param_values=v, given=given)
    return build_block(OBSERVER, name=name, dt=0.0, p=p, x0=[v["z0"], v["omega0"]], output=_output,
                       step=_deriv_c, feedthrough=None, param_values=v, given=given)


OBSERVER = declare(
    "observer",
    factory=observer,
    summary="sliding-velocity observer (21)-(22) with sigma_z dz/dt and the bristle bound, RK4 at 500 Hz",
    inputs=(
        Signal("y", "N*m", "measured friction torque about the CoR (20)"),
        Signal("f_n", "N", "measured normal force"),
        Signal("c_tilde", "1", "estimated normalised CoR"),
    ),
    outputs=(
        Signal("z_hat", "rad", "estimated bristle deflection"),
        Signal("omega_hat", "rad/s", "estimated sliding velocity about the CoR"),
    ),
    states=(
        Signal("z_hat", "rad", "estimated bristle deflection", init="z0"),
        Signal("omega_hat", "rad/s", "estimated sliding velocity", init="omega0"),
    ),
    params=(
        Param("l", 1.0 / 7.4e-4, "rad/(N*m*s^2)", "observer gain (default 1/J of the authors' code)",
              low=0.0, low_open=True),
        Param("substeps", 10, "1", "RK4 steps per sample", low=1, high=100000, kind="int"),
        Param("max_substeps", 1000, "1", "cap of the adaptive RK4 refinement for fast slip", low=1,
              high=10**7, kind="int"),
        Param("g_min", 1e-5, "N*m", "floor of g in the observer (fingers open)", low=0.0, low_open=True),
        Param("relax_rate", BRISTLE_RELAX_RATE, "1/s",
              "relaxation rate of z_hat beyond g/sigma0 (0: the paper's (21))", low=0.0),
        Param("f_n_max", 16.0, "N", "largest grasp force of the construction-time RK4 check", low=0.2),
        Param("c_tilde_max", 1.5, "1", "largest |c~| of the construction-time RK4 check", low=0.0),
        Param("z0", 0.0, "rad", "initial z_hat"),
        Param("omega0", 0.0, "rad/s", "initial omega_hat"),
    ) + CONTACT_PARAMS,
    layout=("l", "substeps", "dt", "g_min", "max_substeps", "relax_rate", ("contact", PACK_SIZE)),
    default_dt=TACTILE_DT,
    feedthrough=(),
    consistent=MODEL_SIDE,  # one contact model per diagram (diagrams check it)
    roles={roles.CONTACT: True},
)
