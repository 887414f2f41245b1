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

z is advanced over each sample exactly for ω held at the mean of the sample's two
ends and g at the sample's value (z' = ω − a z is linear in z: an exponential
step, stable at any rate σ0|ω|/g), then the excess beyond ±g/σ0 relaxes at r over
the sample (the plant's R3; the slider block's default 1000 1/s). Every formula
is the blocks' own: g, σ1 from :mod:`slipsim.blocks.paper.contact`, the relaxation
and the bristle rate ż from ``nb_bristle_rate`` (as in the slider and the observer);
ŷ = σ0 z + σ_z ż + σ1 ω as the slider's ``slider_terms``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit, prange

from slipsim.analysis.paper.campaign_io import Campaign
from slipsim.analysis.paper.identification import ObserverCost
from slipsim.blocks.paper.contact import (
    BRISTLE_RELAX_RATE as _DEFAULT_RELAX, PC_SIGMA0, PC_SIGMA_Z, nb_bristle_rate, nb_g, nb_sigma1,
)

__all__ = ["FrictionCost", "CRITERIA"]

#: Criteria of ``slipsim identify --criterion``.
CRITERIA = ("friction", "observer")

_G_MIN = 1e-5  # N·m: the observer block's floor of g (fingers open)


@njit(cache=True, error_model="numpy")
def _advance_z(z, w, g, s0, h, r):
    """z after a sample of length h at ω = w, g held: exact for z' = w − (σ0|w|/g) z, then R3."""
    a = s0 * abs(w) / g
    if a * h > 1e-9:
        zs = w / a  # ± g/σ0: the steady deflection of a slide
        z = zs + (z - zs) * math.exp(-a * h)
    else:
        z = z + w * h
    zmax = g / s0
    if r > 0.0 and abs(z) > zmax:
        ex = (abs(z) - zmax) * math.exp(-r * h)
        z = zmax + ex if z > 0.0 else -(zmax + ex)
    return z


@njit(parallel=True, cache=True, error_model="numpy")
def _replay_friction(omega, f_n, c_tilde, y, starts, pc, h, r, out):
    """ŷ − y at every sample, every manoeuvre from z = 0 (at rest), in parallel."""
    m = starts.size - 1
    s0 = pc[PC_SIGMA0]
    sz = pc[PC_SIGMA_Z]
    for j in prange(m):
        z = 0.0
        end = starts[j + 1]
        for k in range(starts[j], end):
            g = nb_g(f_n[k], c_tilde[k], pc)
            if g < _G_MIN:
                g = _G_MIN
            w = omega[k]
            zd = nb_bristle_rate(z, w, g, s0, r)
            out[k] = s0 * z + sz * zd + nb_sigma1(f_n[k], c_tilde[k], pc) * w - y[k]
            wm = 0.5 * (w + omega[k + 1]) if k + 1 < end else w
            z = _advance_z(z, wm, g, s0, h, r)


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
                 loss: str = "huber", **kw) -> None:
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
        self.f_scale = self.huber_scale() if loss == "huber" else None
        self._friction_options = {"model_relax_rate": model_relax_rate, "prefilter_hz": prefilter_hz, "loss": loss}

    def on(self, campaign: Campaign) -> "FrictionCost":
        """The same criterion and options (and the same Huber scale) on another campaign."""
        other = FrictionCost(campaign, **self._friction_options, **self._options)
        other.f_scale = self.f_scale
        return other

    def torque(self, params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(ŷ, y) (N·m) at every sample: the model's friction torque from ω, and (20) from the (low-passed) wrench."""
        self._set(params)
        ct, yy = self._cor_outputs(params)
        e = np.empty(self._omega.size)
        _replay_friction(self._omega, self._f_n, ct, yy, self._starts, self._p_cor[self._p_cor.size - self._pack_size:],
                         self.dt, self.model_relax_rate, e)
        yhat = e + yy
        if self._sos is not None:
            # the same zero-phase low-pass as the measured wrench had: ŷ and y see one filter. Run over the
            # whole campaign (manoeuvres start and end near rest, so neighbours barely mix)
            from scipy.signal import sosfiltfilt

            yhat = sosfiltfilt(self._sos, yhat)
        return yhat, yy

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

    def residual(self, params: dict[str, float]) -> np.ndarray:
        """ŷ − y (N·m) at every sample for ``params``."""
        t0 = time.perf_counter()
        yhat, yy = self.torque(params)
        self.eval_seconds += time.perf_counter() - t0
        self.n_evals += 1
        return yhat - yy
