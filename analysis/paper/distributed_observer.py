"""The reduced observer checked against the distributed plant: RMSE, identification, regimes.

Generates a campaign with the distributed plant
(:func:`analysis.paper.distributed_campaign.distributed_campaign`), writes it as
CSV (the format ``slipsim identify`` reads), replays the paper's CoR estimator and
observer (21)-(22) on it (:class:`analysis.paper.identification.ObserverCost`)
with the plant's own contact parameters and with the parameters identified on the
campaign by (32)-(33), and splits the error of ω̂ by regime:

- ``|c~| <= 1.5`` / ``|c~| > 1.5``: the true CoR inside / beyond the estimator's
  saturation c~_max = 1.5 (§6): beyond it the estimator puts the CoR at 1.5 ρ and
  reads a translation v as a rotation ω̂ = v / (1.5 ρ), i.e. ω c~/1.5;
- ``falling f_n``: manoeuvres that lower f_n by 30-60 % while loaded;
- ``fast combined``: |ω| > 0.3 rad/s with 0.3 <= |c~| <= 1.5 (torsion and
  translation of the same order);
- ``sliding``: |ω| > 0.01 rad/s.

Run: ``python -m slipsim.analysis.paper.distributed_observer -o DIR [--manoeuvres N]
[--cells 21] [--substeps 8] [--maxiter 30] [--no-identify] [--reuse] [--params FILE]``;
writes ``campaign.csv``, ``extras.npz`` (per-sample truth), ``observer_check.json``,
``observer_check.md`` and ``observer_regimes.png``. ``--reuse`` reads the campaign
back from DIR; ``--params`` takes the parameters ``slipsim identify DIR/campaign.csv``
fitted (its ``params.yaml``) instead of fitting in process.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from slipsim import jsonio
from slipsim.analysis.paper.campaign import save_campaign
from slipsim.analysis.paper.distributed_campaign import distributed_campaign

__all__ = ["regime_masks", "regime_rmse", "diverged_samples", "diverged_manoeuvres", "DIVERGED", "observer_check", "regimes_figure", "save_extras", "load_extras",
           "read_params", "PAPER_RMSE"]

#: The paper's RMSE of ω̂ over its 1342 manoeuvres (§4), rad/s.
PAPER_RMSE = 0.0222


def regime_masks(campaign, extras) -> dict[str, np.ndarray]:
    """Boolean sample masks of the regimes of the module docstring."""
    ct = np.abs(extras.c_tilde)
    w = np.abs(campaign.omega)
    return {
        "all": np.ones(campaign.n_samples, dtype=bool),
        "|c~| <= 1.5": ct <= 1.5,
        "|c~| > 1.5": ct > 1.5,
        "constant f_n": ~extras.falling,
        "falling f_n": extras.falling,
        "fast combined": (w > 0.3) & (ct >= 0.3) & (ct <= 1.5),
        "sliding": w > 0.01,
    }


#: |ω̂| (rad/s) from which a manoeuvre counts as diverged (the identification's rule).
DIVERGED = 1e3


def diverged_samples(campaign, omega_hat: np.ndarray) -> np.ndarray:
    """Per sample: its manoeuvre has a ω̂ that is not finite or reaches :data:`DIVERGED`."""
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(omega_hat) < DIVERGED)
    man = np.unique(campaign.manoeuvre[bad])
    return np.isin(campaign.manoeuvre, man)


def regime_rmse(err: np.ndarray, masks: dict[str, np.ndarray], exclude: np.ndarray | None = None
                ) -> dict[str, dict[str, float]]:
    """RMSE (rad/s) over the finite samples not in ``exclude`` (diverged manoeuvres),
    their count, and the count of samples left out, per regime."""
    keep = np.isfinite(err)
    if exclude is not None:
        keep &= ~exclude
    out = {}
    for k, m in masks.items():
        mf = m & keep
        out[k] = {"rmse": float(math.sqrt(np.mean(err[mf] ** 2))) if mf.any() else math.nan, "n": int(mf.sum()),
                  "n_excluded": int((m & ~keep).sum())}
    return out


def diverged_manoeuvres(campaign, omega_hat: np.ndarray) -> list[int]:
    """Manoeuvres where the observer diverged (:func:`diverged_samples`)."""
    return [int(j) for j in np.unique(campaign.manoeuvre[diverged_samples(campaign, omega_hat)])]


def save_extras(extras, path) -> Path:
    """Write the per-sample ground truth of a campaign (:class:`Extras`) as ``.npz``."""
    import dataclasses

    np.savez(path, **{f.name: getattr(extras, f.name) for f in dataclasses.fields(extras)})
    return Path(path)


def load_extras(path, n_samples: int):
    """Read :func:`save_extras`'s file; checks it has ``n_samples`` samples (one line error)."""
    import dataclasses

    from slipsim.analysis.paper.distributed_campaign import Extras

    with np.load(path) as z:
        names = [f.name for f in dataclasses.fields(Extras)]
        missing = [k for k in names if k not in z.files]
        if missing:
            raise ValueError(f"{path}: not a campaign extras file (missing {', '.join(missing)})")
        ex = Extras(**{k: np.asarray(z[k]) for k in names})
    if ex.c_tilde.size != n_samples:
        raise ValueError(f"{path}: {ex.c_tilde.size} samples, the campaign has {n_samples}")
    return ex


