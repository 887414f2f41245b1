"""Sensor block: noise statistics, reproducibility by seed, low-pass, sampling."""

import math

import control as ct
import numpy as np
import pytest

from slipsim.blocks.paper.sensor import sensor

N = 20000


def run_kernel(b, u, n):
    """Step the discrete kernel n times with a constant input u; return outputs."""
    k = b.kernel
    x = k.x0.copy()
    y = np.empty(3)
    nxt = np.empty_like(x)
    u = np.asarray(u, dtype=float)
    out = np.empty((n, 3))
    for i in range(n):
        k.output(i * k.dt, x, u, k.p, y)
        out[i] = y
        k.step(i * k.dt, x, u, k.p, nxt)
        x, nxt = nxt, x
    return out


def test_noise_mean_and_std_as_set():
    stds = (0.05, 0.003, 0.2)
    b = sensor(std_f_t=stds[0], std_tau=stds[1], std_f_n=stds[2], seed=11)
    u = np.array([1.0, -0.01, 5.0])
    y = run_kernel(b, u, N)
    e = y - u
    for j, s in enumerate(stds):
        # sample mean ~ N(0, s^2/N): 4 standard errors; sample std: rel. s.e. 1/sqrt(2N)
        assert abs(e[:, j].mean()) < 4 * s / math.sqrt(N)
        assert e[:, j].std() == pytest.approx(s, rel=4 / math.sqrt(2 * N))
    # channels independent
    assert abs(np.corrcoef(e[:, 0], e[:, 2])[0, 1]) < 4 / math.sqrt(N)
    # white: lag-1 autocorrelation ~ 0
    assert abs(np.corrcoef(e[:-1, 0], e[1:, 0])[0, 1]) < 4 / math.sqrt(N)


def test_default_std_is_accuracy_as_three_sigma():
    b = sensor()
    assert b.param_values["std_f_t"] == pytest.approx(0.1 / 3)
    assert b.param_values["std_tau"] == pytest.approx(0.002 / 3)
    e = run_kernel(b, [0.0, 0.0, 0.0], N)
    within = np.mean(np.abs(e[:, 1]) <= 0.002)
    assert within == pytest.approx(0.9973, abs=0.002)


def test_same_seed_same_samples_different_seed_differs():
    a = run_kernel(sensor(seed=5), [0, 0, 0], 500)
    b = run_kernel(sensor(seed=5), [0, 0, 0], 500)
    c = run_kernel(sensor(seed=6), [0, 0, 0], 500)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert abs(np.corrcoef(a[:, 0], c[:, 0])[0, 1]) < 0.2


def test_python_control_path_gives_the_same_samples():
    b = sensor(seed=42)
    T = np.arange(200) * 0.002
    U = np.tile(np.array([[0.3], [0.001], [2.0]]), (1, T.size))
    r = ct.input_output_response(b, T, U, X0=b.x0)
    np.testing.assert_array_equal(r.outputs.T, run_kernel(b, [0.3, 0.001, 2.0], T.size))


def test_noiseless_and_lowpass_step():
    fc, dt = 20.0, 0.002
    b = sensor(std_f_t=0, std_tau=0, std_f_n=0, cutoff_hz=fc)
    k = b.kernel
    x = k.x0.copy()
    y = np.empty(3)
    nxt = np.empty_like(x)
    ys = []
    for i in range(300):
        u = np.array([0.0, 0.0, 0.0]) if i < 10 else np.array([1.0, 0.01, 3.0])
        k.output(i * dt, x, u, k.p, y)
        ys.append(y.copy())
        k.step(i * dt, x, u, k.p, nxt)
        x, nxt = nxt, x
    ys = np.array(ys)
    assert np.all(ys[:10] == 0)
    # first-order discrete response: 1 - (1 - alpha)^(n+1), alpha = 1 - exp(-2 pi fc dt)
    n = np.arange(290)
    expect = 1 - math.exp(-2 * math.pi * fc * dt) ** (n + 1)
    np.testing.assert_allclose(ys[10:, 0], expect, atol=1e-12)
    np.testing.assert_allclose(ys[10:, 2], 3 * expect, atol=1e-12)


def test_continuous_forms():
    b = sensor(dt=0)
    assert b.nstates == 0
    np.testing.assert_array_equal(b.output(0, [], [1, 2, 3]), [1, 2, 3])
    lp = sensor(dt=0, cutoff_hz=10)
    np.testing.assert_allclose(lp.dynamics(0, [0, 0, 0], [1, 1, 1]), [2 * math.pi * 10] * 3)
    assert lp.kernel.feedthrough == ((), (), ())


@pytest.mark.parametrize(
    "bad", [{"std_f_t": -0.1}, {"std_tau": float("nan")}, {"seed": 1.5}, {"seed": -1},
            {"cutoff_hz": -1.0}, {"cutoff_hz": 300.0}]
)
def test_bad_params(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=name):
        sensor(**bad)
