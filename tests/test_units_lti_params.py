"""Units checked at validation, the registered ``lti`` type, python-control ``params=``."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from slipsim import diagrams
from slipsim.blocks import registry
from slipsim.blocks.library.lti import lti, lti_block
from slipsim.blocks.units import dimension, same_dimension

REG = registry()
TIGHT = {"rtol": 1e-10, "atol": 1e-12}


def test_unit_dimensions():
    assert dimension("N*m") == dimension("N m") == dimension("kg*m^2/s^2")
    assert dimension("rad/(N*m*s^2)") == tuple(a - b for a, b in zip(dimension("rad"), dimension("N*m*s^2")))
    assert dimension("1") == dimension("-") == (0,) * 6
    assert dimension("m/N^gamma") is None and dimension("=") is None
    assert not same_dimension("rad/s", "Hz") and same_dimension("Hz", "1/s")
    assert same_dimension("m/N^gamma", "N")  # unreadable: not checked


@pytest.mark.parametrize("src,dst,line_text", [
    ("sensor.tau_m", "pi.S", "  - indicator.S -> pi.S"),
    ("observer.omega_hat", "sum.f_nd", "  - switch.f_nd -> sum.f_nd"),
])
def test_dimension_mismatch_is_a_file_line_error(src, dst, line_text):
    text = diagrams.shipped("slip_avoidance").read_text()
    lines = text.splitlines()
    i = lines.index(line_text)
    lines[i] = f"  - {src} -> {dst}"
    with pytest.raises(diagrams.DiagramError) as e:
        diagrams.load("\n".join(lines) + "\n", name="bad.yaml")
    assert e.value.line == i + 1 and "unit mismatch" in str(e.value) and str(e.value).startswith(f"bad.yaml:{i + 1}:")


_CHAIN = {"add": ("u1", "y"), "lag": ("u", "y"), "integrator": ("u", "y"), "abs": ("u", "y"), "lti": ("u", "y")}


@pytest.mark.parametrize("seed", range(6))
def test_units_propagate_through_generated_chains_of_generic_blocks(seed):
    """A concrete source (the sensor's torque, N*m) through a random chain of
    '=' blocks: every link carries N*m; ending in an N input is an error at the
    last connection, ending in a free lag leaves N*m."""
    rng = np.random.default_rng(seed)
    kinds = list(rng.choice(sorted(_CHAIN), size=int(rng.integers(1, 5))))
    blocks = {"fsrc": "{type: constant, params: {value: 1.0}}", "lsrc": "{type: constant}",
              "sensor": "{type: sensor}"}
    conns = ["fsrc.y -> sensor.f_t, sensor.f_n", "lsrc.y -> sensor.tau"]
    prev = "sensor.tau_m"
    for k, kind in enumerate(kinds):
        n = f"b{k}"
        extra = ", params: {num: [1.0], den: [0.1, 1.0]}" if kind == "lti" else ""
        blocks[n] = f"{{type: {kind}{extra}}}"
        i, o = _CHAIN[kind]
        conns.append(f"{prev} -> {n}.{i}")
        if kind == "add":
            conns.append(f"lsrc.y -> {n}.u2")
        prev = f"{n}.{o}"

    def text(sink):
        b = dict(blocks, sink=sink)
        c = conns + [f"{prev} -> sink.{'f_ext' if 'slider' in sink else 'u'}"]
        if "slider" in sink:
            c += ["lsrc.y -> sink.tau_ext", "fsrc.y -> sink.f_n"]
        body = "\n".join(f"  {k}: {v}" for k, v in b.items())
        return "duration: 0.1\nblocks:\n" + body + "\nconnections:\n" + "\n".join(f"  - {x}" for x in c) + "\n"

    d = diagrams.load(text("{type: lag}"), name="ok.yaml")
    for k in range(len(kinds)):
        assert d.signal_unit(f"b{k}.y") == "N*m"
    assert d.signal_unit("sink.y") == "N*m"
    assert d.signal_unit("fsrc.y") == "N" and d.signal_unit("lsrc.y") == "N*m"
    bad = text("{type: slider}")
    with pytest.raises(diagrams.DiagramError, match=r"unit mismatch: .* is N\*m.* expects N") as e:
        diagrams.load(bad, name="bad.yaml")
    assert e.value.line == bad.splitlines().index(f"  - {prev} -> sink.f_ext") + 1


def test_run_outputs_show_propagated_units(tmp_path):
    d = diagrams.load("slip_avoidance")
    assert d.signal_unit("ref_filter.y") == "N"  # a generic lag on the force reference
    assert d.signal_unit("mode.y") == "1"
    r = diagrams.simulate(d.replace(log=["ref_filter.y", "sensor.tau_m"]), duration=0.05)
    assert r.units["ref_filter.y"] == "N" and r.units["sensor.tau_m"] == "N*m"
    r.save(tmp_path)
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["units"]["ref_filter.y"] == "N"


# ---------------------------------------------------------------------------
# lti
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_lti_from_yaml_matches_python_control(seed):
    rng = np.random.default_rng(seed)
    wn, zeta, k = rng.uniform(5, 40), rng.uniform(0.2, 1.5), rng.uniform(-3, 3)
    num, den = [k * wn**2], [1.0, 2 * zeta * wn, wn**2]
    dt = float(rng.choice([0.0, 0.002, 0.01]))
    method = str(rng.choice(["zoh", "tustin"]))
    text = (f"duration: 1.0\nbase_step: 0.002\nblocks:\n  u: {{type: step, params: {{t_step: 0.0}}}}\n"
            f"  g:\n    type: lti\n    dt: {dt}\n    params: {{num: {num}, den: {den}, method: {method}}}\n"
            "connections:\n  - u.y -> g.u\n")
    d = diagrams.load(text, name="lti.yaml")
    g = d.blocks["g"]
    sys_c = control.tf(num, den)
    if dt:
        ref = control.sample_system(sys_c, dt, method=method)
        w = np.logspace(0, np.log10(0.9 * np.pi / dt), 20)
        np.testing.assert_allclose(g.iosys().lti(np.exp(1j * w * dt)), ref(np.exp(1j * w * dt)), rtol=1e-9)
    else:  # the block's kernel stepped by python-control against the transfer function
        T = np.linspace(0.0, 1.0, 501)
        y = control.input_output_response(g.iosys(), T, np.ones_like(T), X0=g.x0,
                                          solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}).outputs
        np.testing.assert_allclose(y, control.step_response(sys_c, T=T).outputs, atol=1e-5 * max(1.0, abs(k)))


@pytest.mark.slow  # compiles the loop for a new diagram
@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_lti_in_the_simulator_matches_python_control(method):
    num, den, dt = [400.0], [1.0, 8.0, 400.0], 0.002
    text = (f"duration: 1.0\nblocks:\n  u: {{type: step, params: {{t_step: 0.0}}}}\n"
            f"  g:\n    type: lti\n    dt: {dt}\n    params: {{num: {num}, den: {den}, method: {method}}}\n"
            "connections:\n  - u.y -> g.u\n")
    r = diagrams.simulate(diagrams.load(text, name="lti.yaml"))
    ref = control.sample_system(control.tf(num, den), dt, method=method)
    k = np.arange(0, 500)
    y = control.forced_response(ref, T=k * dt, U=np.ones(k.size)).outputs
    np.testing.assert_allclose(r["g.y"][::int(round(dt / r.t[1]))][:500], y, atol=1e-9)


def test_lti_state_space_form_and_errors():
    A, B, C, D = [[0.0, 1.0], [-4.0, -1.0]], [[0.0], [1.0]], [[4.0, 0.0]], [[0.0]]
    b = lti(A=A, B=B, C=C, D=D)
    np.testing.assert_allclose(control.dcgain(b.lti), 1.0)
    assert b.input_labels == ["u"] and b.state_labels == ["x0", "x1"] and b.kernel.feedthrough == ((),)
    g = lti(D=[[2.0, 0.0], [0.0, 3.0]])
    assert g.input_labels == ["u0", "u1"] and g.output_labels == ["y0", "y1"] and g.nstates == 0
    for kw, param in (({"num": [1, 2, 3], "den": [1, 1]}, "num"), ({"num": [1.0]}, "den"), ({}, "num"),
                      ({"A": [[1, 2]], "B": [[1]], "C": [[1]]}, "A"), ({"A": [[-1]], "B": [[1, 2], [3, 4]], "C": [[1]]}, "B"),
                      ({"num": [1], "den": [1, 1], "D": [[1]]}, "num"),
                      ({"num": [1], "den": [1, 1], "x_init": [1, 2]}, "x_init"),
                      ({"num": [1], "den": [1, 1], "output_unit": "furlongs"}, "output_unit"),
                      ({"A": [[-1, 0], [0, -2]], "B": [[1], [1]], "C": [[1, 1]], "method": "matched",
                        "inputs": ["a", "b"]}, "inputs")):
        with pytest.raises(ValueError) as e:
            lti(dt=0.01, **kw)
        assert getattr(e.value, "param", None) == param, (kw, str(e.value))


def test_python_control_system_goes_into_a_diagram_directly():
    d = diagrams.load("slip_avoidance")
    filt = control.tf([1.0], [0.01, 1.0])
    d2 = d.insert("filt", filt, between="switch.f_nd -> sum.f_nd")
    assert d2.blocks["filt"].block_type == "lti" and d2.signal_unit("filt.y") == "N"
    d3 = d.insert("filt", lti_block(filt, dt=0.002), between="switch.f_nd -> sum.f_nd")
    assert d3.blocks["filt"].dt == 0.002
    assert diagrams.load(d3.to_yaml(), name="rt.yaml").blocks["filt"].dt == 0.002
    named = control.tf([1.0], [0.01, 1.0], inputs="f_in", outputs="f_out")
    d4 = d.insert("filt", named, between="switch.f_nd -> sum.f_nd")
    assert "filt.f_in" in {f"{c.dst}.{c.dst_signal}" for c in d4.connections}
    with pytest.raises(diagrams.DiagramError) as e:
        d.insert("filt", control.tf([1.0, 2.0, 3.0], [0.01, 1.0]), between="switch.f_nd -> sum.f_nd")
    assert str(e.value).startswith("<Python edit of slip_avoidance.yaml>: blocks.filt.params.num:")
    with pytest.raises(ValueError, match="continuous"):
        d.insert("filt", control.tf([1.0], [1.0, 1.0], 0.1), between="switch.f_nd -> sum.f_nd")


# ---------------------------------------------------------------------------
# python-control params= and initial states
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("kp", [0.0, 2.5, 9.0])
def test_params_honoured_by_input_output_response(kp):
    pi = REG["pi_s"].factory(name="pi", dt=0.0)
    T = np.linspace(0, 1, 201)
    U = np.vstack([np.full_like(T, 0.9), np.zeros_like(T), np.zeros_like(T)])
    got = control.input_output_response(pi, T, U, X0=pi.x0, params={"k_p": kp}).outputs
    want = control.input_output_response(REG["pi_s"].factory(name="pi", dt=0.0, k_p=kp), T, U, X0=pi.x0).outputs
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    again = control.input_output_response(pi, T, U, X0=pi.x0, params={"pi.k_p": kp}).outputs
    np.testing.assert_allclose(again, want, rtol=1e-9, atol=1e-12)
    # back to the block's own values when params= is not given
    base = control.input_output_response(pi, T, U, X0=pi.x0).outputs
    ref = control.input_output_response(REG["pi_s"].factory(name="pi", dt=0.0), T, U, X0=pi.x0).outputs
    np.testing.assert_allclose(base, ref, rtol=1e-12)


def test_params_rejected_loudly():
    pi = REG["pi_s"].factory(name="pi", dt=0.0)
    T = np.linspace(0, 0.1, 11)
    with pytest.raises(ValueError, match="unknown parameter 'kp'"):
        control.input_output_response(pi, T, np.zeros((3, T.size)), params={"kp": 1.0})
    with pytest.raises(ValueError, match="'k_p'"):
        control.input_output_response(pi, T, np.zeros((3, T.size)), params={"k_p": -1.0})
    f = lti(num=[1.0], den=[1.0, 1.0], name="f")
    with pytest.raises(ValueError, match="signals or states"):
        f.output(0.0, [0.0], [1.0], params={"den": [1.0, 1.0, 1.0]})


def test_params_in_an_interconnection_reach_the_named_block_only():
    a = lti(num=[1.0], den=[0.1, 1.0], name="a")
    b = REG["lag"].factory(name="b", tau=0.2)
    sys = control.interconnect([a, b], connections=[["b.u", "a.y"]], inplist=["a.u"], outlist=["b.y"])
    T = np.linspace(0, 2, 401)
    y1 = control.input_output_response(sys, T, np.ones_like(T), X0=[a.x0, b.x0], params={"b.k": 3.0},
                                       solve_ivp_kwargs=TIGHT).outputs
    y0 = control.input_output_response(sys, T, np.ones_like(T), X0=[a.x0, b.x0], solve_ivp_kwargs=TIGHT).outputs
    np.testing.assert_allclose(y1, 3.0 * y0, rtol=1e-6, atol=1e-9)
    # a name only some subsystems know is theirs (python-control's shared params)
    y2 = control.input_output_response(sys, T, np.ones_like(T), X0=[a.x0, b.x0], params={"k": 2.0},
                                       solve_ivp_kwargs=TIGHT).outputs
    np.testing.assert_allclose(y2, 2.0 * y0, rtol=1e-6, atol=1e-9)


def test_initial_state_in_python_control_form():
    lag = REG["lag"].factory(name="l", x_init=2.0, tau=0.5)
    T = np.linspace(0, 1, 101)
    r = control.input_output_response(lag, T, np.zeros_like(T), X0=lag.x0, solve_ivp_kwargs=TIGHT)
    np.testing.assert_allclose(r.outputs, 2.0 * np.exp(-T / 0.5), rtol=1e-7)
    assert REG["lag"].states[0].init == "x_init"
