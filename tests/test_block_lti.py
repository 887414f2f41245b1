"""C_d filter (36) and the generic LTI kernel."""

import control
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.library.lti import lti_block
from slipsim.blocks.paper.cd_filter import cd_filter, cd_transfer_function

K, Z, P = 10.0, 250.0, 7.0
T = 0.002  # 500 Hz


def cd_exact(w):
    s = 1j * np.asarray(w, dtype=float)
    return K * (s + Z) / (s + P)


def kernel_matrices(block):
    """A, B, C, D read back from the compiled kernels by unit probes (exact for LTI)."""
    k = block.kernel
    nx, nu, ny = k.x0.size, k.ninputs, k.noutputs
    A, B, C, D = np.zeros((nx, nx)), np.zeros((nx, nu)), np.zeros((ny, nx)), np.zeros((ny, nu))
    out, y = np.zeros(nx), np.zeros(ny)
    for j in range(nx):
        x = np.zeros(nx); x[j] = 1.0
        k.step(0.0, x, np.zeros(nu), k.p, out); A[:, j] = out
        k.output(0.0, x, np.zeros(nu), k.p, y); C[:, j] = y
    for j in range(nu):
        u = np.zeros(nu); u[j] = 1.0
        k.step(0.0, np.zeros(nx), u, k.p, out); B[:, j] = out
        k.output(0.0, np.zeros(nx), u, k.p, y); D[:, j] = y
    return A, B, C, D


def kernel_sine_gain(block, f_hz, n_settle=1500, n_fit=500):
    """Complex gain of the discrete kernel to a sampled sinusoid (lock-in over whole periods)."""
    k = block.kernel
    x, xn, y = k.x0.copy(), np.zeros(k.x0.size), np.zeros(1)
    w = 2 * np.pi * f_hz
    ys, ts = [], []
    for i in range(n_settle + n_fit):
        t = i * k.dt
        u = np.array([np.sin(w * t)])
        k.output(t, x, u, k.p, y)
        k.step(t, x, u, k.p, xn)
        x, xn = xn, x
        if i >= n_settle:
            ys.append(y[0]); ts.append(t)
    ts, ys = np.array(ts), np.array(ys)
    M = np.column_stack([np.sin(w * ts), np.cos(w * ts)])
    a, b = np.linalg.lstsq(M, ys, rcond=None)[0]
    return a + 1j * b  # y = Re(G e^{jwt}) / sin input: a sin + b cos = |G| sin(wt + arg G)


def test_continuous_frequency_response_is_eq36():
    blk = cd_filter(dt=0.0)
    w = np.logspace(-1, 5, 200)
    # python-control form
    np.testing.assert_allclose(blk.lti_continuous(1j * w), cd_exact(w), rtol=1e-12)
    # kernel form, through the SlipBlock (linearize calls the kernels)
    lin = control.linearize(blk, [0.0], [0.0])
    np.testing.assert_allclose(lin(1j * w), cd_exact(w), rtol=1e-12)
    A, B, C, D = kernel_matrices(blk)
    kss = control.ss(A, B, C, D)
    np.testing.assert_allclose(kss(1j * w), cd_exact(w), rtol=1e-12)
    # DC gain k z / p = 357.14 N*s/rad, HF gain k = 10 N*s/rad
    assert control.dcgain(blk.lti_continuous) == pytest.approx(K * Z / P, rel=1e-12)
    assert K * Z / P == pytest.approx(357.142857, rel=1e-8)
    assert abs(lin(1j * 1e8)) == pytest.approx(K, rel=1e-5)
    assert D[0, 0] == K
    assert control.dcgain(cd_transfer_function(K, Z, P)) == pytest.approx(357.142857, rel=1e-8)


