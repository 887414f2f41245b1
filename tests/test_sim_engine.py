"""The multi-rate simulator on diagrams of source blocks (exact answers known)."""

from __future__ import annotations

import json
import math
import textwrap

import control
import numpy as np
import pytest

from slipsim import diagrams
from slipsim.diagrams import SimulationError


def _d(text: str) -> diagrams.Diagram:
    return diagrams.load(textwrap.dedent(text), name="test.yaml")


LAGS = """\
    duration: 1.0
    solver: {rtol: 1.0e-8, atol: 1.0e-11}
    blocks:
      stp: {type: step, params: {t_step: 0.2, initial: 0.0, final: 1.0}}
      lagc: {type: lag, params: {tau: 0.1, k: 2.0}}
      lagd: {type: lag, dt: 0.02, params: {tau: 0.1, k: 2.0}}
      integ: {type: integrator, params: {k: 3.0}}
      integd: {type: integrator, dt: 0.01, params: {k: 3.0}}
    connections:
      - stp.y -> lagc.u, lagd.u, integ.u, integd.u
    """


def test_continuous_lag_matches_exact_solution():
    r = diagrams.simulate(_d(LAGS))
    t = r.t
    exact = np.where(t >= 0.2, 2.0 * (1.0 - np.exp(-(t - 0.2) / 0.1)), 0.0)
    assert np.abs(r["lagc.y"] - exact).max() < 1e-6
    ramp = np.where(t >= 0.2, 3.0 * (t - 0.2), 0.0)
    assert np.abs(r["integ.y"] - ramp).max() < 1e-6


def test_discrete_blocks_hold_between_hits_and_update_at_hits():
    r = diagrams.simulate(_d(LAGS))
    t, y = r.t, r["lagd.y"]
    k = np.round(t / 0.02).astype(int)
    changed = np.nonzero(np.diff(y) != 0)[0] + 1  # first sample of each new value
    assert changed.size > 0
    assert np.allclose(np.mod(np.round(t[changed] / 0.001), 20), 0)  # only at 50 Hz hits
    # exact ZOH discretisation: at each hit y[k] = the continuous response of the
    # sampled input (the input at the hit t_k is held from t_k on)
    a = math.exp(-0.02 / 0.1)
    xs = [0.0]
    for j in range(1, 51):
        u = 1.0 if (j - 1) * 0.02 >= 0.2 - 1e-12 else 0.0
        xs.append(a * xs[-1] + (1 - a) * 2.0 * u)
    hit_vals = y[np.round(t / 0.001).astype(int) % 20 == 0]
    assert np.allclose(hit_vals, xs, atol=1e-12)
    # forward-Euler integrator at 100 Hz: x[k+1] = x[k] + dt k u[k]
    yi = r["integd.y"]
    assert yi[np.searchsorted(t, 0.5)] == pytest.approx(3.0 * 0.01 * round((0.5 - 0.2) / 0.01), abs=1e-12)
    assert k.size == 1001


def test_sampled_source_is_held_at_its_rate():
    d = _d(
        """\
        duration: 0.1
        blocks:
          s: {type: sine, dt: 0.004, params: {amplitude: 2.0, frequency: 10.0, phase: 0.3, offset: 1.0}}
          c: {type: sine, params: {amplitude: 2.0, frequency: 10.0, phase: 0.3, offset: 1.0}}
        """
    )
    r = diagrams.simulate(d)
    held_t = np.floor(r.t / 0.004 + 1e-9) * 0.004
    assert np.allclose(r["s.y"], 1.0 + 2.0 * np.sin(2 * np.pi * 10.0 * held_t + 0.3), atol=1e-12)
    assert np.allclose(r["c.y"], 1.0 + 2.0 * np.sin(2 * np.pi * 10.0 * r.t + 0.3), atol=1e-12)


def test_feedback_loop_through_a_lag_reaches_its_fixed_point():
    # y = lag(k (r - y)): steady state y = k r / (1 + k); the add has feedthrough,
    # the lag breaks the loop
    d = _d(
        """\
        duration: 3.0
        blocks:
          r: {type: constant, params: {value: 1.5}}
          e: {type: add, params: {k2: -1.0}}
          g: {type: lag, params: {tau: 0.05, k: 4.0}}
        connections:
          - r.y -> e.u1
          - g.y -> e.u2
          - e.y -> g.u
        """
    )
    r = diagrams.simulate(d)
    assert r["g.y"][-1] == pytest.approx(4.0 * 1.5 / 5.0, rel=1e-6)
    # closed-loop time constant tau / (1 + k)
    i = np.searchsorted(r.t, 0.01)
    assert r["g.y"][i] == pytest.approx(1.2 * (1 - math.exp(-r.t[i] * 5 / 0.05)), rel=2e-4)


