"""``slipsim campaign``: write a synthetic sliding campaign (the paper's bench, §4) as CSV."""

from __future__ import annotations

import argparse
import sys

from slipsim.cli._args import integer, number
from slipsim.cli._common import out_option, quiet_option, seed_option, workers_option

HELP = "simulate a sliding-manoeuvre campaign (slider plant + sensor noise) and write it as CSV"
DESCRIPTION = """\
Stand-in for the paper's data collection (Section 4, Figure 4): a robot presses a
slider against the fingertip at a constant normal force and loads it along a fixed
force/torque mix (near-translation to pure twist). Manoeuvre kinds (--kinds):
'ramp' (load rising past the limit surface to a peak sliding velocity, then
released: the paper's manoeuvres), 'reversal' (slow sliding back and forth: the
bristles reverse, carrying sigma0 and sigma_z) and 'breakaway' (a step from 90 %
to just above the breakaway load); 'vibration' (a load oscillating inside the
limit surface at 5-40 Hz: presliding, which carries sigma0 and sigma_z best). Peak loads stay within 80 % of the tactile
sensor's range (|f_t| <= 10 N, |tau| <= 50 N*mm) unless --no-range. Each
manoeuvre is a run of the bench diagram (diagrams/paper/bench.yaml: bench_load,
the slider plant block, the tactile sensor block sampling at 500 Hz with seeded
noise on f_t, tau, f_n) through the batch API, over local processes (--workers);
the ground-truth omega is the plant's, noiseless. The truth is Table 1 unless given by --truth FILE (YAML
with any of mu, beta_a, sigma0, sigma_z, delta, gamma, e.g. the params.yaml of
'slipsim identify') and/or --mu ... --gamma. The CSV (columns t [s], manoeuvre,
f_n [N], f_t [N], tau [N*m], omega [rad/s]) carries the truth as
'# truth.<name> = value' lines; 'slipsim identify' reads it."""

