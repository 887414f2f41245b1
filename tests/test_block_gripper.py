"""WSG50 gripper: force loop at 50 Hz on a speed-commanded finger with a quadratic pad."""

import control
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.paper.gripper import K2, finger, gripper_controller

T_CMD = 0.02  # 50 Hz
H = 0.001  # finger integration step


def rk4(kernel, x, u, t, h):
    f = kernel.step
    k1, k2, k3, k4 = (np.zeros_like(x) for _ in range(4))
    f(t, x, u, kernel.p, k1)
    f(t + h / 2, x + h / 2 * k1, u, kernel.p, k2)
    f(t + h / 2, x + h / 2 * k2, u, kernel.p, k3)
    f(t + h, x + h * k3, u, kernel.p, k4)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def closed_loop(f_ref_of_t, t_end, ctrl=None, fing=None):
    """Controller at 50 Hz (v_cmd held, ZOH), continuous finger by RK4 at 1 ms.

    f_meas is the finger force at the command instant. Returns times, f_n, v_cmd
    (held value) and the finger speed dx/dt at every fine step.
    """
    ctrl = ctrl or gripper_controller()
    fing = fing or finger()
    kc, kf = ctrl.kernel, fing.kernel
    x = kf.x0.copy()
    y, v = np.zeros(1), np.zeros(1)
    n_sub = int(round(T_CMD / H))
    ts, fs, vs, speeds = [], [], [], []
    t = 0.0
    dx = np.zeros_like(x)
    for k in range(int(round(t_end / T_CMD))):
        kf.output(t, x, np.zeros(1), kf.p, y)
        kc.output(t, np.zeros(0), np.array([f_ref_of_t(t), y[0]]), kc.p, v)
        u = v.copy()
        for j in range(n_sub):
            kf.output(t, x, u, kf.p, y)
            kf.step(t, x, u, kf.p, dx)
            ts.append(t); fs.append(y[0]); vs.append(u[0]); speeds.append(dx[0])
            x = rk4(kf, x, u, t, H)
            t = (k * n_sub + j + 1) * H
    return np.array(ts), np.array(fs), np.array(vs), np.array(speeds)


def test_force_step_by_hand():
    # 1 N -> 5 N at t = 0: with f_meas = k2 x_k^2 the command-instant compression obeys
    # x_{k+1} = x_k + T k_f (x_ref - x_k): error x 0.8 per 20 ms
    t, f, v, sp = closed_loop(lambda t: 5.0, 1.0, fing=finger(f0=1.0))
    x_ref, x0 = np.sqrt(5.0 / K2), np.sqrt(1.0 / K2)
    k = np.arange(50)
    x_hand = x_ref - (x_ref - x0) * 0.8 ** k
    np.testing.assert_allclose(f[::20], K2 * x_hand**2, rtol=1e-9)
    # settles within 2 % of 5 N after 18 commands = 0.36 s, and never overshoots
    within = np.abs(f - 5.0) <= 0.02 * 5.0
    last_out = np.nonzero(~within)[0][-1]
    t_settle = t[last_out + 1]
    assert 0.34 < t_settle <= 0.36 + 1e-9
    assert f.max() <= 5.0 + 1e-9
    # speeds far below the limit here (k_f x error = 5.6 mm/s)
    assert np.abs(sp).max() == pytest.approx(10.0 * (x_ref - x0), rel=1e-9)


def test_step_down_force_never_negative():
    t, f, v, sp = closed_loop(lambda t: 0.03 if t >= 0.2 else 8.0, 1.5, fing=finger(f0=8.0))
    assert (f >= 0).all()
    assert f[-1] == pytest.approx(0.03, rel=0.05)
    # aggressive gain (k_f dt = 1.8): the compression overshoots through 0 into a gap
    t, f, v, sp = closed_loop(lambda t: 0.0 if t >= 0.1 else 5.0, 1.0,
                              ctrl=gripper_controller(k_f=90.0), fing=finger(f0=5.0))
    assert (f >= 0).all() and (f == 0).any()


