"""The adaptive integrators of the continuous part, over one base step (DESIGN §6).

* :func:`integrate_explicit`: an embedded FSAL Runge-Kutta pair given by its
  Butcher tableau (:data:`TABLEAUS`: Bogacki-Shampine 3(2), Dormand-Prince
  5(4)), error control ``atol + rtol |x|`` per component, max norm;
* :func:`integrate_ros`: the L-stable linearly implicit Rosenbrock 2(3) of
  Shampine & Reichelt (MATLAB's ode23s) with Jacobian reuse, for the stiff
  phases of the plant (sliding at low grasp force, where the bristle rate
  σ0|ω|/g reaches 1e5-1e7 1/s, and the stick mode near -(σ1 + σ_z)/J).

Both land exactly on the end of the base step and return 0, 3 (step size
underflow / non-finite derivative) or 4 (more than ``max_sub`` substeps).
``W.stats[0]`` += accepted substeps, ``[1]`` += rejected, ``[2]`` += right-hand
side evaluations, ``[3]`` += Rosenbrock substeps. ``W.hsug`` keeps each
method's step suggestion between base steps; ``W.fsal`` says whether the last
derivative of the previous base step is still f(t0, x0) (FSAL reuse).
"""

from __future__ import annotations

import math

import numpy as np

from slipsim.diagrams._calls import inlined as _inlined, internal as _internal

from slipsim.diagrams._views import row
from slipsim.diagrams.evaluate import rhs

__all__ = ["TABLEAUS", "integrate_explicit", "integrate_ros"]


# ---------------------------------------------------------------------------
# Butcher tableaus of the embedded FSAL methods: (A, b, b_hat, c, lower order)
# ---------------------------------------------------------------------------


def _bs23():
    A = np.zeros((4, 4))
    A[1, 0] = 1 / 2
    A[2, 1] = 3 / 4
    A[3, :3] = [2 / 9, 1 / 3, 4 / 9]
    b = np.array([2 / 9, 1 / 3, 4 / 9, 0.0])
    bh = np.array([7 / 24, 1 / 4, 1 / 3, 1 / 8])
    c = np.array([0.0, 1 / 2, 3 / 4, 1.0])
    return A, b, bh, c, 2


def _dopri5():
    A = np.zeros((7, 7))
    A[1, 0] = 1 / 5
    A[2, :2] = [3 / 40, 9 / 40]
    A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
    A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    A[6, :6] = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
    b = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
    bh = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
    c = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1.0])
    return A, b, bh, c, 4


TABLEAUS = {"bs23": _bs23(), "dopri5": _dopri5()}


@_inlined
def _next_step(tau, hs, t1, span):
    """(step, is it the last) from tau with suggestion hs, landing exactly on t1."""
    if tau + hs >= t1 - 1e-9 * span:
        return t1 - tau, True
    return hs, False


# ---------------------------------------------------------------------------
# explicit embedded Runge-Kutta
# ---------------------------------------------------------------------------


@_internal
def _explicit_stages(tau, h, last, t1, xc, L, V, W, S):
    """Stages 1.. of one substep from (tau, xc); returns the scaled error (max norm)."""
    A, bw, bh, c, K, xs, xn = S.A, S.bw, S.bh, S.c, W.K, W.xs, W.xn
    s, n = bw.size, xc.size
    for i in range(1, s):
        for m in range(n):
            acc = 0.0
            for j in range(i):
                acc += A[i, j] * K[j, m]
            xs[m] = xc[m] + h * acc
        ti = tau + c[i] * h
        if last and c[i] == 1.0:
            ti = t1  # exactly: the FSAL stage may be reused at the next base step
        rhs(ti, xs, row(K, i), L, V)
    W.stats[2] += s - 1
    for m in range(n):  # FSAL: the last stage's argument is the new state
        xn[m] = xs[m]
    err = 0.0
    for m in range(n):
        e = 0.0
        for i in range(s):
            e += (bw[i] - bh[i]) * K[i, m]
        r = abs(h * e) / (S.atol + S.rtol * max(abs(xc[m]), abs(xn[m])))
        if not (r <= err):  # also catches NaN
            err = r
    return err


