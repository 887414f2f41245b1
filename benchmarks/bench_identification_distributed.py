"""Benchmark: the reduced friction criterion on campaigns of the distributed-contact plant.

The distributed plant (``distributed_slider``: a grid of LuGre cells, its own
quadrature of the pressure, an implicit integrator) is not the reduced model the
criterion embeds. At the plant's own parameters (``truth.*`` of the campaign) the
script measures the criterion's RMSE without noise (the model mismatch alone) and
with noise, against the torque noise of y at rest, then fits from the truth
(all six free, the default criterion) and from the data's own guess, and writes
``benchmarks/results/identification_recovery/distributed.md``.

Run: ``python benchmarks/bench_identification_distributed.py [--manoeuvres 300] [--truth A]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def _fit_rows(cost, truth, guess, label):
    from slipsim.analysis.paper.identification import PARAM_NAMES, identify_in_stages

    res = identify_in_stages(cost, guess, stage_manoeuvres=150, maxiter=40)
    err = " | ".join(f"{100 * (res.params[k] / truth[k] - 1):+.1f}" for k in PARAM_NAMES)
    return (f"| {label} | {err} | {res.rmse * 1e3:.4f} | {', '.join(res.at_bound) or '-'} |", res)


def _representable(noisy, clean, extras, truth) -> list[str]:
    """The manoeuvres whose true CoR stays inside the estimator's saturation (median |c~| < 1):
    the mismatch at the truth there, the fit from the truth, and the combinations g (μδ) and σ1 (β_A δ⁴) keep."""
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import PARAM_NAMES, identify

    st = noisy.starts
    med = np.array([np.nanmedian(np.abs(extras.c_tilde[a:b])) for a, b in zip(st[:-1], st[1:])])
    idx = np.flatnonzero(med < 1.0)
    out = ["", f"Manoeuvres whose true CoR stays inside the estimator's saturation (median |c~| < 1): "
           f"{idx.size} of {med.size}.", "",
           "| data | RMSE at the truth, N*mm | RMS of y, N*mm | " + " | ".join(f"{k} %" for k in PARAM_NAMES)
           + " | mu*delta % | beta_a*delta^4 % |", "|" + "---|" * 11]
    for label, camp, loss in (("noiseless", clean, "linear"), ("noise on", noisy, "huber")):
        cost = FrictionCost(camp.subset(idx), loss=loss)
        yh, y = cost.torque(truth)
        r = identify(cost, truth, maxiter=25).params
        e = {k: r[k] / truth[k] for k in PARAM_NAMES}
        out.append(f"| {label} | {1e3 * np.sqrt(np.mean((yh - y) ** 2)):.3f} | {1e3 * np.sqrt(np.mean(y ** 2)):.3f} | "
                   + " | ".join(f"{100 * (e[k] - 1):+.1f}" for k in PARAM_NAMES)
                   + f" | {100 * (e['mu'] * e['delta'] - 1):+.1f} | {100 * (e['beta_a'] * e['delta'] ** 4 - 1):+.1f} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manoeuvres", type=int, default=300)
    ap.add_argument("--truth", default="A", help="a name of bench_identification.TRUTHS")
    ap.add_argument("--out", default="benchmarks/results/identification_recovery/distributed.md")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_identification import TRUTHS, _NAMES

    from slipsim.analysis.paper.distributed_campaign import distributed_campaign
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.initial_guess import initial_guess, multistart_guess, refine_guess

    truth = dict(zip(_NAMES, TRUTHS[args.truth]))
    t0 = time.process_time()
    noisy, extras = distributed_campaign(args.manoeuvres, 0, truth=truth)
    clean, _ = distributed_campaign(args.manoeuvres, 0, truth=truth, noise=False)
    gen_cpu = time.process_time() - t0
    lines = [f"# The reduced friction criterion on the distributed plant (truth {args.truth})", "",
             f"{args.manoeuvres} manoeuvres of `distributed_campaign` (21 cells), truth "
             + ", ".join(f"{k} = {truth[k]:g}" for k in _NAMES) + f"; generated in {gen_cpu:.0f} s CPU.", ""]
    c_clean = FrictionCost(clean, loss="linear")
    c_noisy = FrictionCost(noisy)
    noise = c_noisy.noise_scale()
    lines += ["| at the plant's parameters | RMSE of y - y_hat, N*mm |", "|---|---|",
              f"| noiseless (model mismatch alone, 20 Hz low-pass) | {1e3 * c_clean.rmse(truth):.4f} |",
              f"| noiseless, one step per sample, no inertia (the previous criterion) | "
              f"{1e3 * FrictionCost(clean, loss='linear', model_substeps=1, inertia=0.0).rmse(truth):.4f} |",
              f"| noise on (Huber) | {1e3 * c_noisy.rmse(truth):.4f} |",
              f"| torque noise of y at rest (robust std) | {1e3 * noise:.4f} |", "",
              "| fit (friction criterion, defaults) | " + " | ".join(f"{k} %" for k in _NAMES)
              + " | RMSE N*mm | at bound |", "|" + "---|" * 9]
    row, _ = _fit_rows(c_noisy, truth, truth, "noise on, from the truth")
    lines.append(row)
    g = initial_guess(noisy, c_tilde_max=c_noisy.c_tilde_max)["params"]
    sub = c_noisy.on(noisy.subset(np.unique(np.linspace(0, noisy.n_manoeuvres - 1, 60).round().astype(np.int64))))
    g = multistart_guess(sub, refine_guess(sub, g)["params"], manoeuvres=60)["params"]
    row, _ = _fit_rows(c_noisy, truth, g, "noise on, from the data's own guess")
    lines.append(row)
    row, _ = _fit_rows(c_clean, truth, truth, "noiseless, from the truth")
    lines.append(row)
    lines += _representable(noisy, clean, extras, truth)
    lines += ["", f"Produced by `python benchmarks/bench_identification_distributed.py --manoeuvres {args.manoeuvres} "
              f"--truth {args.truth}` ({time.process_time() - t0:.0f} s CPU in all)."]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
