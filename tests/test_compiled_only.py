"""blocks/_compiled_only.py: kernels and helpers linked without CPython wrappers, same numbers.

The copies are what the run loop links; the originals stay callable from
Python. Checked on every kernel of two shipped diagrams over generated inputs
(the address call against the Python call of the original kernel, bit for bit),
and that a user's numba function is left alone.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

from slipsim import diagrams
from slipsim.blocks import _compiled_only as co
from slipsim.diagrams._calls import KERNEL_SIGNATURE, call_kernel, kernel_address

ARGS = KERNEL_SIGNATURE.args


@njit(cache=False)
def _through_address(addr, t, x, u, p, y):
    call_kernel(addr, t, x, u, p, y)


def _kernels(name):
    for blk in diagrams.load(name).blocks.values():
        k = blk.kernel
        yield blk, k.output, k.noutputs
        if blk.nstates:
            yield blk, k.step, blk.nstates


@pytest.mark.parametrize("name", ["paper/exp1_big_resin", "paper/exp4_can_empty"])
def test_linked_copy_computes_the_same_bits(name):
    rng = np.random.default_rng(18)
    for blk, f, n_out in _kernels(name):
        k = blk.kernel
        for _ in range(3):
            # states and inputs around their initial values, loads of both signs
            x = np.asarray(k.x0, float) + rng.normal(scale=0.01, size=len(k.x0))
            u = rng.normal(scale=2.0, size=k.ninputs)
            t = float(rng.uniform(0.0, 5.0))
            y_py, y_addr = np.full(n_out, 7.0), np.full(n_out, 7.0)
            f(t, x.copy(), u, k.p.copy(), y_py)
            _through_address(kernel_address(f), t, x.copy(), u, k.p.copy(), y_addr)
            assert np.array_equal(y_py, y_addr, equal_nan=True), (blk.name, f.py_func.__qualname__)


PROBE = """
import json
from slipsim import diagrams
from slipsim.blocks import _compiled_only as co
from slipsim.blocks.paper.contact import nb_g
from slipsim.diagrams._calls import KERNEL_SIGNATURE, kernel_address
f = diagrams.load('paper/exp1_big_resin').blocks['indicator'].kernel.output
kernel_address(f)  # compiles nb_g (fresh cache) through its copy
ptr = lambda r, name: r.library.get_pointer_to_function(name)
k = co.compiled_copy(f, KERNEL_SIGNATURE.args).overloads[KERNEL_SIGNATURE.args]
g = co._COPIES[nb_g][False, False]  # the helper's lean copy: the kernel compiled lean
print(json.dumps({"routed": "get_call_template" in vars(nb_g), "copy_is_of": co.original(g) is nb_g,
                  "kernel": [ptr(k, k.fndesc.llvm_cpython_wrapper_name), ptr(k, k.fndesc.llvm_cfunc_wrapper_name)],
                  "helper": [[ptr(r, r.fndesc.llvm_cpython_wrapper_name), ptr(r, r.fndesc.llvm_cfunc_wrapper_name)]
                             for r in g.overloads.values()],
                  "original_overloads": len(nb_g.overloads)}))
"""


def test_the_copies_have_no_cpython_wrapper(tmp_path):
    """In a fresh cache: the kernel's copy keeps only its C wrapper, the helper's copy has none,
    and the helper's own dispatcher compiled nothing (no Python call)."""
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "c"))
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["routed"] and r["copy_is_of"]
    assert r["kernel"][0] == 0 and r["kernel"][1] != 0
    assert r["helper"] and all(h == [0, 0] for h in r["helper"])
    assert r["original_overloads"] == 0


def test_a_users_numba_function_is_not_routed():
    @njit
    def helper(a):
        return 2.0 * a

    @njit
    def kernel(t, x, u, p, y):
        y[0] = helper(u[0]) + t

    co._SCANNED = 0
    co.route_helpers()
    assert kernel_address(kernel) > 0
    assert "get_call_template" not in vars(helper) and "get_call_template" not in vars(kernel)
    y = np.zeros(1)
    _through_address(kernel_address(kernel), 1.0, np.zeros(0), np.array([3.0]), np.zeros(0), y)
    assert y[0] == 7.0 and helper(1.5) == 3.0


def test_copies_go_with_their_kernel():
    """A user's closure kernel and its copy are freed with the block (no process-long table)."""
    import gc

    def make(gain):
        @njit
        def out(t, x, u, p, y):
            y[0] = gain * u[0]

        return out

    k = make(2.0)
    assert kernel_address(k) > 0 and k in co._COPIES
    n = len(co._COPIES)
    del k
    gc.collect()
    assert len(co._COPIES) == n - 1


_HELPER_FIRST = r"""
import numpy as np
from numba import njit
from slipsim.blocks import _compiled_only as co
from slipsim.blocks.paper import cor_estimator as ce
co.route_helpers()

@njit(cache=False)
def caller(t, x, u, p, y):  # a compiled caller: links the kernel's helper copy (no C wrapper)
    ce._step_d(t, x, u, p, y)

a = np.zeros(8)
caller(0.0, a, a, a, a)
print("helper copy compiled")
"""

_KERNEL_AFTER = r"""
from slipsim import diagrams
d = diagrams.load("paper/exp1_big_resin").replace(duration=0.1)
r = diagrams.simulate(d)
print("ran", r.t.size)
"""