def read_params(path) -> dict[str, float]:
    """The six contact parameters of a ``slipsim identify`` ``params.yaml`` (safe_load)."""
    import yaml

    from slipsim.analysis.paper.identification import PARAM_NAMES

    d = yaml.safe_load(Path(path).read_text())
    if not isinstance(d, dict) or any(k not in d for k in PARAM_NAMES):
        raise ValueError(f"{path}: expected the parameters {', '.join(PARAM_NAMES)} (slipsim identify's params.yaml)")
    return {k: float(d[k]) for k in PARAM_NAMES}


def observer_check(out_dir, *, n_manoeuvres: int = 400, seed: int = 0, cells: int = 21, substeps: int = 8,
                   identify: bool = True, maxiter: int = 30, reuse: bool = False, params_file=None,
                   prefilter_hz: float = 0.0, progress=None) -> dict:
    """Campaign, RMSE at the plant's parameters and at the identified ones, regimes, figure.

    The campaign is generated with the plant at ``cells`` and ``substeps`` every step
    (calm stepping off: the settings at which the paper's experiments hold), written
    to ``campaign.csv`` and ``extras.npz``; with ``reuse`` they are read back from
    ``out_dir``. ``params_file`` (a ``slipsim identify`` ``params.yaml``) gives the
    identified parameters instead of the in-process fit (``identify``).
    ``prefilter_hz`` > 0 low-passes the campaign (f_t, τ, f_n and the true ω,
    :func:`analysis.paper.identification.prefilter`) before the observer runs, as
    ``slipsim identify --prefilter`` does for its fit. Manoeuvres where ω̂
    diverges (:func:`diverged_samples`) are left out of the RMSE and listed.
    """
    from slipsim.analysis.paper.identification import PARAM_NAMES, ObserverCost

    say = progress or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    camp, ex = _check_campaign(out, reuse, n_manoeuvres, seed, cells, substeps, say)
    if prefilter_hz > 0.0:
        from slipsim.analysis.paper.identification import prefilter

        camp = prefilter(camp, prefilter_hz)
    masks = regime_masks(camp, ex)
    truth = {k: camp.meta[f"truth.{k}"] for k in PARAM_NAMES}
    report: dict = {"n_manoeuvres": camp.n_manoeuvres, "n_samples": camp.n_samples,
                    "cells": int(camp.meta.get("plant_cells", cells)),
                    "substeps": int(camp.meta.get("plant_substeps", substeps)),
                    "seed": seed, "paper_rmse": PAPER_RMSE, "truth": truth, "prefilter_hz": prefilter_hz,
                    "sim_seconds": camp.meta.get("sim_seconds", math.nan)}
    omega_hat = {}
    cost = ObserverCost(camp)  # the CoR estimator's c~max = 1.5 (paper §6)
    wh = cost.omega_hat(truth)
    omega_hat["truth, c~max 1.5"] = wh
    report["truth_cmax_1.5"] = regime_rmse(wh - camp.omega, masks, diverged_samples(camp, wh))
    report["diverged_truth"] = diverged_manoeuvres(camp, wh)
    fitted = None
    if params_file is not None:
        fitted = {"params": read_params(params_file), "source": str(params_file)}
    elif identify:
        from slipsim.analysis.paper.identification import identify as _identify

        res = _identify(ObserverCost(camp), truth, maxiter=maxiter, progress=say)
        fitted = {"params": res.params, "message": res.message, "iterations": res.n_iterations,
                  "seconds": res.seconds}
    if fitted is not None:
        wh = cost.omega_hat(fitted["params"])
        omega_hat["identified, c~max 1.5"] = wh
        fitted["regimes"] = regime_rmse(wh - camp.omega, masks, diverged_samples(camp, wh))
        fitted["diverged"] = diverged_manoeuvres(camp, wh)
        fitted["relative_error"] = {k: fitted["params"][k] / truth[k] - 1.0 for k in PARAM_NAMES}
        report["identified"] = fitted
    report["wall_seconds"] = time.perf_counter() - t0
    jsonio.write(out / "observer_check.json", report, fallback=float)
    (out / "observer_check.md").write_text(_markdown(report))
    regimes_figure(camp, ex, omega_hat, masks, out / "observer_regimes.png")
    return report