@_internal
def integrate_explicit(t0, t1, xc, L, V, W, S, max_sub):
    """Adaptive embedded FSAL Runge-Kutta (tableau in ``S``) from t0 to t1."""
    K = W.K
    s, n = S.bw.size, xc.size
    if W.fsal[0] == 0:
        rhs(t0, xc, row(K, 0), L, V)
        W.stats[2] += 1
    W.fsal[0] = 0
    tau = t0
    span = t1 - t0
    hs = W.hsug[0]
    if hs <= 0.0 or hs > span:
        hs = span
    hmin = 1e-12 * span
    expo = 1.0 / (S.order_low + 1.0)
    nsub = 0
    while True:
        h, last = _next_step(tau, hs, t1, span)
        err = _explicit_stages(tau, h, last, t1, xc, L, V, W, S)
        nsub += 1
        if err <= 1.0:
            W.stats[0] += 1
            for m in range(n):
                xc[m] = W.xn[m]
                K[0, m] = K[s - 1, m]
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-expo)))
            if last:
                # keep the suggestion of the unclipped step for the next interval
                W.hsug[0] = hs * fac if h >= hs * 0.999 else hs
                W.fsal[0] = 1  # K[0] = f(t1, x(t1)) with this step's held inputs
                return 0
            tau += h
            hs = h * fac
        else:
            W.stats[1] += 1
            hs = h * 0.1 if (err != err or err > 1e300) else h * max(0.1, 0.9 * err ** (-expo))
            if hs < hmin:
                W.hsug[0] = hs
                return 3
        if nsub > max_sub:
            return 4


# ---------------------------------------------------------------------------
# Rosenbrock 2(3)
# ---------------------------------------------------------------------------


@_internal
def _lu(a, piv):
    """In-place LU with partial pivoting of a small dense matrix; False if singular."""
    n = a.shape[0]
    for j in range(n):
        p = j
        m = abs(a[j, j])
        for i in range(j + 1, n):
            if abs(a[i, j]) > m:
                m = abs(a[i, j])
                p = i
        piv[j] = p
        if m == 0.0 or m != m:
            return False
        if p != j:
            for q in range(n):
                tmp = a[j, q]
                a[j, q] = a[p, q]
                a[p, q] = tmp
        for i in range(j + 1, n):
            a[i, j] /= a[j, j]
            f = a[i, j]
            for q in range(j + 1, n):
                a[i, q] -= f * a[j, q]
    return True


@_internal
def _lu_solve(a, piv, b):
    """Solve in place with the factors of _lu."""
    n = a.shape[0]
    for j in range(n):
        p = piv[j]
        if p != j:
            tmp = b[j]
            b[j] = b[p]
            b[p] = tmp
    for i in range(n):
        acc = b[i]
        for q in range(i):
            acc -= a[i, q] * b[q]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for q in range(i + 1, n):
            acc -= a[i, q] * b[q]
        b[i] = acc / a[i, i]


@_internal
def _jacobian(tau, span, xc, L, V, W, S):
    """W.RJ = df/dx and RV[6] = df/dt at (tau, xc), by forward differences.

    The time derivative takes forward and backward differences; where they
    disagree an input jumps at tau (a step source), and the smaller one (the
    smooth side) is used. Needs RV[0] = f(tau, xc).
    """
    n = xc.size
    RJ, F0, T, yt, Fp = W.RJ, row(W.RV, 0), row(W.RV, 6), row(W.RV, 7), row(W.RV, 8)
    for j in range(n):
        dj = 1.5e-8 * max(abs(xc[j]), S.atol / S.rtol)  # sqrt(eps) x the state's scale
        for m in range(n):
            yt[m] = xc[m]
        yt[j] += dj
        rhs(tau, yt, Fp, L, V)
        for m in range(n):
            RJ[m, j] = (Fp[m] - F0[m]) / dj
    dtt = 1.5e-8 * max(abs(tau), span)
    rhs(tau + dtt, xc, Fp, L, V)
    rhs(tau - dtt, xc, yt, L, V)
    for m in range(n):
        tf = (Fp[m] - F0[m]) / dtt
        tb = (F0[m] - yt[m]) / dtt
        if abs(tf - tb) <= 0.1 * (abs(tf) + abs(tb)) + 1e-300:
            T[m] = 0.5 * (tf + tb)
        else:
            T[m] = tf if abs(tf) < abs(tb) else tb
    W.stats[2] += n + 2


