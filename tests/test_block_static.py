"""abs (35), grasp_sum (34), mode_switch (Figure 6b)."""

import control
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.paper.static import abs_block, grasp_sum, mode_switch


def kernel_out(block, u, t=0.0):
    y = np.zeros(block.kernel.noutputs)
    block.kernel.output(t, np.zeros(0), np.asarray(u, dtype=float), block.kernel.p, y)
    return y


def test_abs():
    blk = abs_block()
    for u in [-3.5, -1e-12, 0.0, 2.0, 1e6]:
        assert kernel_out(blk, [u])[0] == abs(u)
        assert blk.output(0.0, [], [u])[0] == abs(u)  # the SlipBlock calls the kernel
    assert blk.kernel.feedthrough == ((0,),)


def test_grasp_sum_by_hand_and_floor():
    blk = grasp_sum()
    assert blk.param_values["f_min"] == 0.03
    assert kernel_out(blk, [2.0, 0.5])[0] == 2.5  # (34)
    assert kernel_out(blk, [0.0, 0.0])[0] == 0.03  # floor
    assert kernel_out(blk, [0.01, 0.01])[0] == 0.03
    assert kernel_out(blk, [-1.0, 0.5])[0] == 0.03  # never below f_min
    blk0 = grasp_sum(f_min=0.0)
    assert kernel_out(blk0, [0.0, 0.0])[0] == 0.0
    assert blk.kernel.feedthrough == ((0, 1),)
    # continuous form through python-control
    c = grasp_sum(dt=0.0)
    t = np.linspace(0, 1, 11)
    r = control.input_output_response(c, t, np.vstack([np.sin(3 * t), np.cos(3 * t)]))
    np.testing.assert_allclose(r.outputs[0], np.maximum(np.sin(3 * t) + np.cos(3 * t), 0.03))


def test_mode_switch_truth_table():
    blk = mode_switch()
    # avoidance: f_ns = f_pi, f_nd = |f_cd|
    np.testing.assert_array_equal(kernel_out(blk, [0.0, 2.0, 7.0, -3.0]), [2.0, 3.0])
    np.testing.assert_array_equal(kernel_out(blk, [0.0, 2.0, 7.0, 3.0]), [2.0, 3.0])
    # pivoting: f_ns = f_pivot, f_nd = 0
    np.testing.assert_array_equal(kernel_out(blk, [1.0, 2.0, 7.0, -3.0]), [7.0, 0.0])
    # threshold 0.5
    np.testing.assert_array_equal(kernel_out(blk, [0.49, 2.0, 7.0, -3.0]), [2.0, 3.0])
    np.testing.assert_array_equal(kernel_out(blk, [0.5, 2.0, 7.0, -3.0]), [7.0, 0.0])
    # fed from an abs block first (Figure 6b drawn literally): same result
    a = abs_block()
    np.testing.assert_array_equal(kernel_out(blk, [0.0, 2.0, 7.0, kernel_out(a, [-3.0])[0]]), [2.0, 3.0])
    # SlipBlock equals kernel
    rng = np.random.default_rng(0)
    for _ in range(20):
        u = np.r_[rng.integers(0, 2), rng.normal(size=3)]
        np.testing.assert_array_equal(blk.output(0.0, [], u), kernel_out(blk, u))
    # f_ns reads mode, f_pi, f_pivot; f_nd reads mode, f_cd
    assert blk.kernel.feedthrough == ((0, 1, 2), (0, 3))


def test_registry_signals():
    reg = registry()
    assert [s.name for s in reg["abs"].inputs] == ["u"]
    assert [s.name for s in reg["grasp_sum"].inputs] == ["f_ns", "f_nd"]
    assert [s.name for s in reg["grasp_sum"].outputs] == ["f_ref"]
    assert [s.name for s in reg["mode_switch"].inputs] == ["mode", "f_pi", "f_pivot", "f_cd"]
    assert [s.name for s in reg["mode_switch"].outputs] == ["f_ns", "f_nd"]
    for n in ("abs", "grasp_sum", "mode_switch"):
        assert reg[n].default_dt == 0.002


@pytest.mark.parametrize(
    "factory, kw, word",
    [
        (grasp_sum, dict(f_min=-0.01), "f_min"),
        (grasp_sum, dict(f_min="0.03"), "f_min"),
        (grasp_sum, dict(f_min=float("inf")), "f_min"),
        (grasp_sum, dict(fmin=0.1), "fmin"),
        (abs_block, dict(gain=2.0), "gain"),
        (mode_switch, dict(threshold=0.5), "threshold"),
        (mode_switch, dict(dt=-1.0), "dt"),
        (abs_block, dict(dt="fast"), "dt"),
    ],
)
def test_bad_parameters(factory, kw, word):
    with pytest.raises(ValueError, match=word):
        factory(**kw)
