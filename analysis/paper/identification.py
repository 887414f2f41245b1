"""Identification of the observer's contact parameters from sliding campaigns, (32)-(33).

The paper (§4) fits the parameters P = (μ, β_A, σ0, σ_z, δ, γ) (its list prints
"σ1" where Table 1 has σ0) by minimising the mean squared error between the
sliding velocity estimated by the RK4-discretised observer (21)-(22) and the
ground truth, over all samples of all manoeuvres::

    min_P  (1/N) Σ_k (ω̂_k − ω_k)²                                     (32)
    s.t.   [ẑ_k, ω̂_k] = f_d(ẑ_{k-1}, ω̂_{k-1}, y_{k-1}; P)            (33)

with SQP under bounds (0 < γ < 1/3 and physical ones).

How the cost is computed. Each manoeuvre is replayed through the very blocks of
the control scheme (Figure 6), sample by sample, with their own numba kernels:
the CoR estimator (``blocks.cor_estimator``: c~ by (13)-(15) and
y = τ − c f_t (20), recomputed with the *candidate* parameters since μ, δ, γ
enter the LS normalisation) feeds the observer (``blocks.observer``: RK4 with its
substeps and refinement, the block's ``step`` kernel). Both are reset at the start
of every manoeuvre, as on the bench. Manoeuvres run in parallel (numba ``prange``);
the estimator's outputs are kept while only β_A, σ0, σ_z change. The observer gain
``l``, ``substeps`` and ``relax_rate`` are options of the fit (default: the observer
block's), not identified.

The gain l and the minimum of (32). The observer lags the plant by about
ω̇/(l σ1) while sliding (its error decays at l σ1), so at the block's l = 1/J the
minimum of (32) is not at the plant's parameters: the fit trades σ0, σ_z, β_A
against the lag and ends with a cost below the truth's. A larger l moves the
minimum onto the truth (l = 3e4 with a Table-2-like contact), at a price: beyond
the bristle bound (S = σ0|ẑ|/g > 1, when g drops with noise on f_n or c~) the
σ_z dẑ/dt term of (22) feeds ω̂ back at l (σ_z (S − 1) − σ1), which the bound's
relaxation (rate r) must outrun, so r must grow with l (r = l), and RK4 then
needs ≈ h r / 2.5 substeps (the block's refinement). Contacts with σ_z ≫ σ1 (Table
1's σ_z = 2) diverge at any l much above 1/J. Sensor noise biases the minimum too
(errors in the inputs of a nonlinear map): :func:`prefilter` low-passes f_t, τ,
f_n and ω alike, forward and backward (no lag), before the fit.

Criteria. :class:`ObserverCost` is (32) itself; the default of ``slipsim identify``
is :class:`slipsim.analysis.paper.friction_cost.FrictionCost`, the same contact
model run forwards from the measured ω and compared in torque with y (20): no
observer lag, the sensor noise an additive output error, σ0 seen through the whole
presliding torque (that module's docstring says why). Both expose ``residual(p)``
(what :func:`identify` makes small), ``objective(r)`` (the loss: squares or Huber,
``cost.loss``/``cost.f_scale``), ``omega_hat(p)`` and ``on(campaign)`` (the same
criterion on a subset, :func:`identify_in_stages`).

Optimisation. The free parameters are optimised in log coordinates
x_i = ln(P_i / P_i,0) (P_0 = initial guess): relative changes, so β_A ≈ 5e9 and
γ ≈ 0.25 have comparable steps; bounds are mapped the same way (physical bounds
intersected with a factor around the guess). The residual Jacobian
∂(ω̂ − ω)/∂x is taken by forward differences (step 1e-3, one cost evaluation per
free parameter); it gives the gradient 2Jᵀr/N and, since (32) is a mean of
squares, the Gauss–Newton Hessian 2JᵀJ/N. The default SQP is
``scipy.optimize.minimize(method="trust-constr")`` with that Hessian (an SQP
trust-region method, interior point for the bounds); ``method="SLSQP"`` uses the
same gradient with SLSQP's quasi-Newton Hessian, which zig-zags along the ridge
β_A δ⁴ (σ1 of (17)) and needs several times more evaluations.

Identifiability. :func:`profile_scan` evaluates the cost along each parameter
around the optimum (default ±30 %, the others fixed): a flat profile means the
data do not determine that parameter. :func:`gauss_newton_summary` gives the
Gauss–Newton curvature in log coordinates (J^T J of the ω̂ residuals), its
eigen-directions and the implied relative standard errors (optimistic: residuals
of an observer are correlated in time).
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numba import njit, prange

from slipsim.blocks.paper.contact import PACK_SIZE, contact_params, pack
from slipsim.blocks.paper.cor_estimator import cor_estimator
from slipsim.blocks.paper.observer import ObserverStepWarning, observer

from slipsim.analysis.paper.campaign_io import PARAM_NAMES, Campaign


__all__ = [
    "PARAM_NAMES",
    "UNITS",
    "TABLE1",
    "PHYSICAL_BOUNDS",
    "ObserverCost",
    "IdentificationResult",
    "identify",
    "identify_in_stages",
    "twist_manoeuvres",
    "refit_sigma_z_on_twists",
    "METHODS",
    "initial_guess",
    "offset_guess",
    "refine_guess",
    "profile_scan",
    "gauss_newton_summary",
    "check_conventions",
    "prefilter",
    "lowpass_manoeuvres",
]

#: SI units of the identified parameters.
UNITS = {
    "mu": "1",
    "beta_a": "N*s/m^3",
    "sigma0": "N*m/rad",
    "sigma_z": "N*m*s/rad",
    "delta": "m/N^gamma",
    "gamma": "1",
}

#: Table 1 of the paper (cardboard slider).
TABLE1 = {"mu": 0.47, "beta_a": 4.9e9, "sigma0": 16.66, "sigma_z": 2.0, "delta": 0.0018, "gamma": 0.254}

#: Physical bounds (inclusive, strictly inside the blocks' admissible ranges):
#: 0 < γ < 1/3 (paper §4, [24]); μ of soft pads 0.05..3; a contact radius δ f_n^γ of
#: 10 µm .. 5 cm at 1 N; stiffness, damping and viscous coefficients over many decades.
PHYSICAL_BOUNDS = {
    "mu": (0.05, 3.0),
    "beta_a": (1e3, 1e14),
    "sigma0": (1e-3, 1e5),
    "sigma_z": (1e-6, 1e3),
    "delta": (1e-5, 0.05),
    "gamma": (1e-3, 1.0 / 3.0 - 1e-3),
}

_COR = cor_estimator().kernel
_COR_OUT = _COR.output
_COR_STEP = _COR.step


def _obs_kernel():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObserverStepWarning)
        return observer().kernel


_OBS = _obs_kernel()
_OBS_OUT = _OBS.output
_OBS_STEP = _OBS.step


@njit(parallel=True, cache=True)
def _replay_cor(f_t, tau, f_n, starts, p_cor, out_ct, out_y):
    """The CoR estimator kernel over every manoeuvre (reset per manoeuvre): c~_k and y_k (20).

    Its outputs depend on the contact parameters only through μ, δ, γ (the LS
    normalisation of (13)-(15) and ρ of (20)), so :class:`ObserverCost` keeps them
    while only β_A, σ0, σ_z change (a Jacobian column, a profile).
    """
    m = starts.size - 1
    for j in prange(m):
        xc = np.zeros(1)
        xc_n = np.zeros(1)
        u = np.zeros(3)
        yc = np.zeros(3)
        for k in range(starts[j], starts[j + 1]):
            u[0] = f_t[k]
            u[1] = tau[k]
            u[2] = f_n[k]
            _COR_OUT(0.0, xc, u, p_cor, yc)
            out_ct[k] = yc[0]
            out_y[k] = yc[2]
            _COR_STEP(0.0, xc, u, p_cor, xc_n)
            xc[0] = xc_n[0]


@njit(parallel=True, cache=True)
def _replay_obs(y, f_n, c_tilde, starts, p_obs, out_wh):
    """The observer kernel over every manoeuvre (reset per manoeuvre), fed by the CoR estimator's
    (y, c~) and f_n: ω̂_k, the output at sample k from the inputs up to k-1, as (33).
    Discrete-block semantics of ``blocks.core``: outputs at the hit, then the state update."""
    m = starts.size - 1
    for j in prange(m):
        xo = np.zeros(2)
        xo_n = np.zeros(2)
        uo = np.zeros(3)
        yo = np.zeros(2)
        for k in range(starts[j], starts[j + 1]):
            uo[0] = y[k]
            uo[1] = f_n[k]
            uo[2] = c_tilde[k]
            _OBS_OUT(0.0, xo, uo, p_obs, yo)
            out_wh[k] = yo[1]
            _OBS_STEP(0.0, xo, uo, p_obs, xo_n)
            xo[0] = xo_n[0]
            xo[1] = xo_n[1]


def _mse(w: np.ndarray, omega: np.ndarray) -> float:
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging candidate: penalised below
        e = w - omega
        v = float(np.mean(e * e))
    return min(v, 1e6) if math.isfinite(v) else 1e6


def _sample_period(c: Campaign) -> float:
    """The campaign's (uniform) sample period; the observer block runs at a fixed rate."""
    inner = np.ones(c.n_samples - 1, dtype=bool)
    inner[c.starts[1:-1] - 1] = False
    dts = np.diff(c.t)[inner]
    if dts.size == 0:
        raise ValueError(f"{c.source}: every manoeuvre has a single sample; nothing to identify")
    h = float(np.median(dts))
    if np.max(np.abs(dts - h)) > 0.05 * h:
        raise ValueError(
            f"{c.source}: the sample period varies from {dts.min():g} to {dts.max():g} s; the observer "
            f"runs at a fixed rate, resample the data to a uniform period (within 5 %)"
        )
    return h


