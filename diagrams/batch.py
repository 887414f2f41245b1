"""Batch runs: one diagram, many parameter sets and seeds, in compiled code.

A :class:`Batch` builds the diagram's plan and imports its compiled loop once;
each run then only rebuilds the parameter vector of the blocks it changes (the
blocks' own factories, so a parameter is turned into kernel numbers in one
place) and runs the linked plan with that vector (:func:`diagrams.engine.run`). A run is
bit-identical to ``simulate(diagram.with_params(params).replace(seed=seed))``.

Runs are grouped into chunks (lists of :class:`Case`) and a chunk is the unit
of work an executor runs: in this process (``workers=1``), in local worker
processes (:class:`LocalExecutor`, the default), or on a Dask ``distributed``
cluster (:class:`DaskExecutor`). Every executor calls the same function on the
same YAML text of the diagram, so the numbers do not depend on where a chunk
ran. A run that stops (NaN/Inf, integrator failure) gives a record with
``ok = False`` and the one-line error; the batch goes on.

Parameter keys are ``"block.param"`` for numbers (``"slider.mu"``), and
``"block.param[i,j]"`` for an entry of a table parameter
(``"load.pulses[1,0]"``: the start time of the second disturbance pulse).
"""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import re
import signal
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from slipsim.diagrams import engine
from slipsim.diagrams.plan import Plan, build_plan, link, new_signals, new_work, settings, step_count
from slipsim.diagrams.model import Diagram, load
from slipsim.diagrams.warmup import scalar_codegen

__all__ = ["Batch", "Case", "RunRecord", "LocalExecutor", "DaskExecutor", "SerialExecutor", "parse_key", "make_executor"]

_KEY = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)(?:\s*,\s*(\d+))?\])?$")


def parse_key(key: str) -> tuple[str, str, tuple[int, ...]]:
    """``"block.param"`` or ``"block.param[i,j]"`` -> (block, param, index)."""
    m = _KEY.match(key.strip()) if isinstance(key, str) else None
    if not m:
        raise ValueError(f"'{key}': expected 'block.param' or 'block.param[row,column]'")
    idx = tuple(int(g) for g in m.groups()[2:] if g is not None)
    return m.group(1), m.group(2), idx


@dataclass(frozen=True)
class Case:
    """One run: parameter overrides (``"block.param"`` -> value) and a seed.

    ``seed`` None keeps the diagram's seed; otherwise it replaces the diagram's
    top-level ``seed`` (block k with a ``seed`` parameter not set in the file
    gets ``seed + k``, as :meth:`Diagram.replace` does).
    """

    index: int
    params: Mapping[str, float] = field(default_factory=dict)
    seed: int | None = None


@dataclass
class RunRecord:
    """What one run gave.

    ``value`` is ``reduce(t, signals, case)`` (or the logged signals, a dict of
    arrays, without ``reduce``) when ``ok``; otherwise None, with ``error`` the
    one-line reason and ``t_stop`` (s) when the run stopped. ``run_s`` is the
    run's wall time (s), ``cpu_s`` the CPU time of the thread that ran it (s;
    on a shared machine the wall time also counts other processes' turns).
    """

    index: int
    ok: bool
    value: Any
    error: str = ""
    t_stop: float = math.nan
    run_s: float = 0.0
    cpu_s: float = 0.0


