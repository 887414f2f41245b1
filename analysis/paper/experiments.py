"""The paper's four experiments (§6): run the diagrams, measure, compare with the paper.

Each experiment is one or two diagrams in ``diagrams/paper/`` (the loads are
designed in :mod:`analysis.design_loads`, see each file's comments). This module
runs them with :func:`diagrams.simulate`, measures on the logged signals the
quantities the paper reports, and writes the comparison:

per hold (a steady window after the lift, before any disturbance)
    grasp force ``f_n`` (mean of ``finger.f_n``), slippage indicator ``S`` (mean
    and standard deviation of ``indicator.S``), ``|c~|`` (mean of
    ``|cor.c_tilde|``), the measured load (``sensor.f_t_m``, ``sensor.tau_m``), the
    quasi-static grasp force of the *true* load in the window
    (:func:`blocks.contact.quasi_static_grasp_force` with S̄_a = 0.8 and
    c~_max = 1.5, the force the loop must settle at) and the slip displacement
    (``slider.slip``: translation of the contact centre, from the lift start to
    the end of the hold, and the rotation ``slider.theta``);
events
    peak ``|ω̂|``, peak ``S`` and peak grasp force during the lift (to
    :data:`LIFT_SETTLE` = 1.5 s after it), peak ``|ω̂|`` during the disturbances, the fraction of the run (from the
    lift on) where the CoR estimator and the plant put the CoR on the same side
    (``cor_side_agreement``); for the pivoting
    experiment the start and end times of the pivoting mode
    (``supervisor.mode``), ``|c~|`` when it ends, the exponential fit of the force
    during pivoting (time constant, R² of ln f_n vs t), the object's rotation
    (``load.phi``) and whether the force stops decreasing afterwards; for the can
    the full/empty force ratio.

The comparison table has one row per (experiment, quantity): the paper's value
(``None`` where the paper gives none, e.g. ω̂ peaks are only in its figures), the
simulated value and the relative difference. Where the model cannot give the
paper's number (the bottle force, the empty can force), the row says why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slipsim import jsonio

__all__ = [
    "Case",
    "Experiment",
    "EXPERIMENTS",
    "S_A",
    "C_TILDE_MAX",
    "paper_dir",
    "load_case",
    "run_case",
    "measure_case",
    "run_all",
    "summary_rows",
    "markdown_table",
    "write_summary",
]

S_A = 0.8  # paper §5
C_TILDE_MAX = 1.5  # paper §6
LIFT_SETTLE = 1.5  # s after the lift counted as "at the lift" (the static force catches up)


def paper_dir() -> Path:
    """Folder of the shipped experiment diagrams (``diagrams/paper``)."""
    from slipsim.diagrams import paper as _paper

    return Path(_paper.__file__).resolve().parent


@dataclass(frozen=True)
class Case:
    """One simulated run of an experiment.

    Attributes
    ----------
    key : str
        ``exp1``, ``exp2``, ``exp3``, ``exp4_full``, ``exp4_empty``.
    file : str
        Diagram file in :func:`paper_dir`.
    obj : str
        Object of Table 2 (for the quasi-static force).
    lift : tuple
        (start, end) of the lift (s).
    hold : tuple
        Window (s) of the steady hold after the lift (before disturbances or
        pivoting).
    disturb : tuple or None
        Window (s) of the operator's disturbances.
    pivot : bool
        The run pivots (supervisor block).
    post_hold : tuple or None
        Window (s) of the hold after pivoting.
    """

    key: str
    file: str
    obj: str
    lift: tuple[float, float]
    hold: tuple[float, float]
    disturb: tuple[float, float] | None = None
    pivot: bool = False
    post_hold: tuple[float, float] | None = None


@dataclass(frozen=True)
class Experiment:
    """A paper experiment: its figure, its runs and what the paper reports."""

    key: str
    title: str
    figure: int
    cases: tuple[Case, ...]
    paper: dict[str, Any] = field(default_factory=dict)


EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        "exp1", "big resin block grasped above its CoG", 11,
        (Case("exp1", "exp1_big_resin.yaml", "big_resin_block", (1.0, 3.0), (11.0, 13.9), (14.0, 22.0)),),
        {"f_n": 5.0, "S": S_A, "c_tilde": 1.5},
    ),
    Experiment(
        "exp2", "small resin block grasped off its CoG", 13,
        (Case("exp2", "exp2_small_resin.yaml", "small_resin_block", (1.0, 3.0), (14.0, 16.9), (17.0, 25.0)),),
        {"f_n": 5.0, "S": S_A, "c_tilde": 0.4},
    ),
    Experiment(
        "exp3", "plastic bottle far from its CoG, pivoted to the vertical", 15,
        (Case("exp3", "exp3_bottle_pivoting.yaml", "plastic_bottle", (4.0, 6.0), (9.5, 11.4), None, True,
              (21.0, 24.0)),),
        {"f_n": 16.0, "S": S_A, "c_tilde": 0.3, "tau": 0.015, "t_pivot_start": 11.5, "t_pivot_end": 16.0,
         "c_tilde_end": 1.0},
    ),
    Experiment(
        "exp4", "aluminium can, full and empty", 17,
        (
            Case("exp4_full", "exp4_can_full.yaml", "aluminum_can", (1.0, 3.0), (12.0, 16.0)),
            Case("exp4_empty", "exp4_can_empty.yaml", "aluminum_can", (1.0, 3.0), (12.0, 16.0)),
        ),
        {"exp4_full.f_n": 8.0, "exp4_full.f_t": 4.0, "exp4_full.tau": 0.006, "exp4_empty.f_n": 0.32,
         "exp4_empty.f_t": 0.24, "exp4_empty.tau": 0.0, "ratio": 8.0 / 0.32, "S": S_A},
    ),
)


def _cases() -> dict[str, Case]:
    return {c.key: c for e in EXPERIMENTS for c in e.cases}


def load_case(case: Case | str):
    """The validated :class:`diagrams.Diagram` of a case (key or :class:`Case`)."""
    from slipsim import diagrams

    if isinstance(case, str):
        cases = _cases()
        if case not in cases:
            raise ValueError(f"unknown experiment case {case!r} (valid: {', '.join(cases)})")
        case = cases[case]
    return diagrams.load(paper_dir() / case.file)


def run_case(case: Case | str, *, duration: float | None = None, params: dict | None = None,
             plant: str = "reduced"):
    """Simulate one case; returns the :class:`diagrams.Result`.

    Parameters
    ----------
    case : Case or str
    duration : float, optional
        Simulated time (s); default the diagram's.
    params : dict, optional
        ``{"block.param": value}`` overrides (e.g. sensor noise off in tests).
    plant : {"reduced", "distributed"}
        The slider plant (:func:`analysis.paper.plant_swap.swap_plant`).
    """
    from slipsim import diagrams
    from slipsim.analysis.paper.plant_swap import swap_plant

    d = swap_plant(load_case(case), plant)
    if params:
        d = d.with_params(params)
    return diagrams.simulate(d, duration=duration)


def _window(t: np.ndarray, a: float, b: float) -> np.ndarray:
    m = (t >= a) & (t <= b)
    if not m.any():
        raise ValueError(f"window [{a}, {b}] s holds no logged sample (run ends at {t[-1]:g} s)")
    return m


def _qs_force(obj: str, f_t: float, tau: float) -> float:
    from slipsim.blocks.paper import contact as C

    return float(C.quasi_static_grasp_force(f_t, tau, C.contact_params(obj), s_ref=S_A, c_tilde_max=C_TILDE_MAX))


def _hold_stats(case: Case, r, window: tuple[float, float]) -> dict[str, float]:
    t = r.t
    m = _window(t, *window)
    f_n = float(np.mean(r["finger.f_n"][m]))
    f_t_true = float(np.mean(r["load.f_ext"][m]))
    tau_true = float(np.mean(r["load.tau_ext"][m]))
    qs = _qs_force(case.obj, f_t_true, tau_true)
    S = r["indicator.S"][m]
    i0 = int(np.searchsorted(t, case.lift[0]))
    i1 = int(np.nonzero(m)[0][-1])
    return {
        "f_n": f_n,
        "S": float(np.mean(S)),
        "S_std": float(np.std(S)),
        "c_tilde": float(np.mean(np.abs(r["cor.c_tilde"][m]))),
        "f_t": float(np.mean(r["sensor.f_t_m"][m])),
        "tau": float(np.mean(r["sensor.tau_m"][m])),
        "f_t_true": f_t_true,
        "tau_true": tau_true,
        "f_n_qs": qs,
        "qs_rel_err": f_n / qs - 1.0 if qs > 0 else math.nan,
        "f_n_drift": float(np.polyfit(t[m], r["finger.f_n"][m], 1)[0]) if m.sum() > 2 else 0.0,
        "slip": float(r["slider.slip"][i1] - r["slider.slip"][i0]),
        "slip_in_window": float(np.ptp(r["slider.slip"][m])),
        "theta": float(r["slider.theta"][i1] - r["slider.theta"][i0]),
    }


def _peak(t: np.ndarray, x: np.ndarray, a: float, b: float) -> float:
    m = (t >= a) & (t <= b)
    return float(np.max(np.abs(x[m]))) if m.any() else math.nan


def _side_agreement(t: np.ndarray, r, t0: float) -> float:
    """Fraction of the samples from ``t0`` on, with a CoR on both sides, where the
    estimator's c~ (``cor.c_tilde``) and the plant's (``slider.c_tilde``) have the same
    sign. Opposite signs mirror the observer's y of (20) (see exp1_big_resin.yaml)."""
    ce, cp = r["cor.c_tilde"], r["slider.c_tilde"]
    m = (t >= t0) & (ce != 0.0) & (cp != 0.0)
    return float(np.mean(np.sign(ce[m]) == np.sign(cp[m]))) if m.any() else math.nan


