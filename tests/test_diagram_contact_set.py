"""Issue #10 part 4: one contact set per diagram, no silent default.

The diagram-level ``common:`` set is inherited by every block that declares its
parameters; the model-side blocks (estimator, observer, indicator) declare the
contact set ``consistent``, so a diagram where they disagree fails validation with
file:line; the plant (the truth) may differ, but only on purpose; ``param_values``
and ``meta.json`` record the values the kernels use.
"""

import json
import re

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.paper.experiments import paper_dir
from slipsim.blocks.paper.contact import contact_params
from slipsim.diagrams import DiagramError

EXP2 = (paper_dir() / "exp2_small_resin.yaml").read_text()


def _load(text, tmp_path, name="d.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return diagrams.load(p)


def _line_of(text, needle):
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


def test_indicator_left_on_the_default_is_an_error(tmp_path):
    """The issue's case: the indicator without the object (cardboard) gave 13.35 N for 8.52 N."""
    text = EXP2.replace("  indicator:\n    type: slip_indicator\n    dt: 0.002\n    params: *contact\n",
                        "  indicator:\n    type: slip_indicator\n    dt: 0.002\n")
    assert text != EXP2
    with pytest.raises(DiagramError) as e:
        _load(text, tmp_path)
    msg = str(e.value)
    assert re.match(rf".*d\.yaml:{_line_of(text, '  indicator:')}: blocks\.indicator\.params\.", msg), msg
    assert "differs" in msg and "common" in msg


@pytest.mark.parametrize("obj", ["big_resin_block", "plastic_bottle", "aluminum_can", "cardboard"])
def test_common_set_is_inherited_and_recorded(tmp_path, obj):
    """common: object is inherited by all four contact blocks; param_values show the
    values the kernels use (the object's mu, beta_a, not Table 1's), equal across them."""
    text = EXP2.replace("shared:\n", f"common:\n  object: {obj}\n\nshared:\n", 1)
    for blk in ("slider", "cor", "observer", "indicator"):
        text = text.replace("<<: *contact, ", "").replace("params: *contact", "params: {}")
    d = _load(text, tmp_path)
    cp = contact_params(None if obj == "cardboard" else obj)
    for blk in ("slider", "cor", "observer", "indicator"):
        pv = d.blocks[blk].param_values
        assert pv["object"] == obj and pv["mu"] == cp.mu and pv["beta_a"] == cp.beta_a, blk
        assert d.specs[blk].params["object"] == obj


def test_plant_may_differ_on_purpose_not_by_accident(tmp_path):
    base = EXP2.replace("shared:\n", "common:\n  object: small_resin_block\n\nshared:\n", 1)
    base = base.replace("<<: *contact, ", "").replace("params: *contact", "params: {}")
    # explicit plant: its own params win over common
    d = _load(base.replace("params: {mass: 0.12245}", "params: {mass: 0.12245, mu: 0.9}"), tmp_path)
    assert d.blocks["slider"].param_values["mu"] == 0.9
    assert d.blocks["cor"].param_values["mu"] == contact_params("small_resin_block").mu
    # inherit: false on the plant: Table 1 on purpose
    t2 = base.replace("  slider:\n    type: slider\n", "  slider:\n    type: slider\n    inherit: false\n")
    assert _load(t2, tmp_path).blocks["slider"].param_values["mu"] == contact_params().mu
    # no common, model blocks agree, plant left on the default: an error naming the plant
    t3 = EXP2.replace("params: {<<: *contact, mass: 0.12245}", "params: {mass: 0.12245}")
    with pytest.raises(DiagramError, match=r"d\.yaml:\d+: blocks\.slider\.params: .*left at its default"):
        _load(t3, tmp_path)


@pytest.mark.parametrize("bad, match", [
    ("common:\n  mu_typo: 0.5\n", r"d\.yaml:\d+: common\.mu_typo: no block"),
    ("common: 3\n", r"d\.yaml:\d+: common: must be a mapping"),
    ("common:\n  mu: -1\n", r"d\.yaml:\d+: blocks\.\w+\.params\.mu"),
])
def test_bad_common_is_one_line(tmp_path, bad, match):
    with pytest.raises(DiagramError, match=match) as e:
        _load(EXP2.replace("shared:\n", bad + "\nshared:\n", 1), tmp_path)
    assert "\n" not in str(e.value)


def test_bad_inherit(tmp_path):
    t = EXP2.replace("  slider:\n    type: slider\n", "  slider:\n    type: slider\n    inherit: 1\n")
    with pytest.raises(DiagramError, match=r"blocks\.slider\.inherit: must be true or false"):
        _load(t, tmp_path)


def test_meta_records_the_kernel_values(tmp_path):
    """meta.json lists the object's mu and beta_a (issue: it listed Table 1's 0.47)."""
    d = diagrams.load(paper_dir() / "exp2_small_resin.yaml")
    r = diagrams.simulate(d, duration=0.1)
    r.save(tmp_path / "out")
    meta = json.loads(next((tmp_path / "out").rglob("meta.json")).read_text())
    cp = contact_params("small_resin_block")
    for blk in ("slider", "cor", "observer", "indicator"):
        assert meta["parameters"][blk]["mu"] == cp.mu and meta["parameters"][blk]["beta_a"] == cp.beta_a
    assert np.isfinite(r["finger.f_n"][-1])