def _check_campaign(out: Path, reuse: bool, n_manoeuvres: int, seed: int, cells: int, substeps: int, say):
    """The campaign and its per-sample truth: read back from ``out`` (``reuse``) or
    generated with the plant at ``cells``/``substeps`` every step and written there."""
    from slipsim.analysis.paper.campaign_io import load_campaign

    if reuse:
        camp = load_campaign(out / "campaign.csv")
        ex = load_extras(out / "extras.npz", camp.n_samples)
        say(f"campaign read: {camp.n_manoeuvres} manoeuvres, {camp.n_samples} samples")
        return camp, ex
    camp, ex = distributed_campaign(n_manoeuvres, seed, cells=cells, substeps=substeps, calm_substeps=substeps)
    say(f"campaign: {camp.n_manoeuvres} manoeuvres, {camp.n_samples} samples, {camp.meta['sim_seconds']:.1f} s")
    save_campaign(camp, out / "campaign.csv", comments=[
        "slipsim sliding campaign generated by the distributed-contact plant (distributed_slider)",
        f"{camp.n_manoeuvres} manoeuvres at 500 Hz, {cells} cells, {substeps} substeps; truth.* are the plant's "
        "contact parameters",
    ])
    save_extras(ex, out / "extras.npz")
    return camp, ex