def _pivot_stats(case: Case, r) -> dict[str, Any]:
    t = r.t
    mode = r["supervisor.mode"]
    on = np.nonzero(mode >= 0.5)[0]
    out: dict[str, Any] = {"pivoted": bool(on.size)}
    if not on.size:
        return out
    i_start = int(on[0])
    off = np.nonzero((mode < 0.5) & (np.arange(t.size) > i_start))[0]
    i_end = int(off[0]) if off.size else t.size - 1
    out["t_pivot_start"] = float(t[i_start])
    out["t_pivot_end"] = float(t[i_end]) if off.size else math.nan
    out["ended"] = bool(off.size)
    ct = np.abs(r["cor.c_tilde"])
    out["c_tilde_start"] = float(ct[i_start])
    out["c_tilde_end"] = float(ct[i_end])
    phi = r["load.phi"]
    out["phi_start_deg"] = float(np.degrees(phi[i_start]))
    out["phi_end_deg"] = float(np.degrees(phi[i_end]))
    f = r["finger.f_n"]
    out["f_n_start"] = float(f[i_start])
    out["f_n_end"] = float(f[i_end])
    # exponential decay: ln f_n linear in t over the pivoting interval (skip the
    # first 0.1 s: the gripper's 50 Hz loop first has to follow the switch)
    m = (t >= t[i_start] + 0.1) & (t <= t[i_end]) & (f > 0)
    if m.sum() > 10:
        k, b0 = np.polyfit(t[m], np.log(f[m]), 1)
        resid = np.log(f[m]) - (k * t[m] + b0)
        ss = np.sum((np.log(f[m]) - np.mean(np.log(f[m]))) ** 2)
        out["decay_time_constant"] = float(-1.0 / k) if k < 0 else math.inf
        out["decay_r2"] = float(1.0 - np.sum(resid**2) / ss) if ss > 0 else math.nan
    # the force stops decreasing once pivoting ends: its minimum afterwards
    if off.size:
        after = t > t[i_end]
        out["f_n_min_after"] = float(np.min(f[after])) if after.any() else math.nan
        out["f_n_final"] = float(f[-1])
    return out


