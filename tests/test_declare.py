"""A block declared once: signature, documented parameters, named p layout, roles.

Also shows that adding a block touches one file and no analysis code: the test
declares new block types here and the analysis finds them by their roles.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from numba import njit

from slipsim import diagrams
from slipsim.analysis.linear.linearize import linearize_block
from slipsim.analysis.linear.loops import OPENINGS, resolve_opening
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear.linearize import linearize_diagram
from slipsim.blocks import registry, roles
from slipsim.blocks._build import build_block, params
from slipsim.blocks.core import Param, ParamError, Signal, _REGISTRY
from slipsim.blocks.declare import Layout, declare, documented_names, param_error
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, PACK_SIZE, QUASI_STATIC_CONTACT, contact_pack
from slipsim.blocks.rates import TACTILE_DT

REG = registry()


def _example(name):
    """Parameters a type needs to build (no default model or data)."""
    if name == "recorded":
        from slipsim.blocks.library.recordings import Recording

        return {"data": Recording.from_arrays([0.0, 1.0], {"y": [0.0, 1.0]})}
    return {"lti": {"num": [2.0], "den": [0.1, 1.0]}}.get(name, {})


@pytest.mark.parametrize("name", sorted(REG))
def test_signature_and_docs_come_from_the_declaration(name):
    bt = REG[name]
    sig = inspect.signature(bt.factory)
    assert list(sig.parameters)[:2] == ["name", "dt"]
    assert sig.parameters["dt"].default == bt.default_dt
    assert {n: p.default for n, p in sig.parameters.items() if n not in ("name", "dt")} == {
        p.name: p.default for p in bt.params
    }
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in sig.parameters.values())
    documented = set(documented_names(bt.factory.__doc__))
    assert {p.name for p in bt.params} <= documented


@pytest.mark.parametrize("name", sorted(t for t in REG if REG[t].layout is not None))
def test_each_parameter_lands_in_its_named_slot(name):
    """Perturb every float parameter that has a slot of its own name: p changes
    exactly there (the factory packs by name, in the kernel's order)."""
    bt = REG[name]
    base_kw = _example(name)
    b0 = bt.factory(**base_kw)
    assert b0.kernel.p.size >= sum(s for _, s in bt.layout.slots if s != "*")
    for p in bt.params:
        if p.kind != "float" or p.name not in bt.layout.names:
            continue
        v0 = b0.param_values[p.name]
        cands = [v0 * 1.01 + 1e-3, v0 * 0.99 - 1e-3]
        ok = [c for c in cands if (c > p.low or (c == p.low and not p.low_open)) and c < p.high]
        for c in ok:
            try:
                b1 = bt.factory(**base_kw, **{p.name: c})
            except ValueError:
                continue  # a cross-parameter check (e.g. f_init > f_max)
            diff = np.flatnonzero(b1.kernel.p != b0.kernel.p)
            i = bt.layout.index(p.name)
            assert i in diff, (name, p.name)
            assert b1.kernel.p[i] == pytest.approx(c)
            break


def test_layout_pack_is_checked():
    lay = Layout.of(["a", ("b", 2), ("rest", "*")])
    np.testing.assert_array_equal(lay.pack("t", a=1, b=[2, 3], rest=[4, 5, 6]), [1, 2, 3, 4, 5, 6])
    assert lay.index("rest") == 3
    assert lay.unpack(np.arange(6.0))["b"].tolist() == [1.0, 2.0]
    with pytest.raises(TypeError, match="missing \\['rest'\\]"):
        lay.pack("t", a=1, b=[2, 3])
    with pytest.raises(TypeError, match="unexpected \\['c'\\]"):
        lay.pack("t", a=1, b=[2, 3], rest=[], c=1)
    with pytest.raises(TypeError, match="slot 'b' holds 2"):
        lay.pack("t", a=1, b=[2], rest=[])
    with pytest.raises(ValueError, match="finite"):
        lay.pack("t", a=math.nan, b=[2, 3], rest=[])
    with pytest.raises(TypeError, match="only the last"):
        Layout.of([("x", "*"), "y"])


def test_shipped_rates_are_one_constant():
    for name in ("pi_s", "cd_filter", "observer", "cor_estimator", "slip_indicator", "sensor", "abs",
                 "grasp_sum", "mode_switch", "pivot_filter", "supervisor"):
        assert REG[name].default_dt == TACTILE_DT == 0.002


def test_factory_errors_name_their_parameter_and_yaml_points_at_it():
    with pytest.raises(ParamError) as e:
        REG["pi_s"].factory(f_init=90.0, f_max=80.0)
    assert e.value.param == "f_init" and "pi_s: parameter 'f_init'" in str(e.value)
    with pytest.raises(ParamError) as e:
        REG["slider"].factory(dt=0.002)
    assert e.value.param == "dt"
    bad = """duration: 1.0
blocks:
  s: {type: constant, params: {value: 0.5}}
  mode: {type: constant}
  pi:
    type: pi_s
    params:
      k_p: 4.0
      t_aw: 0.0001
connections:
  - s.y -> pi.S, pi.f_track
  - mode.y -> pi.mode
"""
    want = 9  # the t_aw line: a cross-parameter check (t_aw < dt), found through .param
    with pytest.raises(diagrams.DiagramError) as e:
        diagrams.load(bad, name="x.yaml")
    assert e.value.line == want and e.value.field.endswith("params.t_aw")


# ---------------------------------------------------------------------------
# new blocks, declared here: analysis finds them by their roles
# ---------------------------------------------------------------------------


@njit(cache=False)
def _abs_out(t, x, u, p, y):
    y[0] = p[0] * abs(u[0])


def _kinked(*, name=None, dt=0.0, **given):
    v = params(_KINKED, given)
    return build_block(_KINKED, name=name, dt=dt, p=_KINKED.pack(k=v["k"]), x0=[], output=_abs_out, step=None,
                       feedthrough={"y": ("u",)}, param_values=v)


def _smooth(*, name=None, dt=0.0, **given):
    v = params(_SMOOTH, given)
    return build_block(_SMOOTH, name=name, dt=dt, p=_SMOOTH.pack(k=v["k"]), x0=[], output=_abs_out, step=None,
                       feedthrough={"y": ("u",)}, param_values=v)


@njit(cache=False)
def _probe_out(t, x, u, p, y):
    y[0] = p[0] * u[0]  # p[1:] is the packed contact, unused


def _probe(*, name=None, dt=TACTILE_DT, **given):
    """A block that takes the contact set and offers a named loop opening."""
    v = params(_PROBE, given)
    return build_block(_PROBE, name=name, dt=dt, p=_PROBE.pack(k=v["k"], contact=contact_pack(v, given)), x0=[],
                       output=_probe_out, step=None, feedthrough={"y": ("u",)}, param_values=v, given=given)


@pytest.fixture(scope="module", autouse=True)
def _test_blocks():
    """Declared here (not at import) so other modules' registry snapshots never see them."""
    global _KINKED, _SMOOTH, _PROBE
    _KINKED = declare("test_kinked_abs", factory=_kinked, summary="k |u| that follows the kinks rule",
                      inputs=(Signal("u", "="),), outputs=(Signal("y", "="),),
                      params=(Param("k", 1.0, "1", "gain"),), layout=("k",), feedthrough=("y",),
                      roles={roles.KINK: True})
    _SMOOTH = declare("test_smooth_abs", factory=_smooth, summary="k |u|, regularised",
                      inputs=(Signal("u", "="),), outputs=(Signal("y", "="),),
                      params=(Param("k", 1.0, "1", "gain"),), layout=("k",), feedthrough=("y",))
    _PROBE = declare("test_contact_probe", factory=_probe, summary="contact-dependent pass-through",
                     inputs=(Signal("u", "1"),), outputs=(Signal("y", "1"),),
                     params=(Param("k", 1.0, "1", "gain"),) + CONTACT_PARAMS,
                     layout=("k", ("contact", PACK_SIZE)), default_dt=TACTILE_DT, feedthrough=("y",),
                     roles={roles.CONTACT: True, roles.OPENING: {"S_probe": "u"},
                            roles.QUASI_STATIC: QUASI_STATIC_CONTACT})
    yield
    for t in ("test_kinked_abs", "test_smooth_abs", "test_contact_probe"):
        _REGISTRY.pop(t, None)


@pytest.mark.parametrize("k", [0.5, 3.0])
def test_new_block_kink_rule_comes_from_its_role(k):
    kinked, smooth = _kinked(k=k), _smooth(k=k)
    for rule, slope in (("plus", k), ("minus", -k), ("regularized", 0.0)):
        assert linearize_block(kinked, [], [0.0], kinks=rule).D[0, 0] == pytest.approx(slope, abs=1e-6)
        # no KINK role: always regularised, whatever the caller asks
        assert linearize_block(smooth, [], [0.0], kinks=rule).D[0, 0] == pytest.approx(0.0, abs=1e-6)


def test_new_contact_block_gets_the_object_and_offers_its_opening():
    d = diagrams.load("slip_avoidance")
    # the new block takes the diagram's object on purpose (one contact set per diagram, issue #10)
    d = d.insert("probe", {"type": "test_contact_probe", "params": {"object": "small_resin_block"}}, between="indicator.S -> pi.S")
    d2 = opm.with_object(d, "big_resin_block")
    assert d2.blocks["probe"].param_values["object"] == "big_resin_block"
    assert opm.contact_of(d2, "probe").mu == pytest.approx(0.85)  # Table 2
    assert "S_probe" in OPENINGS
    _, op = opm.hold_point(d, f_n=3.0)
    ld = linearize_diagram(d, op)
    types = {n: s.type for n, s in d.specs.items()}
    assert resolve_opening(ld, types, "S_probe") == "indicator.S -> probe.u"


def test_declaration_rejects_an_undeclared_documented_parameter():
    def f(*, name=None, dt=0.0, **given):
        """Doc.

        Parameters
        ----------
        nope : float
            Not declared.
        """

    with pytest.raises(TypeError, match="nope"):
        declare("test_bad_doc", factory=f, summary="x", params=(Param("k", 1.0, "1", "gain"),))
    assert "test_bad_doc" not in registry()


def test_param_error_helper():
    e = param_error("foo", "k", "must be > 0")
    assert isinstance(e, ValueError) and e.param == "k" and str(e) == "foo: parameter 'k' must be > 0"


def test_the_hold_asks_the_blocks_quasi_static_role(monkeypatch):
    """analysis.linear knows no contact mechanics: the hold force and the plant's S come
    from the callables the blocks declare (roles.QUASI_STATIC)."""
    from slipsim.blocks.core import registry
    from slipsim.blocks.paper.contact import quasi_static_grasp_force, slippage_indicator_static

    d = diagrams.load("slip_avoidance")
    t = 12.0
    f_t, tau = opm.load_at_rest(d, t)
    ind_contact, plant_contact = opm.contact_of(d, "indicator"), opm.contact_of(d)
    cmax = d.blocks["cor"].param_values["c_tilde_max"]
    s_ref = d.blocks["pi"].param_values["S_a"]
    f_star = opm.quasi_static_force(d, t)
    assert f_star == pytest.approx(quasi_static_grasp_force(f_t, tau, ind_contact, s_ref=s_ref, c_tilde_max=cmax),
                                   rel=1e-12)
    s_plant = slippage_indicator_static(f_t, tau, f_star, plant_contact, d.blocks["slider"].param_values["c_tilde_max"])
    assert opm.plant_indicator(d, f_star, t) == pytest.approx(s_plant, rel=1e-12)
    # a block declaring another model is obeyed, with the loop's s_ref and c~_max handed to it
    seen = []
    model = {**registry()["slip_indicator"].roles[roles.QUASI_STATIC],
             "grasp_force": lambda b, ft, tq, s, c: seen.append((b.name, ft, tq, s, c)) or 4.25}
    monkeypatch.setitem(registry()["slip_indicator"].roles, roles.QUASI_STATIC, model)
    assert opm.quasi_static_force(d, t) == 4.25
    assert seen == [("indicator", f_t, tau, s_ref, cmax)]


def test_a_block_without_the_quasi_static_role_is_a_clear_error():
    d = diagrams.load("slip_avoidance")
    with pytest.raises(ValueError, match=r"^block 'pi' \(pi_s\) declares no quasi-static contact model"):
        opm.contact_of(d, "pi")
