"""The shipped closed loops on the real blocks: they hold, honour rates, repeat."""

from __future__ import annotations

import control
import numpy as np
import pytest

from slipsim import diagrams


@pytest.fixture(scope="module")
def slip():
    return diagrams.load("slip_avoidance")


@pytest.fixture(scope="module")
def slip_run(slip):
    return diagrams.simulate(slip)


def test_slip_avoidance_holds_with_S_at_its_reference(slip_run):
    r = slip_run
    t = r.t
    hold = (t > 8.0) & (t < 13.9)  # after the lift, before the pushes
    S = r["indicator.S"][hold]
    assert abs(S.mean() - 0.8) < 0.03  # the PI's reference S_a
    assert abs(r["indicator.S"][t > 23.0].mean() - 0.8) < 0.05  # back after the pushes
    # held: the object hardly rotates after the start transient, even through the pushes
    theta = r["slider.theta"]
    assert np.ptp(theta[t > 3.0]) < 0.02
    assert np.abs(r["slider.omega"][hold]).max() < 0.01
    f = r["finger.f_n"]
    assert 2.0 < f[hold].mean() < 16.0  # the paper's grasp forces are a few N
    # the friction limit is respected: tangential load below mu f_n (small resin: 0.7)
    assert (r["load.f_ext"][hold] < 0.7 * f[hold]).all()
    # a push makes the controller squeeze harder, then relax
    assert f[(t > 14.0) & (t < 14.6)].max() > f[hold].mean() + 0.3
    assert np.isfinite(np.column_stack(list(r.signals.values()))).all()


def test_rates_are_honoured(slip_run):
    r = slip_run
    steps = np.round(r.t / 0.001).astype(np.int64)

    def change_steps(name):
        y = r[name]
        return steps[1:][np.diff(y) != 0]

    v = change_steps("gripper.v_cmd")
    assert v.size > 100 and (v % 20 == 0).all()  # 50 Hz gripper command
    for name in ("observer.omega_hat", "observer.z_hat", "indicator.S", "sensor.f_n_m", "pi.f_pi"):
        c = change_steps(name)
        assert c.size > 1000 and (c % 2 == 0).all(), name  # 500 Hz
    a = change_steps("lift.a")
    assert a.size > 1000  # 1 kHz robot: changes every base step during the lift
    # the continuous plant changes between controller ticks
    assert (change_steps("slider.omega") % 2 == 1).any()


def test_same_seed_is_bit_identical_and_seed_matters(slip):
    d = slip.replace(duration=2.0)
    a = diagrams.simulate(d)
    b = diagrams.simulate(diagrams.load("slip_avoidance").replace(duration=2.0))
    for n in a.signals:
        assert np.array_equal(a[n], b[n]), n
    c = diagrams.simulate(d.replace(seed=d.seed + 1))
    assert not np.array_equal(a["sensor.f_n_m"], c["sensor.f_n_m"])
    assert np.array_equal(a["lift.z"], c["lift.z"])  # noise only in the sensor


def test_pivoting_pivots_then_holds():
    r = diagrams.simulate(diagrams.load("pivoting"))
    t = r.t
    mode = r["supervisor.mode"]
    on = t[mode > 0.5]
    assert on.size > 0
    assert on.min() == pytest.approx(11.5, abs=0.003)
    assert on.max() < 15.0  # the supervisor ends pivoting (|c~| > 1)
    theta = r["slider.theta"]
    assert theta[t < 11.5].max() < 0.01  # held before pivoting
    assert theta[-1] > 1.2  # rotated toward the vertical while pivoting
    assert np.ptp(theta[t > 15.0]) < 0.01  # held again afterwards
    assert abs(r["indicator.S"][t > 17.0].mean() - 0.8) < 0.08
    # while pivoting the grasp force decreases at least as fast as exp(-t/tau_p)
    # (tau_p = 2 s in the file; S <= 1 makes the pivoting filter's rate >= 1/tau_p)
    f = r["finger.f_n"]
    assert f[np.searchsorted(t, 13.0)] < np.exp(-1.5 / 2.0) * f[np.searchsorted(t, 11.4)]


def test_continuous_idealisation_matches_python_control(slip):
    """Our integrator (continuous=True) vs input_output_response of to_iosys.

    Both integrate the same ODE (every block's dt = 0 form); python-control's
    LSODA at rtol 1e-8 is the reference; ours runs at rtol 1e-6 (the diagram's
    setting), so agreement to ~1e-5 relative is expected; 1e-3 is required.
    """
    d = slip.replace(duration=0.3)
    sys = diagrams.to_iosys(d)
    ours = diagrams.simulate(d, continuous=True)
    ref = control.input_output_response(
        sys, ours.t, 0, X0=sys.x0, t_eval=ours.t, solve_ivp_method="LSODA",
        solve_ivp_kwargs=dict(rtol=1e-8, atol=1e-10),
    )
    for name in ("finger.f_n", "slider.omega", "observer.z_hat", "observer.omega_hat", "indicator.S"):
        a = ours[name]
        b = ref.outputs[sys.output_labels.index(sys.signal_names[name])]
        scale = np.abs(b).max()
        assert scale > 0
        assert np.abs(a - b).max() <= 1e-3 * scale, name


def test_pivoting_continuous_keeps_the_mode_latch_discrete():
    d = diagrams.load("pivoting").replace(duration=0.2)
    r = diagrams.simulate(d, continuous=True)
    assert r.meta["kept_discrete"] == ["supervisor"]
    # python-control cannot mix rates: to_iosys names the block without a continuous form
    with pytest.raises(diagrams.DiagramError, match="supervisor"):
        diagrams.to_iosys(d)
