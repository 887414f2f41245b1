"""analysis.linearize: Jacobians with the non-smooth rule, LFT, exact multi-rate lifting."""

import math

import control
import numpy as np
import pytest

from slipsim import blocks
from slipsim.analysis.linear.linearize import LinearDiagram, base_step, block_jacobians, linearize_block


def _plant(a=1.0, b=2.0):
    return control.nlsys(lambda t, x, u, p: -a * x + b * u, lambda t, x, u, p: x,
                         inputs=["u"], outputs=["y"], states=["x"], name="plant")


def test_continuous_loop_equals_hand_product():
    kp, ki = 3.0, 5.0
    ctrl = control.nlsys(lambda t, x, u, p: -u, lambda t, x, u, p: ki * x - kp * u,
                         inputs=["y"], outputs=["u"], states=["xi"], name="ctrl")
    ld = LinearDiagram([linearize_block(_plant(), [0], [0]), linearize_block(ctrl, [0], [0])],
                       [(("plant", "y"), ("ctrl", "y")), (("ctrl", "u"), ("plant", "u"))])
    L = ld.continuous_loop("ctrl.u -> plant.u")
    # negative-feedback convention: L = C(s) P(s) with C = kp + ki/s, P = 2/(s+1)
    ref = control.tf([kp, ki], [1, 0]) * control.tf([2], [1, 1])
    w = np.array([0.01, 0.3, 1.0, 10.0, 300.0])
    np.testing.assert_allclose(L(1j * w), ref(1j * w), rtol=1e-9)
    # closed-loop poles: s^2 + (1 + 2 kp) s + 2 ki = 0
    poles = np.sort(ld.continuous_closed_loop_poles().real)
    np.testing.assert_allclose(poles, np.sort(np.roots([1, 1 + 2 * kp, 2 * ki]).real), rtol=1e-9)
    # the loop transfer is the same at the other break point of a single loop
    L2 = ld.continuous_loop("plant.y -> ctrl.y")
    np.testing.assert_allclose(L2(1j * w), ref(1j * w), rtol=1e-9)


def _multirate(kp=0.8, ki=2.0, dt=0.01, T=0.05):
    ctrl = control.nlsys(lambda t, x, u, p: x - dt * u, lambda t, x, u, p: ki * x - kp * u,
                         inputs=["y"], outputs=["u"], states=["xi"], name="ctrl", dt=dt)
    samp = control.nlsys(None, lambda t, x, u, p: u, inputs=["a"], outputs=["b"], name="samp", dt=T)
    bl = [linearize_block(_plant(), [0], [0]), linearize_block(ctrl, [0], [0]), linearize_block(samp, [], [0])]
    conns = [(("plant", "y"), ("ctrl", "y")), (("ctrl", "u"), ("samp", "a")), (("samp", "b"), ("plant", "u"))]
    return LinearDiagram(bl, conns)