def _check_params(params: dict[str, float], where: str = "parameters") -> dict[str, float]:
    out = {}
    for k in PARAM_NAMES:
        if k not in params:
            raise ValueError(f"{where}: missing parameter '{k}'")
        v = params[k]
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ValueError(f"{where}: parameter '{k}' must be a finite number, got {v!r}")
        lo, hi = PHYSICAL_BOUNDS[k]
        if not lo <= float(v) <= hi:
            raise ValueError(f"{where}: parameter '{k}' = {v!r} is outside its bounds [{lo:g}, {hi:g}] {UNITS[k]}")
        out[k] = float(v)
    unknown = [k for k in params if k not in PARAM_NAMES]
    if unknown:
        raise ValueError(f"{where}: unknown parameter(s) {', '.join(unknown)} (known: {', '.join(PARAM_NAMES)})")
    return out


class ObserverCost:
    """The cost (32) of a campaign as a function of the contact parameters.

    Parameters
    ----------
    campaign : Campaign
        Uniformly sampled data (the observer block runs at a fixed rate).
    l : float, optional
        Observer gain (rad/(N·m·s²)); default the observer block's (1/J = 1/7.4e-4).
    substeps : int, optional
        Observer RK4 substeps per sample; default the block's (10).
    c_tilde_max : float, optional
        CoR saturation of the estimator; default the CoR estimator block's (1.5).
    zeta : float, optional
        Pressure factor ζ (not identified); default Table 1's 0.6354.
    relax_rate : float, optional
        Observer's bristle-bound relaxation rate r (1/s); default the block's (1000).
        With a large l use r ≈ l (module docstring).
    tau_deadband : float, optional
        CoR estimator's torque dead band (N·m); default the block's (0, the paper's).

    Attributes
    ----------
    n_evals : int
        Cost evaluations so far; ``eval_seconds`` their total wall time.
    """

    def __init__(self, campaign: Campaign, *, l: float | None = None, substeps: int | None = None,
                 c_tilde_max: float | None = None, zeta: float | None = None,
                 relax_rate: float | None = None, tau_deadband: float | None = None) -> None:
        self.campaign = campaign
        self.dt = _sample_period(campaign)
        self._options = {"l": l, "substeps": substeps, "c_tilde_max": c_tilde_max, "zeta": zeta,
                         "relax_rate": relax_rate, "tau_deadband": tau_deadband}
        okw: dict[str, Any] = {}
        if l is not None:
            okw["l"] = l
        if substeps is not None:
            okw["substeps"] = substeps
        if relax_rate is not None:
            okw["relax_rate"] = relax_rate
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ObserverStepWarning)
            obs = observer(dt=self.dt, **okw)
        ckw: dict[str, Any] = {} if c_tilde_max is None else {"c_tilde_max": c_tilde_max}
        if tau_deadband is not None:
            ckw["tau_deadband"] = tau_deadband
        cor = cor_estimator(dt=self.dt, **ckw)
        self.l = float(obs.param_values["l"])
        self.substeps = int(obs.param_values["substeps"])
        self.relax_rate = float(obs.param_values["relax_rate"])
        self.c_tilde_max = float(cor.param_values["c_tilde_max"])
        self.zeta = float(contact_params().zeta if zeta is None else zeta)
        # the blocks' parameter vectors end with pack(contact) (blocks.contact.pack)
        self._p_obs = obs.kernel.p.copy()
        self._p_cor = cor.kernel.p.copy()
        self._f_t = np.ascontiguousarray(campaign.f_t, dtype=np.float64)
        self._tau = np.ascontiguousarray(campaign.tau, dtype=np.float64)
        self._f_n = np.ascontiguousarray(campaign.f_n, dtype=np.float64)
        self._omega = np.ascontiguousarray(campaign.omega, dtype=np.float64)
        self._starts = np.ascontiguousarray(campaign.starts, dtype=np.int64)
        self.n_evals = 0
        self.eval_seconds = 0.0
        self._cor_key: tuple | None = None  # (μ, δ, γ) of the cached CoR estimator outputs
        self._cor_out: tuple[np.ndarray, np.ndarray] | None = None

    def _set(self, params: dict[str, float]) -> None:
        pc = pack(contact_params(zeta=self.zeta, **{k: float(params[k]) for k in PARAM_NAMES}))
        self._p_obs[self._p_obs.size - PACK_SIZE:] = pc
        self._p_cor[self._p_cor.size - PACK_SIZE:] = pc

    #: What :meth:`residual` compares (``identify`` reports it) and its unit.
    criterion = "observer"
    unit = "rad/s"
    _pack_size = PACK_SIZE

    def on(self, campaign: Campaign) -> "ObserverCost":
        """The same criterion, with the same options, on another campaign (e.g. a subset)."""
        return type(self)(campaign, **self._options)

    def _cor_outputs(self, params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(c~, y) of the CoR estimator at ``params`` (cached while μ, δ, γ stay); call after :meth:`_set`."""
        key = (float(params["mu"]), float(params["delta"]), float(params["gamma"]))
        if self._cor_key != key:
            ct = np.empty(self._omega.size)
            yy = np.empty(self._omega.size)
            _replay_cor(self._f_t, self._tau, self._f_n, self._starts, self._p_cor, ct, yy)
            self._cor_key, self._cor_out = key, (ct, yy)
        return self._cor_out

    def simulate(self, params: dict[str, float], with_y: bool = False):
        """(ω̂, c~) at every sample for the parameters ``params`` (dict of :data:`PARAM_NAMES`);
        with ``with_y`` also y = τ − c f_t (20) (N·m)."""
        self._set(params)
        t0 = time.perf_counter()
        ct, yy = self._cor_outputs(params)
        wh = np.empty(self._omega.size)
        _replay_obs(yy, self._f_n, ct, self._starts, self._p_obs, wh)
        self.eval_seconds += time.perf_counter() - t0
        self.n_evals += 1
        return (wh, ct.copy(), yy.copy()) if with_y else (wh, ct.copy())

    def omega_hat(self, params: dict[str, float]) -> np.ndarray:
        """ω̂ (rad/s) at every sample."""
        return self.simulate(params)[0]

    #: Loss on the residuals ("linear": squares; "huber": squares up to ``f_scale``, then linear).
    loss = "linear"
    f_scale: float | None = None

    def residual(self, params: dict[str, float]) -> np.ndarray:
        """What the fit makes small, per sample: here ω̂ − ω (rad/s), (32)."""
        return self.omega_hat(params) - self._omega

    def objective(self, r: np.ndarray) -> float:
        """Mean loss of residuals ``r`` (unit²): the mean square, or Huber's f²·mean ρ(r²/f²)
        (scipy's least_squares' ``huber``); a large finite value if the model diverged."""
        if self.loss != "huber":
            return _mse(r, 0.0)
        f = float(self.f_scale)
        with np.errstate(over="ignore", invalid="ignore"):
            z = (r / f) ** 2
            v = float(f * f * np.mean(np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0)))
        return min(v, 1e6) if math.isfinite(v) else 1e6

    def loss_weights(self, r: np.ndarray) -> np.ndarray:
        """ρ' of the loss at residuals ``r``: the gradient of :meth:`objective` is 2 Jᵀ(ρ' r)/N."""
        if self.loss != "huber":
            return np.ones_like(r)
        a = np.abs(r) / float(self.f_scale)
        return np.where(a <= 1.0, 1.0, 1.0 / np.maximum(a, 1e-300))

    def __call__(self, params: dict[str, float]) -> float:
        """:meth:`objective` of :meth:`residual` (here (32), (rad/s)²)."""
        return self.objective(self.residual(params))

    def rmse(self, params: dict[str, float]) -> float:
        """√ of the cost (here √(32), rad/s)."""
        return math.sqrt(self(params))

    def omega_rmse(self, params: dict[str, float]) -> float:
        """√(32) (rad/s): the observer's ω̂ against ω, whatever the criterion."""
        return math.sqrt(_mse(self.omega_hat(params), self._omega))


