"""Initial guesses of the contact parameters for :func:`~slipsim.analysis.paper.identification.identify`.

Three steps, each cheap against the fit itself:

* :func:`initial_guess` reads γ and μ δ from the dry friction torque of the pure
  twists across f_n, and rough values from two single manoeuvres (the paper's
  initial guess, §4): a near-pure twist and a near-translation in the upper half of
  f_n, their sliding lines (β_A; δ when there are no twists), a stick phase (σ0, σ_z);
  μ from the near-translations' dry force (without twists: along a two-manoeuvre cost).
* :func:`refine_guess` moves (σ0, σ_z) to the lowest cost on a joint log grid
  (one stick phase confounds them; σ_z can come out decades off).
* :func:`multistart_guess` starts from a log grid of (β_A, σ0, σ_z) around that
  guess on an evenly spread subset of manoeuvres, polishes the best few with the
  bounded least squares (wide bounds) and returns the lowest: a guess that one
  manoeuvre put outside the fit's bounds (a factor 10 around it) comes back.

:func:`offset_guess` (the truth moved by a fraction) is for synthetic campaigns only.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from slipsim.analysis.paper.campaign_io import Campaign
from slipsim.analysis.paper.identification import (
    PARAM_NAMES, PHYSICAL_BOUNDS, ObserverCost, _check_params, identify,
)
from slipsim.blocks.paper.contact import contact_params

__all__ = ["initial_guess", "refine_guess", "multistart_guess", "offset_guess"]


def _sliding_ramp(c: Campaign, j: int):
    """(slice, |ω|, mask of the sliding line, index of the peak) of manoeuvre j: the load
    ramp before the peak of |ω|, samples with |ω| between 50 % and 90 % of the peak."""
    s = slice(c.starts[j], c.starts[j + 1])
    w = np.abs(c.omega[s])
    k = int(np.argmax(w))
    idx = np.arange(w.size)
    return s, w, (w > 0.5 * w[k]) & (w < 0.9 * w[k]) & (idx < k), k


def _pick_manoeuvres(c: Campaign) -> tuple[int, int]:
    """(rotational, translational): among the manoeuvres sliding clearly with f_n in the upper
    half, the largest and the smallest median |τ|/|f_t| while sliding (the rotational one with a
    rising |τ| line: a noisy short ramp can fall, and its slope then gives β_A at its bound)."""
    ratios = np.full(c.n_manoeuvres, np.nan)
    fns = np.zeros(c.n_manoeuvres)
    for j in range(c.n_manoeuvres):
        s, w, sl, k = _sliding_ramp(c, j)
        if w.size < 20 or w[k] <= 0 or sl.sum() < 10:
            continue
        ratios[j] = np.median(np.abs(c.tau[s][sl]) / np.maximum(np.abs(c.f_t[s][sl]), 1e-12))
        fns[j] = np.median(c.f_n[s])
    ok = np.flatnonzero(np.isfinite(ratios))
    if ok.size == 0:
        raise ValueError(f"{c.source}: no manoeuvre slides clearly (|omega| never well above 0); cannot guess")
    strong = ok[fns[ok] >= np.median(fns[ok])]
    by_ratio = strong[np.argsort(-ratios[strong])]
    rising = [j for j in by_ratio[:20] if _sliding_line(c, int(j), c.tau)[1] > 0]
    return int(rising[0] if rising else by_ratio[0]), int(strong[np.argmin(ratios[strong])])


def _sliding_line(c: Campaign, j: int, signal: np.ndarray) -> tuple[float, float, float]:
    """(intercept, slope, median f_n) of |signal| = a + b |ω| on manoeuvre j's sliding line."""
    s, w, sl, k = _sliding_ramp(c, j)
    A = np.column_stack([np.ones(sl.sum()), w[sl]])
    coef, *_ = np.linalg.lstsq(A, np.abs(signal[s][sl]), rcond=None)
    return float(coef[0]), float(coef[1]), float(np.median(c.f_n[s]))


