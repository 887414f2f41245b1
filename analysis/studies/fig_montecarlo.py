"""Figures and summary of a Monte-Carlo study (:mod:`.montecarlo`).

``distributions.png``: a histogram per metric (runs that did not stop), the
failing runs stacked in another colour. ``p_fail.png``: probability of failure
against each varied parameter (equal-count bins, 95 % Wilson intervals).
``worst/``: the worst runs re-simulated with full traces (the diagram's plot
panels), each checked to reproduce its row of the table bit for bit.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from slipsim import jsonio
from slipsim.analysis.studies.montecarlo import Study, wilson

__all__ = ["plot_distributions", "plot_p_fail", "worst_runs", "summarise", "metric_unit"]


def metric_unit(study: Study, name: str) -> str:
    """SI unit of a metric: its signal's unit, s for times, 1 for fractions."""
    m = next(m for m in study.metrics if m.name == name)
    if m.reduction in ("settle", "t_peak"):
        return "s"
    if m.reduction == "frac_above":
        return "1"
    return study.diagram.signal_unit(m.signal) or "1"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_distributions(study: Study, df, path: Path) -> Path:
    plt = _plt()
    ok = df[df["status"] == "ok"]
    names = [m.name for m in study.metrics]
    ncol = min(3, len(names))
    nrow = math.ceil(len(names) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.0 * nrow), squeeze=False)
    for ax, name in zip(axes.flat, names):
        v = ok[name].to_numpy()
        f = ok["failed"].to_numpy()
        finite = np.isfinite(v)
        if finite.any():
            lo, hi = np.min(v[finite]), np.max(v[finite])
            bins = np.linspace(lo, hi if hi > lo else lo + 1e-12, 31)
            ax.hist([v[finite & ~f], v[finite & f]], bins=bins, stacked=True, color=["tab:blue", "tab:red"],
                    label=["held", "failed"])
        ax.set_xlabel(f"{name} ({metric_unit(study, name)})")
        ax.set_ylabel("runs")
    for ax in axes.flat[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    stopped = int((df["status"] != "ok").sum())
    fig.suptitle(f"{Path(study.diagram.source).stem}: {len(df)} runs, {int(df['failed'].sum())} failed "
                 f"({' or '.join(c.text for c in study.criteria) or 'no criterion'}), {stopped} stopped", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _binned(x: np.ndarray, fail: np.ndarray, nbins: int):
    edges = np.unique(np.quantile(x, np.linspace(0, 1, nbins + 1)))
    if edges.size < 2:
        edges = np.array([x.min(), x.min() + 1e-12])
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
    rows = []
    for b in range(edges.size - 1):
        sel = idx == b
        n, k = int(sel.sum()), int(fail[sel].sum())
        if n:
            lo, hi = wilson(k, n)
            rows.append((float(np.mean(x[sel])), k / n, lo, hi, n))
    return np.array(rows)


def _curve(ax, x, flag, nbins, **style) -> None:
    if not x.size:
        return
    r = _binned(x, flag, min(nbins, max(1, x.size // 10)))
    # clipped: at p = 0 or 1 the interval's end equals p up to rounding
    err = np.maximum(0.0, [r[:, 1] - r[:, 2], r[:, 3] - r[:, 1]])
    ax.errorbar(r[:, 0], r[:, 1], yerr=err, capsize=3, **style)


def plot_p_fail(study: Study, df, path: Path, nbins: int = 10) -> Path | None:
    """Probability of failure against each varied parameter (None: nothing
    varied): among the runs that ran to the end, and, apart, the probability
    that a run stopped (the simulator gave up: often a gross slip itself)."""
    if not study.vary:
        return None
    plt = _plt()
    ok = df[df["status"] == "ok"]
    n = len(study.vary)
    fig, axes = plt.subplots(1, n, figsize=(4.4 * n, 3.6), squeeze=False)
    for ax, d in zip(axes[0], study.vary):
        _curve(ax, ok[d.key].to_numpy(), ok["failed"].to_numpy(), nbins, fmt="o-", label="P(fail | ran to the end)")
        stopped = (df["status"] != "ok").to_numpy()
        if stopped.any():
            _curve(ax, df[d.key].to_numpy(), stopped, nbins, fmt="s--", color="0.45", label="P(stopped)")
        ax.set_xlabel(f"{d.key} ({_key_unit(study, d.key) or '-'})")
        ax.set_ylabel("probability")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(d.text, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"probability of failure ({' or '.join(c.text for c in study.criteria)}), 95 % Wilson intervals", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _key_unit(study: Study, key: str) -> str:
    """A varied key's unit; a table entry's from the table's per-column units."""
    from slipsim.diagrams.batch import parse_key

    p, _ = study.batch.param_info(key)
    if p.kind != "table":
        return p.unit
    units = [u.strip() for u in p.unit.split(",")]
    col = parse_key(key)[2][1]
    name = p.columns[col] if col < len(p.columns) else f"column {col}"
    return f"{name}, {units[col]}" if len(units) == len(p.columns) and col < len(units) else name


def _severity(study: Study, df) -> np.ndarray:
    """How badly each run fails: max over criteria of value/threshold ('>' criteria)."""
    s = np.zeros(len(df))
    for c in study.criteria:
        v = df[c.metric].to_numpy(dtype=float)
        if c.op == ">" and c.value != 0:
            s = np.fmax(s, v / c.value)
        elif c.op == "<" and np.all(v[np.isfinite(v)] != 0):
            s = np.fmax(s, c.value / v)
    return s


def worst_runs(study: Study, df, out: Path, count: int = 3) -> list[dict[str, Any]]:
    """Re-simulate the ``count`` worst runs (by criterion severity; stopped runs
    are reported in the table, not re-run) with full traces; each must
    reproduce its row of the table exactly."""
    from slipsim import diagrams
    from slipsim.analysis.studies.metrics import Summariser
    from slipsim.diagrams.figure import plot_result

    ok = df[df["status"] == "ok"].copy()
    if not len(ok) or not study.criteria:
        return []
    ok["_sev"] = _severity(study, ok)
    ok = ok.sort_values("_sev", ascending=False).head(count)
    out.mkdir(parents=True, exist_ok=True)
    summ = Summariser(study.metrics)
    rows = []
    for rank, (_, row) in enumerate(ok.iterrows(), start=1):
        i = int(row["index"])
        d = study.diagram_for(i)
        res = diagrams.simulate(d.replace(log=sorted(set(d.log) | set(summ.signals))))
        again = summ(res.t, res.signals, None)
        same = all(again[m.name] == row[m.name] or (math.isnan(again[m.name]) and math.isnan(row[m.name])) for m in study.metrics)
        params = ", ".join(f"{v.key} = {row[v.key]:.4g}" for v in study.vary)
        title = textwrap.fill(f"worst run {rank}: run {i} ({params}), seed {int(row['seed'])}", 100)  # fits the figure
        png = plot_result(d, res, out / f"rank{rank}_run{i}.png", title=title)
        res.save(out / f"rank{rank}_run{i}")
        rows.append({"rank": rank, "index": i, "severity": float(row["_sev"]), "figure": str(png),
                     "reproduced_exactly": bool(same), **{m.name: float(row[m.name]) for m in study.metrics}})
    return rows


def summarise(study: Study, df) -> dict[str, Any]:
    """Counts, failure probability (Wilson 95 %), metric quantiles, run times."""
    ok = df[df["status"] == "ok"]
    n_ok, k = len(ok), int(df["failed"].sum())
    q = {}
    for m in study.metrics:
        v = ok[m.name].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        q[m.name] = {"unit": metric_unit(study, m.name), **({
            "min": float(v.min()), "p05": float(np.quantile(v, 0.05)), "median": float(np.median(v)),
            "p95": float(np.quantile(v, 0.95)), "max": float(v.max()), "mean": float(v.mean())} if v.size else {})}
    lo, hi = wilson(k, n_ok)
    return {
        "study": study.description(),
        "runs": len(df), "ok": n_ok, "stopped": int(len(df) - n_ok), "failed": k,
        "p_fail": k / n_ok if n_ok else math.nan, "p_fail_95ci": [lo, hi],
        "stopped_errors": sorted(set(e.split(": ", 2)[-1][:160] for e in df.loc[df["status"] != "ok", "error"]))[:10],
        "metrics": q,
        "run_s": {"total": float(df["run_s"].sum()), "median": float(df["run_s"].median()) if len(df) else math.nan,
                  "max": float(df["run_s"].max()) if len(df) else math.nan},
        "cpu_s": {"total": float(df["cpu_s"].sum()), "median": float(df["cpu_s"].median()) if len(df) else math.nan,
                  "max": float(df["cpu_s"].max()) if len(df) else math.nan},
    }


def _this_run(r: dict[str, Any] | None) -> list[str]:
    """What the command itself ran (a resumed study runs fewer), with the machine's load."""
    if not r:
        return []
    return [f"This command ran {r['runs']} runs in {r['wall_s']:.1f} s wall ({r['runs_per_s']:.3g} runs/s); "
            f"1-minute load average {r['load_average'][0]:.1f} at the start, {r['load_average'][1]:.1f} at the end", ""]


def write_summary(summary: dict[str, Any], out: Path) -> tuple[Path, Path]:
    js = out / "summary.json"
    jsonio.write(js, summary)
    lines = [f"# Monte-Carlo study of {summary['study']['diagram_source']}", "",
             f"{summary['runs']} runs: {summary['ok']} ran to the end, {summary['stopped']} stopped; "
             f"{summary['failed']} failed ({' or '.join(summary['study']['fail']) or 'no criterion'}): "
             f"P(fail) = {summary['p_fail']:.4g}, 95 % interval [{summary['p_fail_95ci'][0]:.4g}, {summary['p_fail_95ci'][1]:.4g}]", "",
             f"Run time: median {summary['run_s']['median']:.3g} s wall, {summary['cpu_s']['median']:.3g} s CPU per run; "
             f"{summary['cpu_s']['total']:.1f} s CPU in all" + (f"; {summary['wall_s']:.1f} s wall for the study" if "wall_s" in summary else ""), "",
             *_this_run(summary.get("this_run")),
             "| metric | unit | p05 | median | p95 | max |", "|---|---|---|---|---|---|"]
    for name, q in summary["metrics"].items():
        if "median" in q:
            lines.append(f"| {name} | {q['unit']} | {q['p05']:.4g} | {q['median']:.4g} | {q['p95']:.4g} | {q['max']:.4g} |")
    md = out / "summary.md"
    md.write_text("\n".join(lines) + "\n")
    return js, md

