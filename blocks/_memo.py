"""Results of slow pure-Python computations kept in slipsim's cache, bit-exact.

A warm start should not import ``scipy.optimize`` to find the contact's k(ζ)
again, nor rebuild the limit-surface quadrature table it built last time.
:func:`disk_memo` stores a function's result under the cache directory of
:mod:`slipsim.blocks._numba_cache` (same private directory, same writer),
keyed by the exact arguments (``float.hex``), the function's source stamp (its
file and every slipsim module it imports, as for compiled code) and the
numpy/scipy versions. A hit returns the stored bits; anything else (a miss, a
changed source, an unreadable or foreign file, an unusable cache directory)
computes the result as if there were no memo. A miss first looks for the same
entry in the results shipped with the install (:mod:`slipsim.blocks._shipped_cache`,
read-only) and keeps a copy.

Files: ``<cache>/memo/<module>.<function>/<stamp>-<key>.npz``, read with
``allow_pickle=False`` (numbers and float arrays only, never code). Writing an
entry removes that function's entries of other stamps (the memo cleans up
after itself); at most :data:`MAX_ENTRIES` per function are written. The
cache's prune treats the memo as the compiled code (:func:`folder_stamp`):
stale entries, dead writers' temporaries and the least recently used entries
beyond the size bound go; a hit touches its file.
"""

from __future__ import annotations

import functools
import hashlib
import io
import os
import sys
import zipfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["MAX_ENTRIES", "disk_memo", "folder_stamp", "memo_dir"]

MAX_ENTRIES = 512  # per function: past this (e.g. a Monte-Carlo over ζ) results are computed, not stored


def memo_dir(fn: Callable) -> Path:
    """The folder of ``fn``'s entries (not created)."""
    from slipsim.blocks._numba_cache import cache_dir

    from slipsim.blocks._cache_clean import MEMO

    return cache_dir() / MEMO / f"{fn.__module__}.{fn.__qualname__}"


def _key(args: tuple) -> str:
    parts = []
    for a in args:
        if isinstance(a, (bool, np.bool_)) or not isinstance(a, (int, float, np.integer, np.floating)):
            raise TypeError(f"disk_memo: arguments must be numbers, got {a!r}")
        parts.append(float(a).hex())
    return hashlib.sha256(",".join(parts).encode()).hexdigest()[:24]


def _versions() -> str:
    import scipy

    return f"numpy {np.__version__} scipy {scipy.__version__} python {sys.version_info[:2]}"


def _stamp(fn: Callable) -> str:
    return _module_stamp(fn.__module__, fn.__code__.co_filename)


def _module_stamp(module: str, path: str) -> str:
    from slipsim.blocks._numba_cache import source_stamp

    return hashlib.sha256((source_stamp(module, path) + _versions()).encode()).hexdigest()[:24]


def folder_stamp(folder: str) -> str | None:
    """The current stamp of the entries in the memo folder named ``folder``
    (``<module>.<function>``), None if no slipsim module of that name exists.

    The module is found without importing it; the prune
    (:mod:`slipsim.blocks._cache_clean`) removes the entries of other stamps, as
    :func:`disk_memo` does on a write.
    """
    from slipsim.blocks._numba_cache import _module_file

    module = folder.rpartition(".")[0]  # memoised functions are module-level: no dot in the function's name
    if not module.startswith("slipsim."):
        return None
    path = _module_file(module)
    return _module_stamp(module, path) if path is not None else None


def _pack(value: Any) -> bytes:
    """A float, or a tuple of floats and float arrays, as npz bytes."""
    items = value if isinstance(value, tuple) else (value,)
    arrays = {}
    for i, v in enumerate(items):
        if isinstance(v, np.ndarray):
            if v.dtype != np.float64:
                raise TypeError("disk_memo: arrays must be float64")
            arrays[f"a{i}"] = v
        elif isinstance(v, float):
            arrays[f"f{i}"] = np.float64(v)
        else:
            raise TypeError(f"disk_memo: results must be floats or float arrays, got {type(v).__name__}")
    arrays["tuple"] = np.bool_(isinstance(value, tuple))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _unpack(path: Path) -> Any:
    with np.load(path, allow_pickle=False) as z:
        names = [n for n in z.files if n != "tuple"]
        names.sort(key=lambda n: int(n[1:]))
        items = []
        for n in names:
            v = z[n]
            if n[0] == "f":
                items.append(float(v))
            else:
                v.setflags(write=False)  # as the computed tables: shared, never written
                items.append(v)
        return tuple(items) if bool(z["tuple"]) else items[0]


def _shipped(folder: Path, name: str) -> Any | None:
    """The entry ``name`` from the results shipped with the install
    (:mod:`slipsim.blocks._shipped_cache`), None if there is none."""
    from slipsim.blocks._numba_cache import cache_dir
    from slipsim.blocks._shipped_cache import memo_file

    try:
        f = memo_file(folder / name, cache_dir())
        return None if f is None else _unpack(f)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def _store(folder: Path, stamp: str, name: str, value: Any) -> None:
    from slipsim.blocks._cache_clean import _is_tmp
    from slipsim.blocks._numba_cache import _make_private, write_private

    _make_private(folder.parent)
    _make_private(folder)
    entries = os.listdir(folder)
    for e in entries:  # entries of an older source: never read again (not another writer's temporary)
        if not e.startswith(stamp + "-") and not _is_tmp(e):
            try:
                os.unlink(folder / e)
            except OSError:
                pass
    if sum(e.startswith(stamp + "-") for e in entries) < MAX_ENTRIES:
        write_private(folder / name, _pack(value))


def disk_memo(fn: Callable) -> Callable:
    """Decorator: ``fn(*numbers)`` memoised on disk (see the module docstring).

    ``fn`` must be pure, take numbers only and return a float or a tuple of
    floats and float64 arrays (arrays come back read-only). A process keeps
    what it has read or computed (``functools.lru_cache``). It must be a
    module-level function: its folder's name gives the module (:func:`folder_stamp`).
    """
    if "." in fn.__qualname__:
        raise TypeError(f"disk_memo: {fn.__qualname__} is not a module-level function")

    @functools.lru_cache(maxsize=64)
    @functools.wraps(fn)
    def memoised(*args):
        try:
            folder, stamp = memo_dir(fn), _stamp(fn)
            name = f"{stamp}-{_key(args)}.npz"
        except (OSError, TypeError):  # no usable cache: just compute
            return fn(*args)
        try:
            value = _unpack(folder / name)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # a miss, or an entry not of ours
            pass
        else:
            try:  # touched as numba's index on a load: the cache's size bound drops the least recently used
                os.utime(folder / name, follow_symlinks=False)
            except OSError:
                pass
            return value
        value = _shipped(folder, name)
        if value is None:
            value = fn(*args)
        try:
            _store(folder, stamp, name, value)
        except (OSError, TypeError):
            pass
        return value

    memoised.uncached = fn
    return memoised
