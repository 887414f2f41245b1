# The compiled run loop of the multi-rate simulator (DESIGN §6).
#
# This file is not imported as a module. diagrams.engine writes a small module to
# the slipsim cache directory: a header that imports the block kernels of one
# diagram's block types and defines the dispatchers ``call_output(fid, ...)`` and
# ``call_step(fid, ...)`` (if-chains over kernel ids), followed by this text. The
# header holds only identifiers and numbers that engine.py produces from the
# kernels' own module and function names, never text from a diagram file. numba
# caches the compiled result next to the generated file, so a set of block
# types compiles once, whatever the diagram.
#
# Layout: every block b has a row of B (int64):
#   B[b] = [x_off, nx, u_off, nu, y_off, ny, p_off, np, out_fid, step_fid, ticks]
# into the flat arrays X (states), U (inputs), Y (outputs), P (parameters).
# ticks = sample time in base steps (0 = continuous). usrc[i] is the index in Y of
# the output driving input slot i. ``order`` is the static output order
# (topological sort of the direct-feedthrough graph).

import math

XO = 0
NX = 1
UO = 2
NU = 3
YO = 4
NY = 5
PO = 6
NP = 7
OF = 8
SF = 9
TK = 10


@njit(cache=True)
def _gather(b, B, U, Y, usrc):
    for i in range(B[b, UO], B[b, UO] + B[b, NU]):
        U[i] = Y[usrc[i]]


@njit(cache=True)
def _call_out(b, t, B, X, U, P, Y):
    # borrowed views (diagrams/_views.py): slices would cost two atomic
    # reference-count updates each, most of the run time
    xo = B[b, XO]
    uo = B[b, UO]
    yo = B[b, YO]
    po = B[b, PO]
    call_output(B[b, OF], t, view(X, xo, B[b, NX]), view(U, uo, B[b, NU]), view(P, po, B[b, NP]),
                view(Y, yo, B[b, NY]))


@njit(cache=True)
def _call_step(b, t, B, X, U, P, OUT):
    xo = B[b, XO]
    uo = B[b, UO]
    po = B[b, PO]
    call_step(B[b, SF], t, view(X, xo, B[b, NX]), view(U, uo, B[b, NU]), view(P, po, B[b, NP]),
              view(OUT, xo, B[b, NX]))


@njit(cache=True)
def outputs(t, k, cont_only, order, B, X, U, P, Y, usrc):
    """Block outputs in static order: continuous blocks always, discrete at hits."""
    for j in range(order.size):
        b = order[j]
        tk = B[b, TK]
        if cont_only:
            if tk != 0:
                continue
        elif tk != 0 and k % tk != 0:
            continue
        _gather(b, B, U, Y, usrc)
        _call_out(b, t, B, X, U, P, Y)


@njit(cache=True)
def rhs(t, xc, dxc, cidx, cblocks, order, B, X, U, P, Y, DX, usrc):
    """dx/dt of the continuous states, discrete outputs held (ZOH)."""
    for i in range(cidx.size):
        X[cidx[i]] = xc[i]
    outputs(t, 0, True, order, B, X, U, P, Y, usrc)
    for j in range(cblocks.size):
        b = cblocks[j]
        _gather(b, B, U, Y, usrc)
        _call_step(b, t, B, X, U, P, DX)
    for i in range(cidx.size):
        dxc[i] = DX[cidx[i]]


