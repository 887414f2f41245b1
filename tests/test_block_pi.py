"""PI on the slippage indicator (paper §5): step response, windup, sign, bumpless transfer."""

import control
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.paper.pi import pi_s

DT = 0.002


def run(block, S, mode, f_track, x0=None):
    """Step the discrete kernel; returns (f_pi[k], x_i[k]) at the sample instants."""
    k = block.kernel
    x = k.x0.copy() if x0 is None else np.array(x0, float)
    xn, y, u = np.zeros(1), np.zeros(1), np.zeros(3)
    n = len(S)
    f, xi = np.zeros(n), np.zeros(n)
    for i in range(n):
        u[:] = S[i], mode[i], f_track[i]
        k.output(i * k.dt, x, u, k.p, y)
        f[i], xi[i] = y[0], x[0]
        k.step(i * k.dt, x, u, k.p, xn)
        x, xn = xn, x
    return f, xi


def test_step_response_by_hand_discrete():
    blk = pi_s(f_init=2.0)
    n = 500
    f, _ = run(blk, np.full(n, 0.9), np.zeros(n), np.zeros(n))
    t = np.arange(n) * DT
    # jump k_p e = 4 * 0.1 = 0.4 N on top of f_init, then ramp k_i e = 1 N/s
    np.testing.assert_allclose(f, 2.0 + 0.4 + 1.0 * t, rtol=1e-12)
    # S below the reference lowers the force
    f2, _ = run(blk, np.full(n, 0.7), np.zeros(n), np.zeros(n))
    np.testing.assert_allclose(f2, 2.0 - 0.4 - 1.0 * t, rtol=1e-12)


