"""Compiling what a diagram's runs link, ahead of its first run (``slipsim cache warm``).

A first run from an empty cache spends seconds compiling (the run loop, its two
integrators, each block kernel: see the README's cold-start table); every later
run, in any process, loads them from the cache. :func:`precompile` does that
compile on purpose, where it costs nothing: while a container image or a
cluster node is set up, before a timed or interactive session. It runs the
diagram for a single base step (every kernel is linked by then, the loop
compiled and the stiff integrator too where the solver may switch to it), in
the same processes and with the same sharing of the two cores as a first run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from slipsim.blocks._compiled_only import compiled_copy, in_cache
from slipsim.diagrams import warmup
from slipsim.diagrams._calls import KERNEL_SIGNATURE
from slipsim.diagrams.engine import integrator_signature, link_integrator, simulate, stiff_possible
from slipsim.diagrams.integrators import integrate_explicit, integrate_ros
from slipsim.diagrams.loop import run_chunk
from slipsim.diagrams.model import Diagram
from slipsim.diagrams.plan import build_plan, kernels_of, link, new_signals, new_work, settings

__all__ = ["Precompiled", "precompile"]


@dataclass(frozen=True)
class Precompiled:
    """What :func:`precompile` found missing from the cache and compiled."""

    source: str
    kernels: int  # distinct block kernels the diagram links
    compiled: tuple[str, ...]  # those that were not in the cache (module.function)
    loop: bool  # the run loop was not in the cache (all of these are now)
    integrators: tuple[str, ...]  # integrators that were not ("explicit", "Rosenbrock")
    seconds: float  # wall time of the compile (and the one-step run)


class _Missing(NamedTuple):
    kernels: list  # those not in the cache
    total: int  # distinct kernels the diagram links
    loop: bool
    integrators: list[str]
    link_stiff: Callable[[], None]  # compile (or load) the Rosenbrock integrator for this diagram


def _missing(diagram: Diagram) -> _Missing:
    """What a run of ``diagram`` links and the cache does not hold yet."""
    plan, s = build_plan(diagram), settings(diagram)
    sig = new_signals(plan)
    work = new_work(plan, diagram, (1, 1))
    bare = link(plan, np.zeros(1, dtype=np.int64), resolve=False)
    every = kernels_of(plan)
    kernels = [f for f in every if compiled_copy(f, KERNEL_SIGNATURE.args) is None]
    loop = not in_cache(run_chunk, warmup._signature((0, 0, bare, sig, work, s)))
    isig = integrator_signature(bare, sig, work, s)
    integrators = [name for name, f, needed in (("explicit", integrate_explicit, True),
                                                ("Rosenbrock", integrate_ros, stiff_possible(work)))
                   if needed and not in_cache(f, isig)]
    return _Missing(kernels, len(every), loop, integrators, lambda: link_integrator(1, bare, sig, work, s))


def precompile(diagram: Diagram, *, progress: bool = False) -> Precompiled:
    """Compile (or find in the cache) every piece of code a run of ``diagram`` links.

    Parameters
    ----------
    diagram : Diagram
        A validated diagram (:func:`slipsim.diagrams.load`); its parameter values
        do not matter (the code depends on its block types and solver only).
        What a run at the real rates links (``simulate(continuous=True)``
        links other kernels and is not warmed).
    progress : bool
        Show the compile phase on stderr, as :func:`~slipsim.diagrams.simulate` does.

    Returns
    -------
    Precompiled
        What was missing from the cache before the call.

    Raises
    ------
    SimulationError
        The diagram's first base step fails (a NaN at t = 0): everything is
        compiled by then.
    """
    m = _missing(diagram)
    t = time.perf_counter()
    try:
        simulate(diagram, duration=diagram.base_step, progress=progress)
    finally:  # (a failure at t = 0 comes after every compile)
        if "Rosenbrock" in m.integrators:  # one step seldom takes it, and without a second process
            m.link_stiff()                   # (not Linux, or it failed) nothing compiled it
    names = tuple(f"{f.py_func.__module__}.{f.py_func.__qualname__}" for f in m.kernels)
    return Precompiled(str(diagram.source), m.total, names, m.loop, tuple(m.integrators),
                       time.perf_counter() - t)
