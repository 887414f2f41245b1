"""The simulation path imports no python-control, scipy.signal/stats or matplotlib,
and a diagram's plain blocks turn into the same python-control systems."""

import os
import subprocess
import sys

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.blocks.core import Block

HEAVY = ("control", "scipy.signal", "scipy.stats", "matplotlib", "pandas")

_CHECK = r"""
import sys
from slipsim import diagrams
d = diagrams.load({name!r}).replace(duration=0.02)
r = diagrams.simulate(d)
assert r.t.size > 1
print(",".join(m for m in {heavy!r} if m in sys.modules))
"""


# generic lti blocks: num/den sampled (tustin), a continuous state space, a static gain
LTI_DIAGRAM = """\
duration: 0.05
blocks:
  src: {type: constant, params: {value: 1.0}}
  f: {type: lti, dt: 0.002, params: {num: [1.0, 3.0], den: [0.01, 1.0, 2.0], method: tustin}}
  g: {type: lti, params: {A: [[-1.0]], B: [[1.0]], C: [[2.0]], D: [[0.0]]}}
  k: {type: lti, params: {num: [4.0], den: [2.0]}}
connections: ['src.y -> f.u', 'f.y -> g.u', 'g.y -> k.u']
"""


@pytest.mark.parametrize("name", ["slip_avoidance", "paper/exp4_can_full", pytest.param(LTI_DIAGRAM, id="lti_diagram")])
def test_simulate_imports_no_heavy_library(name):
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", _CHECK.format(name=name, heavy=HEAVY)], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1:] in ([], [""]), f"imported: {out.stdout.strip()}"


def test_diagram_blocks_are_plain_and_convert_to_the_same_system():
    import control

    from slipsim.blocks.iosystem import SlipBlock

    d = diagrams.load("slip_avoidance")
    rng = np.random.default_rng(3)
    for name, blk in d.blocks.items():
        assert isinstance(blk, Block) and not isinstance(blk, control.InputOutputSystem)
        sys_ = blk.iosys()
        assert isinstance(sys_, SlipBlock) and isinstance(sys_, Block) and sys_ is blk.iosys()
        assert (sys_.name, sys_.input_labels, sys_.output_labels, sys_.state_labels) == (
            name, blk.input_labels, blk.output_labels, blk.state_labels)
        assert sys_.dt == blk.dt and sys_.signal_units == blk.signal_units
        x, u = blk.x0 + rng.normal(0, 1e-3, blk.nstates), rng.uniform(0.1, 1.0, blk.ninputs)
        y = np.empty(blk.noutputs)
        blk.kernel.output(0.0, x, u, blk.kernel.p, y)
        np.testing.assert_array_equal(sys_.output(0.0, x, u), y)


def test_a_factory_called_directly_is_a_python_control_system():
    import control

    from slipsim.blocks.paper.pi import pi_s

    b = pi_s(name="pi")
    assert isinstance(b, control.NonlinearIOSystem) and isinstance(b, Block) and b.iosys() is b


def test_the_python_control_form_keeps_what_the_factory_gives():
    """A diagram's plain C_d gets its ``.lti`` models through .iosys(), the same
    matrices as the factory called directly; a generic lti block keeps its own."""
    import control

    from slipsim.blocks.paper.cd_filter import cd_filter

    d = diagrams.load("paper/exp1_big_resin")
    plain = d.blocks["cd"]
    assert not hasattr(plain, "lti")
    io, direct = plain.iosys(), cd_filter(**{k: v for k, v in plain.param_values.items()}, dt=plain.dt)
    for attr in ("lti", "lti_continuous"):
        got, want = getattr(io, attr), getattr(direct, attr)
        assert isinstance(got, control.StateSpace) and got.dt == want.dt
        for m in "ABCD":
            np.testing.assert_array_equal(getattr(got, m), getattr(want, m))
    text = ("blocks:\n  src: {type: constant, params: {value: 1.0}}\n"
            "  g: {type: lti, params: {num: [2.0], den: [0.1, 1.0]}}\n"
            "connections: ['src.y -> g.u']\nduration: 0.1\n")
    g = diagrams.load(text, name="lti-case").blocks["g"]
    assert not hasattr(g, "lti") and control.dcgain(g.iosys().lti) == pytest.approx(2.0, rel=1e-12)
    d = diagrams.load(LTI_DIAGRAM, name="lti-diagram")
    for name in ("f", "g", "k"):
        plain = d.blocks[name]
        io, direct = plain.iosys(), d.block_types[name].factory(
            dt=plain.dt, **d.effective_params[name])
        for attr in ("lti", "lti_continuous"):
            got, want = getattr(io, attr), getattr(direct, attr)
            assert got.dt == want.dt and got.input_labels == want.input_labels
            for m in "ABCD":
                np.testing.assert_array_equal(getattr(got, m), getattr(want, m))
