"""Replay speed: a one-hour 500 Hz tactile log through `slipsim observe`.

The log is a simulated 25 s run of the shipped slip_avoidance diagram (sensor
outputs with their seeded noise, ground-truth omega) tiled to one hour (1.8 M
samples), written as CSV and as NPZ (and as a ROS 2 bag with --bag, which takes a
few minutes to write). Prints, per format, the time to read, to replay (the
compiled estimator + controller at 500 Hz) and to write the outputs, and the
replay's speed against real time (3600 s of log per second of wall time).

    python benchmarks/bench_replay.py [--hours 1] [--bag]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def make_log(hours: float, folder: Path) -> dict[str, Path]:
    from slipsim import diagrams

    d = diagrams.load("slip_avoidance").replace(log=None)
    r = diagrams.simulate(d)
    k = np.arange(0, r.t.size - 1, 2)  # 500 Hz samples of one 25 s period
    period = 25.0
    reps = int(np.ceil(hours * 3600.0 / period))
    t = (np.arange(reps)[:, None] * period + r.t[k][None, :]).reshape(-1)
    cols = {n: np.tile(r[s][k], reps) for n, s in
            (("f_t", "sensor.f_t_m"), ("tau", "sensor.tau_m"), ("f_n", "sensor.f_n_m"), ("omega", "slider.omega"))}
    n = int(hours * 3600.0 * 500) + 1
    t = t[:n]
    cols = {c: v[:n] for c, v in cols.items()}
    csv = folder / "hour.csv"
    np.savetxt(csv, np.column_stack([t, *cols.values()]), delimiter=",",
               header="t [s],f_t [N],tau [N*m],f_n [N],omega [rad/s]", comments="", fmt="%.17g")
    npz = folder / "hour.npz"
    np.savez(npz, t=t, **cols)
    return {"csv": csv, "npz": npz, "n": n, "t": t, "cols": cols}


def run(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(out.stderr)
    return dt, out.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--bag", action="store_true", help="also write and replay a ROS 2 bag")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        logs = make_log(args.hours, folder)
        print(f"log: {logs['n']} samples ({args.hours:g} h at 500 Hz), made in {time.perf_counter() - t0:.1f} s")
        paths = {"csv": logs["csv"], "npz": logs["npz"]}
        if args.bag:
            from slipsim.blocks.library.recordings import Recording, write_wrench_bag

            rec = Recording.from_arrays(logs["t"], logs["cols"])
            t0 = time.perf_counter()
            paths["ros2 bag"] = write_wrench_bag(folder / "hour_bag", rec, omega_topic="/omega")
            print(f"ROS 2 bag written in {time.perf_counter() - t0:.1f} s")
        # warm the compiled kernels once (a cold numba cache is a one-off cost)
        run([sys.executable, "-m", "slipsim", "observe", str(paths["npz"]), "-o", str(folder / "warm"), "--no-figure", "--quiet"])
        print(f"{'format':10s} {'wall (s)':>9s} {'read (s)':>9s} {'replay (s)':>10s} {'x real time':>12s}")
        for fmt, path in paths.items():
            extra = ["--wrench-topic", "/tactile/wrench", "--omega-topic", "/omega"] if "bag" in fmt else []
            wall, _ = run([sys.executable, "-m", "slipsim", "observe", str(path), "-o", str(folder / fmt.replace(" ", "_")),
                           "--no-figure", "--quiet", *extra])
            import json

            summ = json.loads((folder / fmt.replace(" ", "_") / "summary.json").read_text())
            tm = summ["timing_s"]
            print(f"{fmt:10s} {wall:9.2f} {tm['read']:9.2f} {tm['simulate']:10.2f} {args.hours * 3600 / tm['simulate']:12.0f}")


if __name__ == "__main__":
    main()
