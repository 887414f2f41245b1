"""Figures 11, 13, 15 and 17 of the paper, drawn from the simulated experiments.

Panels, legends and colours follow the paper's captions (§6):

- Figure 11 (exp. 1, big resin block): top grasp force; middle slippage indicator
  S (blue) and estimated c~ (red); bottom estimated sliding velocity ω̂.
- Figure 13 (exp. 2, small resin block): top grasp force (blue), tangential load
  (red), torsional torque (magenta); middle S (blue) and c~ (red); bottom ω̂.
- Figure 15 (exp. 3, bottle): top grasp force (blue), torsional torque (magenta);
  bottom estimated c~ (the pivoting interval shaded, the end threshold c~ = 1
  dashed).
- Figure 17 (exp. 4, can): top grasp force, tangential force and torsional moment
  for the full can (blue, red, cyan) and the empty can (magenta, green, yellow);
  bottom S for the full (blue) and empty (red) can.

Forces in N, torques in N·mm (the paper's plot unit; the simulation is SI), c~ is
plotted as its magnitude |c~| (the paper plots it positive; our sign follows
sign(c~) = −sign(f_t)·sign(τ)). Forces and torques are the sensor's measured
values (``sensor.*_m``), as the paper plots measurements. Matplotlib with the Agg
backend; one PNG per figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FIGURES", "plot_fig11", "plot_fig13", "plot_fig15", "plot_fig17", "plot_all"]

_BLUE, _RED, _MAGENTA, _CYAN, _GREEN, _YELLOW = "tab:blue", "tab:red", "m", "c", "g", "y"
_NMM = 1e3  # N·m -> N·mm on the plots


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _mark(ax, t0: float | None, label: str, color: str = "0.5") -> None:
    if t0 is None:
        return
    ax.axvline(t0, color=color, lw=0.8, ls=":")
    ax.annotate(label, (t0, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -10),
                textcoords="offset points", fontsize=7, color="0.3")


def _finish(fig, axes, path: Path, title: str) -> Path:
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    _plt().close(fig)
    return path


def _s_c_panel(ax, r) -> None:
    t = r.t
    ax.plot(t, r["indicator.S"], color=_BLUE, lw=1.0, label=r"$\mathcal{S}$")
    ax.plot(t, np.abs(r["cor.c_tilde"]), color=_RED, lw=1.0, label=r"$|\tilde c|$")
    ax.axhline(0.8, color=_BLUE, lw=0.6, ls="--", alpha=0.6)
    ax.set_ylabel(r"$\mathcal{S}$, $|\tilde c|$ (-)")
    ax.set_ylim(0.0, 1.8)


def _omega_panel(ax, r) -> None:
    ax.plot(r.t, r["observer.omega_hat"], color=_BLUE, lw=0.9, label=r"$\hat\omega$")
    ax.set_ylabel(r"$\hat\omega$ (rad/s)")


def plot_fig11(r, case, path: Path) -> Path:
    """Figure 11: exp. 1, big resin block grasped above its CoG."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.0), sharex=True)
    axes[0].plot(r.t, r["finger.f_n"], color=_BLUE, lw=1.0, label=r"grasp force $f_n$")
    axes[0].set_ylabel("force (N)")
    _s_c_panel(axes[1], r)
    _omega_panel(axes[2], r)
    for ax in axes:
        _mark(ax, case.lift[0], "lift")
        if case.disturb:
            _mark(ax, case.disturb[0], "disturbances")
    return _finish(fig, axes, path, "Fig. 11 (simulated) — exp. 1: lifting the big resin block")


