"""`slipsim observe`: recorded logs (CSV, NPZ, ROS 1/2 bags) through the estimator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.paper.replay import observe, replay_diagram
from slipsim.blocks.library.recordings import Recording, RecordingError, read_bag, write_table, write_wrench_bag
from slipsim.cli import main

SIGNALS = {"f_t": "sensor.f_t_m", "tau": "sensor.tau_m", "f_n": "sensor.f_n_m", "omega": "slider.omega"}
COMPARED = {"omega_hat": "observer.omega_hat", "S": "indicator.S", "f_ref": "sum.f_ref", "c_tilde": "cor.c_tilde",
            "z_hat": "observer.z_hat", "f_pi": "pi.f_pi", "f_cd": "cd.f_cd"}


@pytest.fixture(scope="module")
def closed_loop():
    """4 s of the shipped loop (lift at 1-3 s), sensor noise on; 500 Hz samples."""
    d = diagrams.load("slip_avoidance").replace(duration=4.0, log=None)
    r = diagrams.simulate(d)
    k = np.arange(0, r.t.size, 2)  # the sensor's 500 Hz ticks of the 1 kHz log
    rec = Recording.from_arrays(r.t[k], {n: r[s][k] for n, s in SIGNALS.items()},
                                units={"f_t": "N", "tau": "N*m", "f_n": "N", "omega": "rad/s"})
    return d, r, k, rec


def _assert_same(columns, r, k):
    for col, sig in COMPARED.items():
        a, b = columns[col], r[sig][k]
        assert a.shape == b.shape, col
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=col)


def test_replay_reproduces_the_closed_loop_estimates(closed_loop):
    d, r, k, rec = closed_loop
    rp = observe(rec, d)
    _assert_same(rp.columns, r, k)
    assert rp.summary()["omega_rmse_rad_s"] < 0.05


def test_cli_replays_a_csv_to_numerical_precision(closed_loop, tmp_path):
    d, r, k, rec = closed_loop
    cols = {"t": rec.t, **{n: rec[n] for n in rec.names}}
    log = write_table(tmp_path / "log.csv", cols, dict(zip(rec.names, rec.units)))
    assert main(["observe", str(log), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    z = np.load(tmp_path / "out" / "observe.npz")
    _assert_same({c: z[c] for c in COMPARED}, r, k)
    summ = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summ["samples"] == k.size and "omega_rmse_rad_s" in summ
    assert (tmp_path / "out" / "observe.png").stat().st_size > 10000
    # the CSV output reads back with its units
    from slipsim.blocks.library.recordings import read_table

    back = read_table(tmp_path / "out" / "observe.csv")
    np.testing.assert_array_equal(back["S"], z["S"])
    assert back.units[back.names.index("tau")] == "N*m"


@pytest.mark.parametrize("ros", [1, 2])
def test_bags_written_by_rosbags_replay_like_the_csv(closed_loop, tmp_path, ros):
    d, r, k, rec = closed_loop
    bag = write_wrench_bag(tmp_path / ("log.bag" if ros == 1 else "log_bag"), rec, ros=ros, omega_topic="/omega",
                           topic="/wsg/tactile")
    back = read_bag(bag, wrench_topic="/wsg/tactile", omega_topic="/omega", tangential="x")
    np.testing.assert_array_equal(back["f_t"], rec["f_t"])
    np.testing.assert_array_equal(back["tau"], rec["tau"])
    np.testing.assert_allclose(back.t, rec.t, atol=1e-9)  # header stamps: integer nanoseconds
    out = tmp_path / "out"
    assert main(["observe", str(bag), "--wrench-topic", "/wsg/tactile", "--omega-topic", "/omega",
                 "--tangential", "x", "-o", str(out), "--quiet", "--no-figure"]) == 0
    z = np.load(out / "observe.npz")
    _assert_same({c: z[c] for c in COMPARED}, r, k)


def test_float64multiarray_layout(tmp_path, closed_loop):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    _, _, _, rec = closed_loop
    store = get_typestore(Stores.ROS2_HUMBLE)
    Arr = store.types["std_msgs/msg/Float64MultiArray"]
    Layout = store.types["std_msgs/msg/MultiArrayLayout"]
    path = tmp_path / "arr_bag"
    with Writer(path, version=8) as w:
        c = w.add_connection("/tactile/array", Arr.__msgtype__, typestore=store)
        for i in range(200):
            data = np.array([rec["f_n"][i], rec["f_t"][i], rec["tau"][i] * 1e3])  # f_n, f_t, tau in N*mm
            msg = Arr(layout=Layout(dim=[], data_offset=0), data=data)
            w.write(c, int(round(rec.t[i] * 1e9)), store.serialize_cdr(msg, Arr.__msgtype__))
    back = read_bag(path, array_topic="/tactile/array", layout=["f_n", "f_t", "tau"], units={"tau": "N*mm"})
    np.testing.assert_allclose(back["tau"], rec["tau"][:200], rtol=1e-15)
    np.testing.assert_array_equal(back["f_n"], rec["f_n"][:200])
    assert back.units == ("N", "N", "N*m")


def test_bad_bags_are_one_line_errors(tmp_path, closed_loop):
    _, _, _, rec = closed_loop
    bag = write_wrench_bag(tmp_path / "b_bag", rec.select(["f_t", "tau", "f_n"]), topic="/wrench")
    with pytest.raises(RecordingError, match=r"no topic '/nope' \(topics: /wrench \(geometry_msgs/msg/WrenchStamped\)\)"):
        read_bag(bag, wrench_topic="/nope")
    with pytest.raises(RecordingError, match="is geometry_msgs/msg/WrenchStamped, expected std_msgs/Float64MultiArray"):
        read_bag(bag, array_topic="/wrench")
    with pytest.raises(RecordingError, match="give exactly one"):
        read_bag(bag)
    (tmp_path / "junk.bag").write_bytes(b"#ROSBAG V2.0\n garbage")
    with pytest.raises(RecordingError, match="not a readable ROS bag"):
        read_bag(tmp_path / "junk.bag", wrench_topic="/wrench")


def test_cli_errors_are_one_line_without_output(tmp_path, closed_loop, capsys):
    _, _, _, rec = closed_loop
    t = rec.t
    # torque written in N*mm under a header that says nothing: refused as implausible
    write_table(tmp_path / "mm.csv", {"t": t, "f_t": rec["f_t"], "tau": rec["tau"] * 1e3, "f_n": rec["f_n"]})
    out = tmp_path / "out"
    assert main(["observe", str(tmp_path / "mm.csv"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is the torque in N*mm?" in err and "mm.csv:" in err
    assert not out.exists()
    # the same with its unit given replays
    assert main(["observe", str(tmp_path / "mm.csv"), "--unit", "tau=N*mm", "-o", str(out), "--quiet", "--no-figure"]) == 0
    # other spellings of the columns
    write_table(tmp_path / "alt.csv", {"time": t, "Ft": rec["f_t"], "Mz": rec["tau"], "Fn": rec["f_n"]})
    assert main(["observe", str(tmp_path / "alt.csv"), "-o", str(tmp_path / "o2"), "--quiet"]) == 2
    assert "no column for f_t, tau, f_n" in capsys.readouterr().err
    assert main(["observe", str(tmp_path / "alt.csv"), "--f-t", "Ft", "--tau", "Mz", "--f-n", "Fn",
                 "-o", str(tmp_path / "o2"), "--quiet", "--no-figure"]) == 0
    # a gap in the stamps
    tt = t.copy()
    tt[100:] += 1.0
    write_table(tmp_path / "gap.csv", {"t": tt, "f_t": rec["f_t"], "tau": rec["tau"], "f_n": rec["f_n"]})
    assert main(["observe", str(tmp_path / "gap.csv"), "-o", str(tmp_path / "o3")]) == 2
    assert "gap.csv:102: gap of 1.002 s" in capsys.readouterr().err
    assert not (tmp_path / "o3").exists()


def test_replay_refuses_a_diagram_whose_reference_bypasses_the_sensor():
    d = diagrams.load("slip_avoidance")
    # feed the PI's S from the plant directly: not replayable from a wrench log
    # (the plant's CoR, dimensionless as S: the units check passes, the replay check must refuse it)
    d2 = d.add_block("cheat", {"type": "add"}, ["slider.c_tilde -> cheat.u1", "indicator.S -> cheat.u2", "cheat.y -> pi.S"],
                     remove=["indicator.S -> pi.S"])
    rec = Recording.from_arrays(np.arange(0, 1, 0.002), {s: np.ones(500) for s in ("f_t", "tau", "f_n")})
    with pytest.raises(ValueError, match="depends on slider"):
        replay_diagram(d2, rec)


@pytest.mark.slow
def test_pivoting_replay_reproduces_supervisor_and_pivot_filter():
    d = diagrams.load("pivoting").replace(log=None)
    r = diagrams.simulate(d)
    k = np.arange(0, r.t.size, 2)
    rec = Recording.from_arrays(r.t[k], {n: r[s][k] for n, s in SIGNALS.items() if s in r})
    rp = observe(rec, d)
    for col in ("omega_hat", "S", "f_ref", "c_tilde"):
        np.testing.assert_allclose(rp.columns[col], r[COMPARED[col]][k], rtol=1e-12, atol=1e-12, err_msg=col)
    assert np.any(r["supervisor.mode"] > 0.5)  # the replay went through a pivot