def _markdown(r: dict) -> str:
    cols = [k for k in ("truth_cmax_1.5", "identified") if k in r]
    names = {"truth_cmax_1.5": "plant's parameters", "identified": "identified on the campaign"}
    lines = [f"# Reduced observer on a distributed-plant campaign ({r['n_manoeuvres']} manoeuvres, "
             f"{r['cells']}-cell grid, {r['substeps']} substeps); paper RMSE {PAPER_RMSE} rad/s", "",
             "| regime | samples | " + " | ".join(names[c] for c in cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    first = r[cols[0]]
    for reg, v in first.items():
        row = [f"{(r[c]['regimes'] if c == 'identified' else r[c])[reg]['rmse']:.4f}" for c in cols]
        lines.append(f"| {reg} | {v['n']} | " + " | ".join(row) + " |")
    div = {"truth_cmax_1.5": r.get("diverged_truth", []), "identified": r.get("identified", {}).get("diverged", [])}
    lines += ["", f"Prefilter {r.get('prefilter_hz', 0.0):g} Hz (0 = raw). RMSE without the manoeuvres where the "
              f"observer diverged (ω̂ not finite or >= {DIVERGED:g} rad/s): "
              + "; ".join(f"{names[c]}: {div[c] or 'none'}" for c in cols)]
    if "identified" in r:
        p = r["identified"]["params"]
        err = r["identified"]["relative_error"]
        lines += ["", "| parameter | plant | identified | identified / plant − 1 |", "|---|---|---|---|"]
        lines += [f"| {k} | {r['truth'][k]:.4g} | {v:.4g} | {100 * err[k]:+.1f} % |" for k, v in p.items()]
    return "\n".join(lines) + "\n"


def regimes_figure(camp, ex, omega_hat: dict, masks: dict, path) -> Path:
    """Three panels: RMSE per regime; per-manoeuvre RMSE vs the true CoR; the worst manoeuvre."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 10))
    regs = list(masks)
    width = 0.8 / len(omega_hat)
    for i, (lab, wh) in enumerate(omega_hat.items()):
        r = regime_rmse(wh - camp.omega, masks)
        ax[0].bar(np.arange(len(regs)) + i * width, [r[k]["rmse"] for k in regs], width, label=lab)
    ax[0].axhline(PAPER_RMSE, color="k", ls="--", lw=0.8, label="paper 0.0222 rad/s")
    ax[0].set_xticks(np.arange(len(regs)) + 0.4 - width / 2, regs, fontsize=8)
    ax[0].set_yscale("log")
    ax[0].set_ylabel("RMSE of ω̂ (rad/s)")
    ax[0].legend(fontsize=7)
    wh = omega_hat["truth, c~max 1.5"]
    st = camp.starts
    per = np.array([math.sqrt(np.mean((wh[a:b] - camp.omega[a:b]) ** 2)) for a, b in zip(st[:-1], st[1:])])
    kpk = [a + int(np.argmax(np.abs(camp.omega[a:b]))) for a, b in zip(st[:-1], st[1:])]
    ctp = np.abs(ex.c_tilde[kpk])
    fall = ex.falling[kpk]
    ax[1].loglog(ctp[~fall], per[~fall], ".", ms=4, label="constant f_n")
    ax[1].loglog(ctp[fall], per[fall], ".", ms=4, label="falling f_n")
    ax[1].axvline(1.5, color="0.4", ls=":", lw=0.8)
    ax[1].annotate(" estimator saturation c~ = 1.5", (1.5, 0.04), xycoords=("data", "axes fraction"), fontsize=7)
    ax[1].set_xlabel("true |c~| at the peak of |ω| (-)")
    ax[1].set_ylabel("RMSE per manoeuvre,\nplant's parameters (rad/s)")
    ax[1].legend(fontsize=7)
    bad = ~(per < DIVERGED)
    if bad.any():  # the observer diverged: drawn at the top of the panel
        ax[1].plot(ctp[bad], np.full(bad.sum(), np.nanmax(per)), "rx", ms=6, label="observer diverged")
        ax[1].legend(fontsize=7)
    j = int(np.argmax(np.where((ctp <= 1.5) & ~bad, per, -1.0)))  # the worst inside the saturation
    a, b = st[j], st[j + 1]
    tt = camp.t[a:b] - camp.t[a]
    ax[2].plot(tt, camp.omega[a:b], "k", lw=1.2, label="true ω (distributed plant)")
    for lab, w in omega_hat.items():
        ax[2].plot(tt, w[a:b], lw=0.9, label=f"ω̂ ({lab})")
    ax[2].set_xlabel("time in manoeuvre (s)")
    ax[2].set_ylabel("ω (rad/s)")
    ax[2].set_title(f"worst manoeuvre with |c~| <= 1.5: #{j}, f_n {camp.f_n[a]:.2f} N"
                    f"{' falling' if fall[j] else ''}, true |c~| {ctp[j]:.2f}", fontsize=9)
    ax[2].legend(fontsize=7)
    for x in ax:
        x.grid(True, lw=0.3, alpha=0.6)
    fig.suptitle("Reduced observer (21)-(22) on a campaign of the distributed plant", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", default="slipsim-observer-check")
    ap.add_argument("--manoeuvres", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cells", type=int, default=21)
    ap.add_argument("--substeps", type=int, default=8)
    ap.add_argument("--maxiter", type=int, default=30)
    ap.add_argument("--no-identify", action="store_true")
    ap.add_argument("--reuse", action="store_true", help="read OUT/campaign.csv and OUT/extras.npz")
    ap.add_argument("--params", help="identified parameters: a 'slipsim identify' params.yaml")
    ap.add_argument("--prefilter", type=float, default=0.0, help="low-pass the campaign at HZ first (0 = none)")
    a = ap.parse_args(argv)
    r = observer_check(a.out, n_manoeuvres=a.manoeuvres, seed=a.seed, cells=a.cells, substeps=a.substeps,
                       identify=not a.no_identify, maxiter=a.maxiter, reuse=a.reuse, params_file=a.params,
                       prefilter_hz=a.prefilter,
                       progress=lambda s: print(s, file=sys.stderr, flush=True))
    print(_markdown(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
