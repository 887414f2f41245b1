"""A synthetic sliding campaign: the paper's bench (Section 4, Figure 4) simulated.

Stands in for the paper's data collection: a robot presses a slider against the
fingertip at a constant normal force and loads it along a fixed direction of the
normalised limit-surface plane, ``(f_ext / f_tmax, tau_ext / tau_max) ∝ (cos α,
sin α)`` (α = 90°: a pure twist). The slider plant block (1)-(2) is integrated by
RK4 in compiled code with the step following its fastest local rate
(``slider_stiffness``); the friction wrench is sampled at 500 Hz through the sensor
block's kernel (seeded noise) and the plant's ω is the noiseless ground truth. The
true parameters go into the file's metadata (``# truth.mu = 0.6`` ...). The CSV
format itself lives in :mod:`slipsim.analysis.paper.campaign_io` (re-exported here).

Manoeuvre kinds (``kinds`` of :func:`design_campaign`), what each carries:

* ``ramp``: the load rises linearly past the LS to the load whose steady sliding
  velocity is ``omega_peak``, then is released (minimum jerk). The paper's
  manoeuvres ("increasing forces and torques, resulting in increasing sliding
  velocity", §4): the sliding lines carry μ (dry level g (18)) and β_A, δ, γ
  (σ1 (17), the LS normalisation of c~).
* ``reversal``: slow sliding back and forth, ``a_peak sin(2π t/P)`` over two
  periods: at every reversal the bristles unload and deflect the other way
  (presliding hysteresis, z from +g/σ0 to −g/σ0): σ0 and σ_z.
* ``breakaway``: a slow ramp to 90 % of the breakaway load, a 20 ms step to just
  above it (steady slide at a small ``omega_peak``), hold, release: the stick
  stiffness before and the transient at breakaway carry σ0, σ_z.
* ``vibration``: a load oscillating inside the LS (mean 50 %, amplitude 40 % of
  the breakaway load) at 5–40 Hz: pure presliding, ω = ż, the bristle spring σ0
  against the slider's inertia damped by σ_z + σ1. Not in the default mix: measured
  per sample (mean (∂ω̂/∂ln P)², noiseless, l = 3e4, contact μ 0.6, β_A 3e8, σ0 8,
  σ_z 0.3, δ 2.2e-3, γ 0.2) it carries σ0 and σ_z no better than the others
  (6e-5 (rad/s)² against 1.1e-4 for reversals and 7e-5 for ramps): in presliding
  |ω| ≈ 2π f |z| ≤ 2π f g/σ0 is a few 0.01 rad/s, and σ0, σ_z scale that small ω̂.

Bench limits. Every manoeuvre keeps the friction wrench inside the tactile sensor's
range (:data:`SENSOR_RANGE_F_T`, :data:`SENSOR_RANGE_TAU`, 80 % of it): its peak
load is the smaller of the load at ``omega_peak`` and the range, so a viscous
contact slides slower rather than pushing the sensor past its range. Table 1's
β_A = 4.9e9 makes σ1 (17) 230-400× larger than Table 2's 1.24-2.12e7 (N·s/m³ as
(17) needs): at 5 N, ω = 0.5 rad/s a translation (c~ = 1.5) needs |f_t| ≈ 280 N and
a twist 0.21 N·m, where the dry friction μ f_n is 2.4 N and g 4 N·mm; inside a 10 N
range (80 % of it) that contact translates at most at ≈ 0.014 rad/s. With Table 2's β_A the same
slide needs 0.7-1.2 N: the dry friction is most of the signal and μ is well seen.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numba import njit, prange

# numba cache: blocks/_numba_cache.py stamps each function with its module and
# every slipsim module it imports, so these loops, which inline the block
# kernels, never run stale kernels.
from slipsim.analysis.paper.campaign_io import (  # noqa: F401  (re-exported: the data format)
    COLUMNS,
    PARAM_NAMES,
    Campaign,
    load_campaign,
    parse_header,
    save_campaign,
)
from slipsim.blocks.paper.contact import PACK_SIZE as _PACK_SIZE, nb_ftmax, nb_taumax
from slipsim.blocks.paper.bench import (  # noqa: F401  (re-exported: the bench's timing)
    A_RESIDUAL,
    BREAKAWAY_PRELOAD,
    KINDS,
    T_BREAK_PRE,
    T_RELEASE,
    T_REST0,
    T_REST1,
    T_STEP,
    VIB_AMPLITUDE,
    VIB_MEAN,
    _spow,
    bench_wrench,
    manoeuvre_duration,
)
from slipsim.blocks.paper.sensor import SENSOR as _SENSOR_TYPE, sensor as _sensor_factory
from slipsim.blocks.paper.slider import slider as _slider_factory, slider_stiffness, slider_terms

__all__ = [
    "PARAM_NAMES",
    "KINDS",
    "SENSOR_RANGE_F_T",
    "SENSOR_RANGE_TAU",
    "Campaign",
    "CampaignDesign",
    "design_campaign",
    "parse_kinds",
    "synthetic_campaign",
    "load_campaign",
    "save_campaign",
]

# The block kernels (module-level numba functions; the parameters live in ``p``).
_PLANT = _slider_factory().kernel
_SENSOR = _sensor_factory().kernel
_PLANT_STEP = _PLANT.step
_PLANT_OUT = _PLANT.output
_SENSOR_STEP = _SENSOR.step
_SENSOR_OUT = _SENSOR.output

#: Manoeuvre kinds and their codes (the bench_load block's ``kind``).
_RAMP, _REVERSAL, _BREAKAWAY, _VIBRATION = (KINDS[k] for k in ("ramp", "reversal", "breakaway", "vibration"))

#: Tactile sensor range assumed for the bench (the paper gives none for SUNTouch; its
#: experiments measure up to 4 N and 15 N·mm at f_n = 16 N): |f_t| <= 10 N, |tau| <= 50 N·mm.
SENSOR_RANGE_F_T = 10.0
SENSOR_RANGE_TAU = 0.05
_RANGE_USE = 0.8  # manoeuvres stay within 80 % of the range

# Pre-twist: a small torque (A_PRETWIST tau_max, at least 4 sensor-noise std, the
# manoeuvre's torque sign; at small f_n it exceeds the LS and twists the slider) applied
# over T_PRE before the load phase and faded out early in it (from 20 % to 30 % of it).
# The CoR of a near-translation is saturated (|c~| = 1.5) and the CoR estimator keeps
# the side of a saturated CoR; without the twist that side would be set by the first
# loaded sample, whose torque is the slider's inertial couple and noise. With it the
# CoR starts at the centre (c~ = 0, f_t = 0) and moves out on the side of the load's
# torque, through unsaturated values, as the robot of the bench would twist first.
A_PRETWIST = 0.3


@dataclass(frozen=True)
class CampaignDesign:
    """How the synthetic bench loads the slider, manoeuvre by manoeuvre (arrays of shape (M,)).

    ``kind`` (codes of :data:`KINDS`), ``f_n`` (N, constant), the load direction
    ``alpha`` (rad, in the normalised LS plane) with signs ``sign_f``, ``sign_tau``,
    ``omega_peak`` (rad/s, the steady sliding velocity at the peak load, before the
    sensor-range limit) and ``t_ramp`` (s, length of the load phase: the ramp, the two
    reversal periods, or the breakaway pre-ramp, step and hold).
    """

    f_n: np.ndarray
    alpha: np.ndarray
    sign_f: np.ndarray
    sign_tau: np.ndarray
    omega_peak: np.ndarray
    t_ramp: np.ndarray
    kind: np.ndarray | None = None
    freq_hz: np.ndarray | None = None  # vibration frequency (Hz; other kinds: unused)

    def kinds(self) -> np.ndarray:
        return np.zeros(self.f_n.size, dtype=np.int64) if self.kind is None else self.kind.astype(np.int64)


def parse_kinds(spec: str | dict[str, float]) -> dict[str, float]:
    """Manoeuvre mix from ``"ramp=0.6,reversal=0.2,breakaway=0.2"`` (or a dict): fractions summing to 1."""
    if isinstance(spec, str):
        out: dict[str, float] = {}
        for part in filter(None, (p.strip() for p in spec.split(","))):
            name, eq, val = part.partition("=")
            try:
                out[name.strip()] = float(val) if eq else 1.0
            except ValueError:
                raise ValueError(f"kinds: '{part}' is not NAME=FRACTION") from None
        spec = out
    bad = [k for k in spec if k not in KINDS]
    if bad:
        raise ValueError(f"kinds: unknown manoeuvre kind(s) {', '.join(bad)} (known: {', '.join(KINDS)})")
    if not spec or any(not (v >= 0.0 and math.isfinite(v)) for v in spec.values()) or sum(spec.values()) <= 0:
        raise ValueError(f"kinds: fractions must be >= 0 with a positive sum, got {spec}")
    tot = sum(spec.values())
    return {k: float(v) / tot for k, v in spec.items()}


#: The default manoeuvre mix: the paper's ramps, and the manoeuvres that carry σ0, σ_z.
DEFAULT_KINDS = {"ramp": 0.6, "reversal": 0.2, "breakaway": 0.2}


def design_campaign(
    n_manoeuvres: int = 1342,
    seed: int = 0,
    f_n_range: tuple[float, float] = (0.5, 5.0),
    omega_range: tuple[float, float] = (0.05, 0.8),
    t_ramp_range: tuple[float, float] = (0.5, 0.9),
    alpha_range_deg: tuple[float, float] = (2.0, 90.0),
    kinds: str | dict[str, float] | None = None,
    twist_fraction: float = 0.15,
    omega_slow_range: tuple[float, float] = (0.02, 0.15),
    vibration_hz: tuple[float, float] = (5.0, 40.0),
) -> CampaignDesign:
    """Random manoeuvre design of the synthetic bench (seeded).

    ``f_n`` is log-uniform in ``f_n_range`` (N; inside the paper's 0.2–10 N), α
    uniform in ``alpha_range_deg`` and exactly 90° (a pure twist, c~ = 0) for a
    ``twist_fraction`` of the manoeuvres. At the default lower end, 2°, the CoR is
    already saturated at c~ = 1.5 while sliding (the estimator's and plant's
    stand-in for a translation, paper §6) and the small torque still exceeds the
    sensor noise and the slider's inertial torque J ω̇ once sliding; these
    near-translations tell δ from β_A (through the LS normalisation of c~, (13)-(15)).
    An exactly pure translation (α = 0) is left out: the sign of ω about the CoR is
    then set by the sign of a vanishing torque (sign(c~) = −sign(f_t) sign(τ)).

    Ramps: the peak sliding velocity increases over the campaign from
    ``omega_range[0]`` to ``omega_range[1]`` (rad/s, ±20 % jitter), as the paper's
    robot pushes "with increasing forces and torques, resulting in increasing sliding
    velocity" (§4); load phase ``t_ramp_range`` (s). Reversals and breakaway steps
    slide slowly, ``omega_slow_range`` (rad/s); reversals take two periods of 0.5–1 s,
    breakaway steps hold 0.3–0.5 s after a 0.3 s pre-ramp. Vibrations (not in the
    default mix) oscillate inside the LS for 0.6–1 s at a log-uniform frequency in
    ``vibration_hz``.
    """
    n = _check_int(n_manoeuvres, "manoeuvres", 1)
    seed = _check_int(seed, "seed", 0)
    _check_design_ranges(f_n_range=f_n_range, omega_range=omega_range, t_ramp_range=t_ramp_range,
                         omega_slow_range=omega_slow_range, alpha_range_deg=alpha_range_deg, twist_fraction=twist_fraction)
    a_lo, a_hi = alpha_range_deg
    mix = parse_kinds(DEFAULT_KINDS if kinds is None else kinds)
    rng = np.random.default_rng(seed)
    # the paper's ramps first, in the draw order of the ramp-only bench (same seed, same ramps)
    f_n = np.exp(rng.uniform(math.log(f_n_range[0]), math.log(f_n_range[1]), n))
    alpha = np.radians(rng.uniform(a_lo, a_hi, n))
    ramp = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(1)
    omega_peak = (omega_range[0] + (omega_range[1] - omega_range[0]) * ramp) * rng.uniform(0.8, 1.2, n)
    sign_f = rng.choice([-1.0, 1.0], n)
    sign_tau = rng.choice([-1.0, 1.0], n)
    t_ramp = rng.uniform(t_ramp_range[0], t_ramp_range[1], n)
    # then the twists and the manoeuvres that carry sigma0, sigma_z
    alpha[rng.uniform(size=n) < twist_fraction] = 0.5 * math.pi
    names = list(mix)
    kind = np.array([KINDS[names[i]] for i in rng.choice(len(names), size=n, p=[mix[k] for k in names])],
                    dtype=np.int64)
    freq = _slow_kinds(rng, kind, omega_peak, t_ramp, omega_slow_range, vibration_hz)
    return CampaignDesign(f_n=f_n, alpha=alpha, sign_f=sign_f, sign_tau=sign_tau, omega_peak=omega_peak,
                          t_ramp=t_ramp, kind=kind, freq_hz=freq)


def _check_design_ranges(*, alpha_range_deg, twist_fraction, **ranges) -> None:
    for name, (lo, hi) in ranges.items():
        if not (0.0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"design_campaign: parameter '{name}' must satisfy 0 < low <= high, got {(lo, hi)}")
    a_lo, a_hi = alpha_range_deg
    if not (0.0 <= a_lo <= a_hi <= 90.0):
        raise ValueError(f"design_campaign: parameter 'alpha_range_deg' must satisfy 0 <= low <= high <= 90, got {alpha_range_deg}")
    if not (0.0 <= twist_fraction <= 1.0):
        raise ValueError(f"design_campaign: parameter 'twist_fraction' must be in [0, 1], got {twist_fraction!r}")


def _slow_kinds(rng, kind, omega_peak, t_ramp, omega_slow_range, vibration_hz) -> np.ndarray:
    """Reversals, breakaway steps, vibrations: their slow peak velocity and load-phase length
    (in place, the draw order of the former single function), and the vibration frequencies (Hz)."""
    n = kind.size
    slow = kind != _RAMP
    omega_peak[slow] = np.exp(rng.uniform(math.log(omega_slow_range[0]), math.log(omega_slow_range[1]), slow.sum()))
    rev = kind == _REVERSAL
    t_ramp[rev] = 2.0 * rng.uniform(0.5, 1.0, rev.sum())
    brk = kind == _BREAKAWAY
    t_ramp[brk] = T_BREAK_PRE + T_STEP + rng.uniform(0.3, 0.5, brk.sum())
    vib = kind == _VIBRATION
    t_ramp[vib] = rng.uniform(0.6, 1.0, vib.sum())
    freq = np.zeros(n)
    freq[vib] = np.exp(rng.uniform(math.log(vibration_hz[0]), math.log(vibration_hz[1]), vib.sum()))
    return freq


def _check_int(v: Any, name: str, low: int) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or int(v) < low:
        raise ValueError(f"parameter '{name}' must be an integer >= {low}, got {v!r}")
    return int(v)


@njit(cache=True)
def _omega_ss(a, fdir, tdir, g1, f_n, p):
    """Steady sliding velocity (rad/s, >= 0) of the plant under the load (a fdir, a^g1 tdir).

    From the plant's own terms (1)-(2) at ż = ω̇ = 0: |τ_e| = g + σ1 |ω|.
    """
    x = np.zeros(4)
    u = np.empty(3)
    u[0] = a * fdir
    u[1] = _spow(a, g1) * tdir
    u[2] = f_n
    ct, c, g, s1, te, zd, wd, y = slider_terms(x, u, p)
    w = (abs(te) - g) / s1
    return w if w > 0.0 else 0.0


@njit(cache=True)
def _peak_load(fdir, tdir, g1, f_n, omega_peak, p):
    """Load scale a with steady sliding velocity ``omega_peak`` (bisection, in LS units)."""
    lo = 0.0
    hi = 2.0
    while _omega_ss(hi, fdir, tdir, g1, f_n, p) <= omega_peak and hi < 1e9:
        lo = hi
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _omega_ss(mid, fdir, tdir, g1, f_n, p) <= omega_peak:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True)
def _rk4_plant(t, x, h, kind, a_peak, a_break, t_ramp, freq, fdir, tdir, g1, tpre, f_n, p, u, k1, k2, k3, k4, xs):
    """One RK4 step of the slider plant kernel with the load evaluated at the stages."""
    for stage in range(4):
        if stage == 0:
            ts = t
            for i in range(4):
                xs[i] = x[i]
        elif stage == 1:
            ts = t + 0.5 * h
            for i in range(4):
                xs[i] = x[i] + 0.5 * h * k1[i]
        elif stage == 2:
            ts = t + 0.5 * h
            for i in range(4):
                xs[i] = x[i] + 0.5 * h * k2[i]
        else:
            ts = t + h
            for i in range(4):
                xs[i] = x[i] + h * k3[i]
        bench_wrench(ts, kind, a_peak, a_break, t_ramp, freq, fdir, tdir, g1, tpre, u)
        u[2] = f_n
        if stage == 0:
            _PLANT_STEP(ts, xs, u, p, k1)
        elif stage == 1:
            _PLANT_STEP(ts, xs, u, p, k2)
        elif stage == 2:
            _PLANT_STEP(ts, xs, u, p, k3)
        else:
            _PLANT_STEP(ts, xs, u, p, k4)
    for i in range(4):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(parallel=True, cache=True)
def _simulate(kind, f_n, fdir, tdir, g1, tpre, a_peak, a_break, t_ramp, freq, n_samples, starts, dt, hrate, p_plant,
              p_sensor, out_ft, out_tau, out_fn, out_omega, out_substeps):
    """Simulate every manoeuvre (prange) and sample it through the sensor kernel.

    Plant: RK4 on the slider kernel, substeps per sample chosen from
    ``slider_stiffness`` so that h·rate <= ``hrate`` (inside RK4's stability
    interval 2.785). Sensor: the sensor block's kernel, its sample counter set to
    the global sample index so the noise of every sample is distinct.
    """
    m = f_n.size
    for j in prange(m):
        x = np.zeros(4)
        u = np.zeros(3)
        y = np.zeros(8)
        k1 = np.zeros(4)
        k2 = np.zeros(4)
        k3 = np.zeros(4)
        k4 = np.zeros(4)
        xs = np.zeros(4)
        xsen = np.zeros(4)
        xsen_next = np.zeros(4)
        usen = np.zeros(3)
        ysen = np.zeros(3)
        nsub_total = 0
        for k in range(n_samples[j]):
            t = k * dt
            row = starts[j] + k
            bench_wrench(t, kind[j], a_peak[j], a_break[j], t_ramp[j], freq[j], fdir[j], tdir[j], g1, tpre[j], u)
            u[2] = f_n[j]
            _PLANT_OUT(t, x, u, p_plant, y)
            usen[0] = y[0]
            usen[1] = y[1]
            usen[2] = f_n[j]
            xsen[0] = float(row)
            _SENSOR_OUT(t, xsen, usen, p_sensor, ysen)
            _SENSOR_STEP(t, xsen, usen, p_sensor, xsen_next)
            out_ft[row] = ysen[0]
            out_tau[row] = ysen[1]
            out_fn[row] = ysen[2]
            out_omega[row] = x[1]
            # integrate to the next sample; the step follows the current fastest rate
            # (it changes within a sample: the load's CoR, hence g and sigma1, moves)
            tl = t
            t_end = t + dt
            while tl < t_end:
                bench_wrench(tl, kind[j], a_peak[j], a_break[j], t_ramp[j], freq[j], fdir[j], tdir[j], g1, tpre[j], u)
                rate = slider_stiffness(x, u, p_plant)
                h = hrate / rate if rate > 0.0 else dt
                if tl + h >= t_end - 1e-9 * dt:
                    h = t_end - tl
                _rk4_plant(tl, x, h, kind[j], a_peak[j], a_break[j], t_ramp[j], freq[j], fdir[j], tdir[j], g1, tpre[j],
                           f_n[j], p_plant, u, k1, k2, k3, k4, xs)
                tl += h
                nsub_total += 1
        out_substeps[j] = nsub_total


@njit(parallel=True, cache=True)
def _peak_loads(fdir, tdir, g1, f_n, omega_peak, p):
    out = np.empty(f_n.size)
    for j in prange(f_n.size):
        out[j] = _peak_load(fdir[j], tdir[j], g1, f_n[j], omega_peak[j], p)
    return out


def _range_limit(fdir: np.ndarray, tdir: np.ndarray, g1: float) -> np.ndarray:
    """Largest load scale whose wrench stays within ``_RANGE_USE`` of the sensor range."""
    with np.errstate(divide="ignore"):
        a_f = np.where(np.abs(fdir) > 0, _RANGE_USE * SENSOR_RANGE_F_T / np.abs(fdir), np.inf)
        a_t = np.where(np.abs(tdir) > 0, (_RANGE_USE * SENSOR_RANGE_TAU / np.abs(tdir)) ** (1.0 / g1), np.inf)
    return np.minimum(a_f, a_t)


#: Samples per duration group of the batch bench: manoeuvres whose sample counts round
#: up to the same multiple share one diagram (its duration), each run cut to its own length.
BENCH_GROUP_SAMPLES = 50
#: The bench diagram (slider + sensor + bench_load), shipped in diagrams/paper/.
BENCH_DIAGRAM = "paper/bench"
_BENCH_LOG = ("sensor.f_t_m", "sensor.tau_m", "sensor.f_n_m", "slider.omega")
BENCHES = ("batch", "rk4")


def synthetic_campaign(
    n_manoeuvres: int = 1342,
    seed: int = 0,
    *,
    truth: dict[str, float] | None = None,
    J: float | None = None,
    c_tilde_max: float | None = None,
    noise: bool = True,
    dt: float = 0.002,
    hrate: float = 1.0,
    design: CampaignDesign | None = None,
    sensor_range: bool = True,
    bench: str = "batch",
    workers: int | None = None,
    executor: Any = None,
    **design_kw: Any,
) -> Campaign:
    """Simulate the paper's bench: sliding manoeuvres of the slider plant, sampled by the sensor.

    Parameters
    ----------
    n_manoeuvres : int
        Number of manoeuvres (default 1342, as the paper's Figure 5).
    seed : int
        Seeds both the manoeuvre design and the sensor noise.
    truth : dict, optional
        True contact parameters (any of :data:`PARAM_NAMES`, and ``zeta``);
        default Table 1.
    J, c_tilde_max : float, optional
        Slider inertia (kg·m²) and CoR saturation; default the slider block's
        (7.4e-4 kg·m², 1.5).
    noise : bool
        Sensor noise on f_t, τ, f_n (the sensor block's default standard
        deviations, 0.1/3 N and 0.002/3 N·m); False for noiseless data.
    dt : float
        Sample period (s), default 0.002 (500 Hz).
    hrate : float
        ``bench="rk4"`` only: plant RK4 substep bound, h · (fastest rate of
        ``slider_stiffness``) <= hrate.
    design : CampaignDesign, optional
        Manoeuvre design; default :func:`design_campaign` (``design_kw`` are
        passed to it: ``kinds``, ``twist_fraction``, ``f_n_range``, ``omega_range`` ...).
    sensor_range : bool
        Limit every peak load to 80 % of the sensor range (default True; False
        reproduces the unlimited bench, whose forces no fingertip sensor measures).
    bench : {"batch", "rk4"}
        ``"batch"`` (default): the bench diagram ``diagrams/paper/bench.yaml``
        (slider, sensor, bench_load) run by :class:`slipsim.diagrams.batch.Batch`,
        one case per manoeuvre (its load parameters and its own noise seed).
        ``"rk4"``: the reference loop of this module (fixed-rate RK4 on the
        slider kernel, manoeuvres in prange), kept to check the diagram path
        against an integration that does not go through the diagram simulator.
    workers, executor :
        ``bench="batch"``: where the runs go, as for ``slipsim montecarlo``:
        an executor of :func:`slipsim.diagrams.batch.make_executor`, or
        ``workers`` (None every core, 1 this process).

    Returns
    -------
    Campaign
        With ``meta``: ``truth.<name>``, ``J``, ``c_tilde_max``, ``seed``,
        ``noise``, ``sim_seconds``, ``max_abs_f_t``, ``max_abs_tau``,
        ``range_limited`` (manoeuvres slowed by the range), ``n_<kind>``
        (manoeuvres of each kind); ``plant_substeps`` (rk4 only).
    """
    kw = _plant_params(truth, J, c_tilde_max, dt, hrate, bench)
    plant = _slider_factory(**kw)
    if design is None:
        design = design_campaign(n_manoeuvres, seed, **design_kw)
    t0 = _time.perf_counter()
    lo = _bench_loads(design, plant, sensor_range)
    n_samples = np.floor(manoeuvre_duration(design.t_ramp) / dt + 1e-9).astype(np.int64) + 1
    starts = np.concatenate([[0], np.cumsum(n_samples)]).astype(np.int64)
    extra: dict[str, float] = {}
    if bench == "rk4":
        f_t, tau, f_n, omega, nsub = _run_rk4(lo, design, plant, n_samples, starts, seed, noise, dt, hrate)
        extra["plant_substeps"] = float(nsub.sum())
    else:
        f_t, tau, f_n, omega = _run_batch(lo, design, kw, n_samples, starts, seed, noise, dt, workers, executor)
    extra["sim_seconds"] = round(_time.perf_counter() - t0, 3)
    n = int(starts[-1])
    # campaign clock: manoeuvres one after another
    offs = np.concatenate([[0.0], np.cumsum(n_samples[:-1] * dt)])
    t = np.repeat(offs, n_samples) + (np.arange(n) - np.repeat(starts[:-1], n_samples)) * dt
    man = np.repeat(np.arange(design.f_n.size, dtype=np.int64), n_samples)
    meta = _campaign_meta(plant.param_values, seed, noise, extra, f_t, tau, lo["limited"], design.kinds())
    return Campaign(t=t, manoeuvre=man, f_n=f_n, f_t=f_t, tau=tau, omega=omega, starts=starts, meta=meta,
                    source=f"<synthetic campaign seed={seed}>")


def _plant_params(truth, J, c_tilde_max, dt, hrate, bench) -> dict[str, Any]:
    """The slider's parameters of the bench from :func:`synthetic_campaign`'s arguments (checked)."""
    if not (isinstance(dt, (int, float)) and 0 < dt < 1):
        raise ValueError(f"synthetic_campaign: parameter 'dt' must be in (0, 1) s, got {dt!r}")
    if not (0 < hrate <= 2.7):
        raise ValueError(f"synthetic_campaign: parameter 'hrate' must be in (0, 2.7], got {hrate!r}")
    if bench not in BENCHES:
        raise ValueError(f"synthetic_campaign: parameter 'bench' must be one of {', '.join(BENCHES)}, got {bench!r}")
    kw: dict[str, Any] = dict(truth or {})
    bad = [k for k in kw if k not in PARAM_NAMES + ("zeta",)]
    if bad:
        raise ValueError(f"synthetic_campaign: unknown parameter(s) {bad} in 'truth' (known: {PARAM_NAMES})")
    if J is not None:
        kw["J"] = J
    # the bench's truth saturates its CoR as the identified estimator does (1.5 unless
    # given), not at the slider's Coulomb default of 10 (blocks/paper/slider.py)
    kw["c_tilde_max"] = 1.5 if c_tilde_max is None else c_tilde_max
    return kw


def _campaign_meta(pv, seed, noise, extra, f_t, tau, limited, kind) -> dict[str, float]:
    """The campaign's ``# key = value`` metadata: the truth, the bench, the extremes, the mix."""
    meta = {f"truth.{k}": float(pv[k]) for k in PARAM_NAMES}
    meta["truth.zeta"] = float(pv["zeta"])
    meta.update({"J": float(pv["J"]), "c_tilde_max": float(pv["c_tilde_max"]), "seed": float(seed),
                 "noise": 1.0 if noise else 0.0, "sim_seconds": extra.pop("sim_seconds"), **extra,
                 "max_abs_f_t": float(np.abs(f_t).max()), "max_abs_tau": float(np.abs(tau).max()),
                 "range_limited": float(limited.sum())})
    meta.update({f"n_{k}": float(np.sum(kind == v)) for k, v in KINDS.items()})
    return meta


def _bench_loads(design: CampaignDesign, plant: Any, sensor_range: bool) -> dict[str, np.ndarray]:
    """Per manoeuvre, the bench_load parameters: the path (f_dir, tau_dir, g1), the peak and
    breakaway load scales (from the plant's steady sliding), the pre-twist; ``limited``:
    manoeuvres slowed to stay inside the sensor range."""
    m = design.f_n.size
    p_plant = plant.kernel.p
    pc = p_plant[p_plant.size - _PACK_SIZE:]
    # load direction in SI from the LS-normalised direction
    ftm = np.array([nb_ftmax(f, pc) for f in design.f_n])
    tqm = np.array([nb_taumax(f, pc) for f in design.f_n])
    fdir = design.sign_f * np.cos(design.alpha) * ftm
    tdir = design.sign_tau * np.sin(design.alpha) * tqm
    g1 = float(plant.param_values["gamma"]) + 1.0
    a_peak = _peak_loads(fdir, tdir, g1, design.f_n, design.omega_peak, p_plant)
    a_break = _peak_loads(fdir, tdir, g1, design.f_n, np.full(m, 1e-9), p_plant)
    limited = np.zeros(m, dtype=bool)
    if sensor_range:
        a_max = _range_limit(fdir, tdir, g1)
        # a manoeuvre slides slower rather than leave the range (but still slides: >= 2 % past breakaway)
        limited = a_peak > a_max
        a_peak = np.where(limited, np.maximum(a_max, 1.02 * a_break), a_peak)
    # above the sensor's torque noise (its default std, so noisy and noiseless campaigns
    # share the same manoeuvres) as well as a fraction of the LS torque
    std_tau = float(_SENSOR_TYPE.param("std_tau").default)
    tpre = design.sign_tau * np.maximum(A_PRETWIST * tqm, 4.0 * std_tau)
    freq = np.zeros(m) if design.freq_hz is None else np.ascontiguousarray(design.freq_hz, dtype=np.float64)
    return {"kind": np.ascontiguousarray(design.kinds()), "f_n": np.ascontiguousarray(design.f_n, dtype=float),
            "fdir": fdir, "tdir": tdir, "g1": g1, "a_peak": a_peak, "a_break": a_break,
            "t_ramp": np.ascontiguousarray(design.t_ramp, dtype=float), "freq": freq, "tpre": tpre,
            "limited": limited}


def _run_rk4(lo, design, plant, n_samples, starts, seed, noise, dt, hrate):
    """The reference bench: :func:`_simulate` (RK4, prange); the sensor's sample counter
    is the campaign's global sample index (distinct noise per sample)."""
    sen = _sensor_factory(seed=int(seed)) if noise else _sensor_factory(std_f_t=0.0, std_tau=0.0, std_f_n=0.0)
    n = int(starts[-1])
    f_t, tau, f_n, omega = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    nsub = np.zeros(design.f_n.size, dtype=np.int64)
    _simulate(lo["kind"], lo["f_n"], lo["fdir"], lo["tdir"], lo["g1"], lo["tpre"], lo["a_peak"], lo["a_break"],
              lo["t_ramp"], lo["freq"], n_samples, starts, float(dt), float(hrate), plant.kernel.p, sen.kernel.p,
              f_t, tau, f_n, omega, nsub)
    return f_t, tau, f_n, omega, nsub


def bench_diagram(plant_params: dict[str, Any], *, noise: bool = True, dt: float = 0.002):
    """The bench diagram (``diagrams/paper/bench.yaml``) with the slider's truth
    (``plant_params``: slider parameters), the sensor at ``dt`` (s) and its noise on
    or off, logging the sensed wrench and the true ω at every sample."""
    from slipsim.diagrams import load

    d = load(BENCH_DIAGRAM)
    values: dict[str, Any] = {f"slider.{k}": float(v) for k, v in plant_params.items()}
    values.update({"sensor.dt": float(dt), "bench.gamma": float(plant_params.get("gamma", d.effective_params["slider"].get(
        "gamma", _slider_factory().param_values["gamma"])))})
    if not noise:
        values.update({"sensor.std_f_t": 0.0, "sensor.std_tau": 0.0, "sensor.std_f_n": 0.0})
    return d.with_params(values).replace(base_step=float(dt), log=list(_BENCH_LOG))


def bench_cases(lo: dict[str, np.ndarray], seed: int, index: Sequence[int] | np.ndarray) -> list:
    """One :class:`~slipsim.diagrams.batch.Case` per manoeuvre: its bench_load parameters
    and a noise seed drawn from (campaign seed, manoeuvre index)."""
    from slipsim.diagrams.batch import Case

    out = []
    for j in index:
        j = int(j)
        # distinct, reproducible noise per manoeuvre (< 2^52 as diagram seeds must be)
        s = int(np.random.SeedSequence([int(seed), j]).generate_state(1, np.uint64)[0] >> np.uint64(13))
        out.append(Case(j, {"bench.kind": int(lo["kind"][j]), "bench.f_n": float(lo["f_n"][j]),
                            "bench.f_dir": float(lo["fdir"][j]), "bench.tau_dir": float(lo["tdir"][j]),
                            "bench.a_peak": float(lo["a_peak"][j]), "bench.a_break": float(lo["a_break"][j]),
                            "bench.t_ramp": float(lo["t_ramp"][j]), "bench.freq_hz": float(lo["freq"][j]),
                            "bench.tau_pre": float(lo["tpre"][j])}, s))
    return out


def _manoeuvre_samples(t, signals, case):
    """Batch reduce (module level: runs in the workers): the logged samples of the
    manoeuvre's own length, as (f_t, tau, f_n, omega)."""
    dt = float(t[1] - t[0])
    n = int(math.floor(manoeuvre_duration(case.params["bench.t_ramp"]) / dt + 1e-9)) + 1
    return tuple(np.array(signals[k][:n]) for k in _BENCH_LOG)


def _run_batch(lo, design, plant_params, n_samples, starts, seed, noise, dt, workers, executor):
    """The bench diagram run by the batch API: one Batch per duration group (the
    diagram's duration is the group's longest manoeuvre), the same executor for all."""
    from slipsim.diagrams.batch import Batch, make_executor

    d = bench_diagram(plant_params, noise=noise, dt=dt)
    ex = executor if executor is not None else make_executor(workers=workers)
    n = int(starts[-1])
    cols = [np.empty(n) for _ in _BENCH_LOG]
    group = -(-(n_samples - 1) // BENCH_GROUP_SAMPLES) * BENCH_GROUP_SAMPLES
    try:
        for g in np.unique(group):
            idx = np.flatnonzero(group == g)
            batch = Batch(d.replace(duration=float(g) * dt))
            for rec in batch.run(bench_cases(lo, seed, idx), reduce=_manoeuvre_samples, executor=ex):
                if not rec.ok:
                    raise RuntimeError(f"bench manoeuvre {rec.index} (kind {int(lo['kind'][rec.index])}) stopped "
                                       f"at t = {rec.t_stop:.4g} s: {rec.error}")
                s = slice(starts[rec.index], starts[rec.index + 1])
                for col, v in zip(cols, rec.value):
                    col[s] = v
    finally:
        if executor is None:
            ex.close()
    return tuple(cols)