def test_speed_limit_never_exceeded():
    ctrl = gripper_controller(v_max=0.002)
    fing = finger(f0=0.5, v_max=0.002)
    t, f, v, sp = closed_loop(lambda t: 20.0, 2.0, ctrl=ctrl, fing=fing)
    assert np.abs(v).max() == pytest.approx(0.002)  # the controller saturates...
    assert np.abs(sp).max() <= 0.002 + 1e-15  # ...and the finger never moves faster
    assert f[-1] == pytest.approx(20.0, rel=0.02)  # and still gets there
    # the finger clips a command above its own limit
    blk = finger()
    assert blk.dynamics(0.0, blk.x0, [5.0])[0] == pytest.approx(0.42)
    assert blk.dynamics(0.0, blk.x0, [-5.0])[0] == pytest.approx(-0.42)
    # k_f sqrt(80 N / k2) = 0.041 m/s at the default gain: the limit binds only for a stiff gain
    assert gripper_controller().output(0.0, [], [80.0, 0.0])[0] == pytest.approx(10.0 * np.sqrt(80.0 / K2))
    assert gripper_controller(dt=0.0, k_f=200.0).output(0.0, [], [80.0, 0.0])[0] == pytest.approx(0.42)


def test_force_limit():
    t, f, v, sp = closed_loop(lambda t: 200.0, 1.0, fing=finger(f0=60.0))
    assert f.max() <= 80.0 + 1e-9
    assert f[-1] == pytest.approx(80.0, rel=1e-6)


def test_actuator_lag_exact_discrete_matches_continuous():
    c = finger(tau_a=0.01, f0=1.0)
    d = finger(tau_a=0.01, f0=1.0, dt=T_CMD)
    assert c.kernel.x0.size == 2 and c.state_labels == ["x", "v"]
    x_c, x_d = c.kernel.x0.copy(), d.kernel.x0.copy()
    xn = np.zeros(2)
    for k in range(10):
        u = np.array([0.01 * np.sin(k)])
        for j in range(200):
            x_c = rk4(c.kernel, x_c, u, 0.0, T_CMD / 200)
        d.kernel.step(0.0, x_d, u, d.kernel.p, xn)
        x_d = xn.copy()
        np.testing.assert_allclose(x_d, x_c, rtol=1e-9, atol=1e-13)
    # step of speed: v(t) = vc (1 - e^{-t/tau})
    x = c.kernel.x0.copy()
    for j in range(100):
        x = rk4(c.kernel, x, np.array([0.1]), 0.0, 1e-4)
    assert x[1] == pytest.approx(0.1 * (1 - np.exp(-1.0)), rel=1e-8)


def test_discrete_finger_equals_continuous_without_lag():
    c, d = finger(f0=2.0), finger(f0=2.0, dt=T_CMD)
    x_c, x_d = c.kernel.x0.copy(), d.kernel.x0.copy()
    xn = np.zeros(1)
    for u in [0.003, -0.001, 0.0, 0.5]:
        for j in range(20):
            x_c = rk4(c.kernel, x_c, np.array([u]), 0.0, H)
        d.kernel.step(0.0, x_d, np.array([u]), d.kernel.p, xn)
        x_d = xn.copy()
        np.testing.assert_allclose(x_d, np.minimum(x_c, np.sqrt(80.0 / K2)), rtol=1e-12)


def test_slipblocks_equal_kernels():
    ctrl = gripper_controller()
    rng = np.random.default_rng(4)
    for _ in range(20):
        u = rng.uniform(-1, 30, 2)
        y = np.zeros(1)
        ctrl.kernel.output(0.0, np.zeros(0), u, ctrl.kernel.p, y)
        assert ctrl.output(0.0, [], u)[0] == y[0]
        hand = np.clip(10.0 * (np.sqrt(max(u[0], 0) / K2) - np.sqrt(max(u[1], 0) / K2)), -0.42, 0.42)
        assert y[0] == pytest.approx(hand, rel=1e-12)
    fing = finger(f0=1.0)
    t = np.linspace(0, 0.5, 51)
    u = 0.004 * t  # a ramp: python-control interpolates the input linearly, exactly here
    r = control.input_output_response(fing, t, u, X0=fing.x0, solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-15))
    x_hand = np.sqrt(1.0 / K2) + 0.002 * t**2
    np.testing.assert_allclose(np.atleast_2d(r.outputs)[0], K2 * x_hand**2, rtol=1e-7)
    assert ctrl.kernel.feedthrough == ((0, 1),) and fing.kernel.feedthrough == ((),)


