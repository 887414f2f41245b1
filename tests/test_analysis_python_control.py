"""python-control's own tools give the project's numbers on the loops it returns.

``control.stability_margins``, ``frequency_response`` (what ``bode_plot`` draws)
and ``nyquist_response`` (what ``nyquist_plot`` counts) on ``LoopResult.frd()``
and ``LoopResult.L``, over generated holds (random grasp forces, CoG levers and
objects), openings and kinds.
"""

import math
import warnings

import control
import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear.linearize import linearize_diagram
from slipsim.analysis.linear.loops import analyze_loop, margins
from slipsim.analysis.linear.robustness import types_of

warnings.simplefilter("ignore")


OBJECTS = ("big_resin_block", "small_resin_block", "plastic_bottle", "aluminum_can", None)


def _cases(n, seed):
    rng = np.random.default_rng(seed)
    # CoG levers from 2 mm: below, the load torque falls inside the CoR estimator's
    # tau_deadband (3.3 mN m on the shipped diagrams) and hold_point, whose static
    # model does not know the deadband, finds no hold (a known limitation)
    return [(float(np.exp(rng.uniform(math.log(0.5), math.log(10.0)))), float(rng.uniform(0.002, 0.01)),
             OBJECTS[rng.integers(len(OBJECTS))]) for _ in range(n)]


def _check(f_n, l_cog, obj):
    d, op = opm.hold_point(diagrams.load("slip_avoidance"), obj=obj, f_n=f_n, l_cog=l_cog, t=12.0)
    ld = linearize_diagram(d, op)
    ldc = linearize_diagram(d, op, continuous=True)
    types = types_of(d)
    for o, kinds in (("f_ref", ("sampled", "d2d", "continuous")), ("S", ("sampled", "harmonic"))):
        for kind in kinds:
            r = analyze_loop(ldc if kind == "continuous" else ld, o, types=types, kind=kind)
            m = r.margins
            gm, pm, sm, wpc, wc, wms = control.stability_margins(r.frd())
            if math.isfinite(m["gm"]):
                assert gm == pytest.approx(m["gm"], rel=1e-4) and wpc == pytest.approx(m["w_pc"], rel=1e-4)
            else:
                assert not math.isfinite(gm)
            assert pm == pytest.approx(m["pm"], abs=1e-3) and wc == pytest.approx(m["w_c"], rel=1e-4)
            if m["stable"]:
                assert 1 / sm == pytest.approx(m["Ms"], rel=2e-3)
            else:  # no sensitivity peak or disk margin for an unstable closed loop
                assert math.isnan(m["Ms"]) and math.isnan(m["disk_alpha"])
            if kind == "harmonic":
                continue
            # the StateSpace itself: integrators exactly at z = 1, a Bode range
            # around the loop's dynamics, a Nyquist count matching the poles
            resp = control.frequency_response(r.L)
            assert resp.omega[0] > 1e-4
            np.testing.assert_allclose(resp.frdata[0, 0], r.L(np.exp(1j * resp.omega * r.L.dt)) if r.L.dt
                                       else r.L(1j * resp.omega), rtol=1e-9)
            if r.L.dt:
                assert min(abs(abs(p) - 1) for p in r.L.poles() if abs(p - 1) < 1e-3) < 1e-12
            nr = control.nyquist_response(r.L)
            # python-control's own count of open-loop poles outside (indent "right": |p| > 1 strictly)
            unstable_ol = sum((abs(p) > 1) if r.L.dt else (p.real > 0) for p in r.L.poles())
            # the criterion on this L's own feedback loop (at a fast opening the
            # ZOH-held L is an approximation; the result's "stable" is the monodromy's)
            own = margins(r.L)["stable"] if "note" in r.info else m["stable"]
            assert (nr.count + unstable_ol == 0) == own
            if kind == "continuous":  # no sampling: python-control's polynomial margins work here
                gm2, pm2, *_ = control.stability_margins(r.L)
                assert pm2 == pytest.approx(m["pm"], abs=1e-3)


@pytest.mark.parametrize("f_n,l_cog,obj", _cases(1, seed=5))
def test_python_control_margins_and_plots_agree(f_n, l_cog, obj):
    _check(f_n, l_cog, obj)


@pytest.mark.slow
@pytest.mark.parametrize("f_n,l_cog,obj", _cases(8, seed=6))
def test_python_control_agrees_on_many_holds(f_n, l_cog, obj):
    _check(f_n, l_cog, obj)