@njit(cache=True)
def integrate(t0, t1, xc, hsug, cidx, cblocks, order, B, X, U, P, Y, DX, usrc,
              A, bw, bh, c, order_low, rtol, atol, max_sub, K, xs, xn, stats, fsal):
    """Adaptive embedded FSAL Runge-Kutta from t0 to t1 (lands exactly on t1).

    Returns 0, or 3 (step size underflow / non-finite derivative) or 4 (more than
    max_sub substeps). stats[0] += accepted substeps, stats[1] += rejected,
    stats[2] += right-hand-side evaluations.
    """
    s = bw.size
    n = xc.size
    if fsal[0] == 0:
        rhs(t0, xc, row(K, 0), cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
        stats[2] += 1
    fsal[0] = 0
    tau = t0
    span = t1 - t0
    hs = hsug[0]
    if hs <= 0.0 or hs > span:
        hs = span
    hmin = 1e-12 * span
    expo = 1.0 / (order_low + 1.0)
    nsub = 0
    while True:
        last = False
        h = hs
        if tau + h >= t1 - 1e-9 * span:
            h = t1 - tau
            last = True
        for i in range(1, s):
            for m in range(n):
                acc = 0.0
                for j in range(i):
                    acc += A[i, j] * K[j, m]
                xs[m] = xc[m] + h * acc
            ti = tau + c[i] * h
            if last and c[i] == 1.0:
                ti = t1  # exactly: the FSAL stage may be reused at the next base step
            rhs(ti, xs, row(K, i), cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
        stats[2] += s - 1
        # FSAL: the last stage's argument is the new state
        for m in range(n):
            xn[m] = xs[m]
        err = 0.0
        for m in range(n):
            e = 0.0
            for i in range(s):
                e += (bw[i] - bh[i]) * K[i, m]
            e = abs(h * e)
            sc = atol + rtol * max(abs(xc[m]), abs(xn[m]))
            r = e / sc
            if not (r <= err):  # also catches NaN
                err = r
        nsub += 1
        if err <= 1.0:
            stats[0] += 1
            for m in range(n):
                xc[m] = xn[m]
            for m in range(n):
                K[0, m] = K[s - 1, m]
            if err == 0.0:
                fac = 5.0
            else:
                fac = min(5.0, max(0.2, 0.9 * err ** (-expo)))
            if last:
                # keep the suggestion of the unclipped step for the next interval
                if h >= hs * 0.999:
                    hsug[0] = hs * fac
                else:
                    hsug[0] = hs
                fsal[0] = 1  # K[0] = f(t1, x(t1)) with this step's held inputs
                return 0
            tau += h
            hs = h * fac
        else:
            stats[1] += 1
            if err != err or err > 1e300:
                hs = h * 0.1
            else:
                hs = h * max(0.1, 0.9 * err ** (-expo))
            if hs < hmin:
                hsug[0] = hs
                return 3
        if nsub > max_sub:
            return 4


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def integrate_ros(t0, t1, xc, hsug, cidx, cblocks, order, B, X, U, P, Y, DX, usrc,
                  rtol, atol, max_sub, RJ, RL, piv, RV, stats, fsal, jac):
    """Linearly implicit Rosenbrock 2(3) of Shampine & Reichelt (MATLAB ode23s).

    L-stable, for the stiff phases of the plant (sliding at low grasp force,
    where the bristle rate sigma0 |omega| / g reaches 1e5-1e7 1/s, and the
    stick mode near -(sigma1 + sigma_z)/J). Jacobian and time derivative by
    forward differences (the continuous state is small); error estimate
    h/6 (k1 - 2 k2 + k3), max norm on atol + rtol |x|.

    Jacobian reuse (a W-method): the Jacobian is kept for up to jac[2] base
    steps (jac = [valid, age, max_age]) and refreshed at once when a step
    with an old Jacobian is rejected, so the error control always judges a
    step made with a fresh one before shrinking the step. jac[2] = 0 gives a
    new Jacobian at every substep (classical ode23s). fsal[1] = 1: F0 from the
    previous base step is still f(t0, x0). Same return codes and stats as
    ``integrate`` (stats[3] += Rosenbrock steps).
    """
    n = xc.size
    d = 1.0 / (2.0 + math.sqrt(2.0))
    e32 = 6.0 + math.sqrt(2.0)
    F0 = row(RV, 0)
    F1 = row(RV, 1)
    F2 = row(RV, 2)
    k1 = row(RV, 3)
    k2 = row(RV, 4)
    k3 = row(RV, 5)
    T = row(RV, 6)
    yt = row(RV, 7)
    Fp = row(RV, 8)
    span = t1 - t0
    hs = hsug[1]
    if hs <= 0.0 or hs > span:
        hs = span
    hmin = 1e-13 * span
    tau = t0
    if fsal[1] == 0:
        rhs(tau, xc, F0, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
        stats[2] += 1
    fsal[1] = 0
    nsub = 0
    since = 0  # substeps since the Jacobian was refreshed (many: refresh it)
    while True:
        last = False
        h = hs
        if tau + h >= t1 - 1e-9 * span:
            h = t1 - tau
            last = True
        fresh = False
        if jac[0] == 0 or jac[2] == 0 or jac[1] >= jac[2] or since > 8:
            fresh = True
            jac[0] = 1
            jac[1] = 0
            since = 0
        since += 1
        if fresh:
          # Jacobian and time derivative by forward differences
          for j in range(n):
            dj = 1.5e-8 * max(abs(xc[j]), atol / rtol)  # sqrt(eps) x the state's scale
            for m in range(n):
                yt[m] = xc[m]
            yt[j] += dj
            rhs(tau, yt, Fp, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
            for m in range(n):
                RJ[m, j] = (Fp[m] - F0[m]) / dj
          # time derivative: forward and backward differences; where they
          # disagree an input jumps at tau (a step source), and the smaller
          # one (the smooth side) is used
          dtt = 1.5e-8 * max(abs(tau), span)
          rhs(tau + dtt, xc, Fp, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
          rhs(tau - dtt, xc, yt, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
          for m in range(n):
              tf = (Fp[m] - F0[m]) / dtt
              tb = (F0[m] - yt[m]) / dtt
              if abs(tf - tb) <= 0.1 * (abs(tf) + abs(tb)) + 1e-300:
                  T[m] = 0.5 * (tf + tb)
              else:
                  T[m] = tf if abs(tf) < abs(tb) else tb
          stats[2] += n + 2
        for m in range(n):
            for q in range(n):
                RL[m, q] = -h * d * RJ[m, q]
            RL[m, m] += 1.0
        ok = _lu(RL, piv)
        err = 2.0
        if ok:
            for m in range(n):
                k1[m] = F0[m] + h * d * T[m]
            _lu_solve(RL, piv, k1)
            for m in range(n):
                yt[m] = xc[m] + 0.5 * h * k1[m]
            rhs(tau + 0.5 * h, yt, F1, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
            for m in range(n):
                k2[m] = F1[m] - k1[m]
            _lu_solve(RL, piv, k2)
            for m in range(n):
                k2[m] += k1[m]
                yt[m] = xc[m] + h * k2[m]
            rhs(t1 if last else tau + h, yt, F2, cidx, cblocks, order, B, X, U, P, Y, DX, usrc)
            for m in range(n):
                k3[m] = F2[m] - e32 * (k2[m] - F1[m]) - 2.0 * (k1[m] - F0[m]) + h * d * T[m]
            _lu_solve(RL, piv, k3)
            stats[2] += 2
            err = 0.0
            for m in range(n):
                e = abs(h / 6.0 * (k1[m] - 2.0 * k2[m] + k3[m]))
                sc = atol + rtol * max(abs(xc[m]), abs(yt[m]))
                r = e / sc
                if not (r <= err):
                    err = r
        nsub += 1
        if err <= 1.0:
            stats[0] += 1
            stats[3] += 1
            for m in range(n):
                xc[m] = yt[m]
                F0[m] = F2[m]
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.8 * err ** (-1.0 / 3.0)))
            if last:
                hsug[1] = hs * fac if h >= hs * 0.999 else hs
                fsal[1] = 1  # F0 = f(t1, x(t1)) with this step's held inputs
                jac[1] += 1
                return 0
            tau += h
            hs = h * fac
        else:
            stats[1] += 1
            if not fresh:
                jac[0] = 0  # retry the same step with a fresh Jacobian
                hs = h
            elif err != err or err > 1e300:
                hs = h * 0.1
            else:
                hs = h * max(0.1, 0.8 * err ** (-1.0 / 3.0))
            if hs < hmin:
                hsug[1] = hs
                return 3
        if nsub > max_sub:
            return 4


@njit(cache=True)
def run_chunk(k0, k1, nsteps, h, order, rorder, B, X, XN, U, P, Y, DX, usrc, dblocks, cidx, cblocks,
              xc, hsug, A, bw, bh, c, order_low, rtol, atol, max_sub, K, xs, xn,
              RJ, RL, piv, RV, x_save, method, hidx, hprev, fsal, jac, log_idx, log_every, LOG, stats, fail):
    """Major steps k0 .. k1-1 (k1 <= nsteps + 1; step nsteps only logs outputs).

    method[0]: 0 = the explicit tableau, 1 = Rosenbrock, 2 = explicit with
    stiff switching (a base step that needs more than method[1] explicit
    substeps is redone with Rosenbrock, which then runs the next method[2]
    base steps; method[3] is that countdown, kept between chunks), 3 =
    Rosenbrock first. In modes 2 and 3 a Rosenbrock base step that needs more
    than method[4] substeps (a kink: a limit switching on inside the step) is
    redone explicitly without a cap.

    First-same-as-last across base steps: when none of the discrete outputs the
    continuous blocks read (Y[hidx]) changed at this step, the last stage of the
    previous explicit step is f(t, x) with the same inputs, so it is reused
    (fsal[0] = 1); hprev holds those outputs from the previous step.

    Returns 0 when done, else a failure code with fail = [step, index]:
    1 non-finite output Y[index], 2 non-finite state X[index], 3 step underflow,
    4 too many substeps.
    """
    for k in range(k0, k1):
        t = k * h
        outputs(t, k, False, order, B, X, U, P, Y, usrc)
        for i in range(Y.size):
            v = Y[i]
            if not (v - v == 0.0):
                fail[0] = k
                fail[1] = i
                return 1
        if k % log_every == 0:
            row = k // log_every
            for i in range(log_idx.size):
                LOG[row, i] = Y[log_idx[i]]
        if k >= nsteps:
            continue
        # the held inputs of the continuous part: reuse the FSAL derivative?
        same = True
        for i in range(hidx.size):
            v = Y[hidx[i]]
            if v != hprev[i]:
                same = False
                hprev[i] = v
        if not same:
            fsal[0] = 0
            fsal[1] = 0
        # discrete state updates at their hits (inputs complete for this instant)
        for j in range(dblocks.size):
            b = dblocks[j]
            tk = B[b, TK]
            if k % tk != 0:
                continue
            _gather(b, B, U, Y, usrc)
            _call_step(b, t, B, X, U, P, XN)
            for i in range(B[b, XO], B[b, XO] + B[b, NX]):
                X[i] = XN[i]
        # continuous states over [t, t + h], discrete outputs held
        if cidx.size > 0:
            for i in range(cidx.size):
                xc[i] = X[cidx[i]]
            t1 = (k + 1) * h
            code = 0
            use_ros = method[0] == 1 or method[0] == 3 or (method[0] == 2 and method[3] > 0)
            if not use_ros:
                fsal[1] = 0  # the explicit method runs: the Rosenbrock F0 goes stale
                cap = max_sub if method[0] == 0 else method[1]
                for i in range(cidx.size):
                    x_save[i] = xc[i]
                code = integrate(t, t1, xc, hsug, cidx, cblocks, rorder, B, X, U, P, Y, DX, usrc,
                                 A, bw, bh, c, order_low, rtol, atol, cap, K, xs, xn, stats, fsal)
                if code != 0 and method[0] == 2:
                    # too stiff for the explicit method: redo this step implicitly
                    for i in range(cidx.size):
                        xc[i] = x_save[i]
                    use_ros = True
                    method[3] = method[2]
            if use_ros:
                fsal[0] = 0
                if method[0] >= 2:
                    for i in range(cidx.size):
                        x_save[i] = xc[i]
                code = integrate_ros(t, t1, xc, hsug, cidx, cblocks, rorder, B, X, U, P, Y, DX, usrc,
                                     rtol, atol, max_sub if method[0] == 1 else method[4], RJ, RL, piv, RV, stats,
                                     fsal, jac)
                stats[4] += 1
                if method[3] > 0:
                    method[3] -= 1
                if code != 0 and method[0] >= 2:
                    # a kink (a limit switching on) rather than stiffness: the
                    # Rosenbrock Jacobian straddles it; the explicit method steps over
                    for i in range(cidx.size):
                        xc[i] = x_save[i]
                    method[3] = 0
                    code = integrate(t, t1, xc, hsug, cidx, cblocks, rorder, B, X, U, P, Y, DX, usrc,
                                     A, bw, bh, c, order_low, rtol, atol, max_sub, K, xs, xn, stats, fsal)
            for i in range(cidx.size):
                X[cidx[i]] = xc[i]
            if code != 0:
                fail[0] = k
                fail[1] = -1
                return code
        for i in range(X.size):
            v = X[i]
            if not (v - v == 0.0):
                fail[0] = k
                fail[1] = i
                return 2
    return 0