def test_step_response_by_hand_continuous():
    blk = pi_s(dt=0.0, f_init=2.0)
    t = np.linspace(0.0, 1.0, 101)
    u = np.vstack([np.full_like(t, 0.9), np.zeros_like(t), np.zeros_like(t)])
    r = control.input_output_response(blk, t, u, X0=blk.x0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    np.testing.assert_allclose(r.outputs[0], 2.4 + t, rtol=1e-8)


def test_windup_limited_upper():
    f_max = 10.0
    n_sat, n_after = 10000, 1000  # 20 s at S = 1, then 2 s at S = 0.6
    S = np.r_[np.full(n_sat, 1.0), np.full(n_after, 0.6)]
    z = np.zeros_like(S)
    f, xi = run(pi_s(f_max=f_max), S, z, z)
    assert f[n_sat - 1] == f_max
    # integrator parked at the clamp: f_max + (k_i t_aw - k_p) e = 10 N
    assert xi[n_sat] == pytest.approx(f_max, abs=1e-9)
    # leaves the clamp at the first sample: v = k_p (0.6 - 0.8) + 10 = 9.2 N, then -2 N/s
    assert f[n_sat] == pytest.approx(9.2, abs=1e-9)
    assert f[n_sat + 500] == pytest.approx(9.2 - 2.0 * 500 * DT, abs=1e-6)
    # without anti-windup (t_aw -> inf) the integrator reaches 2 N/s * 20 s = 40 N
    # and the output stays clamped for (40 - 0.8 - 10)/2 = 14.6 s
    f_nw, xi_nw = run(pi_s(f_max=f_max, t_aw=1e9), S, z, z)
    assert xi_nw[n_sat] == pytest.approx(40.0, rel=1e-6)
    assert (f_nw[n_sat:] == f_max).all()


def test_windup_limited_lower_and_never_negative():
    # no load: S = 0 for 10 s, output clamped at 0; then S = 0.9: 0.4 N at once
    S = np.r_[np.zeros(5000), np.full(500, 0.9)]
    z = np.zeros_like(S)
    f, xi = run(pi_s(f_init=5.0), S, z, z)
    assert (f >= 0).all()
    assert f[4999] == 0.0
    assert abs(xi[5000]) < 1e-9  # parked at the lower clamp 0
    assert f[5000] == pytest.approx(0.4, abs=1e-9)
    assert f[5499] == pytest.approx(0.4 + 1.0 * 499 * DT, abs=1e-9)


def test_output_bounds_under_random_inputs():
    rng = np.random.default_rng(7)
    n = 20000
    S = rng.uniform(0.0, 1.2, n)
    mode = (np.cumsum(rng.random(n) < 0.002) % 2).astype(float)
    ft = rng.uniform(-5.0, 50.0, n)
    f, xi = run(pi_s(f_max=30.0), S, mode, ft)
    assert f.min() >= 0.0 and f.max() <= 30.0
    assert np.isfinite(xi).all() and np.abs(xi).max() < 60.0


@pytest.mark.parametrize("t_track", [0.0, 0.002])
def test_bumpless_return_to_avoidance(t_track):
    blk = pi_s(f_init=3.0, t_track=t_track)
    n1, n2, n3 = 500, 250, 200  # 1 s avoidance, 0.5 s pivoting, 0.4 s avoidance
    n = n1 + n2 + n3
    rng = np.random.default_rng(1)
    S = np.r_[np.full(n1, 0.9), 0.98 + 0.01 * rng.random(n2), np.full(n3, 0.98)]
    mode = np.r_[np.zeros(n1), np.ones(n2), np.zeros(n3)]
    # applied static force f_ns: f_pi in avoidance, an exponential decay (tau 0.5 s)
    # from the last f_pi while pivoting (what pivot_filter does)
    f_start = 3.0 + 0.4 + 1.0 * (n1 - 1) * DT
    f_piv = f_start * np.exp(-np.arange(1, n2 + 1) * DT / 0.5)
    f_track = np.r_[np.zeros(n1), f_piv, np.zeros(n3)]
    f, _ = run(blk, S, mode, f_track)
    f_ns = np.where(mode > 0.5, f_track, f)
    k = n1 + n2  # first sample back in avoidance
    jump = f[k] - f_ns[k - 1]
    # by hand: the proportional step k_p (S_k - S_{k-1}) plus the tracking lag
    prop = 4.0 * (S[k] - S[k - 1])
    step_piv = f_ns[k - 2] - f_ns[k - 1]  # one pivoting sample's decrease, 0.4 % of f
    if t_track == 0.0:  # deadbeat: exactly the proportional step
        assert jump == pytest.approx(prop, abs=1e-12)
    else:  # 2 ms tracking lag: less than one pivoting sample's change
        assert 0 < jump - prop < step_piv
    assert abs(jump) < 0.05  # vs the 1.62 N applied; a frozen integrator would jump to 4.7 N
    # and f_pi then ramps at k_i e = 1.8 N/s from there
    assert f[k + 100] - f[k] == pytest.approx(10.0 * 0.18 * 100 * DT, rel=1e-6)


def test_continuous_tracking():
    blk = pi_s(dt=0.0, t_track=0.01)
    # pivoting, f_track = 5 N, S = 1: v -> 5 N with time constant 0.01 s
    dx = blk.dynamics(0.0, [0.0], [1.0, 1.0, 5.0])
    assert dx[0] == pytest.approx((5.0 - 4.0 * 0.2 - 0.0) / 0.01)
    with pytest.raises(ValueError, match="t_track"):
        pi_s(dt=0.0, t_track=0.0)


def test_slipblock_equals_kernel():
    blk = pi_s(f_init=1.0)
    rng = np.random.default_rng(2)
    n = 400
    S = rng.uniform(0.6, 1.0, n)
    mode = np.r_[np.zeros(200), np.ones(100), np.zeros(100)]
    ft = rng.uniform(0, 5, n)
    r = control.input_output_response(blk, np.arange(n) * DT, np.vstack([S, mode, ft]), X0=blk.x0)
    f, _ = run(blk, S, mode, ft)
    np.testing.assert_allclose(r.outputs[0], f, rtol=1e-13, atol=1e-13)
    assert blk.kernel.feedthrough == ((0,),)  # S only; f_track is read by the state update


def test_registry():
    bt = registry()["pi_s"]
    assert [s.name for s in bt.inputs] == ["S", "mode", "f_track"]
    assert [s.name for s in bt.outputs] == ["f_pi"]
    assert {p.name: p.default for p in bt.params} == {
        "k_p": 4.0, "k_i": 10.0, "S_a": 0.8, "f_max": 80.0, "f_init": 0.0, "t_aw": 0.4, "t_track": 0.002,
        "f_nd_input": False,
    }


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(k_p=-1.0), "k_p"),
        (dict(k_i=-0.1), "k_i"),
        (dict(S_a=1.0), "S_a"),
        (dict(S_a=0.0), "S_a"),
        (dict(f_max=0.0), "f_max"),
        (dict(f_init=-1.0), "f_init"),
        (dict(f_init=90.0), "f_init"),
        (dict(t_aw=0.0), "t_aw"),
        (dict(t_aw=0.001), "t_aw"),  # < dt
        (dict(t_track=-0.1), "t_track"),
        (dict(kp=4.0), "kp"),
        (dict(dt=float("nan")), "dt"),
    ],
)
def test_bad_parameters(kw, word):
    with pytest.raises(ValueError, match=word):
        pi_s(**kw)