def test_continuous_step_response_by_hand():
    # step of 1 rad/s: f_cd(t) = k z/p - k (z - p)/p e^{-p t}; jumps to k at 0+.
    blk = cd_filter(dt=0.0)
    t = np.linspace(0.0, 1.0, 2001)
    r = control.input_output_response(blk, t, np.ones_like(t), X0=[0.0], solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    hand = K * Z / P - K * (Z - P) / P * np.exp(-P * t)
    np.testing.assert_allclose(r.outputs, hand, rtol=1e-6)
    assert r.outputs[0] == pytest.approx(K)


@pytest.mark.parametrize("f_hz", [5.0, 20.0, 50.0])
def test_kernel_sine_response_equals_sampled_model(f_hz):
    blk = cd_filter(dt=T)
    g_kernel = kernel_sine_gain(blk, f_hz)
    g_model = blk.lti(np.exp(1j * 2 * np.pi * f_hz * T))
    assert abs(g_kernel - g_model) / abs(g_model) < 1e-5
    # and it is close to the continuous C_d (matched: |.| within 0.1 %, phase within 1.5 deg)
    g_c = cd_exact(2 * np.pi * f_hz)
    assert abs(abs(g_kernel) / abs(g_c) - 1) < 1e-3
    assert abs(np.degrees(np.angle(g_kernel / g_c))) < 1.5


def _errors(block, f_max=50.0):
    f = np.linspace(0.01, f_max, 3000)
    w = 2 * np.pi * f
    hd = block.lti(np.exp(1j * w * block.kernel.dt))
    hc = cd_exact(w)
    mag = np.abs(np.abs(hd) / np.abs(hc) - 1)
    ph = np.abs(np.degrees(np.angle(hd / hc)))
    cplx = np.abs(hd - hc) / np.abs(hc)
    return f, mag, ph, cplx


def test_500hz_default_matched_within_1pct_below_50hz():
    blk = cd_filter()  # default dt 0.002, method 'matched'
    assert blk.kernel.dt == T and blk.param_values["method"] == "matched"
    f, mag, ph, cplx = _errors(blk)
    assert mag.max() < 1e-3  # measured 0.02 %
    assert ph.max() < 1.5  # measured 1.46 deg lead at 50 Hz (81 us advance)
    assert cplx[f <= 19.0].max() < 0.01  # complex error 1 % reached at ~20 Hz
    # pole and zero exactly the continuous ones mapped by e^{sT}
    assert control.poles(blk.lti)[0].real == pytest.approx(np.exp(-P * T), rel=1e-12)
    assert control.zeros(blk.lti)[0].real == pytest.approx(np.exp(-Z * T), rel=1e-9)
    assert control.dcgain(blk.lti) == pytest.approx(K * Z / P, rel=1e-12)


def test_500hz_tustin():
    blk = cd_filter(method="tustin")
    f, mag, ph, cplx = _errors(blk)
    assert mag.max() < 0.013  # frequency warping: 1.27 % at 50 Hz
    assert mag[f <= 38.0].max() < 0.01
    assert cplx[f <= 31.0].max() < 0.01
    assert ph.max() < 0.95
    assert control.dcgain(blk.lti) == pytest.approx(K * Z / P, rel=1e-12)
    # Tustin maps s = inf to z = -1: the Nyquist gain is exactly the HF gain k_cd
    assert abs(blk.lti(-1.0)) == pytest.approx(K, rel=1e-9)


def test_500hz_zoh_exact_at_samples_for_held_input():
    blk = cd_filter(method="zoh")
    n = 200
    r = control.input_output_response(blk, np.arange(n) * T, np.ones(n), X0=[0.0])
    t = np.arange(n) * T
    hand = K * Z / P - K * (Z - P) / P * np.exp(-P * t)
    np.testing.assert_allclose(r.outputs, hand, rtol=1e-10)
    # but its frequency response lags: why it is not the default
    f, mag, ph, cplx = _errors(blk)
    assert mag.max() > 0.1 and ph.max() > 5.0


def test_slipblock_equals_kernel_loop():
    blk = cd_filter()
    rng = np.random.default_rng(3)
    n = 300
    u = rng.normal(size=n)
    r = control.input_output_response(blk, np.arange(n) * T, u, X0=blk.x0)
    k = blk.kernel
    x, xn, y = k.x0.copy(), np.zeros(1), np.zeros(1)
    out = []
    for i in range(n):
        k.output(i * T, x, u[i:i + 1], k.p, y)
        k.step(i * T, x, u[i:i + 1], k.p, xn)
        out.append(y[0]); x, xn = xn, x
    np.testing.assert_allclose(r.outputs, out, rtol=1e-13, atol=1e-12)


def test_contract_and_registry():
    bt = registry()["cd_filter"]
    assert [s.name for s in bt.inputs] == ["omega_hat"]
    assert [s.name for s in bt.outputs] == ["f_cd"]
    assert bt.feedthrough == ("f_cd",)
    assert bt.default_dt == T
    blk = cd_filter(name="cd")
    assert blk.kernel.feedthrough == ((0,),)
    assert blk.input_labels == ["omega_hat"] and blk.output_labels == ["f_cd"]
    assert blk.name == "cd"


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(k_cd=0.0), "k_cd"),
        (dict(k_cd=-1.0), "k_cd"),
        (dict(p_cd=0.0), "p_cd"),
        (dict(z_cd=5.0), "z_cd"),  # z_cd < p_cd
        (dict(z_cd=7.0), "z_cd"),  # z_cd == p_cd
        (dict(method="bilinear-ish"), "method"),
        (dict(method=3), "method"),
        (dict(k_cd=float("nan")), "k_cd"),
        (dict(kcd=10.0), "kcd"),
        (dict(dt=-0.002), "dt"),
    ],
)
def test_bad_parameters(kw, word):
    with pytest.raises(ValueError, match=word):
        cd_filter(**kw)