def _stick_phase(c: Campaign, j: int, a_t: float, sigma1: float, notes: dict) -> tuple[float, float]:
    """(σ0, σ_z) from the stick phase of manoeuvre j (NaN where not resolved); fills ``notes``.

    Ramp up to |ω| = 10 % of its peak, |τ| above 3 noise levels and below the sliding
    line's intercept ``a_t``: |τ| = σ0 |θ| + (σ_z + σ1)|ω|, θ = ∫ω dt (presliding, z ≈ θ).
    When the spring term explains < 10 % of the torque (the damper dominates),
    σ_z from |τ| ≈ (σ_z + σ1)|ω| and σ0 = σ_z / 0.1 s (an assumed time constant).
    """
    s, w, sl, k = _sliding_ramp(c, j)
    t = c.t[s] - c.t[s][0]
    om = c.omega[s]
    tq = c.tau[s]
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t))])
    onset = int(np.argmax(w > 0.1 * w[k]))  # the slider leaves the presliding regime
    n_rest = max(5, int(np.sum(np.abs(om[: max(onset, 1)]) < 1e-12)))
    noise = float(np.std(tq[:n_rest])) if n_rest < tq.size else 0.0
    a_ref = max(a_t, 6 * noise, 1e-9)
    stick = np.arange(onset)
    stick = stick[(np.abs(tq[stick]) > 3 * noise + 1e-12) & (np.abs(tq[stick]) < a_ref)]
    if stick.size < 5:
        return float("nan"), float("nan")
    A = np.column_stack([np.abs(theta[stick]), np.abs(om[stick])])
    coef, *_ = np.linalg.lstsq(A, np.abs(tq[stick]), rcond=None)
    s0, sz = float(coef[0]), float(coef[1]) - sigma1
    share = s0 * np.abs(theta[stick]).sum() / max(np.abs(tq[stick]).sum(), 1e-300)
    if s0 > 0 and sz > 0 and share > 0.1:
        notes["sigma0"] = notes["sigma_z"] = (f"manoeuvre {j}: stick phase |tau| = sigma0 |theta| + (sigma_z + sigma1) "
                                              f"|omega| ({stick.size} samples)")
        return s0, sz
    sz = float(np.median(np.abs(tq[stick]) / np.maximum(np.abs(om[stick]), 1e-12))) - sigma1
    if sz <= 0:
        return float("nan"), float("nan")
    notes["sigma_z"] = (f"manoeuvre {j}: stick phase |tau| = (sigma_z + sigma1) |omega| ({stick.size} samples; "
                        f"the spring term is not resolved)")
    notes["sigma0"] = "sigma_z / 0.1 s (assumed presliding time constant (sigma_z + sigma1)/sigma0)"
    return sz / 0.1, sz


def _weighted_line(x: np.ndarray, y: np.ndarray, w: np.ndarray, passes: int = 5) -> tuple[np.ndarray, float, int]:
    """(coefficients (a, b) of y = a + b x, standard error of b, points kept): weighted least squares,
    points beyond 3 robust deviations of the weighted residual dropped and the fit repeated."""
    keep = np.isfinite(y) & (w > 0)
    coef, se = np.array([np.nan, np.nan]), math.inf
    for _ in range(passes):
        if keep.sum() < 3:
            return coef, math.inf, int(keep.sum())
        sw = np.sqrt(w[keep])
        X = np.column_stack([np.ones(keep.sum()), x[keep]])
        coef, *_ = np.linalg.lstsq(X * sw[:, None], y[keep] * sw, rcond=None)
        r = (y - coef[0] - coef[1] * x) * np.sqrt(w)
        mad = 1.4826 * float(np.median(np.abs(r[keep])))
        keep = np.isfinite(y) & (w > 0) & (np.abs(r) <= 3.0 * mad)
    X = np.column_stack([np.ones(keep.sum()), x[keep]])
    try:
        se = mad * math.sqrt(float(np.linalg.inv((X * w[keep][:, None]).T @ X)[1, 1]))
    except np.linalg.LinAlgError:
        pass
    return coef, se, int(keep.sum())