@_internal
def _ros_substep(tau, h, t_end, xc, L, V, W, S):
    """One Rosenbrock 2(3) substep of length h: the new state in RV[7] and
    f(t_end, new state) in RV[2]; returns the scaled error (2 if W is singular)."""
    n = xc.size
    d = 1.0 / (2.0 + math.sqrt(2.0))
    e32 = 6.0 + math.sqrt(2.0)
    RJ, RL, piv, RV = W.RJ, W.RL, W.piv, W.RV
    F0, F1, F2, k1, k2, k3, T, yt = row(RV, 0), row(RV, 1), row(RV, 2), row(RV, 3), row(RV, 4), row(RV, 5), row(RV, 6), row(RV, 7)
    for m in range(n):
        for q in range(n):
            RL[m, q] = -h * d * RJ[m, q]
        RL[m, m] += 1.0
    if not _lu(RL, piv):
        return 2.0
    for m in range(n):
        k1[m] = F0[m] + h * d * T[m]
    _lu_solve(RL, piv, k1)
    for m in range(n):
        yt[m] = xc[m] + 0.5 * h * k1[m]
    rhs(tau + 0.5 * h, yt, F1, L, V)
    for m in range(n):
        k2[m] = F1[m] - k1[m]
    _lu_solve(RL, piv, k2)
    for m in range(n):
        k2[m] += k1[m]
        yt[m] = xc[m] + h * k2[m]
    rhs(t_end, yt, F2, L, V)
    for m in range(n):
        k3[m] = F2[m] - e32 * (k2[m] - F1[m]) - 2.0 * (k1[m] - F0[m]) + h * d * T[m]
    _lu_solve(RL, piv, k3)
    W.stats[2] += 2
    err = 0.0
    for m in range(n):
        e = abs(h / 6.0 * (k1[m] - 2.0 * k2[m] + k3[m]))
        r = e / (S.atol + S.rtol * max(abs(xc[m]), abs(yt[m])))
        if not (r <= err):
            err = r
    return err


@_internal
def integrate_ros(t0, t1, xc, L, V, W, S, max_sub):
    """Linearly implicit Rosenbrock 2(3) of Shampine & Reichelt (MATLAB ode23s).

    Jacobian and time derivative by forward differences (the continuous state
    is small); error estimate h/6 (k1 - 2 k2 + k3), max norm on atol + rtol |x|.
    Jacobian reuse (a W-method): the Jacobian is kept for up to jac[2] base
    steps (W.jac = [valid, age, max_age]) and refreshed at once when a step with
    an old Jacobian is rejected, so the error control always judges a step made
    with a fresh one before shrinking the step. jac[2] = 0 gives a new Jacobian
    at every substep (classical ode23s). fsal[1] = 1: F0 from the previous base
    step is still f(t0, x0).
    """
    n = xc.size
    jac, F0, F2, yt = W.jac, row(W.RV, 0), row(W.RV, 2), row(W.RV, 7)
    span = t1 - t0
    hs = W.hsug[1]
    if hs <= 0.0 or hs > span:
        hs = span
    hmin = 1e-13 * span
    tau = t0
    if W.fsal[1] == 0:
        rhs(tau, xc, F0, L, V)
        W.stats[2] += 1
    W.fsal[1] = 0
    nsub = 0
    since = 0  # substeps since the Jacobian was refreshed (many: refresh it)
    while True:
        h, last = _next_step(tau, hs, t1, span)
        fresh = jac[0] == 0 or jac[2] == 0 or jac[1] >= jac[2] or since > 8
        if fresh:
            jac[0] = 1
            jac[1] = 0
            since = 0
            _jacobian(tau, span, xc, L, V, W, S)
        since += 1
        err = _ros_substep(tau, h, t1 if last else tau + h, xc, L, V, W, S)
        nsub += 1
        if err <= 1.0:
            W.stats[0] += 1
            W.stats[3] += 1
            for m in range(n):
                xc[m] = yt[m]
                F0[m] = F2[m]
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.8 * err ** (-1.0 / 3.0)))
            if last:
                W.hsug[1] = hs * fac if h >= hs * 0.999 else hs
                W.fsal[1] = 1  # F0 = f(t1, x(t1)) with this step's held inputs
                jac[1] += 1
                return 0
            tau += h
            hs = h * fac
        else:
            W.stats[1] += 1
            if not fresh:
                jac[0] = 0  # retry the same step with a fresh Jacobian
                hs = h
            elif err != err or err > 1e300:
                hs = h * 0.1
            else:
                hs = h * max(0.1, 0.8 * err ** (-1.0 / 3.0))
            if hs < hmin:
                W.hsug[1] = hs
                return 3
        if nsub > max_sub:
            return 4