def test_generic_lti_block():
    # second-order low-pass, both forms, feedthrough from D
    sys = control.tf([100.0], [1.0, 14.0, 100.0])
    c = lti_block(sys, dt=0.0, inputs=["u"], outputs=["y"])
    assert c.kernel.feedthrough == ((),)
    w = np.logspace(-1, 3, 50)
    np.testing.assert_allclose(control.linearize(c, np.zeros(2), [0.0])(1j * w), sys(1j * w), rtol=1e-10)
    d = lti_block(sys, dt=0.01, method="zoh")
    assert control.dcgain(d.lti) == pytest.approx(1.0, rel=1e-12)
    A, B, C, D = kernel_matrices(d)
    np.testing.assert_allclose(control.ss(A, B, C, D, 0.01)(np.exp(1j * w * 0.01)), d.lti(np.exp(1j * w * 0.01)), rtol=1e-10)
    with pytest.raises(ValueError, match="method"):
        lti_block(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))), dt=0.01, method="matched")
    with pytest.raises(ValueError, match="sys"):
        lti_block(control.tf([1], [1, 1], 0.1))


def test_cd_mode_input_resets_while_out_of_the_loop():
    """Issue #10 part 3: with mode_input the C_d filter is at rest while mode != 0 and,
    when mode returns to 0, answers as a fresh filter (no state built while out)."""
    import numpy as np

    from slipsim.blocks.paper.cd_filter import cd_filter

    plain, reset = cd_filter(), cd_filter(mode_input=True)
    assert reset.input_labels == ["omega_hat", "mode"] and plain.input_labels == ["omega_hat"]
    rng = np.random.default_rng(5)
    w = rng.normal(0.0, 0.3, 600)
    mode = np.r_[np.zeros(200), np.ones(200), np.zeros(200)]

    def run(b, us):
        k = b.kernel
        x, nxt, y, out = k.x0.copy(), np.empty(1), np.empty(1), []
        for u in us:
            k.output(0.0, x, u, k.p, y)
            out.append(y[0])
            k.step(0.0, x, u, k.p, nxt)
            x[:] = nxt
        return np.array(out)

    got = run(reset, [np.array([a, m]) for a, m in zip(w, mode)])
    assert np.all(got[200:400] == 0.0)
    np.testing.assert_allclose(got[:200], run(plain, [np.array([a]) for a in w[:200]]), rtol=1e-14)
    np.testing.assert_allclose(got[400:], run(plain, [np.array([a]) for a in w[400:]]), rtol=1e-14, atol=1e-15)

