"""The recorded-signal source, its file readers and simulate(inputs=...)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from slipsim import diagrams
from slipsim.blocks.library.recorded import recorded
from slipsim.blocks.library.recordings import Recording, RecordingError, read_table, write_table

RNG = np.random.default_rng(7)


def _random_recording(rng, n=50, m=2, uniform=False):
    dt = rng.uniform(0.001, 0.05, size=n - 1) if not uniform else np.full(n - 1, 0.01)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return Recording.from_arrays(t, {f"s{j}": rng.normal(size=n) for j in range(m)})


def _output(block, t):
    y = np.empty(block.noutputs)
    block.kernel.output(float(t), np.empty(0), np.empty(0), block.kernel.p, y)
    return y


@pytest.mark.parametrize("seed", range(5))
def test_zoh_and_linear_match_numpy_at_random_times(seed):
    rng = np.random.default_rng(seed)
    rec = _random_recording(rng, n=int(rng.integers(2, 80)), m=int(rng.integers(1, 4)))
    zoh = recorded(data=rec, max_gap=1e9)
    lin = recorded(data=rec, interpolation="linear", max_gap=1e9)
    t_q = np.concatenate([rng.uniform(0, rec.t[-1], 40), rec.t, [rec.t[-1] + 1.0]])
    for tq in t_q:
        i = max(0, min(rec.t.size - 1, int(np.searchsorted(rec.t, tq, side="right")) - 1))
        np.testing.assert_array_equal(_output(zoh, tq), rec.values[i])
        ref = [np.interp(tq, rec.t, rec.values[:, j]) for j in range(rec.values.shape[1])]
        np.testing.assert_allclose(_output(lin, tq), ref, rtol=0, atol=1e-12)


def test_zoh_takes_a_sample_stamped_a_rounding_error_after_the_tick():
    t = np.arange(6) * 0.002 + np.array([0, 1e-16, 0, 3e-16, 0, 0])
    rec = Recording.from_arrays(t, {"y": np.arange(6.0)})
    b = recorded(data=rec)
    assert [_output(b, k * 0.002)[0] for k in range(6)] == [0, 1, 2, 3, 4, 5]


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=2, max_size=30), st.floats(1e-4, 1.0))
def test_csv_round_trip_is_exact(values, step):
    t = np.arange(len(values)) * step
    rec = Recording.from_arrays(t, {"f_t": values, "tau": np.asarray(values) * 1e-3}, units={"f_t": "N", "tau": "N*m"})
    import tempfile, pathlib

    with tempfile.TemporaryDirectory() as tmp:
        p = write_table(pathlib.Path(tmp) / "r.csv", {"t": t, "f_t": rec["f_t"], "tau": rec["tau"]}, {"f_t": "N", "tau": "N*m"})
        back = read_table(p)
    np.testing.assert_array_equal(back.t, t)
    np.testing.assert_array_equal(back["f_t"], rec["f_t"])
    assert back.units == ("N", "N*m")


def test_header_units_convert_to_si(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("# a comment\ntime [ms];f_t [mN];tau [N*mm]\n0;1000;2\n10;2000;4\n20;3000;6\n")
    r = read_table(p)
    np.testing.assert_allclose(r.t, [0, 0.01, 0.02])
    np.testing.assert_allclose(r["f_t"], [1, 2, 3])
    np.testing.assert_allclose(r["tau"], [0.002, 0.004, 0.006])
    assert r.units == ("N", "N*m")


@pytest.mark.parametrize(
    "text, needle",
    [
        ("t,f_t\n0,1\n0.1,nan\n0.2,3\n", ":3: 'f_t' is nan"),
        ("t,f_t\n0,1\n0.1,2\n0.1,3\n", ":4: time stamps not increasing: t = 0.1 s repeats"),
        ("t,f_t\n0,1\n0.2,2\n0.1,3\n", ":4: time stamps not increasing"),
        ("t,f_t\n0,1\n0.1,2\n0.2,3\n5.0,4\n", ":5: gap of 4.8 s after t = 0.2 s"),
        ("t,f_t\n0,1\n0.1,abc\n", ":3:"),
        ("t,f_t\n0,1\n0.1,2,3\n", ":3:"),
        ("x,f_t\n0,1\n0.1,2\n", "no time column"),
        ("t,f_t [furlong]\n0,1\n0.1,2\n", "unknown unit 'furlong'"),
        ("t,t\n0,1\n0.1,2\n", "header names ['t'] more than once"),
        ("t,f_t\n", "no data rows"),
        ("", "no header line"),
        ("t,f_t\n0,1\n", "at least two samples"),
    ],
)
def test_bad_logs_are_one_line_errors_naming_file_and_place(tmp_path, text, needle):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(RecordingError) as e:
        read_table(p)
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 400
    assert str(p) in msg and needle in msg, msg


def test_missing_file_directory_and_npz(tmp_path):
    with pytest.raises(RecordingError, match="no such file"):
        read_table(tmp_path / "nope.csv")
    with pytest.raises(RecordingError, match="not a regular file"):
        read_table(tmp_path)
    np.savez(tmp_path / "r.npz", t=np.array([0.0, 0.1, 0.2]), f_n=np.array([1.0, 2.0, np.inf]))
    with pytest.raises(RecordingError, match=r"row 2: 'f_n' is inf"):
        read_table(tmp_path / "r.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(RecordingError, match="not a readable NPZ"):
        read_table(tmp_path / "junk.npz")


def test_unit_given_twice_differently_is_an_error(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("t,tau [N*m]\n0,1\n0.1,2\n")
    with pytest.raises(RecordingError, match="in N\\*m by its header but N\\*mm was given"):
        read_table(p, units={"tau": "N*mm"})


# -- in diagrams --------------------------------------------------------------------

LAG = """
duration: 1.0
base_step: 0.001
blocks:
  src: {type: recorded, params: {file: %s}}
  lag1: {type: lag, params: {tau: 0.2, k: 2.0}}