def test_lifted_loop_matches_brute_force_multirate_simulation():
    kp, ki, dt, T = 0.8, 2.0, 0.01, 0.05
    ld = _multirate(kp, ki, dt, T)
    L = ld.sampled_loop("ctrl.u -> samp.a")
    assert L.dt == pytest.approx(T)
    rng = np.random.default_rng(3)
    w = rng.standard_normal(40)
    # brute force: base step dt, the 50-ms block reads w at its hits and holds it
    a, b = 1.0, 2.0
    Ad, Bd = math.exp(-a * dt), b * (1 - math.exp(-a * dt)) / a
    xp = xc = 0.0
    held = 0.0
    v = []
    for k in range(40 * 5):
        y = xp
        e = -y
        uc = ki * xc + kp * e  # the block's output ki x - kp y
        if k % 5 == 0:
            v.append(uc)  # what the slow block would have read
            held = w[k // 5]  # the injected value replaces it
        xc = xc + dt * e
        xp = Ad * xp + Bd * held
    resp = control.forced_response(-L, U=w, T=np.arange(40) * T)
    np.testing.assert_allclose(resp.outputs, v, atol=1e-12)
    # closed-loop stability from the monodromy agrees with the lifted loop
    Phi, Tp = ld.monodromy()
    assert Tp == pytest.approx(T)
    cl = np.sort(np.abs(np.linalg.eigvals(L.A - L.B @ L.C / (1 + L.D[0, 0]))))
    mono = np.sort(np.abs(np.linalg.eigvals(Phi)))
    np.testing.assert_allclose(cl[-2:], mono[-2:], rtol=1e-9)


def test_exact_gain_margin_matches_monodromy_edge():
    ld = _multirate()
    lo, hi = ld.gain_margin_exact("ctrl.u -> samp.a")
    assert lo == 0.0 and 1.0 < hi < 1e4
    Phi_in, _ = ld.monodromy(gains={("samp", "a"): hi * 0.99})
    Phi_out, _ = ld.monodromy(gains={("samp", "a"): hi * 1.01})
    assert np.max(np.abs(np.linalg.eigvals(Phi_in))) < 1 < np.max(np.abs(np.linalg.eigvals(Phi_out)))
    # and it is the Nyquist-plot gain margin of the lifted loop
    from slipsim.analysis.linear.loops import margins

    L = ld.sampled_loop("ctrl.u -> samp.a")
    assert hi == pytest.approx(margins(L)["gm"], rel=1e-3)


def test_single_rate_d2d_equals_lifted():
    # every discrete block at the slow rate: the two conversions coincide
    dt = 0.05
    ld = _multirate(dt=dt, T=dt)
    w = np.array([0.1, 1.0, 10.0, 50.0])
    La, Lb = ld.sampled_loop("ctrl.u -> samp.a"), ld.sampled_loop("ctrl.u -> samp.a", method="d2d")
    z = np.exp(1j * w * dt)
    np.testing.assert_allclose(La(z), Lb(z), rtol=1e-9)


def test_kink_rule_on_abs_and_jump_rule():
    ab = blocks.registry()["abs"].factory(dt=0.002)
    for rule, slope in (("plus", 1.0), ("minus", -1.0), ("regularized", 0.0)):
        lb = linearize_block(ab, [], [0.0], kinks=rule)
        assert lb.D[0, 0] == pytest.approx(slope, abs=1e-9)
        assert [e.kind for e in lb.nonsmooth] == ["kink"]
    # away from the kink every rule gives the true slope
    assert linearize_block(ab, [], [0.3], kinks="minus").D[0, 0] == pytest.approx(1.0)
    sgn = control.nlsys(None, lambda t, x, u, p: np.sign(u) + 2 * u, inputs=["u"], outputs=["y"], name="sgn")
    A, B, C, D, ev = block_jacobians(sgn, [], [0.0])
    assert D[0, 0] == pytest.approx(2.0) and ev[0].kind == "jump"


def test_plant_kink_is_regularised_at_stick():
    # slider at rest: dz/domega = 1 (|omega| has slope 0), whatever the load
    sl = blocks.registry()["slider"].factory()
    z = 3e-4
    A, B, C, D, ev = block_jacobians(sl, [z, 0.0, 0.0, 0.0], [1.0, 16.66 * z, 5.0])
    assert A[0, 1] == pytest.approx(1.0, rel=1e-6)
    assert any(e.block == sl.name and e.row == "z" and e.col == "omega" for e in ev)


def test_bad_input_is_named():
    ld = _multirate()
    with pytest.raises(ValueError, match="nope"):
        ld.sampled_loop("nope.x -> samp.a")
    with pytest.raises(ValueError, match="method"):
        ld.sampled_loop("ctrl.u -> samp.a", method="tustin")
    with pytest.raises(ValueError, match="kink"):
        block_jacobians(_plant(), [0], [0], kink="both")
    with pytest.raises(ValueError, match="multiple"):
        from slipsim.analysis.linear.linearize import _ratio
        _ratio(0.003, 0.002)
    assert base_step([0.002, 0.02, 0.001]) == pytest.approx(0.001)
