"""Load block: hand-calculated weight and torque, pendulum, support, pulses."""

import math

import numpy as np
import pytest

from slipsim.blocks.paper.load import load


def out(b, t, a=0.0, theta=0.0):
    return b.output(t, [], [a, theta])


def test_hand_values():
    b = load(mass=0.4, l_cog=0.05, phi0=math.pi / 2, share=0.5)
    f, tq, phi = out(b, 0.0)
    assert f == pytest.approx(0.5 * 0.4 * 9.81)  # 1.962 N
    assert tq == pytest.approx(0.5 * 0.4 * 9.81 * 0.05)  # 0.0981 N*m
    assert phi == pytest.approx(math.pi / 2)
    # lift acceleration adds the inertial load
    f, tq, _ = out(b, 0.0, a=2.0)
    assert f == pytest.approx(0.5 * 0.4 * 11.81)
    assert tq == pytest.approx(0.5 * 0.4 * 11.81 * 0.05)


def test_grasped_at_cog_has_no_torque():
    b = load(mass=1.0)
    f, tq, _ = out(b, 0.0, theta=0.3)
    assert tq == 0.0 and f == pytest.approx(0.5 * 9.81)


def test_pendulum_torque_vanishes_at_vertical_and_changes_sign_past_it():
    b = load(mass=0.3, l_cog=0.08, phi0=math.pi / 2)
    t_h = out(b, 0.0, theta=0.0)[1]
    assert out(b, 0.0, theta=0.5)[1] < t_h  # rotation theta > 0 lowers the torque
    assert abs(out(b, 0.0, theta=math.pi / 2)[1]) < 1e-15  # CoG below the axis
    assert out(b, 0.0, theta=math.pi / 2 + 0.2)[1] < 0  # restoring past vertical
    # antisymmetry: phi0 -> -phi0 flips the torque, not the force
    b2 = load(mass=0.3, l_cog=0.08, phi0=-math.pi / 2)
    assert out(b2, 0.0)[1] == pytest.approx(-t_h)
    assert out(b2, 0.0)[0] == pytest.approx(out(b, 0.0)[0])


def test_support_transfer_tied_to_lift():
    b = load(mass=1.0, supported_until_lift=True, t_lift=1.0, transfer_time=0.2)
    full = 0.5 * 9.81
    assert out(b, 0.99)[0] == 0.0
    assert out(b, 1.1)[0] == pytest.approx(0.5 * full)  # min-jerk midpoint
    assert out(b, 1.2)[0] == pytest.approx(full)
    ts = np.linspace(0.9, 1.3, 401)
    fs = [out(b, t)[0] for t in ts]
    assert np.all(np.diff(fs) >= -1e-12)
    step = load(mass=1.0, supported_until_lift=True, t_lift=1.0, transfer_time=0.0)
    assert out(step, 0.999)[0] == 0.0 and out(step, 1.0)[0] == pytest.approx(full)


def test_half_sine_pulses():
    b = load(mass=1.0, pulses=[[2.0, 0.4, 1.5, -0.01], [3.0, 0.2, -0.5, 0.0]])
    base = 0.5 * 9.81
    assert out(b, 1.99)[0] == pytest.approx(base)
    assert out(b, 2.2)[0] == pytest.approx(base + 1.5)  # pulse peak at mid-duration
    assert out(b, 2.2)[1] == pytest.approx(-0.01)
    assert out(b, 2.1)[0] == pytest.approx(base + 1.5 * math.sin(math.pi / 4))
    assert out(b, 3.1)[0] == pytest.approx(base - 0.5)
    assert out(b, 2.5)[0] == pytest.approx(base)


def test_feedthrough_declared():
    b = load()
    assert b.dt == 0
    assert b.kernel.feedthrough == ((0, 1), (0, 1), (1,))


@pytest.mark.parametrize(
    "bad",
    [{"mass": 0.0}, {"mass": -1.0}, {"share": 0.0}, {"share": 1.5}, {"l_cog": -0.01},
     {"transfer_time": -1.0}, {"supported_until_lift": 1}, {"pulses": [[1.0, 0.1, 2.0]]}],
)
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        load(**bad)


def test_bad_pulse_duration():
    with pytest.raises(ValueError, match="pulses"):
        load(pulses=[[1.0, 0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="unknown parameter 'masss'"):
        load(masss=1.0)