def test_a_kernel_also_called_from_compiled_code_keeps_its_c_wrapper(tmp_path):
    """A kernel called by another numba function gets a helper copy without any
    wrapper; numba's cache key holds no compile flags, so under the kernel copy's
    name it was later loaded as the kernel and the loop called a null address
    (a segfault). One process compiles the helper copy first, the next runs the
    diagram from that cache."""
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "cache"))
    for script, want in ((_HELPER_FIRST, "helper copy compiled"), (_KERNEL_AFTER, "ran")):
        r = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, (r.returncode, r.stderr[-1500:])
        assert want in r.stdout


def test_a_kernel_that_allocates_links_with_the_runtime():
    """numba refuses an allocation in a lean copy at compile time: the kernel then links its copy
    with the reference-counting runtime, and computes the same numbers as its Python call."""
    @njit
    def out(t, x, u, p, y):
        tmp = np.empty(2)  # needs numba's runtime
        tmp[0], tmp[1] = u[0], 2.0 * u[0]
        y[0] = tmp.sum() + t

    y = np.zeros(1)
    _through_address(kernel_address(out), 0.5, np.zeros(0), np.array([3.0]), np.zeros(0), y)
    ref = np.zeros(1)
    out(0.5, np.zeros(0), np.array([3.0]), np.zeros(0), ref)
    assert y[0] == ref[0] == 9.5
    assert co.compiled_copy(out, ARGS) is co.linkable(out, nrt=True)
    assert ARGS not in co.linkable(out, nrt=False).overloads  # the lean try left nothing compiled


def test_the_paper_kernels_link_lean():
    """Every kernel of exp. 1 links its lean copy (no reference counting to compile)."""
    for _, f, _ in _kernels("paper/exp1_big_resin"):
        kernel_address(f)
        assert co.compiled_copy(f, ARGS) is co.linkable(f, nrt=False), f.py_func.__qualname__


def test_interpreted_is_the_same_function_run_by_python():
    """The observer's build-time check calls the contact mechanics through the interpreter:
    the same values as the compiled function (to rounding), and nothing compiled for it."""
    from numba.core import event as ev

    from slipsim.blocks.paper.contact import ContactParams, nb_g, nb_sigma1
    from slipsim.blocks.paper.contact.tables import pack

    rng = np.random.default_rng(7)
    for _ in range(5):
        pc = pack(ContactParams(mu=float(rng.uniform(0.2, 1.2)), delta=float(rng.uniform(1e-3, 3e-3)),
                                gamma=float(rng.uniform(0.05, 0.3))))
        compiled = []

        class Seen(ev.Listener):
            def on_start(self, e):
                compiled.append(e.data["dispatcher"].py_func.__qualname__)

            def on_end(self, e):
                pass

        for f in (nb_sigma1, nb_g):
            g = co.interpreted(f)
            assert g is co.interpreted(f) and not co._is_dispatcher(g)
            for fn, ct in zip(rng.uniform(0.0, 30.0, 40), rng.uniform(-3.0, 3.0, 40)):
                with ev.install_listener("numba:compile", Seen()):
                    v = g(float(fn), float(ct), pc)
                assert v == pytest.approx(f(float(fn), float(ct), pc), rel=1e-13, abs=0.0)
        assert compiled == []


_USER_HELPERS = r"""
import json
import numpy as np
from numba import njit
from numba.core.runtime import rtsys
from slipsim.blocks import _compiled_only as co
from slipsim.diagrams._calls import KERNEL_SIGNATURE, call_kernel, kernel_address

@njit
def ident(a):  # lean-compilable: returns its argument
    return a

@njit
def fresh(u):  # allocates
    b = np.empty(3)
    b[:] = u[0]
    return b

@njit
def out(t, x, u, p, y):
    y[0] = ident(u)[0] + fresh(u)[1] + t

@njit
def many(addr, n, x, u, p, y):
    for _ in range(n):
        call_kernel(addr, 0.0, x, u, p, y)

@njit
def user(n):  # ordinary numba code, with the runtime, through the same helper
    s = 0.0
    for i in range(n):
        s += ident(np.arange(3.0) + i)[0]
    return s

fresh(np.ones(1))  # compiled from Python first, with the runtime
addr = kernel_address(out)
x, u, p, y = np.zeros(0), np.array([3.0]), np.zeros(0), np.zeros(1)
many(addr, 1, x, u, p, y)
s0 = rtsys.get_allocation_stats()
many(addr, 200, x, u, p, y)
s1 = rtsys.get_allocation_stats()
print(json.dumps({"lean_safe": co.lean_safe(out), "y": y[0], "alloc": s1.alloc - s0.alloc, "free": s1.free - s0.free,
                  "runtime_copy": co.compiled_copy(out, KERNEL_SIGNATURE.args) is co.linkable(out, nrt=True),
                  "user": user(100)}))
"""


def test_a_user_helper_keeps_the_kernel_on_the_runtime(tmp_path):
    """numba compiles a callee that does not state _nrt with its caller's, and keeps one version
    per signature: a kernel calling a user's @njit helper is never compiled lean (the helper would
    be compiled lean for every caller, or its runtime version leak in a lean kernel). Counted by
    numba's allocation statistics (NUMBA_NRT_STATS), in a fresh cache."""
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "c"), NUMBA_NRT_STATS="1")
    out = subprocess.run([sys.executable, "-c", _USER_HELPERS], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert not r["lean_safe"] and r["runtime_copy"] and r["y"] == 6.0 and r["user"] == 4950.0
    assert r["alloc"] >= 200 and r["alloc"] == r["free"]  # the helper allocates each call; nothing leaks


def test_slipsim_kernels_calling_only_slipsim_helpers_are_lean_safe():
    for _, f, _ in _kernels("paper/exp4_can_empty"):
        assert co.lean_safe(f), f.py_func.__qualname__