def _sliding_lines(c: Campaign) -> dict[str, np.ndarray]:
    """Per clearly sliding manoeuvre: median f_n (N), the sliding lines' intercepts and slopes of
    τ·sign(ω) and |f_t| against |ω| (:func:`_sliding_ramp`), the standard error of the torque's
    intercept, and the medians of |f_t|/f_n and |τ|/|f_t| while sliding."""
    rows = []
    for j in range(c.n_manoeuvres):
        s, w, sl, k = _sliding_ramp(c, j)
        if w.size < 20 or w[k] <= 0 or sl.sum() < 10:
            continue
        fn = float(np.median(c.f_n[s][sl]))
        A = np.column_stack([np.ones(sl.sum()), w[sl]])
        # τ signed by ω (friction follows the slide): noise cannot bias it up as it would |τ|
        tq, ft = c.tau[s][sl] * np.sign(c.omega[s][sl]), np.abs(c.f_t[s][sl])
        (a_t, b_t), *_ = np.linalg.lstsq(A, tq, rcond=None)
        (a_f, b_f), *_ = np.linalg.lstsq(A, ft, rcond=None)
        res = tq - A @ np.array([a_t, b_t])
        se_a = math.sqrt(float(res @ res) / max(sl.sum() - 2, 1) * float(np.linalg.inv(A.T @ A)[0, 0]))
        rows.append((fn, a_t, b_t, se_a, a_f, b_f, float(np.median(ft)) / max(fn, 1e-12),
                     float(np.median(np.abs(tq) / np.maximum(ft, 1e-12)))))
    names = ("f_n", "a_tau", "b_tau", "se_a_tau", "a_f", "b_f", "f_ratio", "tau_ratio")
    return {k: np.array(v, dtype=float) for k, v in zip(names, zip(*rows))} if rows else {}