def measure_case(case: Case, r) -> dict[str, Any]:
    """Every quantity of one case from its :class:`diagrams.Result` (SI units)."""
    out: dict[str, Any] = {"hold": _hold_stats(case, r, case.hold)}
    t = r.t
    w = r["observer.omega_hat"]
    # the lift and the 1.5 s after it, while the PI (at most k_i (1 - S_a) = 2 N/s)
    # catches up with the quasi-static force: the stick-slip bursts are in there
    lift_end = case.lift[1] + LIFT_SETTLE
    out["omega_peak_lift"] = _peak(t, w, case.lift[0], lift_end)
    if case.disturb:
        out["omega_peak_dist"] = _peak(t, w, *case.disturb)
        out["f_n_peak_dist"] = _peak(t, r["finger.f_n"], *case.disturb)
    if case.pivot:
        out["pivot"] = _pivot_stats(case, r)
    if case.post_hold:
        out["post_hold"] = _hold_stats(case, r, case.post_hold)
    out["S_peak_lift"] = _peak(t, r["indicator.S"], case.lift[0], lift_end)
    out["f_n_peak_lift"] = _peak(t, r["finger.f_n"], case.lift[0], lift_end)
    out["cor_side_agreement"] = _side_agreement(t, r, case.lift[0])
    out["slip_total"] = float(r["slider.slip"][-1] - r["slider.slip"][0])
    out["slip_max_abs"] = float(np.max(np.abs(r["slider.slip"])))
    out["duration"] = float(t[-1])
    return out


