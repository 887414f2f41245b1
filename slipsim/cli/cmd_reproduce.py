"""``slipsim reproduce``: the paper's four experiments, figures and summary table.

Runs the diagrams of ``diagrams/paper/`` (experiments 1-4 of the paper's §6),
writes ``fig11.png``, ``fig13.png``, ``fig15.png``, ``fig17.png`` (the paper's
figures, simulated), ``summary.json`` and ``summary.md`` (paper value, simulated
value and relative difference per experiment and quantity) into the output
folder, and prints the Markdown table. See :mod:`analysis.experiments`.
"""

from __future__ import annotations

import argparse
import sys
import time

from slipsim.cli._common import out_option, quiet_option, figures_option

HELP = "reproduce the paper's four experiments: figures 11, 13, 15, 17 and a summary table"
DESCRIPTION = """\
Simulate the paper's four experiments (big resin block, small resin block,
plastic bottle with pivoting, aluminium can full and empty) from the diagrams in
diagrams/paper/, draw the paper's Figures 11, 13, 15 and 17 from the simulated
signals, and write summary.json and summary.md: for each experiment and quantity
(steady grasp force, S, c~, peak estimated sliding velocity, pivoting times, can
force ratio, quasi-static force, slip) the paper's value, the simulated value and
the relative difference. The Markdown table is printed at the end."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    out_option(parser, "output folder (default: slipsim-out)", default="slipsim-out", aliases=("--output",))
    figures_option(parser, "skip the PNG figures")
    parser.add_argument("--save-signals", action="store_true",
                        help="also write each run's logged signals (CSV, NPZ, meta) under DIR/<case>/")
    parser.add_argument("--sensor-noise", action="store_true",
                        help="run with the sensor block's default noise (std = accuracy/3: 0.033 N, 0.67 N*mm) "
                             "instead of the diagrams' noiseless sensor, and the CoR estimator's side read on tau "
                             "low-passed over tau_side = 0.1 s with tau_deadband at 5 sigma of it, |c~| from the wrench "
                             "low-passed over tau_cor = 0.5 s")
    parser.add_argument("--plant", choices=("reduced", "distributed", "both"), default="reduced",
                        help="slider plant: the reduced LuGre-limit-surface model (default), the distributed "
                             "contact (blocks/paper/distributed_slider.py), or both side by side "
                             "(DIR/distributed/ and DIR/compare.md)")
    quiet_option(parser, "no progress lines (the table is still printed)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from slipsim.analysis.paper import experiments as E

    from slipsim.cli._output import check_out_dir, staged_dir

    final = check_out_dir(args.out)
    with staged_dir(final) as out:
        return _reproduce(args, E, out, final)


def _reproduce(args, E, out, final) -> int:
    from pathlib import Path

    t0 = time.perf_counter()

    def progress(msg: str) -> None:
        if not args.quiet:
            print(f"  {msg}", file=sys.stderr, flush=True)

    if not args.quiet:
        print("slipsim reproduce: running the paper's experiments "
              "(code neither in the cache nor shipped with the install compiles first)", file=sys.stderr, flush=True)
    params = None
    if args.sensor_noise:
        from slipsim.blocks.core import registry

        sensor = registry()["sensor"]
        params = {f"sensor.{n}": sensor.param(n).default for n in ("std_f_t", "std_tau", "std_f_n")}
        # a noisy torque near 0 would flip the CoR's side (blocks/paper/cor_estimator.py):
        # read the side on tau low-passed over 0.1 s, held within 5 sigma of that
        from slipsim.blocks.paper.cor_estimator import side_band_for_noise

        params["cor.tau_side"] = 0.1
        params["cor.tau_deadband"] = side_band_for_noise(params["sensor.std_tau"], tau_side=0.1)
        params["cor.tau_cor"] = 0.5  # |c~| from the wrench low-passed over 0.5 s (near-translation noise)
    if args.plant == "both":
        return _run_both(args, out, params, progress, t0)
    run_out = E.run_all(progress=progress, params=params, plant=args.plant)
    results, measures, errors = run_out["results"], run_out["measures"], run_out["errors"]
    if args.save_signals:
        for key, r in results.items():
            r.save(out / key)
    figs = {}
    if not args.no_figures:
        from slipsim.analysis.paper.fig_paper import plot_all

        figs = plot_all(results, out, measures)
    paths = E.write_summary(out, measures, run_out["timing"], errors,
                            note=_note(args))
    wall = time.perf_counter() - t0
    if not args.quiet:
        for num, p in sorted(figs.items()):
            print(f"  wrote {final / Path(p).name} (paper Figure {num})", file=sys.stderr)
        print(f"  wrote {final / Path(paths['json']).name} and {final / Path(paths['md']).name}; {wall:.1f} s in all",
              file=sys.stderr)
    print(E.markdown_table(E.summary_rows(measures, errors)))
    return 1 if errors else 0


def _note(args: argparse.Namespace, plant: str | None = None) -> str:
    notes = []
    if args.sensor_noise:
        notes.append("sensor noise: the sensor block's defaults, CoR side held within 5 sigma_tau")
    plant = plant or args.plant
    if plant != "reduced":
        notes.append(f"plant: {plant} (slider blocks swapped, analysis/paper/plant_swap.py)")
    return "; ".join(notes)


def _run_both(args: argparse.Namespace, out, params, progress, t0: float) -> int:
    """Both plants; figures and summaries per plant, and the side-by-side table."""
    from slipsim import jsonio
    from slipsim.analysis.paper import experiments as E
    from slipsim.analysis.paper.plant_swap import comparison_rows, comparison_table

    rows = {}
    failed = False
    for plant in ("reduced", "distributed"):
        d = out if plant == "reduced" else out / plant
        progress(f"plant: {plant}")
        r = E.run_all(progress=progress, params=params, plant=plant)
        d.mkdir(parents=True, exist_ok=True)
        if not args.no_figures:
            from slipsim.analysis.paper.fig_paper import plot_all

            plot_all(r["results"], d, r["measures"])
        E.write_summary(d, r["measures"], r["timing"], r["errors"], note=_note(args, plant))
        rows[plant] = E.summary_rows(r["measures"], r["errors"])
        rows[plant + "_timing"] = r["timing"]
        failed = failed or bool(r["errors"])
    comp = comparison_rows(rows["reduced"], rows["distributed"])
    table = comparison_table(comp)
    jsonio.write(out / "compare.json", {"rows": comp, "timing_s": {
        "reduced": rows["reduced_timing"], "distributed": rows["distributed_timing"]}}, fallback=str)
    (out / "compare.md").write_text(
        "# The paper's experiments: reduced vs distributed plant vs paper\n\n"
        "SI units except torques (N·mm) and displacements (mm).\n\n" + table + "\n")
    if not args.quiet:
        print(f"  wrote {out / 'compare.md'}; {time.perf_counter() - t0:.1f} s in all", file=sys.stderr)
    print(table)
    return 1 if failed else 0
