"""``slipsim campaign``: write a synthetic sliding campaign (the paper's bench, §4) as CSV."""

from __future__ import annotations

import argparse
import sys

from slipsim.cli._args import integer, number

HELP = "simulate a sliding-manoeuvre campaign (slider plant + sensor noise) and write it as CSV"
DESCRIPTION = """\
Stand-in for the paper's data collection (Section 4, Figure 4): a robot presses a
slider against the fingertip at a constant normal force and pushes it with a load
ramp (force/torque mix from pure translation to pure rotation) past the limit
surface, so it slides at increasing velocity, then releases it. Each manoeuvre is
simulated with the slider plant block (Table 1 contact, J of the slider block),
sampled at 500 Hz by the tactile sensor block (seeded noise on f_t, tau, f_n);
the ground-truth omega is the plant's, noiseless. The CSV (columns t [s],
manoeuvre, f_n [N], f_t [N], tau [N*m], omega [rad/s]) carries the true parameters
as '# truth.<name> = value' lines; 'slipsim identify' reads it."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--out", required=True, metavar="FILE", help="output CSV file")
    parser.add_argument("--manoeuvres", type=integer(1, 100000), default=1342, help="number of manoeuvres (default 1342, as the paper)")
    parser.add_argument("--seed", type=integer(0, 2**32 - 1), default=0, help="seed of the manoeuvre design and the sensor noise (default 0)")
    parser.add_argument("--no-noise", action="store_true", help="noiseless sensor")
    parser.add_argument("--f-n-range", type=number(0, 1e3, low_open=True), nargs=2, default=(0.5, 5.0), metavar=("LO", "HI"),
                        help="normal force range in N (log-uniform; default 0.5 5)")
    parser.add_argument("--omega-range", type=number(0, 1e3, low_open=True), nargs=2, default=(0.05, 0.8), metavar=("LO", "HI"),
                        help="peak sliding velocity, rising over the campaign, rad/s (default 0.05 0.8)")


def run(args: argparse.Namespace) -> int:
    import time

    from slipsim.analysis.paper.campaign import save_campaign, synthetic_campaign

    from slipsim.cli._output import check_out_file, staged_file

    for name, (lo, hi) in (("--f-n-range", args.f_n_range), ("--omega-range", args.omega_range)):
        if not lo <= hi:
            raise ValueError(f"{name}: LO must be <= HI, got {lo:g} {hi:g}")
    out = check_out_file(args.out)  # before the work
    t0 = time.perf_counter()
    c = synthetic_campaign(args.manoeuvres, args.seed, noise=not args.no_noise,
                           f_n_range=tuple(args.f_n_range), omega_range=tuple(args.omega_range))
    with staged_file(out) as tmp:
        save_campaign(c, tmp, comments=[
            "slipsim synthetic sliding campaign (paper section 4 bench): slider plant + sensor block",
            f"{c.n_manoeuvres} manoeuvres, {c.n_samples} samples at 500 Hz; truth.* are the plant's parameters",
        ])
    print(f"wrote {args.out}: {c.n_manoeuvres} manoeuvres, {c.n_samples} samples, "
          f"|omega| up to {abs(c.omega).max():.3g} rad/s (simulated in {c.meta['sim_seconds']:.1f} s, "
          f"total {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0
