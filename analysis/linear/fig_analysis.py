"""Figures of the linear analysis: Bode, Nyquist, sensitivities, stability maps, envelope.

Matplotlib with the Agg backend; frequencies in rad/s (bottom axis) and Hz (top
axis: the rates are in Hz), gains in dB, phases in degrees, forces in N. Bode
plots mark the gain and phase margins where they are read; map axes follow the
grid (logarithmic for a geometric grid). Every function writes one PNG and
returns its path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import control  # noqa: E402

from slipsim.analysis.linear.loops import LoopResult, _freqresp, frequency_grid  # noqa: E402

__all__ = ["bode_figure", "nyquist_figure", "sensitivity_figure", "map_figure", "cd_map_figure", "envelope_figure",
           "uncertainty_figure"]

_STYLE = {"sampled": ("C0", "-"), "harmonic": ("C1", "-."), "d2d": ("C2", "--"), "continuous": ("C3", ":")}
_LABEL = {"sampled": "sampled data (exact lifting)",
          "harmonic": "sampled data, fundamental harmonic L_00 (what a sinusoid test measures)",
          "d2d": "d2d rate conversion (Simulink-style)", "continuous": "continuous idealisation"}


def _label(r: LoopResult) -> str:
    if r.kind == "sampled" and "note" in r.info:
        return "sampled data, injection held over the slow period (ZOH, approximate here)"
    return _LABEL.get(r.kind, r.kind)


def _is_frd(L) -> bool:
    return isinstance(L, control.FrequencyResponseData)


def _grid(results: Sequence[LoopResult]) -> np.ndarray:
    ws = [np.asarray(r.L.omega) if _is_frd(r.L) else frequency_grid(r.L, n=1200) for r in results]
    lo = min(w[0] for w in ws)
    hi = max(w[-1] for w in ws)
    return np.logspace(math.log10(lo), math.log10(hi), 1500)


def _resp(r: LoopResult, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if _is_frd(r.L):
        return np.asarray(r.L.omega), np.asarray(r.L.frdata)[0, 0]
    if r.L.dt:
        w = w[w < math.pi / r.L.dt]
    return w, _freqresp(r.L, w)


def _hz_axis(ax) -> None:
    """A top axis in Hz matching the bottom one in rad/s."""
    top = ax.secondary_xaxis("top", functions=(lambda w: w / (2 * math.pi), lambda f: 2 * math.pi * f))
    top.set_xlabel("frequency (Hz)")


def _mark_margins(ax1, ax2, r: LoopResult, color, text: bool = True) -> None:
    """Gain margin (arrow at the phase crossover, |L| up to 0 dB) and phase margin
    (arrow at the gain crossover, -180 deg up to the phase), as a Bode plot shows
    them; ``text``: also write the values (the other curves' are in the legend)."""
    m = r.margins
    wpc, gm_db = m.get("w_pc", math.nan), m.get("gm_db", math.nan)
    if np.isfinite(wpc) and np.isfinite(gm_db):
        ax1.annotate("", xy=(wpc, 0.0), xytext=(wpc, -gm_db),
                     arrowprops=dict(arrowstyle="<->", color=color, lw=1.2))
        if text:
            ax1.text(wpc, -0.5 * gm_db, f"GM {gm_db:.1f} dB \nat {wpc:.3g} rad/s ", color=color, fontsize=7,
                     va="center", ha="right")
    wc, pm = m.get("w_c", math.nan), m.get("pm", math.nan)
    if np.isfinite(wc) and np.isfinite(pm):
        ax2.annotate("", xy=(wc, -180.0 + pm), xytext=(wc, -180.0),
                     arrowprops=dict(arrowstyle="<->", color=color, lw=1.2))
        if text:
            ax2.text(wc, -180.0 + 0.5 * pm, f" PM {pm:.1f}°\n at {wc:.3g} rad/s", color=color, fontsize=7,
                     va="center")
        ax1.plot([wc], [0.0], "o", color=color, ms=4)


def bode_figure(results: Sequence[LoopResult], path: str | Path, title: str = "") -> Path:
    """Bode plot of the loop transfers L of ``results`` (one opening, several kinds),
    with the gain and phase margins of each marked where they are read."""
    w = _grid(results)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
    zero = []
    for n, r in enumerate(results):
        ww, L = _resp(r, w)
        c, ls = _STYLE.get(r.kind, ("k", "-"))
        lab = _label(r)
        m = r.margins
        if m.get("zero_loop"):
            zero.append(lab)
            continue
        if np.isfinite(m.get("pm", np.nan)):
            lab += f": PM {m['pm']:.1f}°, w_c {m['w_c']:.3g} rad/s"
        if np.isfinite(m.get("gm_db", np.nan)):
            lab += f", GM {m['gm_db']:.1f} dB"
        if m.get("stable") is False:
            lab += " (closed loop UNSTABLE)"
        ax1.semilogx(ww, 20 * np.log10(np.abs(L)), color=c, ls=ls, label=lab)
        ax2.semilogx(ww, np.degrees(np.unwrap(np.angle(L))), color=c, ls=ls)
        _mark_margins(ax1, ax2, r, c, text=n == 0)
        if r.L.dt and not _is_frd(r.L):
            for ax in (ax1, ax2):
                ax.axvline(math.pi / r.L.dt, color=c, lw=0.6, alpha=0.5)
    if zero:
        ax1.text(0.5, 0.5, "identically zero loop (no margins to mark):\n" + "\n".join(zero),
                 transform=ax1.transAxes, ha="center", va="center", fontsize=8)
    ax1.axhline(0.0, color="k", lw=0.6)
    for k in (-180, -540):
        ax2.axhline(k, color="k", lw=0.6, ls="--")
    lo, hi = ax2.get_ylim()
    ax2.set_ylim(max(lo, -720.0), min(hi, 90.0))
    ax1.set_ylim(max(ax1.get_ylim()[0], -100.0), ax1.get_ylim()[1])
    ax1.set_ylabel("|L| (dB)")
    ax2.set_ylabel("phase of L (deg)")
    ax2.set_xlabel("frequency (rad/s)   [thin vertical lines: Nyquist frequency of the sampled loop]")
    _hz_axis(ax1)
    if ax1.get_legend_handles_labels()[0]:
        ax1.legend(fontsize=7, loc="lower left")
    ax1.grid(True, which="both", alpha=0.3)
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or f"Loop transfer L at {results[0].opening}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def nyquist_figure(results: Sequence[LoopResult], path: str | Path, title: str = "") -> Path:
    """Nyquist plot (positive and negative frequencies) near -1, with the disk of
    the symmetric disk margin and the unit circle."""
    w = _grid(results)
    fig, ax = plt.subplots(figsize=(7, 7))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), color="0.7", lw=0.8, label="|L| = 1")
    for r in results:
        ww, L = _resp(r, w)
        c, ls = _STYLE.get(r.kind, ("k", "-"))
        ax.plot(L.real, L.imag, color=c, ls=ls, label=_label(r))
        ax.plot(L.real, -L.imag, color=c, ls=ls, alpha=0.35)
        a = r.margins.get("disk_alpha", np.nan)
        if np.isfinite(a) and a < 2:
            # the skew-0 disk: L may move within gains [(2-a)/(2+a), (2+a)/(2-a)]
            lo, hi = (2 - a) / (2 + a), (2 + a) / (2 - a)
            cx, rad = -0.5 * (1 / lo + 1 / hi), 0.5 * (1 / lo - 1 / hi)
            ax.plot(cx + rad * np.cos(th), rad * np.sin(th), color=c, lw=0.6, ls="-.",
                    label=f"disk margin alpha = {a:.2f} ({r.kind})")
    ax.plot([-1], [0], "kx", ms=10, mew=2, label="-1")
    ax.set_xlim(-3, 1.5)
    ax.set_ylim(-2.5, 2.5)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(title or f"Nyquist of L at {results[0].opening} (negative feedback: -1 is critical)", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def sensitivity_figure(results: Sequence[LoopResult], path: str | Path, title: str = "") -> Path:
    """|S| = |1/(1+L)| and |T| = |L/(1+L)| in dB."""
    w = _grid(results)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r in results:
        ww, L = _resp(r, w)
        c, ls = _STYLE.get(r.kind, ("k", "-"))
        S = 1 / (1 + L)
        ms = r.margins.get("Ms", np.nan)
        note = f"Ms = {ms:.2f}" if np.isfinite(ms) else "closed loop unstable: no Ms"
        ax.semilogx(ww, 20 * np.log10(np.abs(S)), color=c, ls=ls, label=f"|S| {r.kind} ({note})")
        ax.semilogx(ww, 20 * np.log10(np.abs(L * S)), color=c, ls=ls, alpha=0.5, label=f"|T| {r.kind}")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("frequency (rad/s)")
    _hz_axis(ax)
    ax.set_ylabel("gain (dB)")
    ax.set_ylim(-60, 20)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or f"Sensitivity and complementary sensitivity at {results[0].opening}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _scale(v: np.ndarray) -> str:
    """``"log"`` for a geometric grid (equal ratios, positive), else ``"linear"``."""
    v = np.asarray(v, dtype=float)
    if v.size < 3 or np.any(v <= 0):
        return "linear"
    r = np.diff(np.log(v))
    lin = np.diff(v)
    if np.allclose(lin, lin[0], rtol=1e-6):
        return "linear"
    return "log" if np.allclose(r, r[0], rtol=1e-6) else "linear"


def map_figure(gmap: dict[str, Any], path: str | Path, title: str = "", extra: Sequence[tuple] = ()) -> Path:
    """(k_p, k_i) map: phase margin where stable, the stability boundary, the
    diagram's gains marked (and ``extra`` points ``(k_p, k_i, label, color)``)."""
    kp, ki = gmap["kp"], gmap["ki"]
    KP, KI = np.meshgrid(kp, ki, indexing="ij")
    pm = np.where(gmap["stable"], gmap["pm"], np.nan)
    pm = np.where(np.isfinite(pm), pm, np.nan)
    fig, axs = plt.subplots(1, 2, figsize=(12, 5))
    cs = axs[0].contourf(KP, KI, pm, levels=np.arange(0, 181, 10), cmap="viridis")
    fig.colorbar(cs, ax=axs[0], label="phase margin (deg), stable points")
    gm = np.where(gmap["stable"], 20 * np.log10(np.where(np.isfinite(gmap["gm"]), gmap["gm"], 1e6)), np.nan)
    cs2 = axs[1].contourf(KP, KI, np.clip(gm, 0, 40), levels=np.arange(0, 41, 2.5), cmap="magma")
    fig.colorbar(cs2, ax=axs[1], label="gain margin (dB), stable points (clipped at 40)")
    for ax in axs:
        ax.contour(KP, KI, gmap["radius"], levels=[1.0], colors="r", linewidths=1.5)
        ax.contourf(KP, KI, (~gmap["stable"]).astype(float), levels=[0.5, 1.5], colors="none", hatches=["//"])
        p = gmap.get("paper")
        if p is not None:
            ax.plot(p[0], p[1], "w*", ms=16, mec="k", label=f"diagram's gains k_p={p[0]:g}, k_i={p[1]:g}")
        for (a, b, lab, col) in extra:
            ax.plot(a, b, "o", color=col, mec="k", ms=8, label=lab)
        ax.set_xscale(_scale(kp))
        ax.set_yscale(_scale(ki))
        ax.set_xlabel("k_p (N per unit S)")
        ax.set_ylabel("k_i (N/s per unit S)")
        ax.legend(fontsize=7, loc="upper right")
    axs[0].set_title("stability boundary (red; hatched = unstable) and PM", fontsize=9)
    axs[1].set_title("gain margin at the loop opening", fontsize=9)
    fig.suptitle(title or f"(k_p, k_i) map, {gmap['points']} points, {gmap['seconds']:.1f} s", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def cd_map_figure(cmap: dict[str, Any], path: str | Path, title: str = "") -> Path:
    """C_d maps: stability and worst PM over (k_cd, z_cd) at each p_cd slice."""
    k, z, p = cmap["k_cd"], cmap["z_cd"], cmap["p_cd"]
    n = p.size
    fig, axs = plt.subplots(1, n, figsize=(4.5 * n, 4.2), squeeze=False)
    K, Z = np.meshgrid(k, z, indexing="ij")
    for l in range(n):
        ax = axs[0, l]
        gm = np.where(cmap["stable"][:, :, l], cmap["gm"][:, :, l], np.nan)
        gmdb = 20 * np.log10(np.where(np.isfinite(gm) & (gm > 0), gm, np.nan))
        cs = ax.contourf(K, Z, gmdb, levels=20, cmap="viridis")
        r = cmap["radius"][:, :, l]
        if np.nanmin(r) < 1 < np.nanmax(r):
            ax.contour(K, Z, r, levels=[1.0], colors="r")
        ax.contourf(K, Z, np.where(np.isnan(r), np.nan, (r >= 1).astype(float)), levels=[0.5, 1.5],
                    colors="none", hatches=["//"])
        pk, pz, pp = cmap["paper"]
        if abs(p[l] - pp) <= 1e-9 * max(1.0, pp):
            ax.plot(pk, pz, "w*", ms=14, mec="k", label=f"diagram's C_d (k_cd={pk:g}, z_cd={pz:g}, p_cd={pp:g})")
            ax.legend(fontsize=7)
        ax.set_xscale(_scale(k))
        ax.set_yscale(_scale(z))
        ax.set_xlabel("k_cd (N s/rad)")
        ax.set_ylabel("z_cd (rad/s)")
        ax.set_title(f"p_cd = {p[l]:g} rad/s", fontsize=9)
        fig.colorbar(cs, ax=ax, label="worst GM (dB), |.| slopes ±1")
    fig.suptitle(title or f"C_d map (36) at the hold, opening {cmap['opening']}: {cmap['points']} points, "
                          f"{cmap['seconds']:.1f} s; hatched = unstable",
                 fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _coincide(rows: Sequence[dict[str, Any]], key: str) -> bool:
    """Do the objects' curves of ``key`` coincide (same forces, within 1 %)?"""
    by: dict[float, list[float]] = {}
    for r in rows:
        v = r.get(key)
        if r.get("hold", True) and isinstance(v, float) and np.isfinite(v):
            by.setdefault(round(float(r["f_n"]), 6), []).append(v)
    spread = [max(v) - min(v) for v in by.values() if len(v) > 1]
    scale = [max(abs(x) for x in v) for v in by.values() if len(v) > 1]
    return bool(spread) and all(d <= 0.01 * max(s, 1e-9) for d, s in zip(spread, scale))


def envelope_figure(rows: Sequence[dict[str, Any]], path: str | Path, opening: str = "f_ref", title: str = "") -> Path:
    """Phase margin, gain margin and crossover across the grasp-force envelope;
    forces with no hold are marked (grey x on the force axis)."""
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.6))
    objs = sorted({r["object"] for r in rows})
    for i, o in enumerate(objs):
        rr = sorted((r for r in rows if r["object"] == o and r.get("hold", True)), key=lambda r: r["f_n"])
        f = np.array([r["f_n"] for r in rr])
        for kind, ls in (("sampled", "-"), ("continuous", ":")):
            pm = np.array([r.get(f"{opening}.{kind}.pm", np.nan) for r in rr], dtype=float)
            gm = np.array([r.get(f"{opening}.{kind}.gm_db", np.nan) for r in rr], dtype=float)
            wc = np.array([r.get(f"{opening}.{kind}.w_c", np.nan) for r in rr], dtype=float)
            st = np.array([bool(r.get(f"{opening}.{kind}.stable", False)) for r in rr], dtype=bool)
            lab = f"{o} ({kind})"
            # later objects drawn thinner, so that coinciding curves stay visible
            lw, ms = 3.0 - 0.6 * i, 7 - i
            axs[0].semilogx(f, np.where(st, pm, np.nan), ls=ls, marker="o", color=f"C{i}", label=lab, lw=lw, ms=ms)
            axs[1].semilogx(f, np.where(np.isfinite(gm), gm, np.nan), ls=ls, marker="o", color=f"C{i}", label=lab,
                            lw=lw, ms=ms)
            axs[2].loglog(f, wc, ls=ls, marker="o", color=f"C{i}", label=lab, lw=lw, ms=ms)
            axs[0].plot(f[~st], np.zeros((~st).sum()), "rx", ms=10, mew=2)
    missing = [r for r in rows if not r.get("hold", True)]
    for r in missing:
        for ax in axs:
            ax.plot([r["f_n"]], [0.0] if ax is not axs[2] else [1.0], "x", color="0.4", ms=12, mew=2)
    if missing:
        axs[0].text(0.02, 0.02, "grey x: no hold at that force ("
                    + ", ".join(sorted({f"{r['object']} {r['f_n']:g} N" for r in missing})) + ")",
                    transform=axs[0].transAxes, fontsize=6, va="bottom")
    if len(objs) > 1 and _coincide(rows, f"{opening}.sampled.pm") and _coincide(rows, f"{opening}.sampled.gm_db"):
        fig.text(0.5, 0.005, "The objects' curves coincide: at a hold (S = S_a) the loop sees the object only through "
                 "the static gain dS/df_n, about -(1 + gamma) S_a / f_n (mu and delta cancel in (37); gamma is "
                 "Table 1's for every object), so the margins depend on the grasp force alone.",
                 ha="center", va="bottom", fontsize=7.5, style="italic")
    axs[0].set_ylabel("phase margin (deg)  [red x: closed loop unstable]")
    axs[1].set_ylabel("gain margin (dB)")
    axs[1].axhline(0, color="k", lw=0.6)
    axs[2].set_ylabel("gain crossover w_c (rad/s)")
    for ax in axs:
        ax.set_xlabel("grasp force at the hold f_n (N)")
        ax.grid(True, which="both", alpha=0.3)
    axs[0].legend(fontsize=6)
    fig.suptitle(title or f"Margins across the force envelope (opening {opening})", fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def uncertainty_figure(u: dict[str, Any], path: str | Path, title: str = "") -> Path:
    """Margins per uncertainty corner (real object off the controller's model);
    corners without a hold are drawn as such, with the real S there."""
    rows = u["rows"]
    x = np.arange(len(rows))
    held = np.array([bool(r["hold"]) for r in rows])
    stable = np.array([bool(r["stable"]) for r in rows])
    fig, axs = plt.subplots(3, 1, figsize=(max(8, 0.42 * len(rows) + 2), 8), sharex=True)
    for ax, key, lab in ((axs[0], "pm", "phase margin (deg)"), (axs[1], "gm_db", "gain margin (dB)")):
        v = np.array([r[key] for r in rows], dtype=float)
        for sel, col, lab in ((held & stable, "C0", "holds, closed loop stable"),
                              (held & ~stable, "C3", "holds, closed loop UNSTABLE")):
            if sel.any():
                ax.bar(x[sel], np.nan_to_num(v[sel]), color=col, label=lab)
        top = np.nanmax(np.where(np.isfinite(v), v, np.nan)) if np.isfinite(v).any() else 1.0
        for i in x[~held]:
            ax.axvspan(i - 0.45, i + 0.45, color="0.85")
            ax.text(i, 0.5 * top, "no hold:\nslips", ha="center", va="center", fontsize=6, rotation=90)
        ax.set_ylabel(lab)
        ax.grid(True, axis="y", alpha=0.3)
    if axs[0].get_legend_handles_labels()[0]:
        axs[0].legend(fontsize=7, loc="lower right", framealpha=0.9)
    s = np.array([r["S_true"] for r in rows], dtype=float)
    axs[2].bar(x, s, color=np.where(s >= 1.0, "C3", "C2"))
    axs[2].axhline(1.0, color="k", lw=0.8, ls="--")
    axs[2].set_ylabel("real S at the controller's force\n(>= 1: the object slips)")
    axs[2].set_xticks(x)
    axs[2].set_xticklabels([f"mu x{r['mu_factor']:g}\nbeta x{r['beta_a_factor']:g}\nm x{r['mass_factor']:g}"
                            for r in rows], fontsize=6)
    axs[2].set_xlabel("corner (factors on the plant's mu and beta_A and on the object's mass)")
    w = u["worst"]
    fig.suptitle(title or (f"Uncertainty at {u['f_n']:.3g} N ({u['object']}, opening {u.get('opening', 'f_ref')}): "
                           f"{len(rows) - len(w['no_hold'])} of {len(rows)} corners hold; worst PM {w['pm']:.1f} deg, "
                           f"GM {w['gm_db']:.1f} dB"), fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
