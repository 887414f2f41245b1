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


@pytest.mark.parametrize("name", ["slip_avoidance", "paper/exp4_can_full"])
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
