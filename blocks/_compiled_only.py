"""Compiled-only copies of slipsim's numba functions: no CPython wrapper to build.

numba compiles every ``@njit`` function with a CPython wrapper (unboxing its
arguments from Python objects) and a C wrapper, and optimises both. A block
kernel linked by address (:mod:`slipsim.diagrams._calls`) needs only the C
wrapper, and a helper it calls (the contact mechanics' ``nb_*``, ...) neither:
on a cold start of exp. 1 those wrappers cost ~1.5 s of the kernels' 6.5 s of
CPU. The helpers are also called from Python (the numpy API, tests), so they
keep their wrappers there; what changes is only what *compiled code* links:

* :func:`linkable` gives a kernel's copy compiled without the CPython wrapper
  (its own dispatcher on the same Python function, cached under its own name,
  so its entries never mix with those the kernel's Python calls use).
* :func:`route_helpers` makes compiled callers of every slipsim ``@njit``
  function type and link a copy without either wrapper: the dispatcher's
  ``get_call_template``/``get_overload`` (what numba asks when it types and
  lowers a call from compiled code) are set, on that one object, to the
  copy's. A Python call of the helper goes through its own dispatcher as
  before. Only functions of ``slipsim.*`` modules are touched; a user's numba
  functions are not (a user's kernel calling a slipsim helper links the copy).

Both copies are created when first needed (a warm start creates only the
kernels' copies, ~0.6 ms each, and loads them from the cache). Functions
inlined by numba (``inline="always"``) and functions already without wrappers
are left as they are. The machine code of a copy is that of the function
(the same typed IR and optimisation: the logs are bit-identical).
"""

from __future__ import annotations

import sys
import types as pytypes
import weakref
from typing import Any

__all__ = ["linkable", "original", "route_helpers"]

_SUFFIX = "__compiled_only"
_SUFFIX_CFUNC = "__compiled_only_cfunc"
# dispatcher -> {keep the C wrapper: its copy}; weak, so a user's closure kernels are
# freed with their blocks (the copy refers to its original weakly too)
_COPIES: "weakref.WeakKeyDictionary[Any, dict[bool, Any]]" = weakref.WeakKeyDictionary()
_SCANNED = 0  # len(sys.modules) at the last route_helpers scan


def _is_dispatcher(obj: Any) -> bool:
    from numba.core.registry import CPUDispatcher

    return isinstance(obj, CPUDispatcher)


def _is_slipsim(disp: Any) -> bool:
    mod = getattr(disp.py_func, "__module__", "") or ""
    return mod == "slipsim" or mod.startswith("slipsim.")


def _copy(disp: Any, *, cfunc: bool) -> Any:
    """``disp``'s compiled-only copy (created once): same function, same options,
    no CPython wrapper (and no C wrapper unless ``cfunc``)."""
    copies = _COPIES.setdefault(disp, {})
    if cfunc not in copies:
        from numba.core.registry import CPUDispatcher

        f = disp.py_func
        g = pytypes.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
        # its own cache entries (numba names them by qualname), and one name per kind: numba's
        # cache key holds no compile flags, so a helper copy (no C wrapper) cached under the
        # kernel copy's name would be loaded as the kernel, and its missing wrapper called
        g.__qualname__ = f.__qualname__ + (_SUFFIX_CFUNC if cfunc else _SUFFIX)
        g.__kwdefaults__, g.__doc__ = f.__kwdefaults__, f.__doc__
        options = dict(disp.targetoptions, no_cpython_wrapper=True, no_cfunc_wrapper=not cfunc)
        copy = CPUDispatcher(py_func=g, locals=dict(disp.locals), targetoptions=options)
        if hasattr(getattr(disp, "_cache", None), "_cache_file"):  # the original is cached: so is its copy
            copy.enable_caching()
        copy._original = weakref.ref(disp)
        copies[cfunc] = copy
    return copies[cfunc]


def original(disp: Any) -> Any:
    """The function a copy was made of (``disp`` itself if it is not a copy)."""
    ref = getattr(disp, "_original", None)
    return disp if ref is None else ref()


def linkable(kernel: Any) -> Any:
    """The dispatcher to compile ``kernel`` with for linking by address: its copy
    without a CPython wrapper (``kernel`` itself if it is such a copy, or is not
    a slipsim-cacheable numba dispatcher of the plain CPU kind)."""
    if getattr(kernel, "_original", None) is not None or not _is_dispatcher(kernel):
        return kernel
    if kernel.targetoptions.get("no_cpython_wrapper"):
        return kernel
    route_helpers()
    return _copy(kernel, cfunc=True)


def _route(disp: Any) -> None:
    """Compiled callers of ``disp`` type and link its copy (created on the first such call)."""
    if "get_call_template" in vars(disp):  # routed already
        return

    def get_call_template(args, kws):
        return _copy(disp, cfunc=False).get_call_template(args, kws)

    def get_overload(sig):
        return _copy(disp, cfunc=False).get_overload(sig)

    disp.get_call_template = get_call_template
    disp.get_overload = get_overload


def route_helpers() -> None:
    """:func:`_route` every ``@njit`` function of the slipsim modules imported so
    far (rescanned only when modules were imported since)."""
    global _SCANNED
    if len(sys.modules) == _SCANNED:
        return
    _SCANNED = len(sys.modules)
    for name, mod in list(sys.modules.items()):
        if not (name == "slipsim" or name.startswith("slipsim.")) or mod is None:
            continue
        for obj in list(vars(mod).values()):
            if (_is_dispatcher(obj) and _is_slipsim(obj) and getattr(obj, "_original", None) is None
                    and obj.targetoptions.get("inline", "never") == "never"
                    and not obj.targetoptions.get("no_cpython_wrapper")):
                _route(obj)
