"""The loop's compile in a second process (diagrams/warmup.py) never hangs a run
and never outlives it: a stuck child is killed after the timeout, a failing one
reported, Ctrl-C kills it, and it dies with its parent."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from slipsim.diagrams import warmup

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="the second process is forked on Linux only")


class _Fake:
    """A dispatcher stand-in: not compiled, not cached; compile() does what it is told."""

    def __init__(self, action):
        self.overloads = {}
        self._cache = None
        self.action = action

    def compile(self, sig):
        self.action()


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] == "Z"  # a zombie has finished
    except FileNotFoundError:
        return True


def test_done_and_failed():
    assert warmup.finish(warmup.start(_Fake(lambda: None), (1.0,)), timeout=60) == "done"
    assert warmup.finish(warmup.start(_Fake(lambda: 1 / 0), (1.0,)), timeout=60) == "failed"
    assert warmup.finish(None) is None


def test_stuck_child_is_killed_after_the_timeout():
    pid = warmup.start(_Fake(lambda: time.sleep(1000)), (1.0,))
    t0 = time.monotonic()
    assert warmup.finish(pid, timeout=0.3) == "killed"
    assert time.monotonic() - t0 < 10
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)  # reaped: no zombie left


def test_interrupt_while_waiting_kills_the_child(monkeypatch):
    pid = warmup.start(_Fake(lambda: time.sleep(1000)), (1.0,))

    def interrupt(_):
        raise KeyboardInterrupt

    monkeypatch.setattr(warmup.time, "sleep", interrupt)
    with pytest.raises(KeyboardInterrupt):
        warmup.finish(pid, timeout=60)
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)


def test_child_has_its_own_session():
    r, w = os.pipe()

    def report():
        os.write(w, str(os.getsid(0)).encode())

    pid = warmup.start(_Fake(report), (1.0,))
    assert warmup.finish(pid, timeout=60) == "done"
    os.close(w)
    assert int(os.read(r, 64)) == pid != os.getsid(0)
    os.close(r)


def test_child_dies_with_its_parent():
    code = ("import importlib.util, os, time\n"  # warmup.py alone: no slipsim import to wait for
            f"spec = importlib.util.spec_from_file_location('w', {warmup.__file__!r})\n"
            "w = importlib.util.module_from_spec(spec); spec.loader.exec_module(w)\n"
            "class F:\n"
            "    overloads = {}; _cache = None\n"
            "    def compile(self, sig): time.sleep(1000)\n"
            "print(w.start(F(), (1.0,)), flush=True)\n"
            "time.sleep(0.5)\n"
            "os._exit(0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    pid = int(out.stdout.split()[0])
    deadline = time.monotonic() + 20
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _gone(pid)
