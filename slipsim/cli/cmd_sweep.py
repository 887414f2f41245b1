"""``slipsim sweep``: stability and margin maps over (k_p, k_i) and the C_d parameters."""

from __future__ import annotations

import argparse

from slipsim.cli._common import quiet_option

from slipsim.cli.cmd_analyze import add_op_arguments, operating_point_from_args

HELP = "stability/margin maps over (k_p, k_i) and the C_d parameters (PNG + JSON)"
DESCRIPTION = """\
Linearise FILE once at its hold and map the sampled-data closed loop over a grid of
PI gains (k_p, k_i) (the PI's linear model is substituted in the lifted loop, so
thousands of points take seconds): stability (spectral radius of the multi-rate
closed loop over one 50 Hz period), phase and gain margins at the opening, with the
file's gains marked. --cd adds maps over the C_d filter (k_cd, z_cd, p_cd) of
eq. (36), stable only if stable for both slopes of |.| (35) at the hold.
Ranges are a:b:n (n points, linear) or a:b:n:log."""


MAX_AXIS_POINTS = 2000  # points per axis
MAX_MAP_POINTS = 250_000  # points of one map (each a closed-loop eigenvalue problem)


def _cap_points(n: int, what: str) -> None:
    if n > MAX_MAP_POINTS:
        raise ValueError(f"{what}: {n:,} grid points, above the limit of {MAX_MAP_POINTS:,} per map")


def _range(text: str):
    import math

    import numpy as np

    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise ValueError(f"range must be a:b:n or a:b:n:log, got {text!r}")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueError(f"range must be a:b:n with numbers, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"range {text!r}: a and b must be finite")
    if n < 1 or b < a:
        raise ValueError(f"range {text!r}: need n >= 1 and b >= a")
    if n > MAX_AXIS_POINTS:
        raise ValueError(f"range {text!r}: {n} points, above the limit of {MAX_AXIS_POINTS} per axis")
    if len(parts) == 4:
        if parts[3] != "log" or a <= 0:
            raise ValueError(f"range {text!r}: the 4th field must be 'log' with a > 0")
        return np.geomspace(a, b, n)
    return np.linspace(a, b, n)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_op_arguments(parser)
    parser.add_argument("--kp", default="0.25:40:50", help="k_p grid a:b:n, in N per unit of S (default 0.25:40:50)")
    parser.add_argument("--ki", default="0.5:200:50", help="k_i grid a:b:n, in N/s per unit of S (default 0.5:200:50)")
    parser.add_argument("--open", default="f_ref", help="opening for the margins (default f_ref)")
    parser.add_argument("--cd", action="store_true", help="also map the C_d parameters")
    parser.add_argument("--kcd", default="1:100:15:log", help="k_cd grid, in N*s/rad (default 1:100:15:log)")
    parser.add_argument("--zcd", default="20:2500:15:log", help="z_cd grid, in rad/s (default 20:2500:15:log)")
    parser.add_argument("--pcd", default="3.5:14:3:log", help="p_cd grid, in rad/s (default 3.5:14:3:log: 3.5, 7, 14)")
    quiet_option(parser, "no progress bar on stderr", aliases=("--no-progress",))


def run(args: argparse.Namespace) -> int:
    import warnings

    from slipsim.cli._output import check_out_dir, staged_dir

    warnings.simplefilter("ignore")
    # every option checked before any work
    kp, ki = _range(args.kp), _range(args.ki)
    _cap_points(kp.size * ki.size, "--kp x --ki")
    cd_axes = None
    if args.cd:
        cd_axes = (_range(args.kcd), _range(args.zcd), _range(args.pcd))
        _cap_points(cd_axes[0].size * cd_axes[1].size * cd_axes[2].size, "--kcd x --zcd x --pcd")
    final = check_out_dir(args.out)
    with staged_dir(final, stale=("map_cd.png", "map_cd.json")) as out:  # moved into place when complete
        return _maps(args, kp, ki, cd_axes, out, final)


def _maps(args, kp, ki, cd_axes, out, final) -> int:
    from pathlib import Path

    import numpy as np

    from slipsim.analysis.linear import fig_analysis as fa
    from slipsim.analysis.linear.robustness import cd_map, gain_map
    from slipsim.analysis.linear.operating_point import NoHoldError
    from slipsim.analysis.linear.report import write_json

    try:
        d, op = operating_point_from_args(args)
    except NoHoldError as e:  # a finding: no hold to map around
        write_json(out / "map_kp_ki.json", {"file": str(args.file), "hold": False, "reason": str(e)})
        print(f"no hold: {e}; no map (wrote {final}/map_kp_ki.json)")
        return 0
    m = gain_map(d, op, kp, ki, opening=args.open, progress=not args.quiet)
    from slipsim.cli.cmd_analyze import _fn

    f_star = _fn(op)
    data = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in m.items()}
    data["f_n"] = f_star
    data["null_means"] = {"gm": "no phase crossover: infinite gain margin",
                          "pm": "no gain crossover (|L| < 1 everywhere: infinite; > 1 to Nyquist: undefined)",
                          "w_c": "no gain crossover", "w_pc": "no phase crossover",
                          "Ms": "closed loop unstable (a sensitivity peak of an unstable loop means nothing)"}
    write_json(out / "map_kp_ki.json", data, indent=None)  # the results first, then the figure
    fa.map_figure(m, out / "map_kp_ki.png",
                  title=f"{Path(args.file).stem}: (k_p, k_i) map at the hold f_n = {f_star:.3g} N, "
                        f"opening {m['opening']} ({m['points']} points, {m['seconds']:.1f} s)")
    print(f"(k_p, k_i) map: {m['points']} points in {m['seconds']:.2f} s; stable {int(m['stable'].sum())}; "
          f"diagram's gains {m['paper']}")
    if args.cd:
        c = cd_map(d, op, *cd_axes, progress=not args.quiet)
        cdata = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in c.items()}
        cdata["null_means"] = {"radius": "z_cd <= p_cd (not the paper's lag network): not computed",
                               "gm": "no phase crossover (infinite) or not computed", "pm": "no gain crossover"}
        write_json(out / "map_cd.json", cdata, indent=None)
        fa.cd_map_figure(c, out / "map_cd.png")
        print(f"C_d map: {c['points']} points in {c['seconds']:.2f} s; stable {int(np.nansum(c['stable']))}")
    print(f"wrote {final}/map_kp_ki.png/json" + (" and map_cd.png/json" if args.cd else ""))
    return 0
