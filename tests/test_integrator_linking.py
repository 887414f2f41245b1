"""The loop's integrators are linked by address, the stiff one when a run first needs it.

A run whose Rosenbrock integrator is not linked when a base step first needs it
stops there (loop.INTEGRATOR_UNLINKED), engine.run links it and resumes that step; the
result must be bit for bit that of a run with it linked from the start, whatever
the step (generated loads, noise on and off, every solver mode).
"""

from __future__ import annotations

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.diagrams import engine, loop
from slipsim.diagrams.plan import build_plan, link, new_signals, new_work, settings


def _run(d, ros_linked: bool):
    plan, s = build_plan(d), settings(d)
    sig = new_signals(plan)
    work = new_work(plan, d, (s.nsteps // s.log_every + 1, len(d.log)))
    lay = link(plan, np.array([plan.y_index[n] for n in d.log], dtype=np.int64))
    engine.link_integrator(0, lay, sig, work, s)
    if ros_linked:
        engine.link_integrator(1, lay, sig, work, s)
    code, _ = engine.run(lay, sig, work, s)
    return code, work.LOG.copy(), work.stats.copy(), sig.X.copy(), int(lay.fint[1])


def _cases(n, seed):
    """exp. 1 with generated masses, levers, pushes and twists, noise on or off, solver modes."""
    rng = np.random.default_rng(seed)
    base = diagrams.load("paper/exp1_big_resin")
    for i in range(n):
        noise = bool(i % 2)
        # pushes and twists of both signs from t = 3 s
        pulses = [[3.0 + 1.2 * j, float(rng.uniform(0.2, 0.5)), float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-2e-3, 2e-3))]
                  for j in range(3)]
        params = {"load.mass": float(rng.uniform(0.4, 0.9)), "load.l_cog": float(rng.uniform(1e-4, 5e-3)), "load.pulses": pulses,
                  "sensor.std_f_t": 0.02 if noise else 0.0, "sensor.std_tau": 2e-4 if noise else 0.0}
        solver = [{"method": "bs23"}, {"method": "auto"}, {"method": "ros23"}][i % 3]
        yield base.with_params(params).replace(duration=float(rng.uniform(4.0, 9.0)), solver=solver, seed=int(rng.integers(1 << 30)))


def _check_same(d):
    lazy, eager = _run(d, False), _run(d, True)
    assert lazy[0] == eager[0] == 0
    assert np.array_equal(lazy[1], eager[1], equal_nan=True)  # the log, bit for bit
    assert np.array_equal(lazy[2], eager[2]) and np.array_equal(lazy[3], eager[3])
    # linked during the run exactly when a base step took the Rosenbrock integrator
    assert (lazy[4] != 0) == (lazy[2][4] > 0)
    return lazy[2][4]


@pytest.mark.parametrize("d", list(_cases(3, 19)), ids=["bs23", "auto", "ros23"])
def test_linking_the_stiff_integrator_midway_changes_no_bit(d):
    _check_same(d)


def test_a_run_that_never_needs_it_never_links_it():
    d = diagrams.load("paper/exp1_big_resin").replace(duration=2.0, solver={"method": "bs23", "auto_stiff": False})
    code, _, stats, _, ros = _run(d, False)
    assert code == 0 and stats[4] == 0 and ros == 0


def test_exp1_through_engine_run_is_bit_identical():
    """engine.run's own stop, link and resume on exp. 1 (440 stiff base steps)."""
    d = diagrams.load("paper/exp1_big_resin")
    assert loop.INTEGRATOR_UNLINKED not in (1, 2, 3, 4)
    assert _check_same(d) > 0


@pytest.mark.slow
def test_linking_midway_over_generated_cases():
    for d in _cases(18, 2026):
        _check_same(d)


def test_a_layout_straight_from_link_stops_instead_of_calling_address_zero():
    """plan.link leaves both integrator addresses 0: run_chunk called directly stops at the
    first continuous step with INTEGRATOR_UNLINKED (no call of address 0), and resumes
    bit for bit once linked."""
    d = diagrams.load("paper/exp1_big_resin").replace(duration=0.5)
    plan, s = build_plan(d), settings(d)
    sig = new_signals(plan)
    work = new_work(plan, d, (s.nsteps // s.log_every + 1, len(d.log)))
    lay = link(plan, np.array([plan.y_index[n] for n in d.log], dtype=np.int64))
    assert list(lay.fint) == [0, 0]
    code = loop.run_chunk(0, s.nsteps + 1, lay, sig, work, s)
    assert code == loop.INTEGRATOR_UNLINKED and work.fail[0] == 0 and work.method[5] == 1
    engine.link_integrator(0, lay, sig, work, s)
    engine.link_integrator(1, lay, sig, work, s)
    assert loop.run_chunk(int(work.fail[0]), s.nsteps + 1, lay, sig, work, s) == 0
    assert np.array_equal(work.LOG, _run(d, True)[1], equal_nan=True)


def test_the_stiff_stop_comes_mid_run_and_resumes_there():
    """Driven by hand: exp. 1 stops for the Rosenbrock integrator at a step after the start
    (the explicit attempt already made), and the resumed run equals the eagerly linked one."""
    d = diagrams.load("paper/exp1_big_resin")
    plan, s = build_plan(d), settings(d)
    sig = new_signals(plan)
    work = new_work(plan, d, (s.nsteps // s.log_every + 1, len(d.log)))
    lay = link(plan, np.array([plan.y_index[n] for n in d.log], dtype=np.int64))
    engine.link_integrator(0, lay, sig, work, s)
    assert loop.run_chunk(0, s.nsteps + 1, lay, sig, work, s) == loop.INTEGRATOR_UNLINKED
    k = int(work.fail[0])
    assert k > 0 and work.method[3] == work.method[2]  # mid-run, after the explicit attempt switched
    engine.link_integrator(1, lay, sig, work, s)
    assert loop.run_chunk(k, s.nsteps + 1, lay, sig, work, s) == 0
    _, log, stats, x, _ = _run(d, True)
    assert np.array_equal(work.LOG, log, equal_nan=True) and np.array_equal(work.stats, stats)
