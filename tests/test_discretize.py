"""blocks.library.discretize against python-control's sample_system (generated models)."""

import control
import numpy as np
import pytest

from slipsim.blocks.library.discretize import METHODS, discretize


def _stable_model(rng, n, m, p):
    """A random stable model with real poles spread over 1e-1 .. 1e3 rad/s (as the paper's filters)."""
    poles = -(10.0 ** rng.uniform(-1, 3, n))
    V = rng.normal(size=(n, n)) + 3 * np.eye(n)
    A = V @ np.diag(poles) @ np.linalg.inv(V)
    return A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), rng.normal(size=(p, m)) * rng.integers(0, 2)


def _reference(A, B, C, D, dt, method):
    sys = control.ss(A, B, C, D)
    if method == "matched":
        sys = control.tf(sys)
    return control.ss(control.sample_system(sys, dt, method=method))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", range(6))
def test_same_frequency_response_as_python_control(method, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    m, p = (1, 1) if method == "matched" or seed % 2 else (int(rng.integers(1, 3)), int(rng.integers(1, 3)))
    A, B, C, D = _stable_model(rng, n, m, p)
    dt = float(10.0 ** rng.uniform(-4, -1))
    ours = control.ss(*discretize(A, B, C, D, dt, method), dt)
    ref = _reference(A, B, C, D, dt, method)
    z = np.exp(1j * np.logspace(-2, np.log10(np.pi / dt * 0.99), 25) * dt)
    g_ours, g_ref = ours(z), ref(z)
    scale = np.max(np.abs(g_ref)) + 1e-300
    assert np.max(np.abs(g_ours - g_ref)) <= 1e-8 * scale
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ours.A)), np.sort_complex(np.linalg.eigvals(ref.A)),
                               rtol=1e-9, atol=1e-12)


def test_paper_cd_filter_matrices_match_python_control():
    """C_d of eq. (36) with the paper's values at 500 Hz, every method: same matrices
    (same realisation) to rounding."""
    k, z, pc = 10.0, 250.0, 7.0
    A, B, C, D = [[-pc]], [[1.0]], [[k * (z - pc)]], [[k]]
    for method in METHODS:
        ref = _reference(A, B, C, D, 0.002, method)
        for ours, theirs in zip(discretize(A, B, C, D, 0.002, method), (ref.A, ref.B, ref.C, ref.D)):
            np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("model", [
    ([[-100.0]], [[1.0]], [[100.0]], [[0.0]]),  # 1/(0.01 s + 1): no finite zero
    ([[-2.0, -1.0], [1.0, 0.0]], [[1.0], [0.0]], [[0.0, 3.0]], [[0.0]]),  # relative degree 2
    (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.5]]),  # a static gain
])
def test_edge_models_match_python_control(method, model):
    A, B, C, D = (np.asarray(m, dtype=float) for m in model)
    ours = control.ss(*discretize(A, B, C, D, 0.01, method), 0.01)
    ref = _reference(A, B, C, D, 0.01, method) if A.size else control.ss([], [], [], D, 0.01)
    z = np.exp(1j * np.logspace(-1, np.log10(0.99 * np.pi / 0.01), 15) * 0.01)
    np.testing.assert_allclose(ours(z), ref(z), rtol=1e-9, atol=1e-12)


def test_matched_keeps_dc_gain():
    A, B, C, D = [[-3.0, 0.0], [1.0, -40.0]], [[1.0], [0.0]], [[2.0, 5.0]], [[0.5]]
    Ad, Bd, Cd, Dd = discretize(A, B, C, D, 0.01, "matched")
    dc_c = (np.array(D) - np.array(C) @ np.linalg.solve(A, B))[0, 0]
    dc_d = (Dd + Cd @ np.linalg.solve(np.eye(2) - Ad, Bd))[0, 0]
    assert dc_d == pytest.approx(dc_c, rel=1e-12)


@pytest.mark.parametrize("args, match", [
    (([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]], 0.01, "matched"), "SISO"),
    (([[0.0]], [[1.0]], [[1.0]], [[0.0]], 0.01, "matched"), "pole at s = 0"),
    (([[-1.0]], [[1.0]], [[1.0]], [[0.0]], 0.01, "euler"), "must be one of"),
])
def test_bad_input_one_line_error(args, match):
    with pytest.raises(ValueError, match=match) as info:
        discretize(*args)
    assert "\n" not in str(info.value)
