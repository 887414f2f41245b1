"""Pivoting filter (exponential release with tau_p) and the mode supervisor (paper §5)."""

import control
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.paper.pi import pi_s
from slipsim.blocks.paper.pivot import pivot_filter, supervisor
from slipsim.blocks.paper.static import grasp_sum, mode_switch

DT = 0.002


def run(block, U):
    """Step a discrete kernel with inputs U (n x nu); returns outputs (n x ny) and states."""
    k = block.kernel
    x, xn, y = k.x0.copy(), np.zeros(k.x0.size), np.zeros(k.noutputs)
    n = len(U)
    Y, X = np.zeros((n, k.noutputs)), np.zeros((n, k.x0.size))
    for i in range(n):
        u = np.ascontiguousarray(U[i], dtype=float)
        k.output(i * k.dt, x, u, k.p, y)
        Y[i], X[i] = y, x
        k.step(i * k.dt, x, u, k.p, xn)
        x, xn = xn, x
    return Y, X


def fit_tau(t, f):
    slope = np.polyfit(t, np.log(f), 1)[0]
    return -1.0 / slope


def pivot_from(f0, S, n, **kw):
    blk = pivot_filter(f_init=f0, **kw)
    U = np.column_stack([np.full(n, S), np.ones(n), np.zeros(n)])
    Y, _ = run(blk, U)
    return np.arange(n) * DT, Y[:, 0]


@pytest.mark.parametrize("S", [1.0, 1.05, 1.5])  # S above 1 is capped at 1
def test_decays_with_tau_p_at_S_1(S):
    t, f = pivot_from(10.0, S, 1000)
    tau = fit_tau(t, f)
    assert tau == pytest.approx(0.5, rel=0.02)
    assert tau == pytest.approx(0.5, rel=1e-9)  # exact: f+ = f exp(-dt/tau_p)
    assert f[500] == pytest.approx(10.0 * np.exp(-2.0), rel=1e-12)
    assert (np.diff(f) < 0).all() and (f > 0).all()


def test_tau_p_independent_of_S_p_and_faster_while_holding():
    t, f = pivot_from(4.0, 1.0, 500, tau_p=0.2, S_p=1.5)
    assert fit_tau(t, f) == pytest.approx(0.2, rel=1e-9)
    # S = 0.8 with S_p = 1.1: rate (1.1 - 0.8)/(0.1 * 0.5) = 6 1/s (3x faster)
    t, f = pivot_from(4.0, 0.8, 500)
    assert fit_tau(t, f) == pytest.approx(0.5 / 3.0, rel=1e-9)


def test_continuous_form_decays_with_tau_p():
    blk = pivot_filter(dt=0.0, f_init=10.0)
    t = np.linspace(0.0, 2.0, 201)
    U = np.vstack([np.ones_like(t), np.ones_like(t), np.zeros_like(t)])
    r = control.input_output_response(blk, t, U, X0=blk.x0, solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-12))
    assert fit_tau(t, r.outputs[0]) == pytest.approx(0.5, rel=1e-5)


def test_tracks_applied_force_when_not_pivoting():
    n = 50
    for t_track, tol in [(0.0, 0.0), (0.002, 1e-9)]:
        blk = pivot_filter(t_track=t_track)
        U = np.column_stack([np.full(n, 0.5), np.zeros(n), np.full(n, 7.0)])
        Y, _ = run(blk, U)
        assert Y[-1, 0] == pytest.approx(7.0, abs=tol + 1e-12)
    # deadbeat: f_pivot at the first pivoting sample equals the force applied just before
    blk = pivot_filter(t_track=0.0)
    ft = np.r_[np.linspace(2.0, 3.0, 100), np.zeros(100)]
    mode = np.r_[np.zeros(100), np.ones(100)]
    Y, _ = run(blk, np.column_stack([np.ones(200), mode, ft]))
    assert Y[100, 0] == pytest.approx(3.0, abs=1e-12)
    # negative f_track is tracked as 0: output never negative
    Y, _ = run(pivot_filter(f_init=1.0), np.column_stack([np.ones(20), np.zeros(20), np.full(20, -3.0)]))
    assert (Y >= 0).all()


