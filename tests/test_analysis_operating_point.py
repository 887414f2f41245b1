"""analysis.operating_point: holds solved directly agree with contact mechanics and the simulator."""

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.blocks.paper.contact import quasi_static_grasp_force


@pytest.fixture(scope="module")
def diagram():
    return diagrams.load("slip_avoidance")


@pytest.mark.parametrize("obj,f_n", [("big_resin_block", 1.0), ("aluminum_can", 0.2), ("plastic_bottle", 16.0)])
def test_hold_is_the_quasi_static_grasp(diagram, obj, f_n):
    d, op = opm.hold_point(diagram, obj=obj, f_n=f_n, l_cog=0.002, t=12.0)
    assert op.residual < 1e-9
    assert op["finger.f_n"] == pytest.approx(f_n, rel=1e-9)
    assert op["indicator.S"] == pytest.approx(0.8, abs=1e-9)  # S = S_a (37)
    assert abs(op["slider.omega"]) < 1e-9 and abs(op["observer.omega_hat"]) < 1e-9
    # the observer agrees with the plant at rest, and the C_d branch is silent
    assert op["observer.z_hat"] == pytest.approx(op["slider.z"], rel=1e-9)
    assert abs(op["switch.f_nd"]) < 1e-6
    # the hand calculation: quasi-static force for the load at rest
    f_t, tau = op["load.f_ext"], op["load.tau_ext"]
    ref = quasi_static_grasp_force(f_t, tau, opm.contact_of(d), s_ref=0.8, c_tilde_max=1.5)
    assert op["finger.f_n"] == pytest.approx(ref, rel=1e-8)
    # load on one finger = share * m * g
    assert f_t == pytest.approx(0.5 * op.info["mass"] * 9.81, rel=1e-12)
    assert "sensor.k" in op.held  # the noise counter is a clock


def test_nonlinear_run_started_at_the_hold_stays_there(diagram):
    from slipsim.analysis.linear.robustness import start_at_hold

    d, op = opm.hold_point(diagram, f_n=1.0, l_cog=0.002, t=12.0)
    r = diagrams.simulate(start_at_hold(d, op), duration=0.5)
    assert np.max(np.abs(r["finger.f_n"] - 1.0)) < 1e-9
    assert np.max(np.abs(r["indicator.S"] - 0.8)) < 1e-9
    assert np.max(np.abs(r["slider.omega"])) < 1e-9


def test_named_values_and_bad_input(diagram):
    d, op = opm.hold_point(diagram, f_n=2.0, l_cog=0.002, t=12.0)
    names = {(b, k, s) for b, k, s, v in op.rows()}
    assert ("pi", "state", "x_i") in names and ("finger", "output", "f_n") in names
    assert op["pi.x_i"] == pytest.approx(2.0, rel=1e-9)  # the integrator holds the force
    with pytest.raises(KeyError, match="no signal"):
        op["pi.nothing"]
    with pytest.raises(ValueError, match="f_n"):
        opm.hold_point(diagram, f_n=-1.0)
    with pytest.raises(ValueError, match="out of reach"):
        opm.mass_for_force(diagram, 1e6, 12.0)


def test_end_of_run_hold_agrees_with_direct_solve(diagram):
    op = opm.from_simulation(diagram, duration=13.0)  # before the pushes at 14 s
    d, op2 = opm.hold_point(diagram, t=13.0)
    assert op.source == "simulation" and op.residual < 1e-9
    # the object turned a little in the hand during the lift (theta is kept from
    # the run), which changes the gravity torque slightly
    assert op["finger.f_n"] == pytest.approx(op2["finger.f_n"], rel=1e-4)
    assert op["indicator.S"] == pytest.approx(0.8, abs=1e-8)
    assert op.info["end_of_run"]["finger.f_n"] == pytest.approx(op["finger.f_n"], rel=1e-3)
