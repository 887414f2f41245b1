"""Kernels linked by address into one compiled loop (diagrams/_calls.py, plan.py, warmup.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from numba import njit

from slipsim import diagrams
from slipsim.diagrams._calls import call_kernel, kernel_address
from slipsim.diagrams.plan import build_plan, link, new_signals, new_work, settings


@njit(cache=False)
def _through_address(addr, t, x, u, p, y):
    call_kernel(addr, t, x, u, p, y)


def _closure_kernel(gain):
    @njit
    def out(t, x, u, p, y):  # a closure: could not be imported by name by the old generated module
        for i in range(y.size):
            y[i] = gain * p[i] * u[i] + x[i] - t

    return out


@pytest.mark.parametrize("seed", range(5))
def test_call_by_address_equals_direct_call(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    k = _closure_kernel(float(rng.normal()))
    x, u, p = (rng.normal(size=n) for _ in range(3))
    t = float(rng.uniform(-5, 5))
    y_direct, y_addr = np.zeros(n), np.full(n, np.nan)
    k(t, x, u, p, y_direct)
    _through_address(kernel_address(k), t, x, u, p, y_addr)
    assert np.array_equal(y_direct, y_addr)


def test_kernel_address_rejects_non_kernels():
    with pytest.raises(TypeError, match="not a numba-compiled function"):
        kernel_address(lambda t, x, u, p, y: None)

    @njit
    def returns_value(t, x, u, p, y):
        return 1.0

    with pytest.raises(TypeError, match="returns float64"):
        kernel_address(returns_value)


CHAIN = """\
    duration: 0.5
    base_step: 0.01
    blocks:
      src: {type: step, params: {t_step: 0.1, initial: 0.0, final: 1.0}}
      lag: {type: lag, params: {tau: 0.05, k: 1.0}}
      lagd: {type: lag, dt: 0.02, params: {tau: 0.05, k: 2.0}}
    connections:
      - src.y -> lag.u, lagd.u
    """


def test_one_plan_many_parameter_sets_through_the_seam():
    """The batch seam: build and link once, rerun with other parameter vectors."""
    from slipsim.diagrams.engine import run

    d = diagrams.load(textwrap.dedent(CHAIN), name="chain.yaml")
    plan = build_plan(d)
    s = settings(d)
    names = ["lag.y", "lagd.y"]
    layout = link(plan, np.array([plan.y_index[n] for n in names]))
    for gain in (0.5, 1.0, 3.0):
        other = d.with_params({"lag.k": gain})
        sig = new_signals(plan)
        sig.P[:] = build_plan(other).P  # same layout, other values
        work = new_work(plan, d, (s.nsteps // s.log_every + 1, len(names)))
        code, _ = run(layout, sig, work, s)
        ref = diagrams.simulate(other)
        assert code == 0
        assert np.array_equal(work.LOG[:, 0], ref["lag.y"]) and np.array_equal(work.LOG[:, 1], ref["lagd.y"])
        assert abs(work.LOG[-1, 0] - gain) < 1e-3 * gain  # the lag settled at its gain


@pytest.mark.slow
def test_second_diagram_of_known_types_compiles_nothing(tmp_path):
    """A fresh cache: the first diagram compiles; a second one with the same block
    types (another file, other parameters and rates) loads every kernel and the loop.

    Compiling is seen where it lands, in numba's cache data files (the kernels compile as
    wrapper-free copies, partly in the loop's compile process: the original
    dispatchers' own miss counters see none of it); the memo's files are not code.
    """
    probe = textwrap.dedent("""
        import json, sys
        from slipsim import diagrams
        from slipsim.blocks._compiled_only import compiled_copy
        from slipsim.diagrams import _calls, plan, warmup
        d = diagrams.load(sys.argv[1]).replace(duration=0.05)
        uncached = [f for f in plan.kernels_of(plan.build_plan(d))
                    if compiled_copy(f, _calls.KERNEL_SIGNATURE.args) is None]
        diagrams.simulate(d)
        print(json.dumps({"uncached": len(uncached), "types": sorted({s.type for s in d.specs.values()})}))
    """)
    cache = tmp_path / "cache"
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(cache))

    def code_files():  # compiled code (an index is also rewritten when an entry is only used)
        return {(str(f), f.stat().st_mtime_ns) for f in cache.rglob("*.nbc")}

    out, files = [], []
    for name in ("slip_avoidance", str(diagrams.shipped("exp2_small_resin"))):
        r = subprocess.run([sys.executable, "-c", probe, name], env=env, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stderr
        out.append(json.loads(r.stdout.strip().splitlines()[-1]))
        files.append(code_files())
    assert set(out[1]["types"]) <= set(out[0]["types"])
    assert out[0]["uncached"] > 0 and files[0]  # the first run compiled and cached
    assert out[1]["uncached"] == 0 and files[1] == files[0]  # the second wrote no compiled code


def test_progress_separates_compiling_from_simulating(monkeypatch):
    """A 100 s compile must not enter the simulation's estimate of the time left."""
    import io

    from slipsim.diagrams import progress as pr

    clock = [0.0]
    monkeypatch.setattr(pr.time, "perf_counter", lambda: clock[0])
    out = io.StringIO()
    bar = pr.Progress(True, total=10.0, delay=1.0, stream=out)
    bar.compiling(0, 2, "slipsim.blocks.paper.slider._output")  # within the delay: silent
    assert out.getvalue() == ""
    clock[0] = 100.0
    bar.compiling(1, 2, "slipsim.blocks.paper.pi._pi_step")
    bar.waiting("the run loop (in a second process)")
    assert bar.start_simulating() == 100.0
    clock[0] = 102.0
    bar.update(5.0)  # half the simulated time after 2 s of simulating
    bar.close()
    text = out.getvalue()
    assert "compiling  [  2/2 kernels]" in text and "the run loop" in text and "compiled in 100.0 s" in text
    sim = text[text.index("simulating"):]
    assert "2.0 s elapsed" in sim and "~ 2.0 s left" in sim
    assert text.index("compiled in") < text.index("simulating")