def plot_fig13(r, case, path: Path) -> Path:
    """Figure 13: exp. 2, small resin block grasped far from its CoG."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.0), sharex=True)
    t = r.t
    axes[0].plot(t, r["finger.f_n"], color=_BLUE, lw=1.0, label=r"grasp force $f_n$ (N)")
    axes[0].plot(t, r["sensor.f_t_m"], color=_RED, lw=0.8, label=r"tangential load $f_t$ (N)")
    axes[0].plot(t, r["sensor.tau_m"] * _NMM, color=_MAGENTA, lw=0.8, label=r"torque $\tau$ (N·mm)")
    axes[0].set_ylabel("force (N), torque (N·mm)")
    _s_c_panel(axes[1], r)
    _omega_panel(axes[2], r)
    for ax in axes:
        _mark(ax, case.lift[0], "lift")
        if case.disturb:
            _mark(ax, case.disturb[0], "disturbances")
    return _finish(fig, axes, path, "Fig. 13 (simulated) — exp. 2: lifting the small resin block far from the CoG")


def plot_fig15(r, case, path: Path, pivot: dict | None = None) -> Path:
    """Figure 15: exp. 3, plastic bottle lifted far from its CoG, then pivoted."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True)
    t = r.t
    axes[0].plot(t, r["finger.f_n"], color=_BLUE, lw=1.0, label=r"grasp force $f_n$ (N)")
    axes[0].plot(t, r["sensor.tau_m"] * _NMM, color=_MAGENTA, lw=0.8, label=r"torque $\tau$ (N·mm)")
    axes[0].set_ylabel("force (N), torque (N·mm)")
    axes[1].plot(t, np.abs(r["cor.c_tilde"]), color=_BLUE, lw=1.0, label=r"$|\tilde c|$")
    axes[1].axhline(1.0, color="k", lw=0.7, ls="--", label=r"end of pivoting: $\tilde c > 1$")
    axes[1].set_ylabel(r"$|\tilde c|$ (-)")
    axes[1].set_ylim(0.0, 1.6)
    mode = r["supervisor.mode"]
    on = mode >= 0.5
    if on.any():
        for ax in axes:
            ax.fill_between(t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="0.85",
                            alpha=0.6, lw=0, label="pivoting" if ax is axes[0] else None)
    for ax in axes:
        _mark(ax, case.lift[0], "lift")
        _mark(ax, case.lift[1], "lift over")
    return _finish(fig, axes, path, "Fig. 15 (simulated) — exp. 3: the plastic bottle, lift and pivoting")


def plot_fig17(r_full, r_empty, case, path: Path) -> Path:
    """Figure 17: exp. 4, full and empty aluminium can."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True)
    for r, cols, tag in ((r_full, (_BLUE, _RED, _CYAN), "full"), (r_empty, (_MAGENTA, _GREEN, _YELLOW), "empty")):
        t = r.t
        axes[0].plot(t, r["finger.f_n"], color=cols[0], lw=1.0, label=rf"$f_n$ {tag} (N)")
        axes[0].plot(t, r["sensor.f_t_m"], color=cols[1], lw=0.8, label=rf"$f_t$ {tag} (N)")
        axes[0].plot(t, r["sensor.tau_m"] * _NMM, color=cols[2], lw=0.8, label=rf"$\tau$ {tag} (N·mm)")
    axes[0].set_ylabel("force (N), torque (N·mm)")
    axes[1].plot(r_full.t, r_full["indicator.S"], color=_BLUE, lw=1.0, label=r"$\mathcal{S}$ full")
    axes[1].plot(r_empty.t, r_empty["indicator.S"], color=_RED, lw=1.0, label=r"$\mathcal{S}$ empty")
    axes[1].axhline(0.8, color="0.4", lw=0.6, ls="--")
    axes[1].set_ylabel(r"$\mathcal{S}$ (-)")
    axes[1].set_ylim(0.0, 1.5)
    for ax in axes:
        _mark(ax, case.lift[0], "lift")
        _mark(ax, case.lift[1], "lift over")
    fig_axes = list(axes)
    for ax in fig_axes:
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[0].legend(loc="upper right", fontsize=7, ncol=2, framealpha=0.85)
    axes[1].legend(loc="upper right", fontsize=8, framealpha=0.85)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Fig. 17 (simulated) — exp. 4: lifting the aluminium can, full and empty", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


#: paper figure number -> (file name, case keys it needs)
FIGURES = {
    11: ("fig11.png", ("exp1",)),
    13: ("fig13.png", ("exp2",)),
    15: ("fig15.png", ("exp3",)),
    17: ("fig17.png", ("exp4_full", "exp4_empty")),
}


def plot_all(results: dict[str, Any], out_dir: str | Path, measures: dict | None = None) -> dict[int, Path]:
    """Draw every figure whose runs are in ``results``; returns {figure number: path}."""
    from slipsim.analysis.paper.experiments import EXPERIMENTS

    cases = {c.key: c for e in EXPERIMENTS for c in e.cases}
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    out: dict[int, Path] = {}
    for num, (name, keys) in FIGURES.items():
        if not all(k in results for k in keys):
            continue
        path = d / name
        if num == 11:
            out[num] = plot_fig11(results["exp1"], cases["exp1"], path)
        elif num == 13:
            out[num] = plot_fig13(results["exp2"], cases["exp2"], path)
        elif num == 15:
            piv = (measures or {}).get("exp3", {}).get("pivot")
            out[num] = plot_fig15(results["exp3"], cases["exp3"], path, piv)
        else:
            out[num] = plot_fig17(results["exp4_full"], results["exp4_empty"], cases["exp4_full"], path)
    return out
