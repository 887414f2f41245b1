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


class _CacheFile:
    def __init__(self, index):
        self.index = index

    def _load_index(self):
        return self.index


class _FakeKernel:
    """A cached dispatcher stand-in: compile() marks a file (who compiled it) and
    stores it in a shared 'cache' (a folder), as numba would; cached ones load."""

    def __init__(self, i, folder, delay, cached=False):
        self.i, self.folder, self.delay, self.overloads = i, folder, delay, {}
        self._cache = type("C", (), {"_cache_file": _CacheFile({("k", i): 1} if cached else {}),
                                     "_index_key": lambda _, sig, cg: ("k", i)})()
        self.targetctx = type("T", (), {"codegen": lambda _: None})()
        self.py_func = type("F", (), {"__module__": "fake", "__qualname__": f"k{i}"})

    def compile(self, sig):
        if self._cache._cache_file.index or (self.folder / f"{self.i}.done").exists():
            return  # "loaded from the cache"
        time.sleep(self.delay)
        (self.folder / f"{self.i}.{os.getpid()}").write_text("")
        (self.folder / f"{self.i}.done").write_text("")


@pytest.mark.parametrize("loop_cached", [True, False])
def test_kernels_are_shared_and_each_compiled_once(tmp_path, loop_cached):
    ks = [_FakeKernel(i, tmp_path, 0.15, cached=(i == 3)) for i in range(8)]
    kernels = warmup.Kernels(ks, (1.0,))
    assert kernels.shared == [0, 1, 2, 4, 5, 6, 7]  # the cached one is not shared
    loop = _Fake(lambda: time.sleep(0.2))
    if loop_cached:
        loop.overloads = {warmup._signature((1.0,)): object()}
    pid = warmup.start(loop, (1.0,), kernels)
    assert pid is not None
    warmup.compile_kernels(kernels, pid, lambda f: f.compile((1.0,)), timeout=60)
    assert warmup.finish(pid, timeout=60) == "done"
    compiled = sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".done"))
    assert sorted(int(n.split(".")[0]) for n in compiled) == [0, 1, 2, 4, 5, 6, 7]  # each once, none missing
    assert all(kernels.flags[i] == warmup.Kernels.DONE for i in kernels.shared)


def test_no_child_when_loop_cached_and_fewer_than_two_kernels_to_compile(tmp_path):
    loop = _Fake(lambda: None)
    loop.overloads = {warmup._signature((1.0,)): object()}
    kernels = warmup.Kernels([_FakeKernel(0, tmp_path, 0.0), _FakeKernel(1, tmp_path, 0.0, cached=True)], (1.0,))
    assert warmup.start(loop, (1.0,), kernels) is None