def test_registry():
    reg = registry()
    g, f = reg["gripper_controller"], reg["finger"]
    assert [s.name for s in g.inputs] == ["f_ref", "f_meas"] and [s.name for s in g.outputs] == ["v_cmd"]
    assert [s.name for s in f.inputs] == ["v_cmd"] and [s.name for s in f.outputs] == ["f_n"]
    assert g.default_dt == 0.02 and f.default_dt == 0.0


@pytest.mark.parametrize(
    "factory, kw, word",
    [
        (gripper_controller, dict(k_f=0.0), "k_f"),
        (gripper_controller, dict(k_f=100.0), "k_f"),  # k_f dt = 2 at 50 Hz
        (gripper_controller, dict(k2=-1.0), "k2"),
        (gripper_controller, dict(v_max=0.0), "v_max"),
        (gripper_controller, dict(kf=10.0), "kf"),
        (finger, dict(f0=-1.0), "f0"),
        (finger, dict(f0=81.0), "f0"),
        (finger, dict(f_max=0.0), "f_max"),
        (finger, dict(tau_a=-0.01), "tau_a"),
        (finger, dict(k2=0.0), "k2"),
        (finger, dict(dt=-0.1), "dt"),
    ],
)
def test_bad_parameters(factory, kw, word):
    with pytest.raises(ValueError, match=word):
        factory(**kw)


def test_controller_chain_interconnects_in_python_control():
    """pi_s, cd_filter, pivot_filter, mode_switch, grasp_sum, gripper_controller, finger
    (continuous forms) wired with control.interconnect, S, mode and ω̂ as inputs."""
    from slipsim.blocks.paper.cd_filter import cd_filter
    from slipsim.blocks.paper.pi import pi_s
    from slipsim.blocks.paper.pivot import pivot_filter
    from slipsim.blocks.paper.static import grasp_sum, mode_switch

    blks = [pi_s(dt=0, name="pi", f_init=2.0), cd_filter(dt=0, name="cd"), pivot_filter(dt=0, name="pf"),
            mode_switch(dt=0, name="sw"), grasp_sum(dt=0, name="sum"), gripper_controller(dt=0, name="gc"),
            finger(name="fg", f0=2.0)]
    sys = control.interconnect(
        blks,
        connections=[
            ["pi.f_track", "sw.f_ns"], ["pf.f_track", "sw.f_ns"], ["sw.f_pi", "pi.f_pi"],
            ["sw.f_pivot", "pf.f_pivot"], ["sw.f_cd", "cd.f_cd"], ["sum.f_ns", "sw.f_ns"],
            ["sum.f_nd", "sw.f_nd"], ["gc.f_ref", "sum.f_ref"], ["gc.f_meas", "fg.f_n"],
            ["fg.v_cmd", "gc.v_cmd"],
        ],
        inplist=[["pi.S", "pf.S"], ["pi.mode", "pf.mode", "sw.mode"], ["cd.omega_hat"]],
        inputs=["S", "mode", "omega_hat"], outlist=["fg.f_n", "sum.f_ref"], outputs=["f_n", "f_ref"],
    )
    x0 = np.concatenate([b.x0 for b in blks])
    x0[2] = 2.0  # pivot filter state already tracking the applied 2 N
    lin = control.linearize(sys, x0, [0.8, 0.0, 0.0], eps=1e-10)  # x ~ 6e-4 m: small step
    w = np.array([0.3, 1.0, 10.0])
    # S -> f_ref is the PI k_p + k_i/s (f_ns = f_pi in avoidance)
    np.testing.assert_allclose(lin[1, 0](1j * w), 4.0 + 10.0 / (1j * w), rtol=1e-6)
    # f_n follows f_ref through the force loop: at 2 N, x = sqrt(f/k2) linearises to
    # f_n/f_ref = k_f/(s + k_f)
    np.testing.assert_allclose(lin[0, 0](1j * w) / lin[1, 0](1j * w), 10.0 / (1j * w + 10.0), rtol=1e-5)
    # time response: S = 0.9 -> f_ref = 2.4 N + 1 N/s * t; f_n lags by about k_f^-1 * 1 N/s = 0.1 N
    t = np.linspace(0.0, 3.0, 301)
    r = control.input_output_response(sys, t, [np.full_like(t, 0.9), 0 * t, 0 * t], X0=x0)
    np.testing.assert_allclose(r.outputs[1], 2.4 + t, rtol=1e-6)
    assert r.outputs[0][-1] == pytest.approx(r.outputs[1][-1] - 0.1, abs=0.01)
