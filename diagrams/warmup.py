"""Compiling the run loop in a second process while the block kernels compile here.

On a fresh cache the loop (:mod:`slipsim.diagrams.loop`, about half of a cold
start's compile time) and the block kernels are independent: the loop calls
kernels by address, so it compiles from the argument *types* alone. When the
loop is not in the cache yet, :func:`start` forks a child (Linux only) that
compiles it and stores it in the cache, and returns at once; the caller
compiles the kernels meanwhile, then :func:`finish` waits for the child, and the
next call of ``run_chunk`` loads the loop from the cache. On any other
platform, or when the loop is cached, nothing is forked and the loop compiles
(or loads) in this process as before.
"""

from __future__ import annotations

import os
import sys
from typing import Any

from numba import typeof

__all__ = ["start", "finish"]


def _signature(args: tuple) -> tuple:
    return tuple(typeof(a) for a in args)


def _cached(dispatcher: Any, sig: tuple) -> bool:
    """Is ``dispatcher`` compiled, or in the cache, for ``sig``? (never compiles)"""
    if sig in dispatcher.overloads:
        return True
    cache = getattr(dispatcher, "_cache", None)
    try:
        return cache is not None and cache.load_overload(sig, dispatcher.targetctx) is not None
    except Exception:  # an unreadable entry: let the ordinary path compile it
        return False


def start(dispatcher: Any, args: tuple) -> int | None:
    """Fork a child compiling ``dispatcher`` for the types of ``args`` (pid), or None."""
    if sys.platform != "linux" or not hasattr(os, "fork"):
        return None
    sig = _signature(args)
    if _cached(dispatcher, sig):
        return None
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: compile, store in the cache, leave without any exit handler
        code = 0
        try:
            dispatcher.compile(sig)
        except BaseException:
            code = 1
        os._exit(code)
    return pid


def finish(pid: int | None) -> None:
    """Wait for the child of :func:`start` (its failure only means the caller compiles)."""
    if pid is not None:
        os.waitpid(pid, 0)
