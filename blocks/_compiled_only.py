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

Reference counting: a copy is first compiled *lean*, without numba's
reference-counting runtime (``_nrt=False``), and with it only when that does
not compile. A kernel gets borrowed views from the loop (no memory-info record,
:mod:`slipsim.diagrams._views`) and keeps none of its arguments, so the
increments and decrements numba would emit around every array it touches are
no-ops there, but they are code to type, lower and optimise: without them the
kernels of exp. 1 compile in ~9 % less CPU, to the same numbers. Only a
kernel whose every numba callee is slipsim's own and routed to a copy of the
kernel's kind is tried lean (:func:`lean_safe`): numba compiles a callee that
does not state ``_nrt`` with its caller's flag and keeps one version per
signature, so a user's helper would otherwise be compiled lean for all its
callers, or a version with the runtime be linked into a lean kernel. A kernel
that needs the runtime (it allocates an array, returns a new one, uses a typed
list) is refused by numba's compiler at compile time in the lean form, and its
copy is then compiled with the runtime, as before (:func:`compile_linkable`; a
later process finds that copy in the cache and does not try again). The
helpers a kernel calls are compiled in the kernel's kind (:func:`_route`); the
kinds are cached under different names, because numba's cache key holds no
compile flags, and each copy states its ``_nrt``.
"""

from __future__ import annotations

import sys
import threading
import types as pytypes
import weakref
from typing import Any

__all__ = ["compile_linkable", "compiled_copy", "in_cache", "interpreted", "lean_safe", "linkable", "original", "route_helpers"]

# one name per kind of copy (C wrapper or none; with numba's runtime or lean)
_SUFFIX = {(False, True): "__compiled_only", (True, True): "__compiled_only_cfunc",
           (False, False): "__compiled_lean", (True, False): "__compiled_lean_cfunc"}
# dispatcher -> {(keep the C wrapper, with the runtime): its copy}; weak, so a user's closure
# kernels are freed with their blocks (the copy refers to its original weakly too)
_COPIES: "weakref.WeakKeyDictionary[Any, dict[tuple[bool, bool], Any]]" = weakref.WeakKeyDictionary()
_SCANNED = 0  # len(sys.modules) at the last route_helpers scan
# the kind of copy a helper called from compiled code links: the kind of the kernel being
# compiled in this thread (with the runtime outside compile_linkable: a user's numba code)
_KIND = threading.local()
_LOCK = threading.RLock()  # the copies table and the routing scan
_INTERPRETED: "weakref.WeakKeyDictionary[Any, Any]" = weakref.WeakKeyDictionary()


def _is_dispatcher(obj: Any) -> bool:
    from numba.core.registry import CPUDispatcher

    return isinstance(obj, CPUDispatcher)


def _is_slipsim(disp: Any) -> bool:
    mod = getattr(disp.py_func, "__module__", "") or ""
    return mod == "slipsim" or mod.startswith("slipsim.")


def _copy(disp: Any, *, cfunc: bool, nrt: bool = True) -> Any:
    """``disp``'s compiled-only copy (created once): same function, same options,
    no CPython wrapper (and no C wrapper unless ``cfunc``; no reference-counting
    runtime unless ``nrt``)."""
    with _LOCK:  # one copy per kind, also with threads (two would compile and store the same entry)
        return _copy_locked(disp, cfunc, nrt)


def _copy_locked(disp: Any, cfunc: bool, nrt: bool) -> Any:
    copies = _COPIES.setdefault(disp, {})
    if (cfunc, nrt) not in copies:
        from numba.core.registry import CPUDispatcher

        f = disp.py_func
        g = pytypes.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
        # its own cache entries (numba names them by qualname), and one name per kind: numba's
        # cache key holds no compile flags, so a helper copy (no C wrapper) cached under the
        # kernel copy's name would be loaded as the kernel, and its missing wrapper called
        g.__qualname__ = f.__qualname__ + _SUFFIX[cfunc, nrt]
        g.__kwdefaults__, g.__doc__ = f.__kwdefaults__, f.__doc__
        # explicit either way: a copy never takes its caller's kind (numba lets an unset _nrt inherit)
        options = dict(disp.targetoptions, no_cpython_wrapper=True, no_cfunc_wrapper=not cfunc, _nrt=nrt)
        copy = CPUDispatcher(py_func=g, locals=dict(disp.locals), targetoptions=options)
        if hasattr(getattr(disp, "_cache", None), "_cache_file"):  # the original is cached: so is its copy
            copy.enable_caching()
        copy._original = weakref.ref(disp)
        copies[cfunc, nrt] = copy
    return copies[cfunc, nrt]


def original(disp: Any) -> Any:
    """The function a copy was made of (``disp`` itself if it is not a copy)."""
    ref = getattr(disp, "_original", None)
    return disp if ref is None else ref()


def linkable(kernel: Any, *, nrt: bool = False) -> Any:
    """The dispatcher to compile ``kernel`` with for linking by address: its copy
    without a CPython wrapper, lean unless ``nrt`` (``kernel`` itself if it is
    such a copy, or is not a numba dispatcher of the plain CPU
    kind). :func:`compile_linkable` chooses the kind."""
    if getattr(kernel, "_original", None) is not None or not _is_dispatcher(kernel):
        return kernel
    if kernel.targetoptions.get("no_cpython_wrapper"):
        return kernel
    route_helpers()
    return _copy(kernel, cfunc=True, nrt=nrt)


def in_cache(dispatcher: Any, sig: tuple) -> bool:
    """Is ``dispatcher`` compiled, or in the cache, for ``sig``? (never compiles)

    Reads the cache's index only (a small pickle), not the compiled code: a
    warm start would otherwise load every entry twice.
    """
    if sig in dispatcher.overloads:
        return True
    cache = getattr(dispatcher, "_cache", None)
    if cache is None or not hasattr(cache, "_cache_file"):  # not cached (NullCache)
        return False
    try:
        key = cache._index_key(sig, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # an unreadable entry: let the ordinary path compile it
        return False


def compiled_copy(kernel: Any, sig: tuple) -> Any | None:
    """The copy of ``kernel`` that is compiled or cached for ``sig`` (lean first), or None."""
    for nrt in (False, True):
        copy = linkable(kernel, nrt=nrt)
        if in_cache(copy, sig):
            return copy
    return None


def compile_linkable(kernel: Any, sig: tuple) -> Any:
    """``kernel``'s copy for linking, compiled (or loaded from the cache) for ``sig``.

    Lean when it compiles so; else with numba's runtime (the error of that
    compile, if it fails too, is the one raised: the kernel's own).
    """
    from numba.core.errors import NumbaError

    if linkable(kernel) is kernel:  # not a copy: compiled as it is
        kernel.compile(sig)
        return kernel
    lean = lean_safe(kernel)
    found = compiled_copy(kernel, sig) if lean else None
    kinds = ((False, True) if lean else (True,)) if found is None else (found is linkable(kernel, nrt=True),)
    for nrt in kinds:
        copy = linkable(kernel, nrt=nrt)
        before = getattr(_KIND, "nrt", True)
        _KIND.nrt = nrt
        try:
            copy.compile(sig)
            return copy
        except NumbaError:
            if nrt:  # with the runtime too: the kernel's own error
                raise
        finally:
            _KIND.nrt = before
    raise AssertionError("unreachable")  # pragma: no cover


def _referenced(f: Any) -> list[Any]:
    """The objects ``f``'s code may call: its globals, attributes of the modules among
    them, its closure's cells, by the names in its code (nested code objects too)."""
    codes, names = [f.__code__], set()
    while codes:
        code = codes.pop()
        names.update(code.co_names)
        codes.extend(c for c in code.co_consts if isinstance(c, pytypes.CodeType))
    scope = f.__globals__
    found = [scope[n] for n in names if n in scope]
    found += [getattr(m, n) for m in found if isinstance(m, pytypes.ModuleType) for n in names if hasattr(m, n)]
    for cell in f.__closure__ or ():
        try:
            found.append(cell.cell_contents)
        except ValueError:  # an empty cell
            pass
    return found


