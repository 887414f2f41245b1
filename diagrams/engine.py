"""The multi-rate fixed-step simulator (DESIGN §6): :func:`simulate`.

Semantics (those of a fixed-step multi-rate Simulink model):

* a base step ``h`` (``Diagram.base_step``); every discrete block's dt is an
  integer multiple ``ticks · h`` and its sample hits are the steps ``k`` with
  ``k % ticks == 0``;
* at each major step ``t_k = k h``: block outputs in a static order (topological
  sort of the direct-feedthrough graph, computed once); continuous blocks always,
  discrete blocks at their hits, held in between (zero-order hold); then every
  discrete block at its hit updates its state ``x ← step(t_k, x, u)``; then all
  continuous states are integrated together as one ODE over ``[t_k, t_k + h]``
  with the discrete outputs held, by an adaptive integrator with error control
  ``atol + rtol |x|`` per component (:class:`~slipsim.diagrams.model.SolverOptions`,
  :mod:`slipsim.diagrams.integrators`): by default the L-stable Rosenbrock 2(3)
  of ode23s with Jacobian reuse (the plant is stiff), with an explicit
  Bogacki-Shampine 3(2) fallback for steps that straddle a kink;
* first-same-as-last across base steps: when no held input of the continuous
  part changed, the last derivative evaluation of a step starts the next;
* inside the integration only the outputs that reach a continuous block's
  derivative are re-evaluated;
* logged outputs are recorded at ``t_k`` (every ``log_every`` steps) including
  ``t = duration``;
* a NaN or Inf in any output or state stops the run: :class:`SimulationError`
  names the time, block and signal.

The pieces, one job each: :mod:`~slipsim.diagrams.plan` flattens the diagram
into arrays and links the block kernels by address;
:mod:`~slipsim.diagrams.loop` (with :mod:`~slipsim.diagrams.evaluate` and
:mod:`~slipsim.diagrams.integrators`) is the compiled loop, one module for
every diagram; :mod:`~slipsim.diagrams.result` holds the logged signals;
:mod:`~slipsim.diagrams.progress` the display. Every kernel and the loop are
compiled once per machine and kept in slipsim's private cache
(:mod:`slipsim.blocks._numba_cache`); nothing is generated as source text.
"""

from __future__ import annotations

import os
import time
from contextlib import nullcontext
from typing import Any, Mapping

import numpy as np
from numba import typeof, types

from slipsim.blocks._numba_cache import cache_dir
from slipsim.diagrams import warmup
from slipsim.diagrams._calls import KERNEL_SIGNATURE, internal_address, kernel_address
from slipsim.diagrams.integrators import TABLEAUS, integrate_explicit, integrate_ros
from slipsim.diagrams.loop import INTEGRATOR_UNLINKED, Layout, Settings, Signals, Work, run_chunk
from slipsim.diagrams.model import Diagram
from slipsim.diagrams.plan import Plan, build_plan, kernels_of, link, new_signals, new_work, settings
from slipsim.diagrams.progress import Progress
from slipsim.diagrams.result import Result, _plain, versions

__all__ = ["simulate", "run", "failure", "stiff_possible", "integrator_signature", "link_integrator", "Result", "SimulationError", "LogTooLarge", "cache_dir", "TABLEAUS", "MAX_LOG_BYTES"]


class SimulationError(RuntimeError):
    """The run stopped: non-finite value, or the integrator could not proceed.

    ``t`` (s), ``block`` and ``signal`` name where (``signal`` may be a state).
    Subclass of RuntimeError, not ValueError: the diagram was valid.
    """

    def __init__(self, message: str, t: float, block: str = "", signal: str = "") -> None:
        super().__init__(message)
        self.t, self.block, self.signal = t, block, signal


class LogTooLarge(SimulationError):
    """Refused before the run: the log would not fit the memory limit
    (``SLIPSIM_MAX_LOG_GIB``, default :data:`MAX_LOG_BYTES`)."""


MAX_LOG_BYTES = 4 * 2**30  # the log array is allocated whole, before the run