# ---------------------------------------------------------------------------
# Initial guess: analysis/paper/initial_guess.py (names kept here for callers)
# ---------------------------------------------------------------------------

_GUESS_NAMES = ("initial_guess", "refine_guess", "offset_guess", "multistart_guess")


def __getattr__(name: str):
    # lazily: initial_guess imports this module
    if name in _GUESS_NAMES:
        from slipsim.analysis.paper import initial_guess as _guess

        return getattr(_guess, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------------
# SQP
# ---------------------------------------------------------------------------


@dataclass
class IdentificationResult:
    """Outcome of :func:`identify`."""

    params: dict[str, float]
    guess: dict[str, float]
    cost: float  # (rad/s)^2
    rmse: float  # rad/s
    cost_guess: float
    n_evals: int
    n_iterations: int
    seconds: float
    eval_seconds: float
    success: bool
    message: str
    free: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    history: list[dict[str, float]] = field(default_factory=list)
    grad_norm: float = float("nan")  # max |∂c/∂ ln P| / c at the end over ±1 % (least_squares)
    newton_step: float = float("nan")  # max |slope/curvature| along a parameter, ln P (least_squares)
    status: int = 0  # least_squares' status (1: gradient, 2: cost change, 3: step, 0: limit)
    stages: list[dict[str, Any]] = field(default_factory=list)  # identify_in_stages

    @property
    def at_bound(self) -> list[str]:
        """Free parameters that ended within 1 % of a bound (the data did not hold them)."""
        out = []
        for k in self.free:
            lo, hi = self.bounds[k]
            v = self.params[k]
            if v <= lo * 1.01 or v >= hi / 1.01:
                out.append(k)
        return out


def identify(
    cost: ObserverCost,
    guess: dict[str, float],
    *,
    free: tuple[str, ...] = PARAM_NAMES,
    bounds: dict[str, tuple[float, float]] | None = None,
    bound_factor: float = 10.0,
    method: str = "least_squares",
    maxiter: int = 100,
    ftol: float | None = None,
    gtol: float = 1e-6,
    xtol: float = 1e-4,
    fd_step: float = 1e-3,
    progress: Callable[[str], None] | None = None,
    max_nfev: int | None = None,
) -> IdentificationResult:
    """Minimise (32) from ``guess`` under bounds.

    Parameters
    ----------
    cost : ObserverCost
    guess : dict
        Initial parameters (all of :data:`PARAM_NAMES`); the fixed ones stay there.
    free : tuple of str
        Parameters to identify (default all six).
    bounds : dict, optional
        Per-parameter (low, high); default :data:`PHYSICAL_BOUNDS` intersected
        with [guess / bound_factor, guess · bound_factor] (a guess from one
        manoeuvre is within a factor of a few; the paper bounds the space "to
        facilitate convergence").
    method : str
        ``"least_squares"`` (default): (32) is a mean of squares, so
        ``scipy.optimize.least_squares`` (trust-region reflective, bounds,
        ``x_scale="jac"``) on the residuals (ω̂ − ω)/√N, Jacobian by forward
        differences; it stops on the scaled gradient norm (``gtol``) or on the
        relative cost change (``ftol``), and the result states the gradient norm.
        ``"trust-constr"`` (SQP trust region with the Gauss–Newton Hessian 2JᵀJ/N)
        and ``"SLSQP"`` (SQP with a quasi-Newton Hessian; zig-zags on the β_A–δ
        ridge) are the paper's SQP, kept for comparison.
    maxiter : int
        Iteration limit (least_squares: Jacobian evaluations).
    ftol : float, optional
        Tolerance on the relative cost change; default 1e-6 (least_squares) or 1e-10 (SLSQP).
    gtol : float
        Tolerance on the gradient norm (least_squares: its scaled first-order
        optimality relative to the cost; trust-constr: the Lagrangian gradient).
    xtol : float
        Tolerance on the step (log coordinates); least_squares uses a tenth of it
        (1e-5: a 0.001 % change), the stop of a trust region that shrinks on a
        cost too rough for its Jacobian.
    fd_step : float
        Forward-difference step in log coordinates (residual Jacobian: one cost
        evaluation per free parameter).
    progress : callable, optional
        Called with one line per iteration (iteration, cost, RMSE, evaluations,
        elapsed, gradient norm); e.g. ``lambda s: print(s, file=sys.stderr)``.
    max_nfev : int, optional
        least_squares: residual evaluations at most (default 4 ``maxiter``; the
        Jacobian's are not counted).

    The loss on the residuals is the cost's (``cost.loss``, ``cost.f_scale``;
    least_squares only: the SQP methods minimise the mean square).
    """
    guess = _check_params(guess, "guess")
    free = tuple(free)
    bad = [k for k in free if k not in PARAM_NAMES]
    if bad or not free:
        raise ValueError(f"identify: parameter 'free' must name some of {PARAM_NAMES}, got {free}")
    if method not in METHODS:
        raise ValueError(f"identify: parameter 'method' must be one of {', '.join(METHODS)}, got {method!r}")
    bnd = _fit_bounds(guess, bounds, bound_factor)
    if ftol is None:
        ftol = 1e-6 if method == "least_squares" else 1e-10
    if method == "least_squares":
        return _identify_lsq(cost, guess, free, bnd, maxiter=maxiter, ftol=ftol, gtol=gtol, xtol=xtol,
                             fd_step=fd_step, progress=progress, max_nfev=max_nfev)
    return _identify_sqp(cost, guess, free, bnd, method=method, maxiter=maxiter, ftol=ftol, gtol=gtol, xtol=xtol,
                         fd_step=fd_step, progress=progress)


def _fit_bounds(guess: dict[str, float], bounds: dict | None, bound_factor: float) -> dict[str, tuple[float, float]]:
    """Per parameter (low, high): the given ``bounds``, else the physical ones within ``bound_factor`` of the guess."""
    if not bound_factor > 1.0:
        raise ValueError(f"identify: parameter 'bound_factor' must be > 1, got {bound_factor!r}")
    bnd = {}
    for k in PARAM_NAMES:
        lo, hi = PHYSICAL_BOUNDS[k]
        lo, hi = max(lo, guess[k] / bound_factor), min(hi, guess[k] * bound_factor)
        if bounds and k in bounds:
            lo, hi = float(bounds[k][0]), float(bounds[k][1])
            if not (0 < lo <= guess[k] <= hi):
                raise ValueError(f"identify: bounds of '{k}' [{lo:g}, {hi:g}] must be > 0 and contain the guess {guess[k]:g}")
        bnd[k] = (lo, hi)
    return bnd


def identify_in_stages(cost: ObserverCost, guess: dict[str, float], *, stage_manoeuvres: int = 300,
                       polish_iterations: int = 6, progress: Callable[[str], None] | None = None,
                       **kw: Any) -> IdentificationResult:
    """:func:`identify` on an evenly spread subset of ``stage_manoeuvres`` manoeuvres, then on all of them.

    The first stage walks from the guess to the optimum at a fraction of the cost of
    an evaluation; the second, from there, polishes on the whole campaign (at most
    ``polish_iterations`` Jacobians) and decides convergence. A campaign of at most
    twice ``stage_manoeuvres`` is fitted in one stage. Evaluations, times and
    history add up over the stages (``stages`` lists each stage's summary).
    """
    m = cost.campaign.n_manoeuvres
    if isinstance(stage_manoeuvres, bool) or not isinstance(stage_manoeuvres, (int, np.integer)) or stage_manoeuvres < 10:
        raise ValueError(f"identify_in_stages: parameter 'stage_manoeuvres' must be an integer >= 10, got {stage_manoeuvres!r}")
    if isinstance(polish_iterations, bool) or not isinstance(polish_iterations, (int, np.integer)) or polish_iterations < 1:
        raise ValueError(f"identify_in_stages: parameter 'polish_iterations' must be an integer >= 1, got {polish_iterations!r}")
    if m <= 2 * stage_manoeuvres:
        res = identify(cost, guess, progress=progress, **kw)
        res.stages = [{"manoeuvres": m, "message": res.message, "evals": res.n_evals, "seconds": res.seconds}]
        return res
    idx = np.unique(np.linspace(0, m - 1, int(stage_manoeuvres)).round().astype(np.int64))
    sub = cost.on(cost.campaign.subset(idx))
    if progress:
        progress(f"stage 1: {idx.size} of {m} manoeuvres (evenly spread)")
    r1 = identify(sub, guess, progress=progress, **kw)
    if progress:
        progress(f"stage 1: {r1.message}; stage 2: all {m} manoeuvres from there")
    # the polish stops on the gradient (or its iterations), not on a small cost change: it starts near the optimum
    kw2 = dict(kw, maxiter=min(int(kw.get("maxiter", 100)), int(polish_iterations)), ftol=1e-9, max_nfev=int(polish_iterations))
    kw2["bounds"] = {k: (min(lo, r1.params[k]), max(hi, r1.params[k])) for k, (lo, hi) in r1.bounds.items()}
    r2 = identify(cost, r1.params, progress=progress, **kw2)
    r2.stages = [{"manoeuvres": int(idx.size), "message": r1.message, "evals": r1.n_evals, "seconds": r1.seconds},
                 {"manoeuvres": m, "message": r2.message, "evals": r2.n_evals, "seconds": r2.seconds}]
    r2.guess, r2.cost_guess = r1.guess, cost(r1.guess)
    r2.n_evals += r1.n_evals
    r2.n_iterations += r1.n_iterations
    r2.seconds += r1.seconds
    r2.eval_seconds += r1.eval_seconds
    r2.history = r1.history + r2.history
    return r2


def twist_manoeuvres(cost: ObserverCost, params: dict[str, float], *, c_tilde_twist: float = 0.05) -> np.ndarray:
    """Indices of the pure twists: manoeuvres whose CoR estimator's median |c~| while sliding
    (|ω| above 20 % of the manoeuvre's peak) is below ``c_tilde_twist``."""
    c = cost.campaign
    cost._set(params)
    ct, _ = cost._cor_outputs(params)
    out = []
    for j in range(c.n_manoeuvres):
        s = slice(c.starts[j], c.starts[j + 1])
        w = np.abs(c.omega[s])
        sl = w > 0.2 * w.max() if w.size and w.max() > 0 else np.zeros(w.size, dtype=bool)
        if sl.sum() >= 5 and float(np.median(np.abs(ct[s][sl]))) < c_tilde_twist:
            out.append(j)
    return np.array(out, dtype=np.int64)


def refit_sigma_z_on_twists(cost: ObserverCost, params: dict[str, float], *, min_manoeuvres: int = 10,
                            maxiter: int = 20, jointly: tuple[str, ...] = (),
                            progress: Callable[[str], None] | None = None) -> dict[str, Any] | None:
    """σ_z fitted on the pure twists (:func:`twist_manoeuvres`), the other parameters at ``params``
    except those named in ``jointly``, which are refitted with it there (within a factor 2).

    Why: σ_z multiplies ż = ω − σ0|ω|z/g − r(|z| − g/σ0)⁺, which while sliding is the small
    difference of large terms, so an error ε of g (18) gives σ_z ż ≈ σ_z (σ0|ω|/g + r) ε g/σ0;
    sensor noise on the CoR c~ (through g) is such an error, and the fit shrinks σ_z to damp it
    (−9…−38 % on all manoeuvres). On a twist c~ = 0, where ∂g/∂c~ = 0: the noise of c~ does
    not reach g, and σ_z comes out within 1–2 % with the other parameters at the truth. At
    the fitted others σ_z follows their error of g with a relative gain of 10–25; on a twist
    g = τ_max = μ ζ δ f_n^(1+γ) (4), so ``jointly`` = ("delta",) lets the twists set the
    product μ δ (and σ1 through ρ = δ f_n^γ) that σ_z is read against. Only σ_z is meant to
    be taken over (the jointly refitted values are returned for inspection: the twists see
    μ δ, not μ and δ apart). Returns None when fewer than ``min_manoeuvres`` twists are found,
    else ``{"sigma_z", "manoeuvres", "before", "fisher_se", "message", "jointly"}``
    (``jointly``: name -> refitted value).
    """
    jointly = tuple(jointly)
    bad = [k for k in jointly if k not in PARAM_NAMES or k == "sigma_z"]
    if bad:
        raise ValueError(f"refit_sigma_z_on_twists: parameter 'jointly' must name some of "
                         f"{', '.join(k for k in PARAM_NAMES if k != 'sigma_z')}, got {', '.join(map(str, bad))}")
    idx = twist_manoeuvres(cost, params)
    if idx.size < min_manoeuvres:
        if progress:
            progress(f"sigma_z on the pure twists: only {idx.size} twists (|c~| < 0.05 while sliding; need "
                     f"{min_manoeuvres}); sigma_z stays from all manoeuvres")
        return None
    sub = cost.on(cost.campaign.subset(idx))
    # σ_z of all manoeuvres can sit decades low (a flat, biased direction there; a guess at the edge of its
    # grid): start the twists' fit from the best of a log grid over ±2 decades, bounds ±3 decades around it
    lo, hi = PHYSICAL_BOUNDS["sigma_z"]
    grid = np.unique(np.clip(params["sigma_z"] * np.logspace(-2.0, 2.0, 9), lo, hi))
    start = dict(params, sigma_z=float(grid[int(np.argmin([sub(dict(params, sigma_z=float(v))) for v in grid]))]))
    bounds = {"sigma_z": (max(lo, start["sigma_z"] / 1e3), min(hi, start["sigma_z"] * 1e3))}
    for k in jointly:
        lo, hi = PHYSICAL_BOUNDS[k]
        bounds[k] = (max(lo, params[k] / 2.0), min(hi, params[k] * 2.0))
    free = ("sigma_z",) + jointly
    r = identify(sub, start, free=free, maxiter=maxiter, bounds=bounds)
    se = gauss_newton_summary(sub, r.params, names=free)["relative_std_error"]["sigma_z"]
    if progress:
        also = "".join(f", {k} {params[k]:.4g} -> {r.params[k]:.4g}" for k in jointly)
        progress(f"sigma_z on {idx.size} pure twists{' jointly with ' + ', '.join(jointly) if jointly else ''}: "
                 f"{params['sigma_z']:.4g} -> {r.params['sigma_z']:.4g} (Fisher s.e. {100 * se:.1f} %){also}; "
                 f"{r.message.split(';')[0]}")
    return {"sigma_z": r.params["sigma_z"], "manoeuvres": int(idx.size), "before": params["sigma_z"],
            "fisher_se": se, "message": r.message, "jointly": {k: r.params[k] for k in jointly}}


#: ... or when the Newton step slope/curvature along every parameter is below this (0.1 % in ln P).
NEWTON_CONVERGED = 1e-3

#: A fit is converged when the gradient of (32) in log coordinates, relative to the cost,
#: is below this: a 1 % change of any parameter then changes the cost by < 1e-5 of it.
GRAD_CONVERGED = 1e-3

#: Parameters the CoR estimator's outputs depend on (the LS normalisation, ρ).
_COR_PARAMS = ("mu", "delta", "gamma")

#: Solvers of :func:`identify`.
METHODS = ("least_squares", "trust-constr", "SLSQP")


class _LogMap:
    """Free parameters <-> x = ln(P / P_guess) (relative steps: β_A ~ 1e8 and γ ~ 0.2 alike)."""

    def __init__(self, guess, free, bnd):
        self.guess, self.free = guess, free
        self.scale = np.array([guess[k] for k in free])
        self.lb = np.log(np.array([bnd[k][0] for k in free]) / self.scale)
        self.ub = np.log(np.array([bnd[k][1] for k in free]) / self.scale)

    def params(self, x):
        p = dict(self.guess)
        for k, s, xi in zip(self.free, self.scale, np.clip(x, self.lb, self.ub)):
            p[k] = float(s * math.exp(xi))
        return p

    def x(self, params):
        return np.array([math.log(params[k] / s) for k, s in zip(self.free, self.scale)])


class _LsqProblem:
    """Residuals and their forward-difference Jacobian for ``least_squares``, in log coordinates.

    Residuals are scaled so that the guess's cost is 1 (gtol and ftol relative to it);
    the best point seen and one history row per Jacobian are kept.
    """

    def __init__(self, cost, guess, free, bnd, fd_step, progress):
        self.cost, self.free, self.fd_step, self.progress = cost, free, fd_step, progress
        self.mp = _LogMap(guess, free, bnd)
        self.t0 = time.perf_counter()
        self.n0, self.e0 = cost.n_evals, cost.eval_seconds
        self.n = cost.campaign.n_samples
        self.c_guess = cost.objective(cost.residual(guess))
        self.norm = self.c_guess if self.c_guess > 0 else 1.0
        self.sq = math.sqrt(self.n * self.norm)
        self.history: list[dict[str, float]] = []
        self.best = {"cost": math.inf, "x": np.zeros(len(free))}
        self.last: dict[str, Any] = {}
        self.iterations = 0

    def raw(self, x):
        e = self.cost.residual(self.mp.params(x))
        with np.errstate(over="ignore", invalid="ignore"):
            ok = bool(np.all(np.isfinite(e))) and float(np.max(np.abs(e))) < 1e3  # diverged otherwise
        # a diverging candidate: a large, smooth-enough residual pushes the trust region back
        return e / self.sq if ok else np.full(self.n, 1e3 / self.sq)

    def fun(self, x):
        r = self.raw(x)
        c = self.cost.objective(r * self.sq)
        if c < self.best["cost"]:
            self.best.update(cost=c, x=np.array(x, dtype=float))
        self.last.update(x=np.array(x, dtype=float), r=r)
        return r

    def jac(self, x, *args):
        # least_squares asks the Jacobian at the point whose residuals it just had
        r0 = self.last["r"] if "x" in self.last and np.array_equal(self.last["x"], x) else self.fun(x)
        self.iterations += 1
        J = np.empty((self.n, x.size))
        # columns of β_A, σ0, σ_z first: they reuse the CoR estimator's outputs of x
        for i in sorted(range(x.size), key=lambda i: self.free[i] in _COR_PARAMS):
            xp = np.array(x, dtype=float)
            step = self.fd_step if xp[i] + self.fd_step <= self.mp.ub[i] else -self.fd_step
            xp[i] += step
            J[:, i] = (self.raw(xp) - r0) / step
        self._record(x, r0, J)
        return J

    def _record(self, x, r0, J):
        c0 = self.cost.objective(r0 * self.sq)
        grad = 2.0 * self.norm * (J.T @ (self.cost.loss_weights(r0 * self.sq) * r0))  # of the criterion, log coordinates
        row = {"iteration": self.iterations, "cost": c0, "rmse": math.sqrt(c0), "evals": self.cost.n_evals - self.n0,
               "elapsed": time.perf_counter() - self.t0, "grad_norm": float(np.max(np.abs(grad))) / max(c0, 1e-300)}
        row.update(self.mp.params(x))
        self.history.append(row)
        if self.progress:
            u = self.cost.unit
            ps = " ".join(f"{k}={row[k]:.4g}" for k in self.free)
            self.progress(f"iter {self.iterations:3d}  cost {c0:.6e} ({u})^2  rmse {math.sqrt(c0):.5g} {u}  "
                          f"|grad|/cost {row['grad_norm']:.1e}  evals {row['evals']:4d}  {row['elapsed']:6.1f} s  {ps}")


_LSQ_REASONS = {0: "iteration limit", 1: "gradient norm below gtol", 2: "relative cost change below ftol",
                3: "step below xtol", 4: "cost change and step both small"}


def _identify_lsq(cost, guess, free, bnd, *, maxiter, ftol, gtol, xtol, fd_step, progress, max_nfev=None):
    """(32) by ``scipy.optimize.least_squares`` (TRF, bounds, Jacobian scaling)."""
    from scipy.optimize import least_squares

    pb = _LsqProblem(cost, guess, free, bnd, fd_step, progress)
    if progress:
        progress(f"start (least_squares, trf, {cost.criterion} criterion, {cost.loss} loss): cost {pb.c_guess:.6e} "
                 f"({cost.unit})^2  rmse {math.sqrt(pb.c_guess):.5g} {cost.unit}  "
                 f"({cost.campaign.n_manoeuvres} manoeuvres, {cost.campaign.n_samples} samples, "
                 f"{len(free)} free: {', '.join(free)})")
    # gtol of least_squares is the scaled gradient norm relative to the cost; ftol the relative
    # cost change: both say the criterion itself is flat, not only that the steps got small
    res = least_squares(pb.fun, np.zeros(len(free)), jac=pb.jac, bounds=(pb.mp.lb, pb.mp.ub), method="trf",
                        x_scale="jac", ftol=max(ftol, 1e-15), gtol=gtol, xtol=xtol * 0.1,
                        max_nfev=max(5, 4 * maxiter) if max_nfev is None else max(1, int(max_nfev)),
                        loss=cost.loss, f_scale=1.0 if cost.f_scale is None else cost.f_scale / pb.sq)
    x_best = res.x if float(res.fun @ res.fun) * pb.norm <= pb.best["cost"] else pb.best["x"]
    params = pb.mp.params(x_best)
    c_best = cost.objective(cost.residual(params))
    # convergence by the criterion's own slope over ±1 % of each parameter (central differences of the
    # objective): the forward-difference Jacobian at 0.1 % sees the sample-level roughness of the cost (a CoR
    # side decided differently), which least_squares' res.grad inherits, while a 1 % change is the scale
    # GRAD_CONVERGED speaks of
    grad_norm, newton = _slope_at(cost, params, free, bnd, c_best)
    # a steep direction has a large slope a hair off its minimum: the Newton step |slope/curvature| says how far
    converged = grad_norm < GRAD_CONVERGED or newton < NEWTON_CONVERGED
    message = (f"{_LSQ_REASONS.get(res.status, res.message)}; max |gradient|/cost {grad_norm:.2e} per unit of ln P "
               f"over +-1 % steps, Newton step {newton:.1e} ({'converged' if converged else 'NOT converged'}: "
               f"thresholds {GRAD_CONVERGED:g}, {NEWTON_CONVERGED:g}), scaled optimality {res.optimality:.2e}")
    if progress:
        progress(f"least_squares: {message}")
    return IdentificationResult(
        params=params, guess=guess, cost=c_best, rmse=math.sqrt(c_best), cost_guess=pb.c_guess,
        n_evals=cost.n_evals - pb.n0, n_iterations=pb.iterations, seconds=time.perf_counter() - pb.t0,
        eval_seconds=cost.eval_seconds - pb.e0, success=bool(converged), message=message, free=free, bounds=bnd,
        history=pb.history, grad_norm=grad_norm, newton_step=newton, status=int(res.status),
    )


def _slope_at(cost, params, free, bnd, c0, rel=0.01):
    """(max |∂c/∂ln P| / c, max |Newton step| in ln P) over the free parameters, at ``params``.

    Central differences at ±``rel`` give the slope and the curvature along each
    parameter; the Newton step slope/curvature is how far (in ln P) the minimum along
    it lies (inf where the curvature is not positive and the slope is not zero). At a
    bound only the inward side counts, and only when the cost falls that way (a
    minimum on the bound is a minimum).
    """
    worst = 0.0
    step = 0.0
    for k in sorted(free, key=lambda k: k in _COR_PARAMS):  # β_A, σ0, σ_z reuse the CoR outputs
        lo, hi = bnd[k]
        up, dn = min(params[k] * (1.0 + rel), hi), max(params[k] * (1.0 - rel), lo)
        cu = cost(dict(params, **{k: up})) if up > params[k] else None
        cd = cost(dict(params, **{k: dn})) if dn < params[k] else None
        if cu is not None and cd is not None:
            slope = (cu - cd) / math.log(up / dn)
            curv = (cu - 2.0 * c0 + cd) / (math.log(up / params[k]) * math.log(params[k] / dn))
            step = max(step, abs(slope) / curv if curv > 0 else (math.inf if slope else 0.0))
        elif cu is not None:
            slope = min(cu - c0, 0.0) / math.log(up / params[k])
        elif cd is not None:
            slope = min(cd - c0, 0.0) / math.log(params[k] / dn)
        else:
            slope = 0.0
        worst = max(worst, abs(slope) / max(c0, 1e-300))
    return float(worst), float(step)


class _SqpProblem:
    """(32) relative to the guess's cost, its gradient and Gauss–Newton Hessian for ``scipy.optimize.minimize``."""

    def __init__(self, cost, guess, free, fd_step, progress):
        self.cost, self.free, self.fd_step, self.progress = cost, free, fd_step, progress
        self.t0 = time.perf_counter()
        self.n0, self.e0 = cost.n_evals, cost.eval_seconds
        self.n = cost.campaign.n_samples
        self.history: list[dict[str, float]] = []
        self.iterations = 0
        self._cache: dict[bytes, Any] = {}
        self._jac: dict[bytes, Any] = {}
        self.r_guess = cost.residual(guess)
        self.c_guess = _mse(self.r_guess, 0.0)
        self.norm = self.c_guess if self.c_guess > 0 else 1.0

    def setup(self, mp: _LogMap) -> None:
        self.mp = mp
        self._cache[np.zeros(len(self.free)).tobytes()] = self.r_guess

    def residual(self, x):
        """ω̂ − ω at x (cached: fun, jac and hess are asked at the same points); None if diverged."""
        key = x.tobytes()
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            e = self.cost.residual(self.mp.params(x))
            ok = np.all(np.isfinite(e)) and float(np.max(np.abs(e))) < 1e3  # diverged otherwise
            self._cache[key] = e if ok else None
        return self._cache[key]

    def f(self, x):
        r = self.residual(np.clip(np.asarray(x, dtype=float), self.mp.lb, self.mp.ub))
        return min(float(r @ r) / self.n, 1e6) / self.norm if r is not None else 1e6 / self.norm

    def jacobian(self, x):
        """(r, ∂(ω̂ − ω)/∂x) by forward differences (one cost evaluation per column)."""
        x = np.clip(np.asarray(x, dtype=float), self.mp.lb, self.mp.ub)
        key = x.tobytes()
        if key not in self._jac:
            r0 = self.residual(x)
            if r0 is None:
                return None, None
            J = np.empty((self.n, x.size))
            for i in range(x.size):
                xp = x.copy()
                step = self.fd_step if xp[i] + self.fd_step <= self.mp.ub[i] else -self.fd_step
                xp[i] += step
                rp = self.residual(xp)
                J[:, i] = 0.0 if rp is None else (rp - r0) / step
            self._jac = {key: (r0, J)}
        return self._jac[key]

    def grad(self, x):
        r0, J = self.jacobian(x)
        return np.zeros(len(self.free)) if r0 is None else 2.0 * (J.T @ r0) / (self.n * self.norm)

    def hess(self, x, *args):
        # Gauss-Newton: the cost is a mean of squares, so 2 JᵀJ/N is its Hessian up to the residual
        # curvature; it makes the SQP steps Newton-like on the ridges (β_A δ⁴ in σ1 (17)) where a
        # quasi-Newton update zig-zags.
        r0, J = self.jacobian(x)
        return np.eye(len(self.free)) if r0 is None else 2.0 * (J.T @ J) / (self.n * self.norm)

    def callback(self, xk, *args):
        self.iterations += 1
        fk = self.f(xk) * self.norm
        row = {"iteration": self.iterations, "cost": fk, "rmse": math.sqrt(fk), "evals": self.cost.n_evals - self.n0,
               "elapsed": time.perf_counter() - self.t0}
        row.update(self.mp.params(np.clip(xk, self.mp.lb, self.mp.ub)))
        self.history.append(row)
        if self.progress:
            ps = " ".join(f"{k}={row[k]:.4g}" for k in self.free)
            self.progress(f"iter {self.iterations:3d}  cost {fk:.6e} (rad/s)^2  rmse {math.sqrt(fk):.5f} rad/s  "
                          f"evals {row['evals']:4d}  {row['elapsed']:7.1f} s  {ps}")


def _identify_sqp(cost, guess, free, bnd, *, method, maxiter, ftol, gtol, xtol, fd_step, progress):
    """(32) by the paper's SQP (``scipy.optimize.minimize``: trust-constr or SLSQP)."""
    from scipy.optimize import Bounds, minimize

    pb = _SqpProblem(cost, guess, free, fd_step, progress)
    mp = _LogMap(guess, free, bnd)
    pb.setup(mp)
    if progress:
        progress(f"start ({method}): cost {pb.c_guess:.6e} (rad/s)^2  rmse {math.sqrt(pb.c_guess):.5f} rad/s  "
                 f"({cost.campaign.n_manoeuvres} manoeuvres, {cost.campaign.n_samples} samples)")
    x0 = np.zeros(len(free))
    if method == "SLSQP":
        res = minimize(pb.f, x0, jac=pb.grad, method="SLSQP", bounds=Bounds(mp.lb, mp.ub), callback=pb.callback,
                       options={"maxiter": maxiter, "ftol": ftol})
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "delta_grad == 0.0" notes of trust-constr
            res = minimize(pb.f, x0, jac=pb.grad, hess=pb.hess, method="trust-constr",
                           bounds=Bounds(mp.lb, mp.ub, keep_feasible=True), callback=lambda xk, state: pb.callback(xk),
                           options={"maxiter": maxiter, "gtol": gtol, "xtol": xtol,
                                    "initial_tr_radius": 0.3, "initial_barrier_parameter": 1e-3})
    x_best = np.clip(res.x, mp.lb, mp.ub)
    # the best point seen (a line search or barrier step may end elsewhere)
    for row in pb.history:
        if row["cost"] < pb.f(x_best) * pb.norm:
            x_best = mp.x(row)
    c_best = pb.f(x_best) * pb.norm
    return IdentificationResult(
        params=mp.params(x_best), guess=guess, cost=c_best, rmse=math.sqrt(c_best), cost_guess=pb.c_guess,
        n_evals=cost.n_evals - pb.n0, n_iterations=int(getattr(res, "nit", pb.iterations)),
        seconds=time.perf_counter() - pb.t0, eval_seconds=cost.eval_seconds - pb.e0, success=bool(res.success),
        message=str(res.message), free=free, bounds=bnd, history=pb.history,
    )


def lowpass_manoeuvres(x: np.ndarray, starts: np.ndarray, cutoff_hz: float, dt: float, order: int = 2) -> np.ndarray:
    """``x`` low-passed forward and backward (zero phase), each manoeuvre on its own.

    A Butterworth low-pass of ``order`` at ``cutoff_hz`` (Hz, below Nyquist) by
    ``scipy.signal.filtfilt``, padded with each manoeuvre's first/last value (each starts
    at rest); manoeuvres too short to filter are left as they are.
    """
    from scipy.signal import butter, filtfilt

    nyq = 0.5 / dt
    if isinstance(cutoff_hz, bool) or not (isinstance(cutoff_hz, (int, float)) and 0.0 < cutoff_hz < nyq):
        raise ValueError(f"prefilter: parameter 'cutoff_hz' must be in (0, {nyq:g}) Hz (below Nyquist), got {cutoff_hz!r}")
    b, a = butter(int(order), cutoff_hz / nyq)
    v = np.array(x, dtype=float)
    for j in range(starts.size - 1):
        s = slice(starts[j], starts[j + 1])
        if v[s].size > 3 * max(a.size, b.size):
            v[s] = filtfilt(b, a, v[s], padtype="constant")
    return v


def prefilter(campaign: Campaign, cutoff_hz: float, order: int = 2) -> Campaign:
    """The campaign with f_t, τ, f_n and ω low-passed by :func:`lowpass_manoeuvres` (zero phase).

    The same filter on the ground truth ω keeps the comparison (32) fair; zero phase
    adds no lag. Removes most of the sensor noise (white up to 250 Hz at 500 Hz), which
    otherwise biases the minimum of (32).
    """
    dt = _sample_period(campaign)
    out = {k: lowpass_manoeuvres(getattr(campaign, k), campaign.starts, cutoff_hz, dt, order)
           for k in ("f_t", "tau", "f_n", "omega")}
    out["f_n"] = np.maximum(out["f_n"], 0.0)
    meta = dict(campaign.meta, prefilter_hz=float(cutoff_hz))
    return Campaign(t=campaign.t, manoeuvre=campaign.manoeuvre, starts=campaign.starts, meta=meta,
                    source=campaign.source, **out)


# ---------------------------------------------------------------------------
# Conventions of real data
# ---------------------------------------------------------------------------


def check_conventions(cost: ObserverCost, params: dict[str, float]) -> list[str]:
    """Warnings about a campaign's conventions (empty list: nothing suspicious).

    * Sign of ω relative to τ: while sliding the friction torque about the CoR
      y = τ − c f_t (20), with c from (13)-(15) at ``params``, has the sign of ω
      (y = g sign(ω) + σ1 ω in steady slip, (1)-(2)). If most sliding samples
      (|ω| above 20 % of its manoeuvre's peak) have opposite signs, ω (or τ) is
      reversed: the observer can then only fit ω̂ ≈ 0 (μ at its bound).
    * Each manoeuvre must start at rest: the observer starts every manoeuvre at
      ẑ = ω̂ = 0; a first |ω| above 10 % of the campaign's peak is reported.
    """
    c = cost.campaign
    _, _, y = cost.simulate(params, with_y=True)
    out: list[str] = []
    w = c.omega
    peak = np.maximum.reduceat(np.abs(w), c.starts[:-1])
    thr = 0.2 * np.repeat(peak, np.diff(c.starts))
    sliding = (np.abs(w) > thr) & (np.abs(w) > 1e-6)
    if sliding.sum() >= 10:
        agree = float(np.mean(np.sign(y[sliding]) == np.sign(w[sliding])))
        if agree < 0.5:
            out.append(
                f"{c.source}: omega looks reversed relative to tau: y = tau - c f_t (20) has the sign of omega in "
                f"only {100 * agree:.0f} % of the sliding samples (expected most: friction about the CoR has the "
                f"sign of the sliding velocity); flip the sign of omega (README, 'Real sliding data')")
    first = np.abs(w[c.starts[:-1]])
    moving = np.flatnonzero(first > 0.1 * max(float(np.abs(w).max()), 1e-12))
    if moving.size:
        out.append(f"{c.source}: {moving.size} manoeuvre(s) do not start at rest (first: manoeuvre index "
                   f"{int(moving[0])}, |omega| = {first[moving[0]]:.3g} rad/s); the observer starts each at "
                   f"z_hat = omega_hat = 0")
    return out


# ---------------------------------------------------------------------------
# Identifiability
# ---------------------------------------------------------------------------


def profile_scan(cost: ObserverCost, params: dict[str, float], *, span: float = 0.3, points: int = 13,
                 names: tuple[str, ...] = PARAM_NAMES) -> dict[str, Any]:
    """1-D cost profiles through ``params``: each parameter scaled by factors in [1 − span, 1 + span].

    The others stay at ``params`` (at the optimum: the profiles go through it; a
    point below the optimum means the fit had not reached the minimum along that
    parameter, and is returned as ``lower`` for a restart).

    Returns ``{"factors": [...], "cost0": c, "profiles": {name: [cost, ...]},
    "rise_at_span": {name: (cost(1±span) − c)/c, the smaller side},
    "lower": None or {"name", "value", "cost"} (the lowest point below c by > 1e-4 c)}``.
    A rise near zero at ±30 % means the data do not determine that parameter.
    γ is clipped below 1/3.
    """
    if not (0.0 < span < 1.0):
        raise ValueError(f"profile_scan: parameter 'span' must be in (0, 1), got {span!r}")
    if points < 3:
        raise ValueError(f"profile_scan: parameter 'points' must be >= 3, got {points!r}")
    params = _check_params(params, "profile_scan")
    factors = np.linspace(1.0 - span, 1.0 + span, points)
    c0 = cost(params)
    prof: dict[str, list[float]] = {}
    rise: dict[str, float] = {}
    lower = None
    for k in sorted(names, key=lambda k: k in _COR_PARAMS):  # β_A, σ0, σ_z reuse the CoR outputs
        vals = []
        for fct in factors:
            p = dict(params)
            lo, hi = PHYSICAL_BOUNDS[k]
            p[k] = min(max(params[k] * fct, lo), hi)
            v = c0 if fct == 1.0 else cost(p)
            vals.append(v)
            if v < c0 * (1.0 - 1e-4) and (lower is None or v < lower["cost"]):
                lower = {"name": k, "value": p[k], "cost": v}
        prof[k] = vals
        rise[k] = float(min(vals[0], vals[-1]) - c0) / c0 if c0 > 0 else float("nan")
    prof = {k: prof[k] for k in names}
    rise = {k: rise[k] for k in names}
    return {"factors": factors.tolist(), "cost0": c0, "profiles": prof, "rise_at_span": rise, "span": span,
            "lower": lower}


def gauss_newton_summary(cost: ObserverCost, params: dict[str, float], *, step: float = 1e-3,
                         names: tuple[str, ...] = PARAM_NAMES) -> dict[str, Any]:
    """Local identifiability from the residual Jacobian in log coordinates.

    J_ik = ∂ω̂_i/∂ln P_k (forward differences); H = JᵀJ/N. Returns the relative
    standard errors sqrt(s² (JᵀJ)⁻¹) with s² the residual variance (an i.i.d.
    residual assumption, hence optimistic), the correlation matrix, and H's
    eigenvalues and eigenvectors (a small eigenvalue is a parameter combination
    the data barely see, e.g. μ·δ vs μ/δ).
    """
    params = _check_params(params, "gauss_newton_summary")
    r = cost.residual(params)
    w0 = r
    n = r.size
    cols, used, diverged = [], [], []
    # β_A, σ0, σ_z first: they reuse the CoR estimator's outputs at params
    for k in sorted(names, key=lambda k: k in _COR_PARAMS):
        p = dict(params)
        p[k] = params[k] * math.exp(step)
        with np.errstate(over="ignore", invalid="ignore"):
            col = (cost.residual(p) - w0) / step
        if np.all(np.isfinite(col)) and float(np.max(np.abs(col))) < 1e6:
            cols.append(col)
            used.append(k)
        else:
            diverged.append(k)  # the observer diverges when this parameter moves by 0.1 %
    se = {k: float("nan") for k in names}
    corr = np.full((len(used), len(used)), np.nan)
    ev = np.full(len(used), np.nan)
    evec = np.full((len(used), len(used)), np.nan)
    if used:
        J = np.column_stack(cols)
        JTJ = J.T @ J
        s2 = float(r @ r) / max(n - len(used), 1)
        try:
            cov = s2 * np.linalg.inv(JTJ)
            sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
            corr = cov / np.outer(sd, sd)
            se.update({k: float(v) for k, v in zip(used, sd)})
            ev, evec = np.linalg.eigh(JTJ / n)
            evec = evec.T
        except np.linalg.LinAlgError:
            pass
    return {
        "names": used,
        "diverged": diverged,
        "relative_std_error": se,
        "correlation": np.asarray(corr).tolist(),
        "eigenvalues": np.asarray(ev).tolist(),
        "eigenvectors": np.asarray(evec).tolist(),
        "condition_number": float(ev[-1] / ev[0]) if used and np.all(np.isfinite(ev)) and ev[0] > 0 else float("inf"),
    }


def stderr_progress(line: str) -> None:
    """Progress printer for :func:`identify` (stderr, flushed)."""
    print(line, file=sys.stderr, flush=True)
