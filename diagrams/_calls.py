"""Calling block kernels by address from compiled code (the loop's linker).

Each block kernel is compiled and cached by numba on its own, for one
signature: ``kernel(t, x, u, p, y)`` with ``t`` a float64 and four 1-D
C-contiguous float64 arrays. The kernel is compiled with its C-callable wrapper and
without the CPython one (:func:`slipsim.blocks._compiled_only.linkable`);
:func:`kernel_address` returns the C wrapper's address, and :func:`call_kernel`
calls it from inside the run loop. The loop (``diagrams/loop.py``) is therefore
compiled once, whatever the blocks, instead of one module that inlines every
kernel of a diagram: a new diagram of known block types compiles nothing, and
editing one block recompiles only its own kernels (see
:mod:`slipsim.blocks._numba_cache` for when a cached kernel is stale).

The cost is an indirect call instead of an inlined one: about 10 ns per kernel
call (measured), ~1 % of a typical run.
"""

from __future__ import annotations

from typing import Any

import numba.experimental.function_type  # noqa: F401  (registers the FunctionPrototype data model)
from numba import njit, types
from numba.extending import intrinsic

from slipsim.blocks._compiled_only import compile_linkable

__all__ = ["KERNEL_SIGNATURE", "call_internal", "call_kernel", "inlined", "internal", "internal_address", "kernel_address"]

# Every kernel and loop function is compiled with error_model="numpy": a float
# division by zero gives inf/nan (which the loop's finite check reports, naming the
# block and signal) instead of a Python exception, which a kernel called through
# its C wrapper cannot raise: numba would print "Exception ignored" and the run
# would go on with half-written outputs.
#: Decorator of the loop's internal functions: compiled and cached, called only
#: from compiled code, so numba builds neither a CPython nor a C wrapper for
#: them (those wrappers, unboxing tuples of ~20 arrays, were half the compile time).
internal = njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy", _nrt=False)
#: The same for a few-line helper: inlined into its callers by numba itself (no
#: separate compilation at all).
inlined = njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always", error_model="numpy", _nrt=False)

_ARRAY = types.Array(types.float64, 1, "C")
KERNEL_SIGNATURE = types.none(types.float64, _ARRAY, _ARRAY, _ARRAY, _ARRAY)


@intrinsic
def call_kernel(typingctx, addr, t, x, u, p, y):
    """``kernel(t, x, u, p, y)`` for the kernel whose C wrapper is at ``addr`` (int64)."""
    sig = types.none(addr, t, x, u, p, y)

    def codegen(context, builder, signature, args):
        proto = types.FunctionPrototype(types.none, signature.args[1:])
        fn = builder.inttoptr(args[0], context.get_value_type(proto))
        builder.call(fn, args[1:])
        return context.get_dummy_value()

    return sig, codegen


def kernel_address(kernel: Any) -> int:
    """Address of the compiled C wrapper of a numba kernel (compiled or loaded
    from the cache on first use, for :data:`KERNEL_SIGNATURE`).

    Raises
    ------
    TypeError
        ``kernel`` is not a numba dispatcher (``@njit``), or does not compile
        for the kernel signature ``(t, x, u, p, y) -> None``.
    """
    if not hasattr(kernel, "get_compile_result") or not hasattr(kernel, "py_func"):
        raise TypeError(f"kernel {kernel!r} is not a numba-compiled function (@njit)")
    args = KERNEL_SIGNATURE.args
    # its copy without a CPython wrapper, compiled or loaded from the cache (blocks/_compiled_only.py);
    # the return type is inferred, then checked
    compiled = compile_linkable(kernel, args)
    cres = compiled.overloads[args]
    if cres.signature.return_type != types.none:
        name = f"{kernel.py_func.__module__}.{kernel.py_func.__qualname__}"
        raise TypeError(f"kernel {name} returns {cres.signature.return_type}; kernels write their outputs and return nothing")
    addr = int(cres.library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name))
    if addr == 0:  # compiled (or cached) without its C wrapper: calling it would crash the loop
        name = f"{kernel.py_func.__module__}.{kernel.py_func.__qualname__}"
        raise RuntimeError(f"kernel {name} has no C wrapper in its compiled code; "
                           "clear the compiled-code cache (slipsim cache clear) and run again")
    return addr


@intrinsic
def call_internal(typingctx, addr, t0, t1, xc, L, V, W, S, max_sub):
    """``f(t0, t1, xc, L, V, W, S, max_sub) -> int64`` for the :data:`internal`
    function (numba's own calling convention) whose code is at ``addr`` (int64).

    How the loop calls its integrators: linked by address, their code is not
    part of the loop's module (not re-optimised with it, compiled apart and
    in parallel, and the stiff one only when a run first needs it). The callee
    cannot raise (``error_model="numpy"``, no exceptions in the integrators), so
    its status is not read.
    """
    argtys = (t0, t1, xc, L, V, W, S, max_sub)
    sig = types.int64(addr, *argtys)

    def codegen(context, builder, signature, args):
        from llvmlite import ir
        from numba.core import cgutils
        from numba.core.callconv import excinfo_t

        conv = context.call_conv
        fnty = conv.get_function_type(types.int64, argtys)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        ret = cgutils.alloca_once(builder, conv.get_return_type(types.int64).pointee)
        builder.store(cgutils.get_null_value(ret.type.pointee), ret)
        excinfo = cgutils.alloca_once(builder, ir.PointerType(excinfo_t), name="excinfo")
        packed = list(conv._get_arg_packer(argtys).as_arguments(builder, args[1:]))
        builder.call(fn, [ret, excinfo] + packed)
        return context.get_returned_value(builder, types.int64, builder.load(ret))

    return sig, codegen


def internal_address(function: Any, sig: tuple) -> int:
    """Address of an :data:`internal` function compiled (or loaded from the
    cache) for the argument types ``sig``, for :func:`call_internal`."""
    function.compile(sig)
    cres = function.overloads[sig]
    addr = int(cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name))
    if addr == 0:
        raise RuntimeError(f"{function.py_func.__qualname__}: no code in its compiled library; "
                           "clear the compiled-code cache (slipsim cache clear) and run again")
    return addr