def _check_log_size(nlog: int, nsig: int, diagram: Diagram) -> None:
    """Refuse a log that needs more than the limit, naming the figure and the way out."""
    limit = float(os.environ.get("SLIPSIM_MAX_LOG_GIB", MAX_LOG_BYTES / 2**30)) * 2**30
    need = 8.0 * nlog * max(nsig, 1)
    if need > limit:
        raise LogTooLarge(
            f"{diagram.source}: the log would need {need / 2**30:.3g} GiB ({nlog:.4g} samples x {nsig} signals x 8 bytes), "
            f"above the {limit / 2**30:g} GiB limit (SLIPSIM_MAX_LOG_GIB): log less often (log_step), "
            f"fewer signals (log) or a shorter duration", 0.0,
        )


def run(layout: Layout, sig: Signals, work: Work, s: Settings,
        progress: Progress | None = None) -> tuple[int, float | None]:
    """Run the compiled loop over every base step (in chunks, for the display).

    Links the integrators not linked yet when the run first needs them (the
    stiff one: its compile, if any, is then part of the run's time).
    Returns (failure code, 0 = done; seconds of the first chunk). ``sig`` holds
    the final state and ``work.LOG`` the log afterwards; on a failure
    ``work.fail`` says where (:func:`failure` turns it into a SimulationError).
    """
    chunk = max(1000, (s.nsteps + 1) // 100)
    k, code, first = 0, 0, None
    if layout.fint[0] == 0:
        link_integrator(0, layout, sig, work, s)
    while k <= s.nsteps:
        k1 = min(s.nsteps + 1, k + chunk)
        tc = time.perf_counter()
        try:
            code = run_chunk(k, k1, layout, sig, work, s)
            if code == INTEGRATOR_UNLINKED:  # the first step that needs it: link it, resume that step
                with progress.compiling_midway("the stiff integrator (first use)") if progress else nullcontext():
                    for i in (0, 1) if stiff_possible(work) else (0,):
                        if layout.fint[i] == 0:
                            link_integrator(i, layout, sig, work, s)
                code = run_chunk(int(work.fail[0]), k1, layout, sig, work, s)
        except ZeroDivisionError:  # numba's float division checks (e.g. a duration**2 that underflows)
            raise SimulationError(
                f"between t = {k * s.h:.6g} s and {min(k1, s.nsteps) * s.h:.6g} s: a block's equations divided "
                f"by zero (a parameter extremely small or large?)", k * s.h,
            ) from None
        if first is None:
            first = time.perf_counter() - tc
        if code != 0:
            break
        k = k1
        if progress is not None:
            progress.update(min(k, s.nsteps) * s.h)
    return code, first


def stiff_possible(work: Work) -> bool:
    """May the run take the Rosenbrock integrator? (solver mode 1, 2 or 3; mode 0,
    explicit without stiff switching, never does)"""
    return bool(work.method[0] != 0)


def integrator_signature(layout: Layout, sig: Signals, work: Work, s: Settings) -> tuple:
    """The argument types of the loop's integrators (t0, t1, xc, L, V, W, S, max_sub)."""
    return (types.float64, types.float64, typeof(work.xc), typeof(layout), typeof(sig), typeof(work), typeof(s),
            types.int64)


def link_integrator(i: int, layout: Layout, sig: Signals, work: Work, s: Settings) -> None:
    """``layout.fint[i]`` = the address of integrator i (0 explicit, 1 Rosenbrock),
    compiled or loaded from the cache (:mod:`slipsim.diagrams.integrators`)."""
    with warmup.scalar_codegen():  # as the loop (its code, called by address)
        layout.fint[i] = internal_address((integrate_explicit, integrate_ros)[i], integrator_signature(layout, sig, work, s))


def simulate(
    diagram: Diagram,
    *,
    duration: float | None = None,
    continuous: bool = False,
    progress: bool = False,
    inputs: Mapping[str, Any] | None = None,
) -> Result:
    """Run a diagram in time.

    Parameters
    ----------
    diagram : Diagram
        A validated diagram (:func:`diagrams.load`).
    duration : float, optional
        Simulated time (s); default ``diagram.duration``.
    continuous : bool
        Rebuild every block with dt = 0 (the continuous idealisation: discrete
        controllers become their continuous forms) and integrate the whole loop
        as one ODE with the same adaptive integrator; outputs still logged at the
        base step. A block whose type has no continuous form (the supervisor's
        mode latch) keeps its rate (``meta["kept_discrete"]`` names them).
    progress : bool
        Show on stderr the compiling phase (when kernels are compiled rather
        than loaded from the cache) and a simulation progress bar, each only
        when it lasts more than ~1 s.
    inputs : mapping, optional
        Samples played into block inputs, ``{"block.input": (t, y)}`` (see
        :func:`slipsim.diagrams.inputs.with_inputs`): each replaces that input's
        driver by a ``recorded`` block at the rate of the block it feeds.

    Returns
    -------
    Result

    Raises
    ------
    SimulationError
        A NaN/Inf appeared (time, block and signal named) or the integrator
        could not meet its tolerance.
    CacheError
        The compiled-code cache directory is not private (an ``OSError``).
    """
    if duration is not None:
        diagram = diagram.replace(duration=duration)
    if inputs:
        from slipsim.diagrams.inputs import with_inputs

        diagram = with_inputs(diagram, inputs)
    bar = Progress(progress, diagram.duration)
    t_build = time.perf_counter()
    plan = build_plan(diagram, continuous=continuous)
    s = settings(diagram)
    log_names = list(diagram.log)
    _check_log_size(s.nsteps // s.log_every + 1, len(log_names), diagram)
    sig = new_signals(plan)
    work = new_work(plan, diagram, (s.nsteps // s.log_every + 1, len(log_names)))
    log_idx = np.array([plan.y_index[n] for n in log_names], dtype=np.int64)
    layout, t_linked = _compile(plan, log_idx, sig, work, s, bar)
    compile_s = bar.start_simulating()
    t_run = time.perf_counter()
    try:
        code, first = run(layout, sig, work, s, bar)
    except SimulationError as exc:
        bar.close()
        raise SimulationError(f"{diagram.source}: {exc}", exc.t) from None
    bar.close()
    t_end = time.perf_counter()
    if code != 0:
        raise failure(code, work.fail, plan, s.h, diagram, sig.X, sig.DX)
    timing = {"plan_and_link_kernels": t_linked - t_build, "compile_or_load": compile_s,
              "first_chunk": first, "run": t_end - t_run}
    return _result(diagram, plan, s, work, log_names, continuous, timing)


def _compile(plan: Plan, log_idx: np.ndarray, sig: Signals, work: Work, s: Settings,
             bar: Progress) -> tuple[Layout, float]:
    """Compile (or load from the cache) everything the run links: the layout,
    and when the kernels were linked (``time.perf_counter``).

    On a fresh cache the loop and the integrators compile in a second process
    while the kernels compile in both (:mod:`slipsim.diagrams.warmup`).
    """
    kernels = warmup.Kernels(kernels_of(plan), KERNEL_SIGNATURE.args)
    bare = link(plan, log_idx, resolve=False)
    isig = integrator_signature(bare, sig, work, s)
    # the integrators too; the stiff one where the solver may switch to it (else linked on first need)
    integrators = [(integrate_explicit, isig)] + ([(integrate_ros, isig)] if stiff_possible(work) else [])
    child = warmup.start(run_chunk, (0, 0, bare, sig, work, s), kernels, also=integrators)
    try:
        warmup.compile_kernels(kernels, child, kernel_address, on_kernel=bar.compiling)
        layout = link(plan, log_idx)  # every kernel compiled or loaded: addresses only
    except BaseException:  # a kernel that does not compile, Ctrl-C: the child is not left running
        warmup.kill(child)
        raise
    t_linked = time.perf_counter()
    if child is not None:
        bar.waiting("the second process (the run loop, kernels)")
    warmup.finish(child)
    link_integrator(0, layout, sig, work, s)
    if stiff_possible(work) and warmup.in_cache(integrate_ros, isig):  # compiled by the child (or before)
        link_integrator(1, layout, sig, work, s)
    with warmup.scalar_codegen():  # as in the child, if the loop compiles here
        run_chunk(0, 0, layout, sig, work, s)  # loads (or compiles) the loop, runs no step
    return layout, t_linked


def _result(diagram: Diagram, plan: Plan, s: Settings, work: Work, log_names: list[str],
            continuous: bool, timing: dict[str, Any]) -> Result:
    LOG = work.LOG
    signals = {n: LOG[:, i] for i, n in enumerate(log_names)}
    units = {n: diagram.signal_unit(n) for n in log_names}
    tvec = np.arange(LOG.shape[0]) * (s.h * s.log_every)
    stats = work.stats
    meta = {
        "source": diagram.source,
        "diagram_text": diagram.text,
        "diagram": diagram.to_dict(),
        "parameters": diagram.resolved_params() if not continuous else {
            n: {"type": b.block_type, **{k2: _plain(v) for k2, v in b.param_values.items()}, "dt": b.kernel.dt}
            for n, b in plan.blocks.items()
        },
        # what the file gave (a preset such as a contact 'object' sets the values
        # not given; the resolved dict above lists the blocks' defaults for those)
        "parameters_given": {n: {k: _plain(v) for k, v in sp.params.items()} for n, sp in diagram.specs.items()},
        "seed": diagram.seed,
        "duration": diagram.duration,
        "base_step": s.h,
        "log_step": s.h * s.log_every,
        "continuous": continuous,
        "kept_discrete": plan.kept_discrete,  # blocks without a continuous form (continuous=True)
        "solver": dict(vars(diagram.solver)) if hasattr(diagram.solver, "__dict__") else str(diagram.solver),
        "versions": versions(),
        "timing_s": timing,
        "integrator": {
            "substeps": int(stats[0]), "rejected": int(stats[1]), "rhs_evaluations": int(stats[2]),
            "rosenbrock_substeps": int(stats[3]), "rosenbrock_base_steps": int(stats[4]),
        },
    }
    return Result(tvec, signals, units, meta)


def failure(code: int, fail: np.ndarray, plan: Plan, h: float, diagram: Diagram, X: np.ndarray, DX: np.ndarray) -> SimulationError:
    k, i = int(fail[0]), int(fail[1])
    t = k * h
    if code == 1:
        name = plan.y_names[i]
        blk, sig = name.split(".", 1)
        return SimulationError(f"{diagram.source}: t = {t:.6g} s: block '{blk}' output '{sig}' is not finite (NaN or Inf)", t, blk, sig)
    if code == 2:
        name = plan.x_names[i]
        blk, sig = name.split(".", 1)
        return SimulationError(
            f"{diagram.source}: t = {t:.6g} s: block '{blk}' state '{sig}' is not finite (NaN or Inf) after the step to {t + h:.6g} s",
            t, blk, sig,
        )
    # integrator trouble: name the continuous state whose derivative is not
    # finite, else the one changing fastest relative to its tolerance
    rel = np.full(len(plan.x_names), -1.0)
    for i in plan.cidx:
        d, x = DX[i], X[i]
        rel[i] = np.inf if not np.isfinite(d) or not np.isfinite(x) else abs(d) / (diagram.solver.atol + diagram.solver.rtol * abs(x))
    blk = sig = ""
    where = ""
    if plan.cidx.size:
        i = int(np.argmax(rel))
        blk, sig = plan.x_names[i].split(".", 1)
        kind = "has a non-finite derivative" if not np.isfinite(rel[i]) else "changes fastest"
        where = f"; state '{sig}' of block '{blk}' {kind}"
    what = "step size underflow (non-finite or extremely stiff derivative)" if code == 3 else (
        f"more than {diagram.solver.max_substeps} substeps in one base step")
    return SimulationError(
        f"{diagram.source}: t = {t:.6g} s: continuous integration failed: {what}{where} "
        f"(continuous blocks: {', '.join(plan.names[b] for b in plan.cblocks)})",
        t, blk, sig,
    )