DEFAULT_KINDS_SPEC = "ramp=0.6,reversal=0.2,breakaway=0.2"
_PARAMS = ("mu", "beta_a", "sigma0", "sigma_z", "delta", "gamma")
_UNITS = {"mu": "dimensionless", "beta_a": "N*s/m^3", "sigma0": "N*m/rad", "sigma_z": "N*m*s/rad", "delta": "m/N^gamma",
          "gamma": "dimensionless"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    out_option(parser, "output CSV file", file=True, required=True)
    parser.add_argument("--manoeuvres", type=integer(1, 100000), default=1342, help="number of manoeuvres (default 1342, as the paper)")
    seed_option(parser, "seed of the manoeuvre design and the sensor noise (default 0)", high=2**32 - 1)
    parser.add_argument("--no-noise", action="store_true", help="noiseless sensor")
    parser.add_argument("--truth", metavar="FILE", default=None,
                        help="YAML file with the true contact parameters (any of mu, beta_a, sigma0, sigma_z, delta, gamma)")
    for k in _PARAMS:
        parser.add_argument(f"--{k.replace('_', '-')}", dest=f"truth_{k}", type=float, default=None,
                            help=f"true {k} [{_UNITS[k]}] (overrides --truth; default Table 1)")
    parser.add_argument("--kinds", default=DEFAULT_KINDS_SPEC, metavar="MIX",
                        help="manoeuvre mix, fractions of ramp, reversal, breakaway, vibration (default ramp=0.6,reversal=0.2,breakaway=0.2)")
    parser.add_argument("--twist-fraction", type=number(0, 1), default=0.15,
                        help="fraction of pure twists, dimensionless (alpha = 90 deg, c~ = 0; default 0.15)")
    parser.add_argument("--f-n-range", type=number(0, 1e3, low_open=True), nargs=2, default=(1.0, 8.0), metavar=("LO", "HI"),
                        help="normal force range in N (log-uniform; default 1 8)")
    parser.add_argument("--plant", choices=("reduced", "distributed"), default="reduced",
                        help="the plant that generates the data: the reduced slider (default) or the independent "
                             "distributed_slider (analysis/paper/distributed_campaign.py)")
    parser.add_argument("--cells", type=integer(1, 200), default=21,
                        help="distributed plant: cells across the contact diameter (default 21, the block's)")
    parser.add_argument("--omega-range", type=number(0, 1e3, low_open=True), nargs=2, default=(0.05, 0.8), metavar=("LO", "HI"),
                        help="peak sliding velocity of the ramps, rising over the campaign, rad/s (default 0.05 0.8)")
    workers_option(parser, "local worker processes for the bench diagram's batch (default: every core; 1: this process)")
    parser.add_argument("--bench", choices=("batch", "rk4"), default="batch",
                        help="batch (default): the bench diagram diagrams/paper/bench.yaml run by the batch API; "
                             "rk4: the reference RK4 loop (analysis/paper/campaign.py), to check against")
    quiet_option(parser, "no progress line (the summary line is still printed)")
    parser.add_argument("--no-range", action="store_true",
                        help="do not limit the loads to the sensor's range (forces no fingertip sensor measures)")


def read_truth(args: argparse.Namespace) -> dict:
    """The truth from --truth FILE and the per-parameter options (one-line errors)."""
    import yaml

    truth: dict = {}
    if args.truth:
        with open(args.truth, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
        if not isinstance(data, dict):
            raise ValueError(f"{args.truth}: expected a mapping of parameter names to numbers")
        for k, v in data.items():
            if k not in _PARAMS:
                raise ValueError(f"{args.truth}: unknown parameter '{k}' (known: {', '.join(_PARAMS)})")
            if isinstance(v, str):  # YAML 1.1 reads 2.0e8 (no sign in the exponent) as a string
                try:
                    v = float(v)
                except ValueError:
                    pass
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{args.truth}: parameter '{k}' must be a number, got {v!r}")
            truth[k] = float(v)
    for k in _PARAMS:
        v = getattr(args, f"truth_{k}")
        if v is not None:
            truth[k] = v
    return truth


def run(args: argparse.Namespace) -> int:
    import time

    from slipsim.analysis.paper.campaign import synthetic_campaign
    from slipsim.analysis.paper.campaign_io import save_campaign
    from slipsim.cli._output import check_out_file, staged_file

    for name, (lo, hi) in (("--f-n-range", args.f_n_range), ("--omega-range", args.omega_range)):
        if not lo <= hi:
            raise ValueError(f"{name}: LO must be <= HI, got {lo:g} {hi:g}")
    out = check_out_file(args.out)  # before the work
    truth = read_truth(args)
    t0 = time.perf_counter()
    if args.plant == "distributed":
        from slipsim.analysis.paper.distributed_campaign import distributed_campaign

        if truth or args.kinds != DEFAULT_KINDS_SPEC or args.no_range or args.bench != "batch" or args.workers:
            raise ValueError("--truth, --mu ... --gamma, --kinds, --no-range, --bench and --workers apply to the reduced plant only "
                             "(the distributed plant has its own design: analysis/paper/distributed_campaign.py)")

        c, _ = distributed_campaign(args.manoeuvres, args.seed, noise=not args.no_noise, cells=args.cells,
                                    f_n_range=tuple(args.f_n_range), omega_range=tuple(args.omega_range))
        with staged_file(out) as tmp:
            save_campaign(c, tmp, comments=[
                "slipsim sliding campaign generated by the distributed-contact plant (distributed_slider) + sensor block",
                f"{c.n_manoeuvres} manoeuvres, {c.n_samples} samples at 500 Hz; truth.* are the plant's parameters",
            ])
        print(f"wrote {args.out}: {c.n_manoeuvres} manoeuvres, {c.n_samples} samples (distributed plant, "
              f"{args.cells} cells across; {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
        return 0
    if not args.quiet:
        print(f"simulating {args.manoeuvres} manoeuvres ...", file=sys.stderr, flush=True)
    c = synthetic_campaign(args.manoeuvres, args.seed, truth=truth, noise=not args.no_noise,
                           f_n_range=tuple(args.f_n_range), omega_range=tuple(args.omega_range), kinds=args.kinds,
                           twist_fraction=args.twist_fraction, sensor_range=not args.no_range, bench=args.bench,
                           workers=args.workers)
    with staged_file(out) as tmp:
        save_campaign(c, tmp, comments=[
            "slipsim synthetic sliding campaign (paper section 4 bench): slider plant + sensor block",
            f"{c.n_manoeuvres} manoeuvres, {c.n_samples} samples at 500 Hz; truth.* are the plant's parameters",
        ])
    m = c.meta
    print(f"wrote {args.out}: {c.n_manoeuvres} manoeuvres ({int(m['n_ramp'])} ramps, {int(m['n_reversal'])} reversals, "
          f"{int(m['n_breakaway'])} breakaway steps, {int(m['n_vibration'])} vibrations), {c.n_samples} samples; |omega| up to {abs(c.omega).max():.3g} rad/s, "
          f"|f_t| up to {m['max_abs_f_t']:.3g} N, |tau| up to {1e3 * m['max_abs_tau']:.3g} N*mm"
          + ("" if args.no_range else f" ({int(m['range_limited'])} manoeuvres slowed to stay in the sensor range)")
          + f"; simulated in {m['sim_seconds']:.1f} s, total {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0