@pytest.mark.parametrize("method", ["auto", "bs23", "dopri5", "ros23"])
def test_every_integrator_is_accurate(method):
    for rtol, atol in ((1e-5, 1e-8), (1e-8, 1e-11)):
        d = _d(LAGS).replace(solver={"method": method, "rtol": rtol, "atol": atol})
        r = diagrams.simulate(d)
        exact = np.where(r.t >= 0.2, 2.0 * (1.0 - np.exp(-(r.t - 0.2) / 0.1)), 0.0)
        # global error of a few hundred steps of local error <= rtol |y| + atol
        assert np.abs(r["lagc.y"] - exact).max() < 100 * (rtol * 2.0 + atol), (method, rtol)


def test_stiff_block_switches_to_rosenbrock_and_stays_accurate():
    # tau = 1 us: eigenvalue -1e6 1/s, 1000 x the base step rate
    d = _d(
        """\
        duration: 0.2
        blocks:
          s: {type: sine, params: {amplitude: 1.0, frequency: 5.0}}
          fast: {type: lag, params: {tau: 1.0e-6}}
        connections:
          - s.y -> fast.u
        """
    )
    r = diagrams.simulate(d)
    assert r.meta["integrator"]["rosenbrock_base_steps"] > 100
    # a lag much faster than the input follows it: y = u lagged by tau
    assert r["fast.y"][0] == 0.0
    assert np.abs(r["fast.y"] - np.sin(2 * np.pi * 5 * (r.t - 1e-6)))[1:].max() < 2e-5  # rtol 1e-5
    explicit = diagrams.simulate(d.replace(solver={"method": "bs23", "auto_stiff": False}))
    assert explicit.meta["integrator"]["substeps"] > 10 * r.meta["integrator"]["substeps"]
    assert np.abs(explicit["fast.y"] - r["fast.y"]).max() < 4e-5


def test_nan_stops_the_run_naming_time_block_and_signal():
    d = _d(
        """\
        duration: 1.0
        blocks:
          big: {type: constant, params: {value: 1.0e308}}
          st: {type: step, params: {t_step: 0.25, initial: 1.0, final: 10.0}}
          prod: {type: add, params: {k1: 1.0, k2: 1.0e308}}
        connections:
          - big.y -> prod.u1
          - st.y -> prod.u2
        """
    )
    with pytest.raises(SimulationError) as info:
        diagrams.simulate(d)
    e = info.value
    assert e.block == "prod" and e.signal == "y"
    assert e.t == pytest.approx(0.0)  # 1e308 + 1e308 overflows at once
    assert "t = 0 s" in str(e) and "'prod'" in str(e) and "'y'" in str(e)


def test_nan_in_state_is_named():
    d = _d(
        """\
        duration: 1.0
        blocks:
          st: {type: step, params: {t_step: 0.5, initial: 0.0, final: 1.0e308}}
          i: {type: integrator, params: {k: 1.0e308}}
        connections:
          - st.y -> i.u
        """
    ).replace(solver={"auto_stiff": False})
    with pytest.raises(SimulationError) as info:
        diagrams.simulate(d)
    assert info.value.block == "i"
    assert 0.49 <= info.value.t <= 0.51


def test_log_selection_and_log_step():
    d = _d(textwrap.dedent(LAGS) + "log: [lagc, integ.y]\nlog_step: 0.01\n")
    r = diagrams.simulate(d)
    assert list(r.signals) == ["lagc.y", "integ.y"]
    assert r.t.size == 101 and r.t[-1] == pytest.approx(1.0)
    full = diagrams.simulate(_d(LAGS))
    assert np.array_equal(r["lagc.y"], full["lagc.y"][::10])


def test_duration_override_and_units():
    r = diagrams.simulate(_d(LAGS), duration=0.5)
    assert r.t[-1] == pytest.approx(0.5)
    assert r.units["integ.y"] == "1"


