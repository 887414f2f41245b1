"""Pieces that became functions of their own when long functions were split (issue #18).

Each is checked against something we did not write or against a hand calculation,
over seeded generated cases: the kink/jump classification of the finite-difference
Jacobian (|.|, sign, smooth functions with the non-smooth point anywhere within a
step), the batched loop response (python-control's own evaluation of each loop),
and the bristle decay of the distributed contact (the closed-form solution of
ż = v − a z and its derivatives).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from slipsim.analysis.linear.linearize import _slopes
from slipsim.analysis.linear.robustness import _batched_grid_response
from slipsim.blocks.paper.distributed_contact import _bristle_decay


@pytest.mark.parametrize("seed", range(20))
def test_slopes_tell_kinks_jumps_and_smooth_apart(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0.5, 5.0, 2) * rng.choice([-1, 1], 2)
    x0 = rng.uniform(-2, 2)
    h = 1e-6 * abs(x0) + 1e-7
    off = rng.uniform(-0.09, 0.09) * h  # the non-smooth point inside the finest step (a hold: |w| ~ 1e-12)
    c = x0 + off

    def ev(v):
        x = v[0]
        return np.array([a * abs(x - c), b * (1.0 if x > c else -1.0), x * x, math.sin(x)])

    s = _slopes(ev, np.array([x0]), 0, h)
    assert list(s.kinked) == [True, False, False, False]
    assert list(s.jumped) == [False, True, False, False]
    assert s.left[0] == pytest.approx(-a, rel=1e-6) and s.right[0] == pytest.approx(a, rel=1e-6)
    for rule, slope in (("regularized", 0.0), ("plus", a), ("minus", -a)):
        col = s.column(rule)
        assert col[0] == pytest.approx(slope, abs=1e-6 * abs(a))
        assert col[1] == pytest.approx(0.0, abs=1e-9)  # a jump contributes slope 0
        assert col[2] == pytest.approx(2 * x0, rel=1e-5, abs=1e-6) and col[3] == pytest.approx(math.cos(x0), rel=1e-5, abs=1e-6)
    assert [(i, k) for i, k, _ in s.events("plus")] == [(0, "kink"), (1, "jump")]


def _random_loop(rng, n):
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.2, 0.95) / max(abs(np.linalg.eigvals(A)))  # stable, spectral radius < 1
    return A, rng.normal(size=(n, 1)), rng.normal(size=(1, n)), rng.normal(size=(1, 1)) * rng.choice([0.0, 1.0])


@pytest.mark.parametrize("seed", range(6))
def test_batched_grid_response_is_python_controls(seed):
    rng = np.random.default_rng(50 + seed)
    n, m, T = int(rng.integers(1, 6)), int(rng.integers(1, 5)), float(rng.choice([0.002, 0.02]))
    loops = [_random_loop(rng, n) for _ in range(m)]
    A, B, C, D = (np.stack([lp[k] for lp in loops]) for k in range(4))
    w = np.logspace(-2, math.log10(0.99 * math.pi / T), int(rng.integers(5, 150)))
    L = _batched_grid_response(A, B, C, D, T, w)
    assert L.shape == (m, w.size + 1)
    for k, (a, b, c, d) in enumerate(loops):
        sys = control.ss(a, b, c, d, T)
        ref = np.array([complex(sys(z)) for z in np.exp(1j * w * T)])
        np.testing.assert_allclose(L[k, :-1], ref, rtol=1e-9, atol=1e-12)
        assert L[k, -1] == pytest.approx(complex(sys(-1.0)), rel=1e-9, abs=1e-12)  # Nyquist: z = -1 exactly
        assert L[k, -1].imag == 0.0


@pytest.mark.parametrize("seed", range(10))
def test_bristle_decay_is_the_exact_solution(seed):
    rng = np.random.default_rng(90 + seed)
    zmax = 10 ** rng.uniform(-6, -3)
    h = float(rng.choice([1e-4, 1e-3]))
    for s in np.concatenate([[0.0], 10 ** rng.uniform(-12, 2, 25)]):
        e, phi, de, dphi, inv_s = _bristle_decay(s, h, zmax, 1.0 / zmax)
        a = s / zmax
        ah = a * h
        if ah >= 1e-8:  # the closed form (the kernel's switch to the series is at a h = 1e-8)
            assert e == pytest.approx(math.exp(-ah), rel=1e-12, abs=1e-300)
            # phi = (1 - e)/a loses digits to cancellation as a h -> 0: about eps/(a h)
            assert phi == pytest.approx(-math.expm1(-ah) / a, rel=1e-12 + 4e-16 / ah)
            assert de == pytest.approx(-h * math.exp(-ah), rel=1e-9, abs=1e-300)
            if ah > 1e-3:  # dphi cancels twice (eps/(a h)^2): checked where it is resolved
                da = 1e-6 * a
                num = (-math.expm1(-(a + da) * h) / (a + da) + math.expm1(-(a - da) * h) / (a - da)) / (2 * da)
                assert dphi == pytest.approx(num, rel=1e-4, abs=1e-14 * h * h)
        else:  # series: e = 1 - a h, phi = h (1 - a h / 2), their a-derivatives
            assert e == pytest.approx(1.0 - ah, abs=1e-15) and phi == pytest.approx(h, rel=1e-6)
            assert de == -h and dphi == -0.5 * h * h
        assert 0.0 <= e <= 1.0 and 0.0 < phi <= h
        assert inv_s == (1.0 / s if s > 0 else 0.0)