class Batch:
    """A diagram built once, run with other parameters and seeds.

    Parameters
    ----------
    diagram : Diagram
        The validated diagram.
    log : sequence of str, optional
        Signals to record per run (default: the diagram's ``log``). Fewer
        signals cost less memory, not noticeably less time.
    continuous : bool
        Run the continuous idealisation (as ``simulate(continuous=True)``).
    """

    def __init__(self, diagram: Diagram, *, log: Sequence[str] | None = None, continuous: bool = False) -> None:
        self.source_diagram = diagram  # with its own log: diagram_for() re-runs with full traces
        if log is not None:
            diagram = diagram.replace(log=list(log))
        self.diagram = diagram
        self.continuous = continuous
        self._runner = _Runner(diagram, continuous)
        self.plan: Plan = self._runner.plan
        self._index = {n: b for b, n in enumerate(self.plan.names)}
        self._given = diagram.effective_params
        self._specs = diagram.specs
        rows = step_count(diagram) // diagram.log_every + 1
        self.t = np.arange(rows) * (diagram.base_step * diagram.log_every)  # log times (s), as simulate's

    # -- parameters -------------------------------------------------------------
    def param_info(self, key: str):
        """The registry's :class:`~blocks.core.Param` of ``"block.param[...]"``
        and the value the diagram gives it (the table entry for an index);
        ValueError (one line) for an unknown block, parameter or index."""
        blk, pname, idx = parse_key(key)
        if blk not in self._index:
            raise ValueError(f"'{key}': no block named '{blk}' (blocks: {', '.join(self.plan.names)})")
        bt = self.diagram.block_types[blk]
        known = {p.name: p for p in bt.params}
        if pname not in known:
            raise ValueError(f"'{key}': {bt.name} has no parameter '{pname}' (known: {', '.join(sorted(known))})")
        p = known[pname]
        current = self.plan.blocks[blk].param_values.get(pname)
        if p.kind == "table":
            if len(idx) != 2:
                raise ValueError(f"'{key}': {pname} is a table; name an entry as {blk}.{pname}[row,column]")
            tab = np.asarray(current, dtype=float)
            if tab.ndim != 2 or idx[0] >= tab.shape[0] or idx[1] >= tab.shape[1]:
                raise ValueError(f"'{key}': {blk}.{pname} has shape {tab.shape}, no entry [{idx[0]},{idx[1]}]")
            return p, float(tab[idx])
        if idx:
            raise ValueError(f"'{key}': {pname} is not a table, it takes no index")
        if p.kind not in ("float", "int"):
            raise ValueError(f"'{key}': {pname} is a {p.kind} parameter; only numbers can vary in a batch")
        return p, current

    def _block_params(self, blk: str, changes: Mapping[tuple[str, tuple[int, ...]], Any], seed: int | None) -> dict:
        params = dict(self._given[blk])
        for (pname, idx), v in changes.items():
            if idx:
                tab = np.array(params.get(pname, self.plan.blocks[blk].param_values[pname]), dtype=float)
                tab[idx] = v
                params[pname] = tab.tolist()
            else:
                params[pname] = v
        if seed is not None and "seed" in params and "seed" not in self._specs[blk].params and ("seed", ()) not in changes:
            params["seed"] = params["seed"] - self.diagram.seed + int(seed)
        return params

    def _seeded_blocks(self) -> list[str]:
        return [n for n in self.plan.names if "seed" in self._given[n] and "seed" not in self._specs[n].params]

    def vectors(self, params: Mapping[str, Any] | None = None, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The parameter vector P and initial state X0 of one run.

        Only the blocks whose parameters change (or that take the run's seed)
        are rebuilt, each by its own factory at its built rate. ValueError (one
        line, naming the key) for an unknown key, a value outside the
        parameter's range, a factory's own check, or a change that would alter
        the block's structure (state or parameter count, kernels).
        """
        by_block: dict[str, dict[tuple[str, tuple[int, ...]], Any]] = {}
        for key, v in (params or {}).items():
            blk, pname, idx = parse_key(key)
            p, _ = self.param_info(key)
            try:
                v = p.check(v, self.diagram.block_types[blk].name) if not idx else float(v)
            except ValueError as exc:
                raise ValueError(f"'{key}': {exc}") from None
            by_block.setdefault(blk, {})[(pname, idx)] = v
        if seed is not None:
            for blk in self._seeded_blocks():
                by_block.setdefault(blk, {})
        P = self.plan.P.copy()
        X0 = self.plan.X0.copy()
        for blk, changes in by_block.items():
            b = self._index[blk]
            old = self.plan.blocks[blk]
            bt = self.diagram.block_types[blk]
            try:
                new = bt.factory(name=blk, dt=old.kernel.dt, **self._block_params(blk, changes, seed))
            except (ValueError, TypeError, ArithmeticError) as exc:
                keys = ", ".join(f"{blk}.{n}" + (f"[{i[0]},{i[1]}]" if i else "") for n, i in changes) or f"{blk}.seed"
                raise ValueError(f"{keys}: {' '.join(str(exc).split())}") from None
            k0, k1 = old.kernel, new.kernel
            # the plan's compiled calls stay valid only for the very same kernels
            same = (k1.p.size == k0.p.size and k1.x0.size == k0.x0.size and k1.output is k0.output
                    and k1.step is k0.step)
            if not same:
                raise ValueError(f"{blk}: changing {', '.join(n for n, _ in changes)} changes the block's structure "
                                 "(states, parameter layout or kernels); vary it with separate diagrams")
            B = self.plan.B[b]
            P[B[6]:B[6] + B[7]] = k1.p
            X0[B[0]:B[0] + B[1]] = k1.x0
        return P, X0

    # -- running ----------------------------------------------------------------
    def run_case(self, case: Case, reduce: Callable | None = None) -> RunRecord:
        """One run (in this process). ValueError for a bad case, before running."""
        P, X0 = self.vectors(case.params, case.seed)
        t0, c0 = time.perf_counter(), time.thread_time()
        signals, err = self._runner.run(P, X0)
        el, cpu = time.perf_counter() - t0, time.thread_time() - c0
        if err is not None:
            return RunRecord(case.index, False, None, " ".join(str(err).split()), float(err.t), el, cpu)
        value = signals if reduce is None else reduce(self.t, signals, case)
        return RunRecord(case.index, True, value, "", math.nan, el, cpu)

    def diagram_for(self, case: Case) -> Diagram:
        """The diagram of one case (parameters and seed applied, the log of the
        diagram given), for :func:`diagrams.simulate` with full traces; it runs
        bit-identically."""
        values: dict[str, Any] = {}
        tables: dict[str, np.ndarray] = {}
        for key, v in case.params.items():
            blk, pname, idx = parse_key(key)
            if idx:
                name = f"{blk}.{pname}"
                if name not in tables:
                    tables[name] = np.array(self.plan.blocks[blk].param_values[pname], dtype=float)
                tables[name][idx] = v
            else:
                values[key] = v
        values.update({k: t.tolist() for k, t in tables.items()})
        d = self.source_diagram.with_params(values) if values else self.source_diagram
        return d.replace(seed=case.seed) if case.seed is not None else d

    def run_chunk(self, cases: Sequence[Case], reduce: Callable | None = None) -> list[RunRecord]:
        return [self.run_case(c, reduce) for c in cases]

    def check(self, cases: Iterable[Case]) -> None:
        """Build every case's vectors without running: the first bad one raises."""
        for c in cases:
            self.vectors(c.params, c.seed)

    def spec(self) -> "BatchSpec":
        """What a worker process needs to rebuild this batch (picklable).

        ``yaml`` is None for a diagram that has no YAML form (a parameter given
        from Python only): forked local workers inherit the batch itself, other
        workers refuse it with a one-line error.
        """
        try:
            text = self.diagram.to_yaml()
        except Exception:  # a value YAML cannot represent
            text = None
        return BatchSpec(text, self.diagram.source, self.continuous, _digest(self.plan))

    def run(
        self,
        cases: Sequence[Case] | Sequence[Mapping[str, Any]],
        *,
        reduce: Callable | None = None,
        executor: "SerialExecutor | LocalExecutor | DaskExecutor | None" = None,
        chunk_size: int | None = None,
        on_chunk: Callable[[int, int], None] | None = None,
    ) -> list[RunRecord]:
        """Run every case; records in case order.

        ``cases``: :class:`Case` objects or plain mappings of parameter
        overrides (seed kept). ``reduce(t, signals, case)`` runs where the run
        ran (a module-level function, so worker processes can import it) and
        its result is the record's ``value``. ``executor`` default: local
        processes over every core. ``on_chunk(done, total)`` reports progress.
        """
        cases = [c if isinstance(c, Case) else Case(i, dict(c)) for i, c in enumerate(cases)]
        self.check(cases)
        executor = executor or LocalExecutor()
        chunks = split(cases, chunk_size or executor.chunk_size(len(cases)))
        out: dict[int, RunRecord] = {}
        done = 0
        for _, recs in executor.map_chunks(self, chunks, reduce):
            for r in recs:
                out[r.index] = r
            done += len(recs)
            if on_chunk:
                on_chunk(done, len(cases))
        return [out[c.index] for c in cases]


class _Runner:
    """The engine seam (layout18's): a built and linked plan, run with a
    parameter vector and initial state (:mod:`diagrams.plan`, :func:`diagrams.engine.run`)."""

    def __init__(self, diagram: Diagram, continuous: bool) -> None:
        self.diagram = diagram
        self.plan = build_plan(diagram, continuous=continuous)
        self.settings = settings(diagram)
        self.log_names = list(diagram.log)
        log_idx = np.array([self.plan.y_index[n] for n in self.log_names], dtype=np.int64)
        self.layout = link(self.plan, log_idx)
        self.rows = self.settings.nsteps // self.settings.log_every + 1
        self._loop_ready = False  # has a run loaded (or compiled) the loop in this process?

    def run(self, P: np.ndarray, X0: np.ndarray):
        """(logged signals, None), or (None, SimulationError) if the run stopped."""
        sig = new_signals(self.plan)
        sig.P[:] = P
        sig.X[:] = X0
        work = new_work(self.plan, self.diagram, (self.rows, len(self.log_names)))
        if self._loop_ready:
            code, _ = engine.run(self.layout, sig, work, self.settings)
        else:
            with scalar_codegen():  # the loop may compile in this first run: as simulate() compiles it
                code, _ = engine.run(self.layout, sig, work, self.settings)
            self._loop_ready = True
        if code != 0:
            return None, engine.failure(code, work.fail, self.plan, self.settings.h, self.diagram, sig.X, sig.DX)
        return {n: work.LOG[:, i] for i, n in enumerate(self.log_names)}, None


@dataclass(frozen=True)
class BatchSpec:
    """A batch as text: the diagram's YAML, its source name, the run mode and
    a digest of the plan's vectors (a worker checks it rebuilt the same plan)."""

    yaml: str | None
    source: str
    continuous: bool
    digest: str


def _digest(plan: Plan) -> str:
    h = hashlib.sha256()
    for a in (plan.P, plan.X0, plan.B, plan.usrc, plan.order):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:20]


_WORKER_BATCHES: dict[BatchSpec, Batch] = {}


def batch_from_spec(spec: BatchSpec) -> Batch:
    """The worker's Batch for a spec (built once per process)."""
    b = _WORKER_BATCHES.get(spec)
    if b is None:
        if spec.yaml is None:
            raise ValueError(f"{spec.source}: this diagram has no YAML form (a parameter given from Python only), "
                             "so other processes cannot rebuild it; run it with workers=1 or from a file")
        b = Batch(load(spec.yaml, name=spec.source), continuous=spec.continuous)
        if _digest(b.plan) != spec.digest:
            raise RuntimeError(f"{spec.source}: the worker rebuilt a different plan from the diagram's YAML")
        _WORKER_BATCHES.clear()  # one study at a time per worker: keep memory flat
        _WORKER_BATCHES[spec] = b
    return b


def run_spec_chunk(spec: BatchSpec, cases: Sequence[Case], reduce: Callable | None) -> list[RunRecord]:
    """A chunk in a worker (module-level: local processes and Dask call it)."""
    return batch_from_spec(spec).run_chunk(cases, reduce)


def split(cases: Sequence[Case], size: int) -> list[list[Case]]:
    size = max(1, int(size))
    return [list(cases[i:i + size]) for i in range(0, len(cases), size)]


# ---------------------------------------------------------------------------
# executors: where chunks run
# ---------------------------------------------------------------------------


class SerialExecutor:
    """Chunks in this process, one after the other."""

    workers = 1

    def chunk_size(self, n: int) -> int:
        return max(1, min(50, n))

    def map_chunks(self, batch: Batch, chunks: Sequence[Sequence[Case]], reduce) -> Iterator[tuple[int, list[RunRecord]]]:
        for i, ch in enumerate(chunks):
            yield i, batch.run_chunk(ch, reduce)

    def close(self) -> None:
        pass


class LocalExecutor:
    """Chunks in local worker processes (default: one per core).

    Processes are forked where the platform allows (the compiled loop is then
    already in memory), else spawned (each imports it from the compiled cache).
    """

    def __init__(self, workers: int | None = None) -> None:
        n = workers if workers is not None else (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count())
        if int(n) < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        self.workers = int(n)

    def chunk_size(self, n: int) -> int:
        # a few chunks per worker for balance, small enough for progress
        return max(1, min(50, math.ceil(n / (4 * self.workers))))

    def map_chunks(self, batch: Batch, chunks: Sequence[Sequence[Case]], reduce) -> Iterator[tuple[int, list[RunRecord]]]:
        if self.workers == 1 or len(chunks) <= 1:
            yield from SerialExecutor().map_chunks(batch, chunks, reduce)
            return
        spec = batch.spec()
        _WORKER_BATCHES.clear()  # one batch at a time: keep memory flat
        _WORKER_BATCHES[spec] = batch  # forked children inherit the built batch
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods and sys.platform != "darwin" else "spawn")
        # workers ignore Ctrl-C; the parent stops them (terminate), so an
        # interrupted study ends at once with its finished chunks written
        pool = ctx.Pool(min(self.workers, len(chunks)), initializer=_ignore_sigint)
        try:
            jobs = [(i, spec, ch, reduce) for i, ch in enumerate(chunks)]
            yield from pool.imap_unordered(_indexed_chunk, jobs)
        except BaseException:
            pool.terminate()
            raise
        else:
            pool.close()
        finally:
            pool.join()

    def close(self) -> None:
        pass


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _indexed_chunk(job) -> tuple[int, list[RunRecord]]:
    i, spec, cases, reduce = job
    return i, run_spec_chunk(spec, cases, reduce)


