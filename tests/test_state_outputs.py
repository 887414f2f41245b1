"""State outputs (``BlockType.state_outputs``): the right-hand side copies a
state instead of calling a block's output kernel when the derivatives need only
such outputs of it. The declaration must be true of the kernel, and a run with
the copies must equal, bit for bit, a run that calls the kernel."""

from __future__ import annotations

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.blocks import registry
from slipsim.blocks.core import Signal
from slipsim.blocks.declare import declare
from slipsim.diagrams import engine
from slipsim.diagrams.plan import _rhs_groups, build_plan, link, new_signals, new_work, settings

DECLARING = sorted(n for n, bt in registry().items() if bt.state_outputs)


def test_the_slider_declares_its_state_outputs():
    assert "slider" in DECLARING


@pytest.mark.parametrize("name", DECLARING)
def test_declared_state_outputs_equal_the_states_for_generated_states_and_inputs(name):
    bt = registry()[name]
    b = bt.factory()
    k = b.kernel
    rng = np.random.default_rng(17)
    pairs = [(b.output_labels.index(y), b.state_labels.index(x)) for y, x in bt.state_outputs.items()]
    for case in range(200):
        scale = 10.0 ** rng.uniform(-6, 1)
        x = rng.normal(0.0, scale, b.nstates) * rng.choice([-1.0, 1.0], b.nstates)
        u = np.abs(rng.normal(0.0, 3.0, b.ninputs)) + (case % 2) * rng.normal(0.0, 1.0, b.ninputs)
        y = np.full(b.noutputs, np.nan)
        k.output(float(rng.uniform(0, 30)), x, u, k.p.copy(), y)
        for j, i in pairs:
            assert y[j] == x[i], (name, b.output_labels[j], x, u)


def _run(d, plan, layout):
    s = settings(d)
    sig = new_signals(plan)
    work = new_work(plan, d, (s.nsteps // s.log_every + 1, layout.log_idx.size))
    code, _ = engine.run(layout, sig, work, s)
    assert code == 0
    return work.LOG.copy(), work.stats.copy()


@pytest.mark.parametrize("name,mu,seed", [("slip_avoidance", 0.62, 3), ("pivoting", 0.75, 8), ("exp1_big_resin", 0.8, 21),
                                          ("exp4_can_full", 0.9, 5)])
def test_copying_state_outputs_runs_bit_identically_to_calling_the_kernel(name, mu, seed):
    d = diagrams.load(name).replace(duration=2.5, seed=seed).with_params({"slider.mu": mu})
    plan = build_plan(d)
    assert plan.rcopy.shape[0] >= 1  # the load reads the slider's theta
    log_idx = np.array([plan.y_index[n] for n in d.log], dtype=np.int64)
    fast = link(plan, log_idx)
    names = list(plan.blocks)
    every, _ = _rhs_groups(plan.blocks, d.drivers, d.output_groups)
    slow = fast._replace(rorder=np.array([names.index(n) for n, _ in every], dtype=np.int64),
                         rcopy=np.zeros((0, 2), dtype=np.int64))
    assert slow.rorder.size > fast.rorder.size
    (a, sa), (b, sb) = _run(d, plan, fast), _run(d, plan, slow)
    assert np.array_equal(sa, sb)
    assert np.array_equal(a, b, equal_nan=True)


def test_a_false_state_output_declaration_is_refused():
    f = lambda **kw: None  # noqa: E731  (never built)
    with pytest.raises(TypeError, match="state_outputs 'y'"):
        declare("bad_state_output_t", factory=f, summary="x", outputs=(Signal("y", "1"),), states=(Signal("x", "1"),),
                feedthrough=("y",), state_outputs={"y": "x"})
    with pytest.raises(TypeError, match="state_outputs 'y'"):
        declare("bad_state_output_t", factory=f, summary="x", outputs=(Signal("y", "1"),), states=(Signal("x", "1"),),
                state_outputs={"y": "nope"})
    assert "bad_state_output_t" not in registry()
