"""Figures of the identification: the paper's Figure 5 and the cost profiles."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from slipsim.analysis.paper.campaign_io import Campaign

__all__ = ["figure5", "profile_figure", "pick_zoom_manoeuvres"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def pick_zoom_manoeuvres(campaign: Campaign, k: int = 2) -> list[int]:
    """Manoeuvres for the zoom insets: one slow and one fast slide (by peak |ω|)."""
    peaks = np.array([np.abs(campaign.omega[campaign.starts[j]:campaign.starts[j + 1]]).max()
                      for j in range(campaign.n_manoeuvres)])
    order = np.argsort(peaks)
    if campaign.n_manoeuvres < k:
        return list(range(campaign.n_manoeuvres))
    qs = np.linspace(0.25, 0.9, k)
    return sorted({int(order[int(q * (order.size - 1))]) for q in qs})


def figure5(campaign: Campaign, omega_hat: np.ndarray, path: str | Path, *, rmse: float | None = None,
            zoom: list[int] | None = None, title: str | None = None) -> Path:
    """ω (blue), ω̂ (red) and ω̂ − ω (magenta) over the campaign, with two zoom insets.

    Like the paper's Figure 5: the whole campaign on one time axis (s), the inner
    plots zoom on single manoeuvres whose areas are boxed in black.
    """
    plt = _plt()
    c = campaign
    t = c.t
    # one continuous campaign clock even if each manoeuvre restarts its time
    if np.any(np.diff(t) <= 0):
        dt = np.median(np.diff(t)[np.diff(t) > 0])
        t = np.arange(t.size) * dt
    err = omega_hat - c.omega
    fig, ax = plt.subplots(figsize=(11, 5.2))
    ax.plot(t, c.omega, color="tab:blue", lw=0.6, label=r"$\omega$ (ground truth)", rasterized=True)
    ax.plot(t, omega_hat, color="tab:red", lw=0.6, label=r"$\hat\omega$ (observer)", rasterized=True)
    ax.plot(t, err, color="m", lw=0.5, label=r"$\hat\omega-\omega$", rasterized=True)
    ax.set_xlabel("time over the campaign [s]")
    ax.set_ylabel("sliding velocity [rad/s]")
    ttl = title or f"{c.n_manoeuvres} sliding manoeuvres"
    if rmse is not None:
        ttl += f"; RMSE of $\\hat\\omega$ = {rmse:.4f} rad/s (paper: 0.0222 rad/s)"
    ax.set_title(ttl, fontsize=10)
    ax.set_xlim(t[0], t[-1])
    lo = min(c.omega.min(), omega_hat.min(), err.min())
    hi = max(c.omega.max(), omega_hat.max(), err.max())
    span = hi - lo
    ax.set_ylim(lo - 0.05 * span, hi + 0.9 * span)  # room for the insets above the data
    ax.legend(loc="lower left", fontsize=8, ncol=3)
    zoom = pick_zoom_manoeuvres(c) if zoom is None else zoom
    positions = [[0.05, 0.56, 0.4, 0.38], [0.56, 0.56, 0.4, 0.38]]
    for pos, j in zip(positions, zoom[:2]):
        s = slice(c.starts[j], c.starts[j + 1])
        ins = ax.inset_axes(pos)
        ins.plot(t[s], c.omega[s], color="tab:blue", lw=1.0)
        ins.plot(t[s], omega_hat[s], color="tab:red", lw=1.0)
        ins.plot(t[s], err[s], color="m", lw=0.8)
        ins.set_xlim(t[s][0], t[s][-1])
        ylo = min(c.omega[s].min(), omega_hat[s].min(), err[s].min())
        yhi = max(c.omega[s].max(), omega_hat[s].max(), err[s].max())
        pad = 0.08 * (yhi - ylo + 1e-12)
        ins.set_ylim(ylo - pad, yhi + pad)
        ins.tick_params(labelsize=7)
        ins.set_xlabel("t [s]", fontsize=7, labelpad=1)
        ins.set_ylabel("rad/s", fontsize=7, labelpad=1)
        f_n = float(np.median(c.f_n[s]))
        r = float(np.sqrt(np.mean(err[s] ** 2)))
        ins.set_title(f"manoeuvre {j}: f_n = {f_n:.2g} N, RMSE {r:.4f} rad/s", fontsize=7, pad=2)
        ax.indicate_inset_zoom(ins, edgecolor="black", alpha=0.9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def profile_figure(scan: dict[str, Any], path: str | Path, *, truth: dict[str, float] | None = None,
                   fitted: dict[str, float] | None = None, criterion: str = "cost (32)") -> Path:
    """Cost (32) along each parameter around the optimum (others fixed), relative to the optimum.

    ``criterion`` names the cost in the title (e.g. "friction criterion (Huber)").

    A flat profile (the relative rise stays near 0 over ±30 %) shows a parameter
    the data do not determine. The truth (if known) is marked.
    """
    from slipsim.analysis.paper.identification import UNITS

    plt = _plt()
    names = list(scan["profiles"])
    f = np.asarray(scan["factors"])
    c0 = scan["cost0"]
    ncol = 3
    nrow = int(np.ceil(len(names) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(11, 3.1 * nrow), squeeze=False)
    for ax, k in zip(axs.ravel(), names):
        rel = np.asarray(scan["profiles"][k]) / c0 - 1.0
        ax.plot((f - 1.0) * 100, rel * 100, "o-", ms=3)
        ax.axhline(0.0, color="0.6", lw=0.8)
        if truth and fitted and k in truth:
            xt = (truth[k] / fitted[k] - 1.0) * 100
            if abs(xt) <= 100 * scan["span"] * 1.05:
                ax.axvline(xt, color="g", ls="--", lw=1, label="truth")
                ax.legend(fontsize=7)
        ax.set_xlabel(f"{k} change from the fit [%]  ({k} = {fitted[k]:.4g} {UNITS[k]})" if fitted else f"{k} change [%]",
                      fontsize=8)
        ax.set_ylabel("cost rise [%]", fontsize=8)
        ax.set_title(f"{k}: rise at ±{100 * scan['span']:.0f} % = {100 * scan['rise_at_span'][k]:.3g} %", fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axs.ravel()[len(names):]:
        ax.axis("off")
    fig.suptitle(f"Identifiability: {criterion} along each parameter, the others at the fit", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