class DaskExecutor:
    """Chunks on a Dask ``distributed`` cluster at ``address``.

    The connection is made (and checked) at construction: a scheduler that
    does not answer within ``timeout`` seconds is a one-line ``ConnectionError``
    before any run. Workers need slipsim installed (the same version, for the
    same numbers: each worker checks it rebuilt the same plan).
    """

    def __init__(self, address: str, *, timeout: float = 10.0) -> None:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - declared dependency
            raise ImportError("--scheduler needs the 'distributed' package (pip install distributed)") from exc
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            msg = " ".join(str(exc).split())[:200]
            raise ConnectionError(f"Dask scheduler at {address} does not answer within {timeout:g} s ({type(exc).__name__}: {msg})") from None
        info = self.client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def chunk_size(self, n: int) -> int:
        return max(1, min(50, math.ceil(n / (4 * self.workers))))

    def map_chunks(self, batch: Batch, chunks: Sequence[Sequence[Case]], reduce) -> Iterator[tuple[int, list[RunRecord]]]:
        from distributed import as_completed

        spec = batch.spec()
        spec_f = self.client.scatter(spec, broadcast=True)
        futs = [self.client.submit(run_spec_chunk, spec_f, ch, reduce, pure=False, key=f"slipsim-chunk-{spec.digest}-{i}-{time.time_ns()}")
                for i, ch in enumerate(chunks)]
        index = {f.key: i for i, f in enumerate(futs)}
        for f in as_completed(futs, loop=self.client.loop):
            yield index[f.key], f.result()
            f.release()

    def close(self) -> None:
        self.client.close()


def make_executor(scheduler: str | None = None, workers: int | None = None, *, timeout: float = 10.0):
    """``scheduler`` None: local processes (``workers``, default every core;
    1 runs in this process); else a Dask scheduler address (``timeout`` s to answer)."""
    if scheduler:
        return DaskExecutor(scheduler, timeout=timeout)
    if workers == 1:
        return SerialExecutor()
    return LocalExecutor(workers)