def run_all(*, params: dict | None = None, durations: dict | None = None, progress=None,
            plant: str = "reduced") -> dict[str, Any]:
    """Run every case; returns ``{"results": {key: Result}, "measures": {key: dict}, "timing": {...}}``.

    Parameters
    ----------
    params : dict, optional
        ``{"block.param": value}`` applied to every case (e.g. sensor noise).
    durations : dict, optional
        Per-case simulated time (s) overrides.
    progress : callable, optional
        Called with a one-line message per case.
    plant : {"reduced", "distributed"}
        The slider plant of every case.
    """
    from slipsim.diagrams import SimulationError

    results: dict[str, Any] = {}
    measures: dict[str, Any] = {}
    errors: dict[str, str] = {}
    timing: dict[str, float] = {}
    for e in EXPERIMENTS:
        for c in e.cases:
            t0 = time.perf_counter()
            try:
                r = run_case(c, duration=(durations or {}).get(c.key), params=params, plant=plant)
            except SimulationError as exc:
                # a run that stops (NaN, integrator failure) is reported, not hidden
                timing[c.key] = time.perf_counter() - t0
                errors[c.key] = " ".join(str(exc).split())
                if progress:
                    progress(f"{c.key}: FAILED after {timing[c.key]:.1f} s wall: {errors[c.key]}")
                continue
            timing[c.key] = time.perf_counter() - t0
            results[c.key] = r
            measures[c.key] = measure_case(c, r)
            if progress:
                h = measures[c.key]["hold"]
                progress(f"{c.key}: {timing[c.key]:.1f} s wall, f_n {h['f_n']:.3f} N, S {h['S']:.3f}")
    return {"results": results, "measures": measures, "errors": errors, "timing": timing}


# ---------------------------------------------------------------------------
# comparison with the paper
# ---------------------------------------------------------------------------

_NOTES = {
    "exp3.f_n": (
        "model cannot give it: for tau = 15 N*mm and c~ = 0.3, eq. (37) with S = 0.8 needs 11.3 N; "
        "16 N would need tau = 23.2 N*mm at c~ = 0.3, or c~ = 0.73 at 15 N*mm (design_loads.bottle_consistency)"
    ),
    "exp4_empty.f_n": (
        "model cannot give it: 0.32 N = f_t/mu is the Coulomb limit (S ~ 1); S = 0.8 with c~ saturated at 1.5 "
        "needs 0.380 N for f_t = 0.24 N and tau = 0, 0.416 N with the 0.2 mm lever of 'almost zero' torque "
        "(tau = 0.048 N*mm, see exp4_can_empty.yaml)"
    ),
    "exp4.ratio": "follows from the two forces; the paper's §7 quotes 40x and 0.2 N, its §6 8 N / 0.32 N = 25x",
    "exp4_full.f_n": "tau = 6 N*mm, f_t = 4 N give 8.90 N at S = 0.8 (c~ = 0.77)",
    "exp3.t_pivot_end": "tau_p (not in the paper) was chosen to give the paper's 16 s; depends also on S_p and the slider inertia",
}


