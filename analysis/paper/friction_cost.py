"""The friction criterion: the contact model's friction torque against the measured one.

Why a second criterion next to (32). (32) compares the observer's ω̂ with the
ground-truth ω; ω̂ lags the slide by about ω̇/(l σ1) (its error decays at l σ1),
so its minimum is the plant's parameters only for l σ1 far above the manoeuvres'
bandwidth. With Table-2-like contacts (β_A ≈ 2e7, σ1 ≈ 1e-3 N·m·s/rad) that needs
l ≈ 1e6, where RK4 needs 100 substeps a sample and the σ_z term of (22) beyond the
bristle bound diverges; sensor noise in y then passes through the observer's
nonlinearity (a dead zone at ±g) and biases the minimum further (errors in the
inputs of a nonlinear map). Both biases come from running the model *backwards*
(from torque to velocity).

Run forwards instead: the bench measures ω (the ground truth of (32)), so the
LuGre model (1)–(2) with the candidate parameters predicts the friction torque
about the CoR from it,

    ż = ω − σ0 z |ω| / g(f_n, c~) − r (z − clip(z, ±g/σ0))          (1) + R3
    ŷ = σ0 z + σ_z ż + σ1(f_n, c~) ω                                  (2), (17), (18)

and the criterion is the mean squared ŷ − y, with y = τ − c f_t (20) from the
CoR estimator block at the same candidate parameters (exactly as (32) feeds the
observer). There is no gain and no lag; the sensor noise enters y additively
(an output error, unbiased to first order) and only c~, f_n carry noise into the
model's inputs. σ0 and σ_z are seen where the torque is large and ω small (in
presliding ŷ ≈ σ0 θ: the whole stick torque), not only through the tiny ω̂ they
cause in (32).

z is carried over each sample in ``model_substeps`` (8) exact steps: (1) + R3 are
linear in z on each side of the bound ±g/σ0 (an exponential step, stable at any rate
σ0|ω|/g + r), with ω interpolated between the samples (cubic) and g held at the
sample's value (interpolating g too is exact on noiseless data but passes the
sample-to-sample noise of c~ into the model: ``g_between``). One step per sample with
ω at the mean of its ends left a 0.4 % error of z at reversals, 1.5 % of the torque
through σ_z ż. The slider's inertial wrench J ω̇, which the sensor misses and which
lies on the LS point of the CoR rather than on the load's ray, is added back before
the CoR estimator (``inertia``: J of the campaign's ``# J = ...``; 0 = off), so c~ is
the load's CoR as in the plant (R2 of the slider block). Every formula is the
blocks' own: g, σ1 from :mod:`slipsim.blocks.paper.contact`, the bristle rate ż
from ``nb_bristle_rate`` (as in the slider and the observer), the inertial direction
from the slider's ``inertial_direction``; ŷ = σ0 z + σ_z ż + σ1 ω as the slider's
``slider_terms``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit, prange

from slipsim.analysis.paper.campaign_io import Campaign
from slipsim.analysis.paper.identification import ObserverCost
from slipsim.blocks.paper.contact import (
    BRISTLE_RELAX_RATE as _DEFAULT_RELAX, PACK_SIZE, PC_SIGMA0, PC_SIGMA_Z, nb_bristle_rate, nb_cor, nb_g, nb_radius, nb_sigma1,
)
from slipsim.blocks.paper.slider import inertial_direction, slider as _slider

__all__ = ["FrictionCost", "CRITERIA"]

#: Criteria of ``slipsim identify --criterion``.
CRITERIA = ("friction", "observer")

_G_MIN = 1e-5  # N·m: the observer block's floor of g (fingers open)


@njit(cache=True, error_model="numpy")
def _advance_z(z, w, g, s0, h, r):
    """z after a substep of length h at ω = w, g held: exact for (1) + R3, which are linear in z.

    Inside the bound z' = w − a z (a = σ0|w|/g) tends to ±g/σ0 and never crosses it;
    beyond it the relaxation adds −r (z ∓ g/σ0): rate a + r, until z is back on the bound.
    """
    zmax = g / s0
    a = s0 * abs(w) / g
    if r > 0.0 and abs(z) > zmax:
        sg = 1.0 if z > 0.0 else -1.0
        zs = (w + r * sg * zmax) / (a + r)
        z2 = zs + (z - zs) * math.exp(-(a + r) * h)
        if sg * z2 >= zmax:
            return z2
        # back on the bound within the step (at t*): the rest of it inside, z' = w − a z
        h = h - math.log((z - zs) / (sg * zmax - zs)) / (a + r)
        z = sg * zmax
    if a * h > 1e-9:
        zs = w / a  # ± g/σ0: the steady deflection of a slide
        return zs + (z - zs) * math.exp(-a * h)
    return z + w * h


@njit(cache=True, error_model="numpy")
def _omega_between(omega, k, first, end, s):
    """ω at the fraction s of the sample interval [k, k+1]: Catmull–Rom cubic through k−1 .. k+2."""
    w0 = omega[k]
    w1 = omega[k + 1]
    wm = omega[k - 1] if k > first else w0
    w2 = omega[k + 2] if k + 2 < end else w1
    return w0 + 0.5 * s * ((w1 - wm) + s * ((2.0 * wm - 5.0 * w0 + 4.0 * w1 - w2) + s * (3.0 * (w0 - w1) + w2 - wm)))


@njit(parallel=True, cache=True, error_model="numpy")
def _replay_friction(omega, f_n, c_tilde, y, starts, pc, h, r, substeps, g_between, out):
    """ŷ − y at every sample, every manoeuvre from z = 0 (at rest), in parallel.

    z is carried over each sample in ``substeps`` exact steps of :func:`_advance_z`
    with ω interpolated (cubic) and g held: at a reversal or across breakaway ω
    changes within a sample, and the bristle rate ż that σ_z multiplies is the
    small difference ω − σ0|ω|z/g (a 0.4 % error of z made 1.5 % of the torque).
    """
    m = starts.size - 1
    s0 = pc[PC_SIGMA0]
    sz = pc[PC_SIGMA_Z]
    hs = h / substeps
    for j in prange(m):
        z = 0.0
        first = starts[j]
        end = starts[j + 1]
        for k in range(first, end):
            g = nb_g(f_n[k], c_tilde[k], pc)
            if g < _G_MIN:
                g = _G_MIN
            w = omega[k]
            zd = nb_bristle_rate(z, w, g, s0, r)
            out[k] = s0 * z + sz * zd + nb_sigma1(f_n[k], c_tilde[k], pc) * w - y[k]
            if k + 1 < end:
                g1 = nb_g(f_n[k + 1], c_tilde[k + 1], pc) if g_between else g
                if g1 < _G_MIN:
                    g1 = _G_MIN
                for i in range(substeps):
                    s = (i + 0.5) / substeps
                    z = _advance_z(z, _omega_between(omega, k, first, end, s), g + (g1 - g) * s, s0, hs, r)


@njit(parallel=True, cache=True, error_model="numpy")
def _add_inertia(f_t, tau, f_n, jw, starts, c_tilde_max, p_slider, out_f, out_tau):
    """The load wrench: the sensed one plus the inertial wrench J ω̇ (d_f, d_τ) of the slider (R2, R4).

    The direction is that of the sensed wrench's CoR by (13)–(15) (``nb_cor``, the last
    sample's c~ where the wrench vanishes): the correction is small, so the CoR it
    leans on need not be the corrected one.
    """
    pc = p_slider[p_slider.size - PACK_SIZE:]
    for j in prange(starts.size - 1):
        u = np.zeros(3)
        ct = 0.0
        for k in range(starts[j], starts[j + 1]):
            u[0] = f_t[k]
            u[1] = tau[k]
            u[2] = f_n[k]
            ct = nb_cor(f_t[k], tau[k], f_n[k], ct, c_tilde_max, pc)
            df, dtau = inertial_direction(ct, ct * nb_radius(f_n[k], pc), u, p_slider)
            out_f[k] = f_t[k] + jw[k] * df
            out_tau[k] = tau[k] + jw[k] * dtau


@njit(parallel=True, cache=True, error_model="numpy")
def _torque_about_cor(f_t, tau, f_n, c_tilde, pc, out):
    """y = τ − c f_t (20) of the sensed wrench about the CoR c = c~ρ(f_n)."""
    for k in prange(f_t.size):
        out[k] = tau[k] - c_tilde[k] * nb_radius(f_n[k], pc) * f_t[k]


class FrictionCost(ObserverCost):
    """Mean squared friction-torque error ((N·m)²) of a campaign, the forward criterion.

    Parameters
    ----------
    campaign : Campaign
        Uniformly sampled data with the ground-truth ω.
    model_relax_rate : float, optional
        Bristle relaxation rate r of the model (1/s); default the slider block's (1000).
    c_tilde_max, zeta, tau_deadband : optional
        As :class:`~slipsim.analysis.paper.identification.ObserverCost` (the CoR
        estimator's options); ``l``, ``substeps``, ``relax_rate`` set the observer
        that :meth:`omega_hat` runs (the (32) RMSE reported next to the fit).

    prefilter_hz : float
        Zero-phase Butterworth low-pass (order 2, Hz) of f_t, τ, f_n before the CoR
        estimator, and of the model torque ŷ alike (default 20; 0: none). ω is not filtered.
    loss : {"huber", "linear"}
        "huber" (default): squares up to ``f_scale`` = :meth:`huber_scale` (three
        torque-noise deviations), linear beyond; "linear": plain mean square.
    model_substeps : int
        Exact z steps per sample (default 8; 1: one per sample).
    inertia : float, optional
        Slider inertia J (kg·m²) whose inertial wrench is added back to the sensed one
        before the CoR estimator; default the campaign's ``J`` metadata, else 0 (off).
    g_between : bool
        Interpolate g between samples within the z steps (default False: held).

    Notes
    -----
    :meth:`residual` is ŷ − y (N·m) per sample, the vector
    :func:`~slipsim.analysis.paper.identification.identify` minimises; ``cost(p)``
    its mean loss (:meth:`objective`); :meth:`omega_hat` stays the observer's ω̂
    at ``p`` and :meth:`omega_rmse` its √(32).
    """

    criterion = "friction"
    unit = "N*m"

    def __init__(self, campaign: Campaign, *, model_relax_rate: float | None = None, prefilter_hz: float = 20.0,
                 loss: str = "huber", model_substeps: int = 8, inertia: float | None = None, g_between: bool = False, **kw) -> None:
        from slipsim.analysis.paper.identification import prefilter

        if isinstance(prefilter_hz, bool) or not isinstance(prefilter_hz, (int, float)) or not prefilter_hz >= 0:
            raise ValueError(f"FrictionCost: parameter 'prefilter_hz' must be a number >= 0 (Hz; 0 = none), got {prefilter_hz!r}")
        # the CoR estimator reads the low-passed wrench; the model is driven by the measured ω as it is
        super().__init__(prefilter(campaign, prefilter_hz) if prefilter_hz else campaign, **kw)
        self.campaign = campaign
        self._omega = np.ascontiguousarray(campaign.omega, dtype=np.float64)
        self.prefilter_hz = float(prefilter_hz)
        self._sos = None
        if prefilter_hz:
            from scipy.signal import butter

            self._sos = butter(2, prefilter_hz * 2.0 * self.dt, output="sos")
        r = _DEFAULT_RELAX if model_relax_rate is None else float(model_relax_rate)
        if not (math.isfinite(r) and r >= 0.0):
            raise ValueError(f"FrictionCost: parameter 'model_relax_rate' must be a finite number >= 0 (1/s), "
                             f"got {model_relax_rate!r}")
        self.model_relax_rate = r
        if loss not in ("huber", "linear"):
            raise ValueError(f"FrictionCost: parameter 'loss' must be 'huber' or 'linear', got {loss!r}")
        # the CoR estimator's side flips (a CoR on the wrong side moves y by 2 c f_t) are outliers of y
        self.loss = loss
        if isinstance(model_substeps, bool) or not isinstance(model_substeps, (int, np.integer)) or not 1 <= model_substeps <= 1000:
            raise ValueError(f"FrictionCost: parameter 'model_substeps' must be an integer in [1, 1000], got {model_substeps!r}")
        self.model_substeps = int(model_substeps)
        self.g_between = bool(g_between)
        self.inertia = self._check_inertia(campaign, inertia)
        self._jw = self._inertial_torque(campaign) if self.inertia > 0.0 else None
        self._p_slider = _slider(c_tilde_max=self.c_tilde_max).kernel.p.copy()
        self._inputs_key: tuple | None = None
        self._inputs: tuple[np.ndarray, np.ndarray] | None = None
        self.f_scale = self.huber_scale() if loss == "huber" else None
        self._friction_options = {"model_relax_rate": model_relax_rate, "prefilter_hz": prefilter_hz, "loss": loss,
                                  "model_substeps": model_substeps, "inertia": self.inertia, "g_between": g_between}

    @staticmethod
    def _check_inertia(campaign: Campaign, inertia: float | None) -> float:
        """J (kg·m²): given, else the campaign's ``# J = ...`` metadata, else 0 (no inertial correction)."""
        if inertia is None:
            inertia = campaign.meta.get("J", 0.0)
        if isinstance(inertia, bool) or not isinstance(inertia, (int, float, np.floating)) or not (
                math.isfinite(inertia) and inertia >= 0.0):
            raise ValueError(f"FrictionCost: parameter 'inertia' must be a finite number >= 0 (kg*m^2), got {inertia!r}")
        return float(inertia)

    def _inertial_torque(self, campaign: Campaign) -> np.ndarray:
        """J ω̇ (N·m) per sample: ω̇ by central differences within each manoeuvre, low-passed as the wrench."""
        w = np.asarray(campaign.omega, dtype=float)
        wd = np.zeros_like(w)
        for a, b in zip(campaign.starts[:-1], campaign.starts[1:]):
            if b - a >= 2:
                wd[a:b] = np.gradient(w[a:b], self.dt)
        if self.prefilter_hz:
            from slipsim.analysis.paper.identification import lowpass_manoeuvres

            wd = lowpass_manoeuvres(wd, campaign.starts, self.prefilter_hz, self.dt)
        return np.ascontiguousarray(self.inertia * wd)

    def on(self, campaign: Campaign) -> "FrictionCost":
        """The same criterion and options (and the same Huber scale) on another campaign."""
        other = FrictionCost(campaign, **self._friction_options, **self._options)
        other.f_scale = self.f_scale
        return other

    def torque(self, params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(ŷ, y) (N·m) at every sample: the model's friction torque from ω, and (20) from the (low-passed) wrench."""
        self._set(params)
        ct, yy = self._friction_inputs(params)
        e = np.empty(self._omega.size)
        _replay_friction(self._omega, self._f_n, ct, yy, self._starts, self._p_cor[self._p_cor.size - self._pack_size:],
                         self.dt, self.model_relax_rate, self.model_substeps, self.g_between, e)
        yhat = e + yy
        if self._sos is not None:
            # the same zero-phase low-pass as the measured wrench had: ŷ and y see one filter. Run over the
            # whole campaign (manoeuvres start and end near rest, so neighbours barely mix)
            from scipy.signal import sosfiltfilt

            yhat = sosfiltfilt(self._sos, yhat)
        return yhat, yy

    def _friction_inputs(self, params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(c~, y) the model is driven by and compared with, at ``params`` (call after :meth:`_set`).

        Without inertia: the CoR estimator's (13)–(15), (20). With it, the sensed wrench is
        the load minus the slider's inertial wrench J ω̇ (d_f, d_τ) (R2 of the slider
        block), which lies on the LS point of the CoR, not on the load's ray: (13)–(15)
        of the sensed wrench then miss the CoR during every acceleration (by 0.03–0.1
        in c~ on a ramp: g off by up to 7 %). So c~ is the estimator's on the load
        wrench (the sensed one plus the inertial wrench along the sensed wrench's CoR), and y
        = τ − c f_t (20) of the sensed wrench about that CoR. Cached while μ, δ, γ stay.
        """
        if self._jw is None:
            return self._cor_outputs(params)
        key = (float(params["mu"]), float(params["delta"]), float(params["gamma"]))
        if self._inputs_key != key:
            n = self._omega.size
            pc = self._p_cor[self._p_cor.size - self._pack_size:]
            self._p_slider[self._p_slider.size - PACK_SIZE:] = pc
            f_l, tau_l = np.empty(n), np.empty(n)
            _add_inertia(self._f_t, self._tau, self._f_n, self._jw, self._starts, self.c_tilde_max, self._p_slider,
                         f_l, tau_l)
            ct, y_l = np.empty(n), np.empty(n)
            from slipsim.analysis.paper.identification import _replay_cor

            _replay_cor(f_l, tau_l, self._f_n, self._starts, self._p_cor, ct, y_l)
            yy = np.empty(n)
            _torque_about_cor(self._f_t, self._tau, self._f_n, ct, pc, yy)
            self._inputs_key, self._inputs = key, (ct, yy)
        return self._inputs

    def noise_scale(self, rest_samples: int = 10) -> float:
        """Robust standard deviation (N·m) of y over the first ``rest_samples`` of every manoeuvre.

        Each manoeuvre starts at rest and unloaded (README, 'Real sliding data'), where y is
        the sensor's noise after the low-pass: 1.4826 × the median absolute deviation.
        The Huber scale of :func:`identify` is three of these (at least 1e-6 N·m).
        """
        _, yy = self._cor_outputs(self._guess_for_noise())
        idx = np.concatenate([np.arange(a, min(a + rest_samples, b)) for a, b in zip(self._starts[:-1], self._starts[1:])])
        v = yy[idx]
        return float(1.4826 * np.median(np.abs(v - np.median(v))))

    def huber_scale(self) -> float:
        """f_scale (N·m) of the Huber loss: 3 × :meth:`noise_scale`, at least 1e-6 N·m."""
        return max(3.0 * self.noise_scale(), 1e-6)

    def _guess_for_noise(self) -> dict[str, float]:
        # at rest and unloaded the CoR estimator's y is τ − c f_t with f_t ≈ 0: any contact will do
        from slipsim.analysis.paper.identification import TABLE1

        self._set(TABLE1)
        return TABLE1

    #: Per-sample factor on the residual (None: every sample alike); set by :meth:`weigh_manoeuvres`.
    sample_scale: np.ndarray | None = None

    def weigh_manoeuvres(self, params: dict[str, float], *, clip: float = 10.0) -> np.ndarray:
        """Weight each manoeuvre by the inverse of its residual's spread at ``params``; returns the factors.

        A feasible weighted least squares: where the model's inputs are noisy (a near-translation's
        CoR, c~ saturated, reaches g through (18)) the residual at the truth is larger and
        correlated with the parameters (errors in the inputs of a nonlinear map), and such
        manoeuvres carried half the loss at truth B. Each manoeuvre's residual is multiplied by
        s_ref / s_j (s_j its RMS at ``params``, s_ref the median over manoeuvres; the ratio clipped
        to [1/clip, clip]), so every manoeuvre counts by its information, not its noise.
        """
        self.sample_scale = None
        r = self.residual(params)
        lengths = np.diff(self._starts)
        rms = np.sqrt(np.add.reduceat(r * r, self._starts[:-1]) / np.maximum(lengths, 1))
        ref = float(np.median(rms))
        fac = np.clip(ref / np.maximum(rms, 1e-300), 1.0 / clip, clip)
        self.sample_scale = np.repeat(fac, lengths)
        return fac

    def residual(self, params: dict[str, float]) -> np.ndarray:
        """ŷ − y (N·m) at every sample for ``params`` (times :attr:`sample_scale` when set)."""
        t0 = time.perf_counter()
        yhat, yy = self.torque(params)
        self.eval_seconds += time.perf_counter() - t0
        self.n_evals += 1
        return yhat - yy if self.sample_scale is None else (yhat - yy) * self.sample_scale
