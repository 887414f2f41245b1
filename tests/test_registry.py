"""Registry: every block type builds with defaults, documents units, rejects bad params."""

import math
import warnings

import control as ct
import pytest

from slipsim import cli
from slipsim.blocks import registry
from slipsim.blocks.core import SlipBlock

REG = registry()
NAMES = sorted(REG)


def _example_params(name):
    """Types that play data given by the user need some to build (their outputs follow it)."""
    if name == "recorded":
        from slipsim.blocks.library.recordings import Recording

        return {"data": Recording.from_arrays([0.0, 1.0], {"y": [0.0, 1.0]})}
    if name == "lti":  # no default model
        return {"num": [1.0], "den": [0.1, 1.0]}
    return {}

# Types this engineer owns must be there (others are added by their modules).
MINE = ("lift", "load", "slider", "sensor", "cor_estimator", "observer", "slip_indicator")


def test_physical_and_estimation_blocks_registered():
    for n in MINE:
        assert n in REG


@pytest.mark.parametrize("name", NAMES)
def test_builds_with_defaults_and_matches_its_declaration(name):
    bt = REG[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # defaults must not warn (e.g. observer RK4 step)
        b = bt.factory(**_example_params(name))
    assert isinstance(b, SlipBlock) and isinstance(b, ct.NonlinearIOSystem)
    assert b.block_type == name
    assert b.dt == bt.default_dt
    assert b.input_labels == [s.name for s in bt.inputs]
    if bt.outputs:  # a type with no declared outputs names them from its data
        assert b.output_labels == [s.name for s in bt.outputs]
    k = b.kernel
    assert len(k.feedthrough) == len(b.output_labels)
    ft = {o for o, f in zip(b.output_labels, k.feedthrough) if f}
    assert ft <= set(bt.feedthrough)
    assert k.x0.size == b.nstates


@pytest.mark.parametrize("name", NAMES)
def test_units_on_every_signal_and_param(name):
    bt = REG[name]
    for s in bt.inputs + bt.outputs + bt.states:
        assert s.unit.strip(), f"{name}.{s.name} has no unit"
    for p in bt.params:
        assert p.unit.strip(), f"{name} param {p.name} has no unit"
        assert p.doc.strip(), f"{name} param {p.name} has no description"
    assert bt.summary.strip()


def _bad_value(p):
    if p.kind == "bool":
        return 3
    if p.kind == "choice":
        return "no-such-choice"
    if p.kind == "table":
        return [[1.0] * (len(p.columns) + 1)]
    if p.kind in ("text", "path"):
        return 3.5
    if p.kind == "names":
        return ["not a name"]
    if p.kind == "object":
        return "not-an-object-of-the-expected-kind"
    if p.kind in ("vector", "matrix"):
        return ["not-a-number"]
    if math.isfinite(p.low):
        return p.low - 1.0 if not p.low_open else p.low
    if math.isfinite(p.high):
        return p.high + 1.0 if not p.high_open else p.high
    return "not-a-number"


@pytest.mark.parametrize("name", NAMES)
def test_bad_params_raise_value_error_naming_them(name):
    bt = REG[name]
    with pytest.raises(ValueError, match="unknown parameter 'no_such_param'"):
        bt.factory(no_such_param=1.0, **_example_params(name))
    for p in bt.params:
        with pytest.raises(ValueError, match=f"'{p.name}'") as e:
            bt.factory(**{**_example_params(name), p.name: _bad_value(p)})
        assert getattr(e.value, "param", None) == p.name  # structured: no message parsing needed
    with pytest.raises(ValueError, match="dt") as e:
        bt.factory(dt=-1.0, **_example_params(name))
    assert e.value.param == "dt"


def test_cli_lists_every_block(capsys):
    assert cli.main(["blocks", "--brief"]) == 0
    out = capsys.readouterr().out
    for n in NAMES:
        assert n in out
    assert cli.main(["blocks", "slider"]) == 0
    out = capsys.readouterr().out
    for s in REG["slider"].outputs:
        assert s.name in out
    assert "J" in out and "7.4e-04" in out or "0.00074" in out
    assert "[N*m]" in out
    assert cli.main(["blocks", "--json", "observer"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data[0]["type"] == "observer"
    assert {p["name"] for p in data[0]["params"]} >= {"l", "substeps", "mu", "sigma0"}
    assert cli.main(["blocks", "no_such_block"]) == 2
    assert "unknown block type" in capsys.readouterr().err