def _rel(paper: float | None, sim: float | None) -> float | None:
    if paper is None or sim is None or not np.isfinite(sim):
        return None
    if paper == 0.0:
        return None
    return sim / paper - 1.0


def summary_rows(measures: dict[str, Any], errors: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Rows ``{experiment, quantity, unit, paper, sim, rel_diff, note}`` (SI values).

    ``paper`` is ``None`` where the paper reports no number (ω̂ peaks, slip
    displacements, quasi-static forces are ours).
    """
    rows: list[dict[str, Any]] = []
    for e in EXPERIMENTS:
        for c in e.cases:
            if errors and c.key in errors:
                rows.append(_row(c.key, "run", "", None, None, f"simulation failed: {errors[c.key]}"))
            if c.key not in measures:
                rows += _unmatched_rows(e, c)
                continue
            rows += _hold_rows(e, c, measures[c.key])
            rows += _pivot_rows(e, c, measures[c.key])
        if e.key == "exp4" and {"exp4_full", "exp4_empty"} <= set(measures):
            ratio = measures["exp4_full"]["hold"]["f_n"] / measures["exp4_empty"]["hold"]["f_n"]
            rows.append(_row("exp4", "ratio", "1", e.paper.get("ratio"), ratio))
    return rows


def _row(exp: str, q: str, unit: str, paper: float | None, sim: float | None, note: str = "") -> dict[str, Any]:
    note = note or _NOTES.get(f"{exp}.{q}", "")
    return {"experiment": exp, "quantity": q, "unit": unit, "paper": paper,
            "sim": None if sim is None else float(sim), "rel_diff": _rel(paper, sim), "note": note}


def _paper_value(e: Experiment, c: Case):
    """The paper's number of a quantity for case ``c`` (``<case>.<q>`` first when the
    experiment has several cases, then the experiment's own)."""
    pre = "" if len(e.cases) == 1 else f"{c.key}."
    return (lambda k: e.paper.get(pre + k, e.paper.get(k))) if pre else e.paper.get


def _unmatched_rows(e: Experiment, c: Case) -> list[dict[str, Any]]:
    """A case without measures: the paper's numbers stay in the table (with their notes), unmatched."""
    pre = "" if len(e.cases) == 1 else f"{c.key}."
    units = {"f_n": "N", "S": "1", "c_tilde": "1", "f_t": "N", "tau": "N*m", "t_pivot_start": "s",
             "t_pivot_end": "s", "c_tilde_end": "1"}
    rows = []
    for q, unit in units.items():
        v = e.paper.get(pre + q, e.paper.get(q) if not pre or q == "S" else None)
        if v is not None:
            rows.append(_row(c.key, q, unit, v, None))
    return rows


def _hold_rows(e: Experiment, c: Case, m: dict[str, Any]) -> list[dict[str, Any]]:
    """The hold of case ``c``: f_n, S, c~, the load, the quasi-static force, slip, ω̂ peaks."""
    h, pv, k = m["hold"], _paper_value(e, c), c.key
    rows = [_row(k, "f_n", "N", pv("f_n"), h["f_n"]),
            _row(k, "S", "1", e.paper.get("S"), h["S"], f"std {h['S_std']:.3g} over the hold window"),
            _row(k, "c_tilde", "1", pv("c_tilde"), h["c_tilde"])]
    if pv("f_t") is not None:
        rows.append(_row(k, "f_t", "N", pv("f_t"), h["f_t"], "the paper's load (input of the design)"))
    if pv("tau") is not None:
        rows.append(_row(k, "tau", "N*m", pv("tau"), h["tau"], "the paper's load (input of the design)"))
    rows.append(_row(k, "f_n_qs", "N", None, h["f_n_qs"], f"quasi-static force of the load; sim f_n off by "
                     f"{100 * h['qs_rel_err']:+.2f} %"))
    rows.append(_row(k, "slip", "m", None, h["slip"], "contact-centre translation, lift start to end of hold"))
    rows.append(_row(k, "omega_peak_lift", "rad/s", None, m["omega_peak_lift"],
                     f"paper: figure only; peak S {m['S_peak_lift']:.3g}, peak f_n {m['f_n_peak_lift']:.3g} N"))
    if "omega_peak_dist" in m:
        rows.append(_row(k, "omega_peak_dist", "rad/s", None, m["omega_peak_dist"], "paper: figure only"))
    return rows


def _pivot_rows(e: Experiment, c: Case, m: dict[str, Any]) -> list[dict[str, Any]]:
    """Pivoting (start, end, final c~, the f_n decay, the lever angle) and the hold after it."""
    rows, k = [], c.key
    if "pivot" in m and m["pivot"].get("pivoted"):
        p = m["pivot"]
        rows.append(_row(k, "t_pivot_start", "s", e.paper.get("t_pivot_start"), p["t_pivot_start"]))
        rows.append(_row(k, "t_pivot_end", "s", e.paper.get("t_pivot_end"), p.get("t_pivot_end")))
        rows.append(_row(k, "c_tilde_end", "1", e.paper.get("c_tilde_end"), p["c_tilde_end"],
                         "the paper's threshold: pivoting ends when c~ > 1"))
        if "decay_time_constant" in p:
            rows.append(_row(k, "pivot_decay_tau", "s", None, p["decay_time_constant"],
                             f"exponential fit of f_n during pivoting, R^2 = {p.get('decay_r2', math.nan):.4f}"))
        rows.append(_row(k, "phi_end", "deg", None, p["phi_end_deg"],
                         f"CoG lever angle from the vertical, {p['phi_start_deg']:.1f} deg at the start"))
    if "post_hold" in m:
        ph = m["post_hold"]
        rows.append(_row(k, "post_pivot_f_n", "N", None, ph["f_n"],
                         f"hold after pivoting: S {ph['S']:.3f}, quasi-static {ph['f_n_qs']:.3f} N "
                         f"({100 * ph['qs_rel_err']:+.2f} %)"))
    return rows


def _fmt(v: float | None, unit: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if unit == "N*m":
        return f"{v * 1e3:.3g} N·mm"
    if unit == "m":
        return f"{v * 1e3:.3g} mm"
    return f"{v:.4g}" + ("" if unit in ("1", "") else f" {unit}")


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a Markdown table (torques in N·mm, displacements in mm)."""
    lines = [
        "| experiment | quantity | paper | simulated | rel. diff. | note |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        rd = "–" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.1f} %"
        lines.append(
            f"| {r['experiment']} | {r['quantity']} | {_fmt(r['paper'], r['unit'])} | {_fmt(r['sim'], r['unit'])} "
            f"| {rd} | {r['note']} |"
        )
    return "\n".join(lines)


def write_summary(
    out_dir: str | Path,
    measures: dict[str, Any],
    timing: dict[str, float] | None = None,
    errors: dict[str, str] | None = None,
    note: str = "",
) -> dict[str, Path]:
    """Write ``summary.json`` (rows + every measure) and ``summary.md``; return their paths.

    ``note`` (one line, e.g. the run's options) goes under the Markdown title and
    into the JSON.
    """
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    rows = summary_rows(measures, errors)
    js = jsonio.write(d / "summary.json", {"rows": rows, "measures": measures, "errors": errors or {},
                                           "timing_s": timing or {}, "note": note})
    md = d / "summary.md"
    md.write_text(
        "# slipsim reproduce: the paper's experiments (Costanzo et al. 2023, §6) vs simulation\n\n"
        + (f"{note}\n\n" if note else "")
        + "SI units except torques (N·mm) and displacements (mm); rel. diff. = simulated / paper − 1.\n\n"
        + markdown_table(rows)
        + "\n"
    )
    return {"json": js, "md": md}