def test_supervisor_schedule_spike_and_end():
    n = 3000  # 6 s
    t = np.arange(n) * DT
    c = np.full(n, 0.3)
    c[(t >= 1.02) & (t < 1.04)] = 2.0  # spike inside t_min: ignored
    ramp = t > 2.0
    c[ramp] = 0.3 + 0.7 * (t[ramp] - 2.0)  # crosses 1 at t = 3.0 s
    c[t > 4.0] = 0.2  # and falls again: stays in avoidance (one manoeuvre)
    blk = supervisor(t_pivot=1.0)
    Y, X = run(blk, c[:, None])
    mode = Y[:, 0]
    assert (mode[t < 1.0 - 1e-9] == 0).all()
    assert mode[np.searchsorted(t, 1.0 - 1e-9)] == 1  # first sample at t_pivot
    k_first = int(np.argmax((c > 1.0) & (t > 2.0)))
    assert t[k_first] == pytest.approx(3.002)  # first sample with c > 1
    assert (mode[(t >= 1.0 - 1e-9) & (t <= 3.002 + 1e-9)] == 1).all()
    assert (mode[t > 3.003] == 0).all()
    assert Y[-1, 1] == pytest.approx(3.004)  # t_end: first avoidance sample
    assert X[-1, 1] == pytest.approx(1.0)  # t_start


def test_supervisor_t_min_and_sign_and_never():
    n = 500
    t = np.arange(n) * DT
    c = np.where(t >= 0.05, -1.5, 0.0)  # signed c_tilde beyond the threshold from 0.05 s
    Y, _ = run(supervisor(t_pivot=0.0, t_min=0.3), c[:, None])
    assert Y[0, 0] == 1  # t_pivot = 0: pivoting from the start
    # ends at the first sample with t - t_start >= t_min = 0.3 s, effective one sample later
    k_end = int(np.argmax(Y[:, 0] == 0))
    assert t[k_end] == pytest.approx(0.302)
    assert Y[-1, 1] == pytest.approx(0.302)
    Y, _ = run(supervisor(t_pivot=-1.0), np.full((n, 1), 0.1))
    assert (Y[:, 0] == 0).all() and (Y[:, 1] == -1).all()


def test_supervisor_t_confirm_rejects_single_samples_above_the_threshold():
    n = 2000  # 4 s
    t = np.arange(n) * DT
    c = np.full(n, 0.6)
    k1, k2, k3 = 750, 1000, 1500  # samples at t = 1.5, 2.0, 3.0 s
    c[k1] = 1.4  # one noisy sample above c_end, after t_min
    c[k2:k2 + 10] = -1.2  # 20 ms above: still shorter than t_confirm
    c[k3:] = 1.1  # the CoR really moves out from t = 3 s
    paper = run(supervisor(t_pivot=1.0), c[:, None])[0][:, 0]
    # the paper's rule (t_confirm = 0) ends at the single sample
    assert t[int(np.argmax((paper == 0) & (t > 1.0)))] == pytest.approx(t[k1] + DT)
    Y, X = run(supervisor(t_pivot=1.0, t_confirm=0.05), c[:, None])
    mode = Y[:, 0]
    assert (mode[(t >= 1.0) & (t < 3.0)] == 1).all()  # neither burst ends it
    k_end = int(np.argmax((mode == 0) & (t > 1.0)))
    # above from t = 3.0; ends at the first sample 0.05 s later, effective one sample on
    assert t[k_end] == pytest.approx(t[k3] + 0.05 + DT)
    assert Y[-1, 1] == pytest.approx(t[k3] + 0.05 + DT)
    with pytest.raises(ValueError, match="t_confirm"):
        supervisor(t_confirm=-0.01)


def test_slipblocks_equal_kernels():
    n = 300
    t = np.arange(n) * DT
    rng = np.random.default_rng(5)
    sup = supervisor(t_pivot=0.1, t_min=0.05)
    c = rng.uniform(0, 1.3, n)
    r = control.input_output_response(sup, t, c, X0=sup.x0)
    Y, _ = run(sup, c[:, None])
    np.testing.assert_array_equal(r.outputs, Y.T)
    pf = pivot_filter(f_init=2.0)
    U = np.column_stack([rng.uniform(0.5, 1, n), (t > 0.2).astype(float), rng.uniform(0, 3, n)])
    r = control.input_output_response(pf, t, U.T, X0=pf.x0)
    Y, _ = run(pf, U)
    np.testing.assert_allclose(r.outputs[0], Y[:, 0], rtol=1e-14)
    assert pf.kernel.feedthrough == ((),) and sup.kernel.feedthrough == ((), ())


