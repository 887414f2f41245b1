"""Borrowed array views for the compiled loop (no reference counting).

Slicing a numba array (``X[a:b]``) makes a view that shares the parent's
memory-info record, so every slice passed to a kernel costs an atomic
increment and decrement of its reference count: measured ~120 ns per kernel
call, most of the simulator's time. :func:`view` and :func:`row` build the same
1-D C-contiguous float64 view straight from the parent's data pointer, with no
memory-info record, which costs nothing to create or drop. The caller keeps the
parent array alive (the loop's arrays live for the whole run) and kernels never
keep their arguments, so a borrowed view is safe here.

Both are intrinsics (code emitted in place, no function of their own): the loop
is compiled without numba's reference-counting runtime (``_nrt=False``, see
:mod:`slipsim.diagrams._calls`), where a compiled function may not return a new
array, and an intrinsic is not a function.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["view", "row"]

_VIEW = types.Array(types.float64, 1, "C")


def _borrowed(context, builder, data, n):
    """A 1-D C-contiguous float64 array value over ``n`` doubles at ``data``."""
    out = context.make_array(_VIEW)(context, builder)
    itemsize = context.get_constant(types.intp, 8)
    context.populate_array(out, data=data, shape=[n], strides=[itemsize], itemsize=itemsize, meminfo=None)
    return out._getvalue()


@intrinsic
def view(typingctx, a, offset, n):
    """``a[offset:offset + n]`` of a 1-D contiguous float64 array, borrowed."""
    if not (isinstance(a, types.Array) and a.dtype == types.float64 and a.ndim == 1 and a.layout == "C"):
        return None

    def codegen(context, builder, signature, args):
        arr = context.make_array(a)(context, builder, value=args[0])
        start = builder.gep(arr.data, [context.cast(builder, args[1], signature.args[1], types.intp)])
        return _borrowed(context, builder, start, context.cast(builder, args[2], signature.args[2], types.intp))

    return _VIEW(a, offset, n), codegen


@intrinsic
def row(typingctx, a, i):
    """``a[i]`` of a 2-D C-contiguous float64 array, borrowed."""
    if not (isinstance(a, types.Array) and a.dtype == types.float64 and a.ndim == 2 and a.layout == "C"):
        return None

    def codegen(context, builder, signature, args):
        arr = context.make_array(a)(context, builder, value=args[0])
        n = cgutils.unpack_tuple(builder, arr.shape, 2)[1]
        start = builder.gep(arr.data, [builder.mul(context.cast(builder, args[1], signature.args[1], types.intp), n)])
        return _borrowed(context, builder, start, n)

    return _VIEW(a, i), codegen
