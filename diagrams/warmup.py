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

Robustness: the child writes the cache as every process does (each file to a
unique temporary, then renamed; numba treats an index naming a data file not
written yet as a miss), so a child killed at any instant leaves no entry that
loads wrong, only a temporary file the cache's prune removes later. The
parent never waits for a child forever: :func:`finish` gives up after
``timeout`` seconds (a child stuck, e.g. on a lock held at the fork) and kills
it; an exception in the parent (Ctrl-C) kills it too (:func:`kill`), and the
child is killed by the kernel if the parent dies (``PR_SET_PDEATHSIG``). In
each case the parent compiles the loop itself. The child runs in a session of
its own (``setsid``): a scheduler that shares CPU per session (Linux autogroup)
then gives it its own share next to the parent's, as two independent
processes would have on a loaded machine; on an idle machine it changes nothing.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import time
from typing import Any

from numba import typeof

__all__ = ["start", "finish", "kill", "WAIT_S"]

WAIT_S = 600.0  # the loop compiles in ~8 s of CPU; past this the child is stuck, not slow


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


def _die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux prctl)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def start(dispatcher: Any, args: tuple) -> int | None:
    """Fork a child compiling ``dispatcher`` for the types of ``args`` (pid), or None."""
    if sys.platform != "linux" or not hasattr(os, "fork"):
        return None
    sig = _signature(args)
    if _cached(dispatcher, sig):
        return None
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: compile, store in the cache, leave without any exit handler
        code = 0
        try:
            _die_with_parent()
            if os.getppid() != parent:  # the parent died before prctl took effect
                os._exit(1)
            os.setsid()
            dispatcher.compile(sig)
        except BaseException:
            code = 1
        os._exit(code)
    return pid


def kill(pid: int | None) -> None:
    """Kill and reap the child of :func:`start` (nothing if None or already gone)."""
    if pid is None:
        return
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass


def finish(pid: int | None, timeout: float = WAIT_S) -> str | None:
    """Wait for the child of :func:`start`: ``"done"``, ``"failed"``, ``"killed"`` (it
    outlived ``timeout`` seconds) or None (no child). Only ``"done"`` means the
    loop is in the cache; otherwise the caller compiles it. An exception while
    waiting (Ctrl-C) kills the child and propagates."""
    if pid is None:
        return None
    deadline = time.monotonic() + timeout
    pause = 0.005
    try:
        while True:
            try:
                done, status = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere
                return "failed"
            if done:
                return "done" if os.waitstatus_to_exitcode(status) == 0 else "failed"
            if time.monotonic() >= deadline:
                kill(pid)
                return "killed"
            time.sleep(pause)
            pause = min(2 * pause, 0.1)
    except BaseException:
        kill(pid)
        raise