def _dry_levels(c: Campaign, c_tilde_max: float, zeta: float | None = None) -> dict[str, Any] | None:
    """γ, μ δ from the dry friction torque of the (near-)pure twists across f_n and μ from the
    near-translations' dry force, or None.

    On a twist (c~ = 0) the sliding line's intercept is g(f_n, 0) = τ*(0) τ_max (18), with
    τ_max = μ ζ δ f_n^(γ+1) (4): ln a = ln(τ*(0) μ ζ δ) + (1 + γ) ln f_n over the twists of
    the campaign gives γ (which no single manoeuvre shows) and μ δ. Twists: median |f_t|/f_n
    while sliding below 5 % of its 90th percentile over the manoeuvres (no parameter needed).
    Each intercept is weighted by its own precision (a fast ramp has few sliding samples);
    lines that do not rise and outliers are dropped. μ: the median over the 10 % of the
    manoeuvres with the smallest |τ|/|f_t| (at least 5) of their |f_t| intercept
    f*(c~m) μ f_n (3), (5), the CoR taken at the estimator's saturation c~m, as for their
    slope in :func:`initial_guess`. The wrench is low-passed at 20 Hz first (as the friction
    criterion's). ``zeta``: the pressure factor ζ (default Table 1's). None with fewer than 10
    usable twists or f_n spanning less than a factor 1.5.
    """
    from slipsim.analysis.paper.identification import prefilter
    from slipsim.blocks.paper.contact import ls_functions, max_torque

    L = _sliding_lines(prefilter(c, 20.0))
    if not L:
        return None
    fn, a = L["f_n"], L["a_tau"]
    # a sliding line rises (σ1 > 0): a falling one is a ramp too short for its noise
    twist = (L["f_ratio"] < 0.05 * np.percentile(L["f_ratio"], 90)) & (a > 0) & (L["b_tau"] > 0) & (fn > 0)
    if twist.sum() < 10 or fn[twist].max() < 1.5 * fn[twist].min():
        return None
    coef, se_g, n = _weighted_line(np.log(fn[twist]), np.log(a[twist]),
                                   (a[twist] / np.maximum(L["se_a_tau"][twist], 1e-300)) ** 2)
    if n < 10 or not np.all(np.isfinite(coef)):
        return None
    zeta = float(contact_params().zeta if zeta is None else zeta)
    unit = float(ls_functions(0.0, zeta=zeta)[1]) * float(max_torque(1.0, contact_params(mu=1.0, delta=1.0, zeta=zeta)))
    ok = np.flatnonzero((L["a_f"] > 0) & (L["b_f"] > 0) & (fn > 0))
    tr = ok[np.argsort(L["tau_ratio"][ok])[: max(5, ok.size // 10)]]
    mu = float(np.median(L["a_f"][tr] / fn[tr])) / float(ls_functions(c_tilde_max, zeta=zeta)[0]) if tr.size else math.nan
    return {"gamma": float(coef[1]) - 1.0, "mu_delta": math.exp(float(coef[0])) / unit, "twists": n,
            "gamma_se": se_g, "f_n": (float(fn[twist].min()), float(fn[twist].max())), "mu": mu,
            "translations": int(tr.size)}


def initial_guess(campaign: Campaign, *, c_tilde_max: float = 1.5, zeta: float | None = None,
                  cost_options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Rough parameters from the twists' dry friction and two single manoeuvres (the paper's initial guess, §4).

    * γ and μ δ: the dry friction torque of the pure twists across f_n
      (:func:`_dry_levels`); without enough twists γ = 1/6 (the middle of (0, 1/3))
      and δ from the ratio of two sliding slopes, below.
    * The rotational and translational manoeuvres: :func:`_pick_manoeuvres`; their sliding
      lines |signal| = a + b|ω| (:func:`_sliding_line`; bristles settled, z = g/σ0).
    * Without the twists' μ δ: the contact radius from the ratio of the slopes (17):
      rotational d|τ|/d|ω| = (π/2) ρ_r⁴ β_A, translational d|f_t|/d|ω| = σ1(c~m)/c =
      π ρ_t³ β_A (c~m² + 1/2)/c~m, with ρ_r/ρ_t = (f_n,r/f_n,t)^γ: ρ_t, then δ = ρ_t / f_n,t^γ.
      (One slope off by 1.5x, as a ramp's inertia and σ_z ż can make it, and a wrong γ put
      δ 2.6x and β_A 10x off on a noiseless campaign: the fit then ended in another basin.)
    * β_A from the rotational slope at ρ_r = δ f_n,r^γ.
    * σ0, σ_z: the rotational manoeuvre's stick phase (:func:`_stick_phase`); last resort
      the geometric middle of their bounds.
    * μ: with the twists, the near-translations' dry force (:func:`_dry_levels`), and
      δ = μδ/μ; otherwise the minimum of the cost (32) of the two manoeuvres alone along μ
      (log grid 0.05..3; along it the cost of a noisy pair can fall to the bound).

    Returns ``params`` (clipped into :data:`PHYSICAL_BOUNDS`), ``rotational``/``translational``
    (manoeuvre indices), ``twists`` (the dry-level fit or None) and ``notes`` (how each value
    was obtained). Raises ValueError when no manoeuvre slides clearly.
    """
    zeta = float(contact_params().zeta if zeta is None else zeta)
    c = campaign
    j_rot, j_tr = _pick_manoeuvres(c)
    dry = _dry_levels(c, c_tilde_max, zeta)
    a_t, b_t, fn_r = _sliding_line(c, j_rot, c.tau)
    _, b_f, fn_t = _sliding_line(c, j_tr, c.f_t)
    sigma1 = max(b_t, 1e-12)
    lo_g, hi_g = PHYSICAL_BOUNDS["gamma"]
    if dry is not None:
        gamma = min(max(dry["gamma"], lo_g), hi_g)
        notes = {"gamma": (f"{dry['twists']} pure twists, f_n {dry['f_n'][0]:.3g}..{dry['f_n'][1]:.3g} N: dry torque "
                           f"g(f_n, 0) = mu zeta delta f_n^(1+gamma) (4), (18) (gamma s.e. {dry['gamma_se']:.2g})")}
        notes["delta"] = f"mu*delta = {dry['mu_delta']:.4g} m of the twists' dry torque, divided by mu"
    else:
        gamma = 1.0 / 6.0
        notes = {"gamma": "middle of (0, 1/3): too few pure twists across f_n to see it"}
        cm = c_tilde_max
        rho_t = (b_t / b_f) * 2.0 * (cm * cm + 0.5) / cm / (fn_r / fn_t) ** (4 * gamma)
        notes["delta"] = (f"manoeuvres {j_rot} (rotational, f_n = {fn_r:.3g} N) and {j_tr} (translational, "
                          f"f_n = {fn_t:.3g} N): ratio of the sliding slopes {b_t:.4g} N*m*s/rad, {b_f:.4g} N*s/rad "
                          f"gives rho = {rho_t:.4g} m")
    notes["beta_a"] = f"manoeuvre {j_rot}: slope d|tau|/d|omega| = (pi/2) rho^4 beta_A"

    def contact_at(mu: float) -> dict[str, float]:
        delta = dry["mu_delta"] / mu if dry is not None else rho_t / fn_t**gamma
        return {"mu": mu, "delta": delta, "beta_a": 2.0 * sigma1 / (math.pi * (delta * fn_r**gamma) ** 4)}

    sigma0, sigma_z = _stick_phase(c, j_rot, a_t, sigma1, notes)
    raw = {"mu": 0.5, "beta_a": 0.0, "sigma0": sigma0, "sigma_z": sigma_z, "delta": 0.0, "gamma": gamma}

    def clipped(values: dict[str, float]) -> dict[str, float]:
        out = {}
        for k, v in values.items():
            lo, hi = PHYSICAL_BOUNDS[k]
            out[k] = float(min(max(v, lo), hi)) if math.isfinite(v) else float(math.sqrt(lo * hi))
        return out

    if dry is not None and math.isfinite(dry["mu"]) and dry["mu"] > 0:
        params = clipped({**raw, **contact_at(dry["mu"])})
        notes["mu"] = (f"{dry['translations']} near-translations (smallest |tau|/|f_t|): dry force f*(c~m) mu f_n "
                       f"of their sliding lines")
    else:
        pair = ObserverCost(c.subset(sorted({j_rot, j_tr})), c_tilde_max=c_tilde_max, zeta=zeta, **(cost_options or {}))
        grid = np.geomspace(PHYSICAL_BOUNDS["mu"][0], PHYSICAL_BOUNDS["mu"][1], 25)
        candidates = [clipped({**raw, **contact_at(float(m))}) for m in grid]
        vals = [pair(p) for p in candidates]
        params = candidates[int(np.argmin(vals))]
        notes["mu"] = (f"manoeuvres {j_rot}, {j_tr}: minimum of their cost (32) along mu (25-point log grid"
                       + (", delta = mu*delta / mu, beta_a from the slope at each)" if dry is not None else ")"))
    return {"params": params, "rotational": j_rot, "translational": j_tr, "twists": dry, "notes": notes}


def refine_guess(cost: ObserverCost, guess: dict[str, float], *, decades: tuple[float, float] = (1.5, 3.0),
                 points: tuple[int, int] = (7, 9)) -> dict[str, Any]:
    """The guess with (σ0, σ_z) moved to the lowest cost on a joint log grid around it.

    :func:`initial_guess` reads σ0, σ_z from one stick phase, where σ_z and the spring
    term are confounded (σ_z can come out decades off, outside the fit's bounds, a
    factor around the guess). The grid spans ``decades`` = (σ0's, σ_z's) either side
    with ``points`` values each (within :data:`PHYSICAL_BOUNDS`); joint, because the
    two trade against each other (a stiff spring makes up for a large damper: one
    parameter at a time walks off along that ridge). β_A, σ0, σ_z reuse the CoR
    estimator's outputs, so the grid is cheap. Returns ``{"params", "notes"}``.
    """
    if not (min(decades) > 0 and min(points) >= 3):
        raise ValueError(f"refine_guess: 'decades' must be > 0 and 'points' >= 3, got {decades!r}, {points!r}")
    p = _check_params(guess, "refine_guess")
    grids = []
    for k, d, n in zip(("sigma0", "sigma_z"), decades, points):
        lo, hi = PHYSICAL_BOUNDS[k]
        grids.append(np.unique(np.clip(p[k] * np.logspace(-d, d, int(n)), lo, hi)))
    best = (math.inf, p["sigma0"], p["sigma_z"])
    for s0 in grids[0]:
        for sz in grids[1]:
            v = cost(dict(p, sigma0=float(s0), sigma_z=float(sz)))
            if v < best[0]:
                best = (v, float(s0), float(sz))
    notes = {k: f"{p[k]:.4g} -> {v:.4g}: lowest cost on a {grids[0].size} x {grids[1].size} log grid of (sigma0, sigma_z)"
             for k, v in (("sigma0", best[1]), ("sigma_z", best[2]))}
    p.update(sigma0=best[1], sigma_z=best[2])
    return {"params": p, "notes": notes}


def multistart_guess(cost: ObserverCost, guess: dict[str, float], *, manoeuvres: int = 60,
                     factors: dict[str, tuple[float, ...]] | None = None, polish: int = 2, maxiter: int = 12,
                     bound_factor: float = 100.0, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The lowest of a few fits from a log grid around ``guess``, on a subset of the campaign.

    The grid multiplies β_A, σ0, σ_z by ``factors`` (default β_A and σ_z by 1/10 .. 10,
    σ0 by 1/3 .. 3; the single-manoeuvre rules put these furthest off: β_A from one slope,
    σ_z from one stick phase), evaluated on ``manoeuvres`` evenly spread manoeuvres
    (β_A, σ0, σ_z reuse the CoR estimator's outputs: a grid point costs one replay). The
    ``polish`` best distinct points are each fitted there by :func:`identify` (all six
    free, bounds ``bound_factor`` around the start, at most ``maxiter`` Jacobians); the
    lowest fitted cost wins. Returns ``{"params", "notes", "starts"}`` (``starts``: the
    polished start points with their fitted cost).
    """
    if isinstance(manoeuvres, bool) or not isinstance(manoeuvres, (int, np.integer)) or manoeuvres < 2:
        raise ValueError(f"multistart_guess: parameter 'manoeuvres' must be an integer >= 2, got {manoeuvres!r}")
    if isinstance(polish, bool) or not isinstance(polish, (int, np.integer)) or polish < 1:
        raise ValueError(f"multistart_guess: parameter 'polish' must be an integer >= 1, got {polish!r}")
    p0 = _check_params(guess, "multistart_guess")
    fac = {"beta_a": (0.1, 0.3, 1.0, 3.0, 10.0), "sigma0": (1 / 3, 1.0, 3.0), "sigma_z": (0.1, 0.3, 1.0, 3.0, 10.0)}
    fac.update(factors or {})
    m = cost.campaign.n_manoeuvres
    sub = cost.on(cost.campaign.subset(np.unique(np.linspace(0, m - 1, min(int(manoeuvres), m)).round().astype(np.int64))))
    names = tuple(fac)
    grid = []
    for combo in np.array(np.meshgrid(*[fac[k] for k in names], indexing="ij")).reshape(len(names), -1).T:
        p = dict(p0)
        for k, f in zip(names, combo):
            lo, hi = PHYSICAL_BOUNDS[k]
            p[k] = float(min(max(p0[k] * f, lo), hi))
        grid.append((sub(p), p))
    grid.sort(key=lambda cp: cp[0])
    starts = []
    for c0, p in grid[: int(polish)]:
        r = identify(sub, p, maxiter=int(maxiter), bound_factor=bound_factor)
        starts.append({"start": p, "start_cost": c0, "fitted": r.params, "cost": r.cost})
        if progress:
            progress(f"multi-start {len(starts)}/{polish} on {sub.campaign.n_manoeuvres} manoeuvres: cost {c0:.4e} -> "
                     f"{r.cost:.4e} (beta_a {r.params['beta_a']:.3g}, sigma0 {r.params['sigma0']:.3g}, "
                     f"sigma_z {r.params['sigma_z']:.3g})")
    best = min(starts, key=lambda s: s["cost"])
    notes = {k: f"{p0[k]:.4g} -> {best['fitted'][k]:.4g}: best of {len(starts)} fits from a {len(grid)}-point grid "
                f"(beta_a, sigma0, sigma_z) on {sub.campaign.n_manoeuvres} manoeuvres" for k in PARAM_NAMES}
    return {"params": dict(best["fitted"]), "notes": notes, "starts": starts}


def offset_guess(truth: dict[str, float], offset: float = 0.3) -> dict[str, float]:
    """The truth moved by ``offset`` (relative) on every parameter, alternating signs.

    μ, σ0, δ go up by the offset, β_A, σ_z, γ down (γ up would leave (0, 1/3) for
    offsets above 0.31), so every parameter starts at least ``offset`` off.
    """
    if not (0.0 <= offset < 1.0):
        raise ValueError(f"offset_guess: parameter 'offset' must be in [0, 1), got {offset!r}")
    signs = {"mu": 1, "beta_a": -1, "sigma0": 1, "sigma_z": -1, "delta": 1, "gamma": -1}
    out = {}
    for k in PARAM_NAMES:
        if k not in truth:
            raise ValueError(f"offset_guess: the truth has no parameter '{k}'")
        v = truth[k] * (1.0 + signs[k] * offset)
        lo, hi = PHYSICAL_BOUNDS[k]
        out[k] = min(max(v, lo), hi)
    return out
