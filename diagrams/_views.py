"""Borrowed array views for the compiled loop (no reference counting).

Slicing a numba array (``X[a:b]``) makes a view that shares the parent's
memory-info record, so every slice passed to a kernel costs an atomic
increment and decrement of its reference count: measured ~120 ns per kernel
call, most of the simulator's time. :func:`view` builds the same 1-D C
contiguous float64 view from the data pointer with no memory-info record
(``numba.carray``), which costs nothing to create or drop. The caller keeps
the parent array alive (the loop's arrays live for the whole run) and kernels
never keep their arguments, so a borrowed view is safe here.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["view", "row"]


@intrinsic
def _voidptr(typingctx, addr):
    """An integer address as a ``void*`` (for ``numba.carray``)."""
    sig = types.voidptr(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


@njit(cache=True, error_model="numpy")
def view(a, offset, n):
    """``a[offset:offset + n]`` of a 1-D contiguous float64 array, borrowed."""
    return carray(_voidptr(a.ctypes.data + 8 * offset), n, dtype=np.float64)


# inlined: called with constant row numbers, a separate function would be
# compiled once per constant (numba specialises on literal arguments): ten
# copies, a quarter of the loop's compile time
@njit(cache=True, inline="always", error_model="numpy")
def row(a, i):
    """``a[i]`` of a 2-D C-contiguous float64 array, borrowed."""
    n = a.shape[1]
    return carray(_voidptr(a.ctypes.data + 8 * i * n), n, dtype=np.float64)