def test_quiet_progress_writes_nothing():
    import io

    from slipsim.diagrams.progress import Progress

    out = io.StringIO()
    bar = Progress(False, total=1.0, delay=0.0, stream=out)
    bar.compiling(0, 1, "k")
    bar.start_simulating()
    bar.update(1.0)
    bar.close()
    assert out.getvalue() == ""


@pytest.mark.slow
def test_a_fresh_compile_specialises_no_function_on_constants(tmp_path):
    """numba compiles a function once per distinct literal argument: the loop and the
    contact kernels pass no constants to compiled functions (row() had 10 copies)."""
    code = textwrap.dedent("""
        import sys
        from numba.core.registry import CPUDispatcher
        import numpy as np
        from slipsim import diagrams
        from slipsim.diagrams import engine, integrators, loop, plan as P
        d = diagrams.load("slip_avoidance").replace(duration=0.01)
        plan = P.build_plan(d)  # compiled here, not in simulate()'s second process
        s, sig = P.settings(d), P.new_signals(plan)
        work = P.new_work(plan, d, (s.nsteps // s.log_every + 1, len(d.log)))
        lay = P.link(plan, np.array([plan.y_index[n] for n in d.log], dtype=np.int64))
        engine.link_integrator(1, lay, sig, work, s)  # both integrators compiled here too
        code, _ = engine.run(lay, sig, work, s)  # links the explicit one
        assert code == 0 and lay.fint[0] != 0 and lay.fint[1] != 0
        assert len(loop.run_chunk.overloads) == 1
        assert len(integrators.integrate_explicit.overloads) == len(integrators.integrate_ros.overloads) == 1
        many = []
        for name, m in list(sys.modules.items()):
            if name.startswith(("slipsim.diagrams", "slipsim.blocks.paper.contact")):
                for k, v in vars(m).items():
                    if isinstance(v, CPUDispatcher) and v.__module__ == name and len(v.overloads) > 1:
                        many.append(f"{name}.{k}: {len(v.overloads)}")
        print("MANY", many)
    """)
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "MANY []"