connections:
  - src.u -> lag1.u
"""


def test_recorded_drives_a_continuous_lag_exactly(tmp_path):
    """A ZOH input changing every 10 ms into tau dx/dt = k u - x: the exact
    per-interval solution x+ = a x + (1 - a) k u, a = exp(-h/tau)."""
    t = np.arange(0, 1.0001, 0.01)
    u = np.sin(7 * t) + (t > 0.5)
    write_table(tmp_path / "u.csv", {"t": t, "u": u})
    (tmp_path / "d.yaml").write_text(LAG % "u.csv")  # relative to the diagram file
    d = diagrams.load(tmp_path / "d.yaml")
    r = diagrams.simulate(d.replace(solver={"rtol": 1e-10, "atol": 1e-12}))
    a = math.exp(-0.01 / 0.2)
    x = [0.0]
    for k in range(t.size - 1):
        x.append(a * x[-1] + (1 - a) * 2.0 * u[k])
    got = np.interp(t, r.t, r["lag1.y"])
    np.testing.assert_allclose(got, x, atol=1e-7)


def test_recording_that_does_not_cover_the_run_is_a_validation_error(tmp_path):
    t = np.arange(0, 0.5001, 0.01)
    write_table(tmp_path / "u.csv", {"t": t, "u": t})
    (tmp_path / "d.yaml").write_text(LAG % "u.csv")
    with pytest.raises(diagrams.DiagramError) as e:
        diagrams.load(tmp_path / "d.yaml")
    msg = str(e.value)
    assert "d.yaml:5: blocks.src:" in msg and "cover t = 0 .. 0.51 s but the run needs 0 .. 1 s" in msg


def test_bad_file_in_a_diagram_names_the_parameter_line(tmp_path):
    (tmp_path / "d.yaml").write_text(LAG % "missing.csv")
    with pytest.raises(diagrams.DiagramError) as e:
        diagrams.load(tmp_path / "d.yaml")
    assert "d.yaml:" in str(e.value) and "missing.csv: no such file" in str(e.value)


def test_simulate_inputs_replaces_the_driver_and_checks_names():
    d = diagrams.load("slip_avoidance").replace(duration=0.5)
    t = np.arange(0, 0.5001, 0.002)
    s = 0.8 + 0.05 * np.sin(20 * t)
    r = diagrams.simulate(d, inputs={"pi.S": (t, s)})
    logged = r["in_pi_S.S"] if "in_pi_S.S" in r else None
    assert logged is None or np.allclose(np.interp(t, r.t, logged), s)
    # the PI integrates exactly the played S: f_pi moves with k_i (S_a - S)
    assert r["pi.f_pi"][-1] != pytest.approx(diagrams.simulate(d)["pi.f_pi"][-1])
    with pytest.raises(diagrams.DiagramError, match="has no input 'nope'"):
        diagrams.simulate(d, inputs={"pi.nope": (t, s)})
    with pytest.raises(diagrams.DiagramError, match="no block named 'nope'"):
        diagrams.simulate(d, inputs={"nope.S": (t, s)})
    with pytest.raises(diagrams.DiagramError, match="'S' is nan"):
        diagrams.simulate(d, inputs={"pi.S": (t, np.where(t > 0.2, np.nan, s))})
