"""Discretising a continuous state-space model, without python-control.

:func:`discretize` gives the matrices python-control's ``sample_system`` gives
(``zoh``, ``foh``, ``tustin``: the formulas of ``scipy.signal.cont2discrete``;
``matched``: pole-zero matching with the DC gain kept, as python-control's
``_c2d_matched``, realised in the controllable canonical form of
``scipy.signal.tf2ss``: :func:`controllable_canonical`, which the generic
``lti`` block's num/den uses too). It is here so that building a diagram (the C_d filter
of every shipped experiment) does not import python-control and scipy.signal,
about 1 s of every process start; ``tests/test_discretize.py`` compares it with
python-control on generated systems.
"""

from __future__ import annotations

import numpy as np

from slipsim.blocks.core import ParamError

__all__ = ["controllable_canonical", "discretize", "METHODS"]

METHODS = ("matched", "tustin", "zoh", "foh")


def discretize(A, B, C, D, dt: float, method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Ad, Bd, Cd, Dd) of the continuous model (A, B, C, D) sampled every ``dt`` s.

    Parameters
    ----------
    A, B, C, D : array_like
        Continuous state-space matrices (n x n, n x m, p x n, p x m).
    dt : float
        Sample time (s), > 0.
    method : {'matched', 'tustin', 'zoh', 'foh'}
        ``matched`` needs a SISO model without a pole at s = 0.

    Raises
    ------
    ParamError
        Of ``method`` (``.problem`` without the parameter's name): unknown,
        ``matched`` on a MIMO model or with a pole at s = 0.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    n, m = a.shape[0] if a.size else 0, d.shape[1]
    a, b, c = a.reshape(n, n), b.reshape(n, m), c.reshape(d.shape[0], n)
    if method in ("zoh", "foh", "tustin"):
        from scipy import linalg  # here, not at import: the shipped diagrams' loads only match poles (0.2-0.4 s less)
    if method == "zoh":
        em = np.vstack((np.hstack((a, b)), np.zeros((m, n + m))))
        ms = linalg.expm(dt * em)[:n, :]
        return ms[:, :n], ms[:, n:], c, d
    if method == "foh":
        em = np.block([[linalg.block_diag(np.block([a, b]) * dt, np.eye(m))], [np.zeros((m, n + 2 * m))]])
        ms = linalg.expm(em)
        ms11, ms12, ms13 = ms[:n, :n], ms[:n, n:n + m], ms[:n, n + m:]
        return ms11, ms12 - ms13 + ms11 @ ms13, c, d + c @ ms13
    if method == "tustin":  # the generalised bilinear transform with alpha = 1/2
        ima = np.eye(n) - 0.5 * dt * a
        bd = linalg.solve(ima, dt * b)
        return linalg.solve(ima, np.eye(n) + 0.5 * dt * a), bd, linalg.solve(ima.T, c.T).T, d + 0.5 * (c @ bd)
    if method == "matched":
        return _matched(a, b, c, d, dt)
    raise _method_error(f"must be one of {', '.join(METHODS)}, got {method!r}", " ")


def _method_error(problem: str, sep: str = ": ") -> ParamError:
    return ParamError(f"parameter 'method'{sep}{problem}", param="method", problem=problem)


def _matched(a, b, c, d, dt):
    """Pole-zero matching: s-plane poles and finite zeros mapped by z = exp(s dt),
    gain set so the DC gains agree."""
    if d.shape != (1, 1):
        raise _method_error("'matched' needs a SISO system")
    den = np.poly(a) if a.size else np.ones(1)
    num = np.poly(a - b @ c) + (d[0, 0] - 1.0) * den if a.size else d[0].copy()  # ss -> tf (as scipy's ss2tf)
    if den[-1] == 0.0:
        raise _method_error("'matched' keeps the DC gain, which a pole at s = 0 makes infinite")
    # leading coefficients that are rounding residue of ss -> tf: kept, each would be a
    # zero far out on the real axis, mapped to z = 0 (the output one sample early) or to
    # exp(+huge) (NaN matrices). scipy's normalize trims |c| <= 1e-14 (den monic) for
    # python-control; the residue scales with den's coefficients, hence also 64 eps max|den|
    residue = max(1e-14, 64.0 * np.finfo(float).eps * float(np.max(np.abs(den))))
    lead = 0
    while lead < num.size and abs(num[lead]) <= residue:
        lead += 1
    num = num[lead:]
    zeros, poles = np.roots(num) if num.size else np.zeros(0), np.roots(den)
    zz, zp = np.exp(zeros * dt), np.exp(poles * dt)
    zgain = np.prod(1.0 - zz) / np.prod(1.0 - zp)
    # the DC gain evaluated as python-control does (complex polynomial values: the same bits)
    dc = (np.polyval(num, 0j) / np.polyval(den, 0j)).real if num.size else 0.0
    # np.poly of no roots is the scalar 1.0: keep 1-D coefficient arrays
    numd = (dc / zgain.real) * np.atleast_1d(np.poly(zz).real) if num.size else np.zeros(1)
    dend = np.atleast_1d(np.poly(zp).real)
    return controllable_canonical(numd, dend)


def controllable_canonical(num, den):
    """(A, B, C, D): the controllable canonical realisation of num/den, as scipy's
    ``tf2ss`` builds it after its ``normalize`` (``num`` no longer than ``den``,
    ``den[0] != 0``; no coefficient trimmed here)."""
    num, den = num / den[0], den / den[0]
    k = den.size - 1
    num = np.concatenate((np.zeros(den.size - num.size), num))
    if k == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), num.reshape(1, 1)
    A = np.zeros((k, k))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(k - 1)
    B = np.eye(k, 1)
    C = (num[1:] - num[0] * den[1:]).reshape(1, k)
    return A, B, C, num[:1].reshape(1, 1)