def test_result_save_round_trip(tmp_path):
    d = _d(LAGS)
    r = diagrams.simulate(d)
    paths = r.save(tmp_path / "out")
    data = np.load(paths["npz"])
    assert np.array_equal(data["lagc.y"], r["lagc.y"])
    csv = np.loadtxt(paths["csv"], delimiter=",", skiprows=1)
    assert csv.shape == (r.t.size, 1 + len(r.signals))
    assert np.allclose(csv[:, 0], r.t)
    header = paths["csv"].read_text().splitlines()[0].split(",")
    assert header[0] == "t" and header[1:] == list(r.signals)
    meta = json.loads(paths["meta"].read_text())
    assert meta["diagram_text"] == d.text
    assert meta["parameters"]["lagc"]["tau"] == 0.1 and meta["parameters"]["lagd"]["dt"] == 0.02
    assert set(meta["versions"]) >= {"slipsim", "numpy", "numba", "control"}
    assert meta["seed"] == 0 and meta["base_step"] == pytest.approx(0.001)


def test_same_diagram_twice_is_bit_identical():
    a = diagrams.simulate(_d(LAGS))
    b = diagrams.simulate(_d(LAGS))
    for n in a.signals:
        assert np.array_equal(a[n], b[n])


def test_continuous_mode_matches_python_control():
    d = _d(LAGS)
    sys = diagrams.to_iosys(d)
    rc = diagrams.simulate(d, continuous=True)
    res = control.input_output_response(
        sys, rc.t, 0, X0=sys.x0, t_eval=rc.t, solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-12, max_step=1e-3)
    )
    for name in ("lagc.y", "lagd.y", "integ.y", "integd.y"):
        ours = rc[name]
        theirs = res.outputs[sys.output_labels.index(sys.signal_names[name])]
        assert np.abs(ours - theirs).max() < 1e-4 * max(1.0, np.abs(theirs).max()), name
    # in the continuous idealisation the 50 Hz lag equals the continuous one
    assert np.abs(rc["lagd.y"] - rc["lagc.y"]).max() < 1e-9


def test_to_iosys_names_inputs_and_initial_state():
    d = _d(LAGS.replace("{tau: 0.1, k: 2.0}}\n      lagd", "{tau: 0.1, k: 2.0, x_init: 0.5}}\n      lagd"))
    sys = diagrams.to_iosys(d, inputs=["lagc.u"], outputs=["lagc.y", "integ.y"])
    assert sys.input_labels == ["lagc_u"] and sys.output_labels == ["lagc_y", "integ_y"]
    assert sys.nstates == 4 and sys.x0[sys.state_labels.index("lagc_x")] == 0.5
    # the opened input: the lag's DC gain 2 from its new external input
    lin = control.linearize(sys, sys.x0, [0.0])
    assert complex(lin[0, 0](1e-4j)) == pytest.approx(2.0, rel=1e-4)
    with pytest.raises(diagrams.DiagramError):
        diagrams.to_iosys(d, inputs=["lagc.y"])


def test_with_params_replace_and_insert():
    d = _d(LAGS)
    d2 = d.with_params({"lagc.tau": 0.2, "lagd.dt": 0.01})
    assert d2.blocks["lagc"].param_values["tau"] == 0.2 and d2.blocks["lagd"].kernel.dt == 0.01
    assert d.blocks["lagc"].param_values["tau"] == 0.1  # the original is untouched
    with pytest.raises(diagrams.DiagramError, match="outside its range"):
        d.with_params({"lagc.tau": -1.0})
    with pytest.raises(diagrams.DiagramError, match="unknown parameter"):
        d.with_params({"lagc.tauu": 1.0})
    d3 = d.replace(duration=2.0, seed=7)
    assert d3.duration == 2.0 and d3.seed == 7
    # injection at a loop opening: stp.y -> inj.u1, inj.y -> lagc.u, probe.y -> inj.u2
    d4 = d.add_block("probe", {"type": "sine", "params": {"amplitude": 0.5, "frequency": 2.0}})
    d4 = d4.insert("inj", {"type": "add"}, between="stp.y -> lagc.u", connections=["probe.y -> inj.u2"])
    r = diagrams.simulate(d4)
    assert np.allclose(r["inj.y"], r["stp.y"] + r["probe.y"])
    assert diagrams.load(d4.to_yaml()).to_dict() == d4.to_dict()
    with pytest.raises(diagrams.DiagramError, match="no such connection"):
        d.insert("x", {"type": "add"}, between="stp.y -> integ.k")


def test_insert_accepts_a_built_block():
    from slipsim.blocks.library.sources import lag

    d = _d(LAGS).insert("extra", lag(name="extra", tau=0.05), between="stp.y -> integ.u")
    r = diagrams.simulate(d)
    assert r["integ.y"][-1] < diagrams.simulate(_d(LAGS))["integ.y"][-1]
