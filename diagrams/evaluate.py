"""Evaluating a diagram's blocks inside the compiled loop (DESIGN §6).

Block outputs in their static order, and the right-hand side of the continuous
part with the discrete outputs held (zero-order hold). ``L`` and ``V`` are the
:class:`~slipsim.diagrams.loop.Layout` and :class:`~slipsim.diagrams.loop.Work`
tuples; kernels are called by address (:mod:`slipsim.diagrams._calls`).
"""

from __future__ import annotations

import numpy as np

from slipsim.diagrams._calls import call_kernel, inlined as _inlined, internal as _internal
from slipsim.diagrams._views import view

__all__ = ["outputs", "rhs"]

# columns of the block table B (see diagrams/loop.py)
XO, NX, UO, NU, YO, NY, PO, NP, TK = 0, 1, 2, 3, 4, 5, 6, 7, 10


@_inlined
def _gather(b, L, V):
    B = L.B
    for i in range(B[b, UO], B[b, UO] + B[b, NU]):
        V.U[i] = V.Y[L.usrc[i]]


@_inlined
def _call_out(b, t, L, V):
    # borrowed views (diagrams/_views.py): slices would cost two atomic
    # reference-count updates each, most of the run time
    B = L.B
    call_kernel(L.fout[b], t, view(V.X, B[b, XO], B[b, NX]), view(V.U, B[b, UO], B[b, NU]),
                view(V.P, B[b, PO], B[b, NP]), view(V.Y, B[b, YO], B[b, NY]))


@_inlined
def _call_step(b, t, L, V, OUT):
    B = L.B
    call_kernel(L.fstep[b], t, view(V.X, B[b, XO], B[b, NX]), view(V.U, B[b, UO], B[b, NU]),
                view(V.P, B[b, PO], B[b, NP]), view(OUT, B[b, XO], B[b, NX]))


@_internal
def outputs(t, k, cont_only, order, L, V):
    """Block outputs in static order: continuous blocks always, discrete at hits."""
    for j in range(order.size):
        b = order[j]
        tk = L.B[b, TK]
        if cont_only:
            if tk != 0:
                continue
        elif tk != 0 and k % tk != 0:
            continue
        _gather(b, L, V)
        _call_out(b, t, L, V)


@_internal
def rhs(t, xc, dxc, L, V):
    """dx/dt of the continuous states, discrete outputs held (ZOH)."""
    cidx, rcopy = L.cidx, L.rcopy
    for i in range(cidx.size):
        V.X[cidx[i]] = xc[i]
    for i in range(rcopy.shape[0]):  # state outputs (y = x): no kernel call
        V.Y[rcopy[i, 0]] = V.X[rcopy[i, 1]]
    # numpy scalars, not literals: numba compiles a function once per distinct
    # literal argument, and outputs() is a large one (one copy, not two)
    outputs(t, np.int64(0), np.bool_(True), L.rorder, L, V)
    for j in range(L.cblocks.size):
        b = L.cblocks[j]
        _gather(b, L, V)
        _call_step(b, t, L, V, V.DX)
    for i in range(cidx.size):
        dxc[i] = V.DX[cidx[i]]
