"""The compiled run loop of the multi-rate simulator (DESIGN §6).

One module, compiled once per machine whatever the diagram: block kernels are
called by address (:mod:`slipsim.diagrams._calls`), so the loop knows blocks
only as rows of integers; so are its two integrators (``fint``), compiled
apart from it (in parallel, on a fresh cache) and the stiff one only when a
diagram's solver may switch to it or a run first needs it. It is compiled
without numba's reference-counting runtime: it allocates nothing and the
Python caller keeps every array alive.

Layout: every block b has a row of ``B`` (int64)::

    B[b] = [x_off, nx, u_off, nu, y_off, ny, p_off, np, -, -, ticks]

into the flat arrays X (states), U (inputs), Y (outputs), P (parameters);
``ticks`` = sample time in base steps (0 = continuous). ``fout[b]`` and
``fstep[b]`` are the addresses of its output and step kernels. ``usrc[i]`` is
the index in Y of the output driving input slot i. ``order`` is the static
output order (topological sort of the direct-feedthrough graph), ``rorder``
the part of it the continuous right-hand side needs, ``rcopy`` the [y, x]
pairs of state outputs it copies instead (``Y[y] = X[x]``, see
:func:`slipsim.diagrams.plan._state_copies`).

The arrays travel in three named tuples built by :mod:`slipsim.diagrams.plan`:
:class:`Layout` (the diagram, read-only), :class:`Signals` (states, inputs,
parameters, outputs), :class:`Work` (the integrators' work arrays and the log)
and :class:`Settings` (scalars). The
integrators' algorithms are described in :mod:`slipsim.diagrams.integrators`.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from slipsim.diagrams._calls import call_internal, inlined as _inlined

from slipsim.diagrams.evaluate import TK, XO, NX, _call_step, _gather, outputs

__all__ = ["Layout", "Signals", "Work", "Settings", "run_chunk", "INTEGRATOR_UNLINKED"]

#: run_chunk's return when a base step needs an integrator whose address in
#: ``L.fint`` is 0 (the Rosenbrock one, linked on first need; either, for a
#: Layout straight from :func:`~slipsim.diagrams.plan.link`): the caller links it
#: and calls again from step W.fail[0] (W.method[5] = 1 resumes that step where
#: it stopped, see :func:`run_chunk`; :func:`slipsim.diagrams.engine.run` does both).
INTEGRATOR_UNLINKED = 5

#: The diagram as integer arrays (read-only in the loop).
#: ``fint`` = [address of integrate_explicit, of integrate_ros (0: not linked yet)]
#: (:mod:`slipsim.diagrams.integrators`, called by :func:`~slipsim.diagrams._calls.call_internal`).
Layout = namedtuple("Layout", "B usrc order rorder dblocks cblocks cidx hidx log_idx fout fstep rcopy fint")
#: Block states, signals and every work array of the integrators (mutated).
#: ``stats`` = [substeps, rejected, rhs evaluations, Rosenbrock substeps,
#: Rosenbrock base steps]; ``fail`` = [step, index] of a failure; ``method``,
#: ``fsal``, ``jac``: integrator modes and reuse flags (see :func:`_continuous_step`;
#: ``method[5]`` = 1: resume a step stopped by :data:`INTEGRATOR_UNLINKED`).
Work = namedtuple("Work", "XN xc xs xn x_save K RJ RL piv RV hsug hprev fsal jac method stats fail LOG")
#: The block signals: states X, inputs U, parameters P, outputs Y, derivatives DX
#: (apart from Work: the right-hand side passes only these, a short argument list).
Signals = namedtuple("Signals", "X U P Y DX")
#: Scalars: base step h (s), number of steps, tolerances, substep cap, log decimation,
#: and the explicit tableau (A, b, b_hat, c, lower order as float).
Settings = namedtuple("Settings", "h nsteps rtol atol max_sub log_every A bw bh c order_low")


@_inlined
def _first_nonfinite(a):
    for i in range(a.size):
        v = a[i]
        if not (v - v == 0.0):
            return i
    return -1


@_inlined
def _held_inputs_changed(L, V, W):
    """Did a discrete output read by the continuous part change? (updates hprev)"""
    same = True
    for i in range(L.hidx.size):
        v = V.Y[L.hidx[i]]
        if v != W.hprev[i]:
            same = False
            W.hprev[i] = v
    return not same


@_inlined
def _discrete_updates(k, t, L, V, W):
    """x <- step(t, x, u) of every discrete block at its hit (inputs complete)."""
    B = L.B
    for j in range(L.dblocks.size):
        b = L.dblocks[j]
        if k % B[b, TK] != 0:
            continue
        _gather(b, L, V)
        _call_step(b, t, L, V, W.XN)
        for i in range(B[b, XO], B[b, XO] + B[b, NX]):
            V.X[i] = W.XN[i]


# inlined into run_chunk, its one caller: compiled on its own it was one more
# level re-optimising both integrators (~1 s of the loop's first compile)
@_inlined
def _continuous_step(k, L, V, W, S):
    """All continuous states over [t_k, t_k + h], discrete outputs held.

    W.method[0]: 0 = the explicit tableau, 1 = Rosenbrock, 2 = explicit with
    stiff switching (a base step that needs more than method[1] explicit
    substeps is redone with Rosenbrock, which then runs the next method[2]
    base steps; method[3] is that countdown, kept between chunks), 3 =
    Rosenbrock first. In modes 2 and 3 a Rosenbrock base step that needs more
    than method[4] substeps (a kink: a limit switching on inside the step) is
    redone explicitly without a cap. Returns 0 or an integrator failure code.
    """
    cidx, xc, m = L.cidx, W.xc, W.method
    if L.fint[0] == 0:  # not linked: stop before anything changed (the caller links, resumes)
        return INTEGRATOR_UNLINKED
    for i in range(cidx.size):
        xc[i] = V.X[cidx[i]]
    t, t1 = k * S.h, (k + 1) * S.h
    code = 0
    use_ros = m[0] == 1 or m[0] == 3 or (m[0] == 2 and m[3] > 0)
    if not use_ros:
        W.fsal[1] = 0  # the explicit method runs: the Rosenbrock F0 goes stale
        cap = S.max_sub if m[0] == 0 else m[1]
        for i in range(cidx.size):
            W.x_save[i] = xc[i]
        code = call_internal(L.fint[0], t, t1, xc, L, V, W, S, cap)
        if code != 0 and m[0] == 2:
            # too stiff for the explicit method: redo this step implicitly
            for i in range(cidx.size):
                xc[i] = W.x_save[i]
            use_ros = True
            m[3] = m[2]
    if use_ros:
        if L.fint[1] == 0:
            # not linked yet: the caller links it and resumes here, from the step's start
            # (xc; the explicit attempt's right-hand sides left their trial states in X)
            for i in range(cidx.size):
                V.X[cidx[i]] = xc[i]
            return INTEGRATOR_UNLINKED
        W.fsal[0] = 0
        if m[0] >= 2:
            for i in range(cidx.size):
                W.x_save[i] = xc[i]
        code = call_internal(L.fint[1], t, t1, xc, L, V, W, S, S.max_sub if m[0] == 1 else m[4])
        W.stats[4] += 1
        if m[3] > 0:
            m[3] -= 1
        if code != 0 and m[0] >= 2:
            # a kink (a limit switching on) rather than stiffness: the
            # Rosenbrock Jacobian straddles it; the explicit method steps over
            for i in range(cidx.size):
                xc[i] = W.x_save[i]
            m[3] = 0
            code = call_internal(L.fint[0], t, t1, xc, L, V, W, S, S.max_sub)
    for i in range(cidx.size):
        V.X[cidx[i]] = xc[i]
    return code


@njit(cache=True, no_cfunc_wrapper=True, error_model="numpy", _nrt=False)  # the one entry point, called from Python only
def run_chunk(k0, k1, L, V, W, S):
    """Major steps k0 .. k1-1 (k1 <= nsteps + 1; step nsteps only logs outputs).

    Arrays come from Python and are read without reference counting (the loop
    is compiled without numba's runtime: the Python caller keeps them alive).

    First-same-as-last across base steps: when none of the discrete outputs the
    continuous blocks read (Y[hidx]) changed at this step, the last stage of the
    previous step is f(t, x) with the same inputs, so it is reused (fsal = 1);
    hprev holds those outputs from the previous step.

    Returns 0 when done, else a failure code with W.fail = [step, index]:
    1 non-finite output Y[index], 2 non-finite state X[index], 3 step underflow,
    4 too many substeps; or :data:`INTEGRATOR_UNLINKED` (W.fail[0] = the step, and
    W.method[5] = 1: called again from that step, the loop skips the step's
    outputs and discrete updates, already done, and starts its continuous part
    again, now with the integrator linked).

    One function, not a wrapper around the steps: every separately compiled
    function links (and LLVM re-optimises) all it calls, so a level less
    saves a re-optimisation of the whole loop at its first compile.
    """
    for k in range(k0, k1):
        t = k * S.h
        resumed = W.method[5] == 1
        W.method[5] = 0
        if not resumed:
            outputs(t, k, np.bool_(False), L.order, L, V)  # not a literal: see evaluate.rhs
            bad = _first_nonfinite(V.Y)
            if bad >= 0:
                W.fail[0] = k
                W.fail[1] = bad
                return 1
            if k % S.log_every == 0:
                r = k // S.log_every
                for i in range(L.log_idx.size):
                    W.LOG[r, i] = V.Y[L.log_idx[i]]
            if k >= S.nsteps:
                continue
            if _held_inputs_changed(L, V, W):
                W.fsal[0] = 0
                W.fsal[1] = 0
            _discrete_updates(k, t, L, V, W)
        if L.cidx.size > 0:
            code = _continuous_step(k, L, V, W, S)
            if code != 0:
                W.fail[0] = k
                W.fail[1] = -1
                if code == INTEGRATOR_UNLINKED:
                    W.method[5] = 1
                return code
        bad = _first_nonfinite(V.X)
        if bad >= 0:
            W.fail[0] = k
            W.fail[1] = bad
            return 2
    return 0
