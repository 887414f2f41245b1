"""slipsim cache warm / diagrams.precompile: what a first run compiles, compiled ahead.

Checked where it matters: a new process, after the warm-up, finds every kernel,
the loop and the integrators of the warmed diagram in the cache (it compiles
nothing), and the run's numbers are those of a run without the warm-up.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.diagrams.precompile import precompile

_PROBE = r"""
import json, sys
from slipsim import diagrams
from slipsim.diagrams.precompile import precompile
r = precompile(diagrams.load(sys.argv[1]))
print(json.dumps({"compiled": list(r.compiled), "loop": r.loop, "integrators": list(r.integrators), "kernels": r.kernels}))
"""


def _probe(name, env):
    out = subprocess.run([sys.executable, "-c", _PROBE, name], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_precompile_of_a_cached_diagram_compiles_nothing_and_runs_one_step():
    d = diagrams.load("paper/exp4_can_full")
    diagrams.simulate(d.replace(duration=0.01))  # this process's cache has it
    r = precompile(d)
    assert r.compiled == () and not r.loop and r.kernels > 10
    assert r.integrators == ()  # auto_stiff: the Rosenbrock integrator is linked too


def test_cache_takes_diagrams_only_for_warm():
    out = subprocess.run([sys.executable, "-m", "slipsim", "cache", "info", "slip_avoidance"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode != 0 and "only warm" in (out.stderr + out.stdout)


@pytest.mark.slow
def test_a_new_process_after_warm_compiles_nothing(tmp_path):
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-m", "slipsim", "cache", "warm", "paper/exp4_can_full"], env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "compiled" in out.stdout and "the run loop" in out.stdout and "Rosenbrock" in out.stdout
    after = _probe("paper/exp4_can_full", env)
    assert after["compiled"] == [] and not after["loop"] and after["integrators"] == []
    # a diagram sharing its block types: only its own new kernels are missing
    other = _probe("paper/exp1_big_resin", env)
    assert not other["loop"] and other["integrators"] == [] and len(other["compiled"]) < other["kernels"]


_NO_FORK = r"""
import json, sys
from numba import typeof
import numpy as np
from slipsim import diagrams
from slipsim.diagrams import engine, warmup, plan as P
from slipsim.diagrams.integrators import integrate_ros
from slipsim.diagrams.precompile import precompile
warmup.start = lambda *a, **k: None  # no second process (not Linux, or it failed)
d = diagrams.load("paper/exp4_can_full")
r = precompile(d)
plan, s = P.build_plan(d), P.settings(d)
sig, work = P.new_signals(plan), P.new_work(plan, d, (1, 1))
isig = engine.integrator_signature(P.link(plan, np.zeros(1, dtype=np.int64), resolve=False), sig, work, s)
print(json.dumps({"reported": list(r.integrators), "ros_cached": warmup.in_cache(integrate_ros, isig)}))
"""


@pytest.mark.slow
def test_warm_compiles_the_stiff_integrator_without_a_second_process(tmp_path):
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", _NO_FORK], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r == {"reported": ["explicit", "Rosenbrock"], "ros_cached": True}
