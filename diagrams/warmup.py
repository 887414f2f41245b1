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

Kernels are shared between the two processes (:class:`Kernels`): the parent
compiles the kernels not in the cache in link order, the child, once the
loop is done (or at once when the loop is cached), from the other end; each
takes a kernel by marking it in a shared byte array, so the two meet
wherever the work splits evenly (both cores busy until the end) and a
kernel is compiled once. The parent then loads from the cache what the
child compiled. A kernel the child could not compile is left to the parent,
which reports its error as it would have alone.
"""

from __future__ import annotations

import contextlib
import ctypes
import mmap
import os
import signal
import sys
import threading
import time
from typing import Any, Callable, Iterator

from numba import typeof

from slipsim.blocks._compiled_only import compile_linkable, compiled_copy, in_cache, original

__all__ = ["Kernels", "start", "compile_kernels", "finish", "in_cache", "kill", "scalar_codegen", "WAIT_S"]

WAIT_S = 600.0  # the loop compiles in ~8 s of CPU; past this the child is stuck, not slow


def _signature(args: tuple) -> tuple:
    return tuple(typeof(a) for a in args)


class Kernels:
    """The block kernels one run links, shared between the parent and the child.

    ``flags[i]`` (a byte in memory shared across the fork): 0 free, 1 taken
    (being compiled), 2 done (compiled and stored in the cache, or given up).
    Only kernels not yet in the cache and cached by numba (``cache=True``) are
    shared; the others are the parent's, as without a child.
    """

    FREE, TAKEN, DONE = 0, 1, 2

    def __init__(self, kernels: list[Any], sig: tuple) -> None:
        self.kernels, self.sig = list(kernels), sig
        self.shared = [i for i, f in enumerate(self.kernels)
                       if hasattr(getattr(f, "_cache", None), "_cache_file") and compiled_copy(f, sig) is None]
        self.flags = mmap.mmap(-1, max(1, len(self.kernels)))  # MAP_SHARED | MAP_ANONYMOUS, all FREE

    def take(self, i: int) -> bool:
        """Claim kernel i (False: the other process has it). Two processes
        claiming at once both compile it: wasted work, never a wrong entry."""
        if self.flags[i] != self.FREE:
            return False
        self.flags[i] = self.TAKEN
        return True


@contextlib.contextmanager
def scalar_codegen() -> Iterator[None]:
    """numba's LLVM loop vectoriser off for the compiles inside (restored after).

    The run loop is scalar code over short, variable-length arrays: the
    vectoriser finds nothing worth its cost there (the loop compiles in ~8 %
    less CPU without it, the same machine speed, bit-identical logs; the
    kernels gain nothing measurable). numba reads ``config.LOOP_VECTORIZE``
    each time it optimises a module, so only compiles inside the ``with``
    are affected: a user's numba code compiled elsewhere keeps the default
    (one compiled from another thread while the loop compiles would not).
    """
    from numba.core import config

    global _scalar_depth, _scalar_before
    with _SCALAR_LOCK:  # nested or concurrent windows: the outermost restores
        if _scalar_depth == 0:
            _scalar_before = config.LOOP_VECTORIZE
            config.LOOP_VECTORIZE = 0
        _scalar_depth += 1
    try:
        yield
    finally:
        with _SCALAR_LOCK:
            _scalar_depth -= 1
            if _scalar_depth == 0:
                config.LOOP_VECTORIZE = _scalar_before


_SCALAR_LOCK = threading.Lock()
_scalar_depth, _scalar_before = 0, 1


def _die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux prctl)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def start(dispatcher: Any, args: tuple, kernels: Kernels | None = None,
          also: list[tuple[Any, tuple]] = ()) -> int | None:
    """Fork a child compiling ``dispatcher`` for the types of ``args``, then each
    (dispatcher, signature) of ``also`` not in the cache, then its share of
    ``kernels`` (pid), or None (nothing worth a second process)."""
    if sys.platform != "linux" or not hasattr(os, "fork"):
        return None
    sig = _signature(args)
    loop_cached = in_cache(dispatcher, sig)
    also = [(f, a) for f, a in also if not in_cache(f, a)]
    if loop_cached and not also and (kernels is None or len(kernels.shared) < 2):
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
            with scalar_codegen():
                if not loop_cached:
                    dispatcher.compile(sig)
                for f, a in also:
                    f.compile(a)
        except BaseException:
            code = 1
        if kernels is not None:
            _child_kernels(kernels)
        os._exit(code)
    return pid


def _child_kernels(kernels: Kernels) -> None:
    """The child's share: free kernels from the end of the link order."""
    for i in reversed(kernels.shared):
        if kernels.take(i):
            try:
                compile_linkable(kernels.kernels[i], kernels.sig)
            except BaseException:  # the parent compiles it again and reports the error
                pass
            kernels.flags[i] = Kernels.DONE


def _exited(pid: int | None) -> bool:
    """Has the child exited? (without reaping it: :func:`finish` still can)"""
    if pid is None:
        return True
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except ChildProcessError:
        return True


def compile_kernels(kernels: Kernels, pid: int | None, compile_one: Callable[[Any], Any],
                    on_kernel: Callable[[int, int, str], None] | None = None, timeout: float = WAIT_S) -> None:
    """The parent's side: ``compile_one(kernel)`` (compile or load) for every kernel,
    in order, taking the free ones and leaving those the child has taken until
    it is done with them, has exited, or ``timeout`` seconds have passed."""
    n = len(kernels.kernels)
    waiting = []
    for i, f in enumerate(kernels.kernels):
        if on_kernel is not None:
            shown = original(f).py_func  # the kernel's name, not its compiled-only copy's
            on_kernel(i, n, f"{shown.__module__}.{shown.__qualname__}")
        if kernels.take(i) or kernels.flags[i] == Kernels.DONE:
            compile_one(f)
            kernels.flags[i] = Kernels.DONE
        else:
            waiting.append(i)
    pause, deadline = 0.005, time.monotonic() + timeout
    for i in waiting:  # the child's: loaded from the cache once it has stored them
        while kernels.flags[i] != Kernels.DONE and not _exited(pid) and time.monotonic() < deadline:
            time.sleep(pause)
            pause = min(2 * pause, 0.05)
        compile_one(kernels.kernels[i])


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
