"""The generic ``lti`` block realises num/den in numpy, as python-control does (bit for bit).

python-control (without slycot) realises a SISO transfer function through
scipy's ``tf2ss``: the controller canonical form of the normalised polynomials.
``blocks.library.lti.tf_matrices`` builds the same form without importing
either; generated transfer functions (orders 0..6, proper and strictly proper,
scales over 12 decades, exact and tiny leading coefficients, negative leading
denominators, zero numerators) must give python-control's matrices bit for bit.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from slipsim.blocks.library.lti import LTI, lti, pack_matrices, sample_matrices, tf_matrices


def random_tf(rng: np.random.Generator) -> tuple[list[float], list[float]]:
    """A proper or strictly proper num/den of order 0..6, with the awkward cases mixed in."""
    order = int(rng.integers(0, 7))
    strict = order > 0 and rng.random() < 0.5
    m = int(rng.integers(0, order if strict else order + 1))  # numerator degree
    scale = 10.0 ** rng.uniform(-6, 6)

    def poly(n: int) -> np.ndarray:
        c = rng.normal(size=n + 1) * 10.0 ** rng.uniform(-3, 3, n + 1) * scale
        c[rng.random(n + 1) < 0.2] = 0.0  # exact zeros inside
        c[0] = c[0] or scale * rng.choice([-1.0, 1.0])  # the leading one is not zero
        return c

    den, num = poly(order), poly(m)
    kind = rng.random()
    if kind < 0.1:
        num = np.zeros(int(rng.integers(1, order + 2)))  # a zero numerator
    elif kind < 0.2 and order > m:  # a leading term within python-control's 1e-14 trim, or just outside it
        num = np.r_[den[0] * rng.choice([1e-16, 5e-15, 1e-14, 3e-14]) * rng.choice([-1, 1]), num]
    if rng.random() < 0.15:
        num = np.r_[np.zeros(int(rng.integers(1, 3))), num]  # exact leading zeros (trimmed first)
    if rng.random() < 0.1:
        den = np.r_[0.0, den]
    return [float(x) for x in num], [float(x) for x in den]


def _reference(num, den):
    """python-control's realisation, as the lti block made it before (control.ss(control.tf(...)))."""
    import control

    n, d = np.trim_zeros(np.asarray(num), "f"), np.trim_zeros(np.asarray(den), "f")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy's BadCoefficients on trimmed numerators
        ss = control.tf2ss(control.tf(n if n.size else [0.0], d), method="scipy")
    return ss.A, ss.B, ss.C, ss.D


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype == np.float64 and a.tobytes() == b.tobytes()


def _check(num, den) -> None:
    want = _reference(num, den)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = tf_matrices(num, den)
    for name, g, w in zip("ABCD", got, want):
        assert _same_bits(g, w), f"{name} of {num}/{den}: {g!r} != {w!r}"


def test_generated_transfer_functions_fast():
    rng = np.random.default_rng(18)
    for _ in range(300):
        _check(*random_tf(rng))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_generated_transfer_functions(seed):
    rng = np.random.default_rng(1000 + seed)
    for _ in range(5000):
        _check(*random_tf(rng))


@pytest.mark.parametrize("num, den", [
    ([3.0], [2.0]),  # static
    ([0.0], [1.0, 2.0]), ([0.0], [-1.0, 2.0]),  # zero numerators (signed zeros in C)
    ([1.0, 3.0, 3.0], [1.0, 2.0, 1.0]),  # scipy's docstring example
    ([1e-15, 1.0], [1.0, 1.0, 1.0]), ([2e-14, 1.0], [1.0, 1.0, 1.0]),  # the trim's edge
    ([0.0, 0.0, 1.0], [0.0, -2.0, 1.0, 4.0]),
])
def test_hand_cases(num, den):
    _check(num, den)


def test_the_block_packs_python_control_s_matrices():
    """The whole factory: p of the block == p from python-control's realisation, sampled the same way."""
    rng = np.random.default_rng(7)
    for i in range(60):
        num, den = random_tf(rng)
        dt, method = (0.0, "zoh") if i % 4 == 0 else (float(rng.choice([1e-3, 2e-3, 0.01])), str(rng.choice(["zoh", "foh", "tustin"])))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            blk = lti(num=num, den=den, dt=dt, method=method)
        A, B, C, D = sample_matrices(*_reference(num, den), dt, method)
        nx, nu, ny = np.shape(A)[0], 1, 1
        assert _same_bits(blk.kernel.p, LTI.pack(ss=pack_matrices(A, B, C, D, nx, nu, ny))), (num, den, dt, method)


def test_a_dropped_tiny_leading_coefficient_warns():
    with pytest.warns(UserWarning, match="numerator"):
        tf_matrices([1e-16, 1.0], [1.0, 1.0, 1.0])