def lean_safe(kernel: Any) -> bool:
    """May ``kernel`` be compiled lean? Only if it and every numba function it can
    reach are slipsim's own and each links a copy of the caller's kind (routed),
    is inlined, or states ``_nrt`` itself.

    numba compiles a callee that does not state ``_nrt`` with its caller's, and
    keeps one compiled version per signature whatever the flags: a user's
    ``@njit`` helper compiled inside a lean kernel would be compiled lean for
    every caller (and cached so under its own name), or its version with the
    runtime reused by the lean kernel (a leak per call). Such kernels are
    compiled with the runtime, as before.
    """
    route_helpers()
    todo, seen = [kernel], set()
    while todo:
        disp = todo.pop()
        if id(disp) in seen:
            continue
        seen.add(id(disp))
        disp = original(disp)
        opts = disp.targetoptions
        if not _is_slipsim(disp) or not ("get_call_template" in vars(disp) or disp is original(kernel)
                                          or opts.get("inline", "never") == "always" or "_nrt" in opts):
            return False
        todo.extend(obj for obj in _referenced(disp.py_func) if _is_dispatcher(obj))
    return True


def _route(disp: Any) -> None:
    """Compiled callers of ``disp`` type and link its copy (created on the first such call),
    of the kind (lean or with the runtime) of the kernel being compiled in this thread."""
    if "get_call_template" in vars(disp):  # routed already
        return

    def get_call_template(args, kws):
        return _copy(disp, cfunc=False, nrt=getattr(_KIND, "nrt", True)).get_call_template(args, kws)

    def get_overload(sig):
        return _copy(disp, cfunc=False, nrt=getattr(_KIND, "nrt", True)).get_overload(sig)

    disp.get_call_template = get_call_template
    disp.get_overload = get_overload