def test_switching_chain_is_bumpless_both_ways():
    """supervisor -> pi_s, pivot_filter -> mode_switch -> grasp_sum, f_ns fed back as f_track.

    Synthetic S and c_tilde (no plant): f_ns must be continuous at the start of the
    pivoting (pivot_filter starts from the applied force) and at its end (pi_s
    resumes from it).
    """
    sup, pi, pf, sw, gs = supervisor(t_pivot=1.0), pi_s(f_init=2.0), pivot_filter(), mode_switch(), grasp_sum()
    blocks = [sup, pi, pf, sw, gs]
    X = [b.kernel.x0.copy() for b in blocks]
    n = 2000
    t = np.arange(n) * DT
    S = np.where(t < 1.0, 0.85, 1.0)
    S[t > 2.6] = 0.95
    c = np.where(t < 2.5, 0.3, 1.2)
    f_ns, f_ref, modes = np.zeros(n), np.zeros(n), np.zeros(n)
    y = [np.zeros(b.kernel.noutputs) for b in blocks]
    for i in range(n):
        ti = t[i]
        k = [b.kernel for b in blocks]
        k[0].output(ti, X[0], np.array([c[i]]), k[0].p, y[0])
        mode = y[0][0]
        k[1].output(ti, X[1], np.array([S[i], mode, 0.0]), k[1].p, y[1])
        k[2].output(ti, X[2], np.array([S[i], mode, 0.0]), k[2].p, y[2])
        k[3].output(ti, X[3], np.array([mode, y[1][0], y[2][0], 0.0]), k[3].p, y[3])
        k[4].output(ti, X[4], np.array([y[3][0], y[3][1]]), k[4].p, y[4])
        f_ns[i], f_ref[i], modes[i] = y[3][0], y[4][0], mode
        ins = [np.array([c[i]]), np.array([S[i], mode, f_ns[i]]), np.array([S[i], mode, f_ns[i]])]
        for j in range(3):
            xn = np.zeros_like(X[j])
            k[j].step(ti, X[j], ins[j], k[j].p, xn)
            X[j] = xn
    k_on = int(np.argmax(modes == 1))
    k_off = k_on + int(np.argmax(modes[k_on:] == 0))
    assert t[k_on] == pytest.approx(1.0) and t[k_off] == pytest.approx(2.502)
    d = np.abs(np.diff(f_ns))
    # at the start: one sample of release (plus the 2 ms tracking lag, 0.4 %)
    assert abs(f_ns[k_on] - f_ns[k_on - 1]) < 0.01 * f_ns[k_on - 1]
    assert f_ns[k_on] < f_ns[k_on - 1]
    # at the end: k_p times the change of S at that sample only (here S constant: ~0)
    assert abs(f_ns[k_off] - f_ns[k_off - 1]) < 0.01 * f_ns[k_off - 1]
    assert d[t[1:] < 2.59].max() < 0.05  # (at 2.6 s S steps in avoidance: k_p dS = 0.2 N, legit)
    # released exponentially in between: 1.5 s at S = 1 -> factor e^-3
    assert f_ns[k_off - 1] / f_ns[k_on] == pytest.approx(np.exp(-(t[k_off - 1] - t[k_on]) / 0.5), rel=1e-9)
    assert (f_ref >= 0.03).all()


def test_registry():
    reg = registry()
    assert [s.name for s in reg["pivot_filter"].inputs] == ["S", "mode", "f_track"]
    assert [s.name for s in reg["pivot_filter"].outputs] == ["f_pivot"]
    assert [s.name for s in reg["supervisor"].inputs] == ["c_tilde"]
    assert [s.name for s in reg["supervisor"].outputs] == ["mode", "t_end"]


@pytest.mark.parametrize(
    "factory, kw, word",
    [
        (pivot_filter, dict(tau_p=0.0), "tau_p"),
        (pivot_filter, dict(tau_p=-0.5), "tau_p"),
        (pivot_filter, dict(S_p=1.0), "S_p"),
        (pivot_filter, dict(S_p=0.9), "S_p"),
        (pivot_filter, dict(f_init=-1.0), "f_init"),
        (pivot_filter, dict(t_track=-0.1), "t_track"),
        (pivot_filter, dict(dt=0.0, t_track=0.0), "t_track"),
        (pivot_filter, dict(taup=0.5), "taup"),
        (supervisor, dict(c_end=0.0), "c_end"),
        (supervisor, dict(t_min=-0.1), "t_min"),
        (supervisor, dict(t_pivot=float("inf")), "t_pivot"),
        (supervisor, dict(dt=0.0), "dt"),
    ],
)
def test_bad_parameters(factory, kw, word):
    with pytest.raises(ValueError, match=word):
        factory(**kw)