def test_share_rule_by_hand_over_generated_states():
    """f_nd_input (issue #10): a negative error unwinds k_i e f_pi/(f_pi + |f_nd|); a positive
    error, f_nd = 0 and the option off are the paper's law; the output never reads f_nd."""
    paper, share = pi_s(), pi_s(f_nd_input=True)
    assert share.input_labels[-1] == "f_nd" and len(paper.input_labels) == 3
    rng = np.random.default_rng(17)
    kp, ki, taw = 4.0, 10.0, 0.4
    xp, xs, yp, ys = np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    for _ in range(500):
        x = np.array([rng.uniform(-1.0, 20.0)])
        S = rng.uniform(0.0, 1.0)
        f_nd = float(rng.choice([0.0, rng.uniform(-30.0, 30.0)]))
        paper.kernel.step(0.0, x, np.array([S, 0.0, 0.0]), paper.kernel.p, xp)
        share.kernel.step(0.0, x, np.array([S, 0.0, 0.0, f_nd]), share.kernel.p, xs)
        paper.kernel.output(0.0, x, np.array([S, 0.0, 0.0]), paper.kernel.p, yp)
        share.kernel.output(0.0, x, np.array([S, 0.0, 0.0, f_nd]), share.kernel.p, ys)
        assert ys[0] == yp[0]
        e = S - 0.8
        v = kp * e + x[0]
        f_pi = min(max(v, 0.0), 80.0)
        w = 1.0 if (e >= 0 or f_pi + abs(f_nd) == 0) else f_pi / (f_pi + abs(f_nd))
        assert xs[0] == pytest.approx(x[0] + DT * (ki * e * w + (f_pi - v) / taw), rel=1e-12, abs=1e-12)
        if e >= 0 or f_nd == 0:
            assert xs[0] == xp[0]
        else:
            assert xs[0] >= xp[0]  # unwinds no faster than the paper's PI


def test_share_rule_keeps_the_integrator_while_cd_carries_the_force():
    """A C_d tail (f_nd 10 N decaying at p_cd = 7 1/s) over a 2 N static part with S 0.4: the
    paper's integrator unwinds to the clamp in 0.5 s, the share rule keeps most of it."""
    n = 250
    t = np.arange(n) * DT
    f_nd = 10.0 * np.exp(-7.0 * t)
    S = np.full(n, 0.4)
    _, xi_paper = run(pi_s(f_init=2.0), S, np.zeros(n), np.zeros(n))
    blk = pi_s(f_init=2.0, f_nd_input=True)
    k = blk.kernel
    x, xn = k.x0.copy(), np.zeros(1)
    for i in range(n):
        k.step(i * DT, x, np.array([S[i], 0.0, 0.0, f_nd[i]]), k.p, xn)
        x, xn = xn, x
    # paper: 4 N/s down to v = 0 at x_i = 1.6 N (0.1 s), then the back-calculation to 0 (t_aw 0.4 s)
    assert xi_paper[-1] == pytest.approx(1.6 * np.exp(-0.4 / 0.4), rel=0.05)
    assert x[0] > 1.5