def route_helpers() -> None:
    """:func:`_route` every ``@njit`` function of the slipsim modules imported so
    far (rescanned only when modules were imported since)."""
    global _SCANNED
    with _LOCK:
        if len(sys.modules) == _SCANNED:
            return
        _SCANNED = len(sys.modules)
        _route_all()


def _route_all() -> None:
    for name, mod in list(sys.modules.items()):
        if not (name == "slipsim" or name.startswith("slipsim.")) or mod is None:
            continue
        for obj in list(vars(mod).values()):
            if (_is_dispatcher(obj) and _is_slipsim(obj) and getattr(obj, "_original", None) is None
                    and obj.targetoptions.get("inline", "never") == "never"
                    and not obj.targetoptions.get("no_cpython_wrapper")):
                _route(obj)


def interpreted(disp: Any) -> Any:
    """``disp``'s Python function, calling the Python functions of the numba
    functions it calls (transitively): the same code run by the interpreter.

    For a few calls from Python at build time (a block's parameter check),
    where compiling the function and its callees with their CPython wrappers
    would cost more than every call together (on a fresh cache ~1 s before a
    first run could start compiling its kernels). Values may differ from the
    compiled function's in the last bits (integer powers, contractions): not
    for code whose result must be bit for bit the kernels'.
    """
    if not _is_dispatcher(disp):
        return disp
    if disp not in _INTERPRETED:
        f = disp.py_func
        names = f.__code__.co_names
        scope = dict(f.__globals__)
        _INTERPRETED[disp] = g = pytypes.FunctionType(f.__code__, scope, f.__name__, f.__defaults__, f.__closure__)
        for name in names:  # the callees, once each (a recursive call finds g)
            if _is_dispatcher(scope.get(name)):
                scope[name] = interpreted(scope[name])
    return _INTERPRETED[disp]
