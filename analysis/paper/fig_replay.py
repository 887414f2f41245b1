"""The figure of a replayed log, laid out as the paper's Figures 5 and 11.

Top: the recorded grasp force f_n, tangential force f_t and the force reference
f_ref the controller would have commanded (N); then the recorded torsional moment
τ (N·mm, the paper's plot unit); the slippage indicator S with the PI's set-point
band and S = 1 (the edge of gross slip) and the estimated CoR c̃; bottom the
estimated sliding velocity ω̂ (rad/s), over the recorded ω where the log has it
(as Figure 5 compares the observer with the measured velocity).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["plot_replay"]

_NMM = 1e3  # N·m -> N·mm on the plot


def plot_replay(columns: Mapping[str, np.ndarray], path: str | Path, *, title: str = "", s_ref: float | None = 0.8,
                summary: Mapping[str, Any] | None = None) -> Path:
    """Draw the replay figure into ``path`` (PNG) and return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = columns
    t = c["t"]
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 9.0), sharex=True)
    ax = axes[0]
    ax.plot(t, c["f_n"], color="tab:blue", lw=1.0, label="f_n recorded")
    ax.plot(t, c["f_t"], color="tab:red", lw=0.8, label="f_t recorded")
    if "f_ref" in c:
        ax.plot(t, c["f_ref"], color="k", lw=0.9, ls="--", label="f_ref replayed")
    ax.set_ylabel("force (N)")
    ax = axes[1]
    ax.plot(t, c["tau"] * _NMM, color="m", lw=0.8, label="τ recorded")
    ax.set_ylabel("torque (N·mm)")
    ax = axes[2]
    ax.plot(t, c["S"], color="tab:blue", lw=0.9, label="S")
    if "c_tilde" in c:
        ax.plot(t, np.abs(c["c_tilde"]), color="tab:red", lw=0.8, label="|c̃|")
    ax.axhline(1.0, color="0.3", lw=0.7, ls=":", label="S = 1 (gross slip)")
    if s_ref is not None:
        ax.axhline(s_ref, color="tab:green", lw=0.7, ls="--", label=f"S̄_a = {s_ref:g}")
    ax.set_ylim(0.0, max(1.15, 1.05 * float(np.max(c["S"]))))
    ax.set_ylabel("S, |c̃| (-)")
    ax = axes[3]
    if "omega" in c:
        ax.plot(t, c["omega"], color="0.55", lw=1.4, label="ω recorded")
    ax.plot(t, c["omega_hat"], color="tab:blue", lw=0.8, label="ω̂ replayed")
    ax.set_ylabel("ω (rad/s)")
    ax.set_xlabel("time from the first sample (s)")
    for a in axes:
        a.grid(True, lw=0.3, alpha=0.6)
        a.legend(loc="upper right", fontsize=7, framealpha=0.85)
    text = title
    if summary and "omega_rmse_rad_s" in summary:
        text += f"  (ω̂ RMSE {summary['omega_rmse_rad_s']:.4g} rad/s)"
    fig.suptitle(text, fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
