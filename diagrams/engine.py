"""The multi-rate fixed-step simulator (DESIGN §6), compiled with numba.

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
  ``atol + rtol |x|`` per component (:class:`~diagrams.model.SolverOptions`):
  by default the L-stable Rosenbrock 2(3) of ode23s with Jacobian reuse (the
  plant is stiff: its stick mode sits near -3e3 1/s and the bristle rate
  σ0|ω|/g reaches 1e5-1e7 1/s when sliding at low grasp force), with an
  explicit Bogacki-Shampine 3(2) fallback for steps that straddle a kink (a
  limit switching on); explicit Bogacki-Shampine 3(2) or Dormand-Prince 5(4)
  with automatic stiff switching on request;
* first-same-as-last across base steps: when no held input of the continuous
  part changed, the last derivative evaluation of a step starts the next;
* inside the integration only the outputs that reach a continuous block's
  derivative are re-evaluated;
* logged outputs are recorded at ``t_k`` (every ``log_every`` steps) including
  ``t = duration``;
* a NaN or Inf in any output or state stops the run: :class:`SimulationError`
  names the time, block and signal.

The whole loop runs in compiled code. Blocks' kernels are heterogeneous numba
functions, so for each *set of kernels* a small module is generated in the
slipsim cache directory (``$SLIPSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/slipsim``
or ``~/.cache/slipsim``): it imports the kernels by their module and function
name and dispatches on an integer kernel id; the loop itself
(``_loop_template.py``) follows. The set is the diagram's kernels at their
rates and in their continuous forms, so ``continuous=True`` and every diagram
with the same block types share it; numba caches the compiled module next to
it, so each set of block types compiles once per machine, not once per diagram.
The module's name includes a digest of the block modules' source, so editing a
block recompiles (numba itself does not notice edits of called functions).
Generated text holds only identifiers (kernels' module and function names,
checked) and integers produced here, never text from a diagram file.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from slipsim.diagrams.model import Diagram, _order_groups

__all__ = ["simulate", "Result", "SimulationError", "LogTooLarge", "cache_dir", "TABLEAUS", "MAX_LOG_BYTES"]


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


# ---------------------------------------------------------------------------
# Butcher tableaus of the embedded FSAL methods: (A, b, b_hat, c, lower order)
# ---------------------------------------------------------------------------


def _bs23():
    A = np.zeros((4, 4))
    A[1, 0] = 1 / 2
    A[2, 1] = 3 / 4
    A[3, :3] = [2 / 9, 1 / 3, 4 / 9]
    b = np.array([2 / 9, 1 / 3, 4 / 9, 0.0])
    bh = np.array([7 / 24, 1 / 4, 1 / 3, 1 / 8])
    c = np.array([0.0, 1 / 2, 3 / 4, 1.0])
    return A, b, bh, c, 2


def _dopri5():
    A = np.zeros((7, 7))
    A[1, 0] = 1 / 5
    A[2, :2] = [3 / 40, 9 / 40]
    A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
    A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    A[6, :6] = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
    b = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
    bh = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
    c = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1.0])
    return A, b, bh, c, 4


TABLEAUS = {"bs23": _bs23(), "dopri5": _dopri5()}

# ---------------------------------------------------------------------------
# generated dispatch modules
# ---------------------------------------------------------------------------

_TEMPLATE = Path(__file__).with_name("_loop_template.py")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_MODULES: dict[str, Any] = {}


def cache_dir() -> Path:
    """Directory of the generated dispatch modules and their numba cache."""
    env = os.environ.get("SLIPSIM_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "slipsim"
    try:
        base.mkdir(parents=True, exist_ok=True)
        probe = base / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError:
        base = Path(tempfile.gettempdir()) / f"slipsim-cache-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
        base.mkdir(parents=True, exist_ok=True)
    return base


def _kernel_ref(fn: Any) -> tuple[str, str]:
    """(module, name) of a module-level numba kernel, checked to be importable."""
    py = getattr(fn, "py_func", None)
    if py is None:
        raise TypeError(f"kernel {fn!r} is not a numba dispatcher (@njit)")
    mod, name = py.__module__, py.__name__
    if not _IDENT.match(mod) or not _IDENT.match(name) or "." in name:
        raise TypeError(f"kernel {mod}.{name} has a name that cannot be imported")
    m = sys.modules.get(mod) or importlib.import_module(mod)
    if getattr(m, name, None) is not fn:
        raise TypeError(f"kernel {mod}.{name} is not a module-level function (closures cannot be cached)")
    return mod, name


def _sources_digest(refs: list[tuple[str, str]]) -> str:
    """Digest of the source files of the kernels' packages.

    numba's cache does not notice when a *called* function's module changes, so
    the generated module's name includes this digest: editing a block module
    gives a new module, compiled afresh.
    """
    h = hashlib.sha1()
    dirs = set()
    for mod, _ in refs:
        f = getattr(sys.modules.get(mod), "__file__", None)
        if f:
            dirs.add(Path(f).resolve().parent)
    for d in sorted(dirs):
        for p in sorted(d.glob("*.py")):
            h.update(p.name.encode())
            h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _dispatch_source(out_refs: list[tuple[str, str]], step_refs: list[tuple[str, str]]) -> str:
    lines = [
        "# Generated by slipsim (diagrams/engine.py); do not edit. Kernel dispatch for one",
        "# set of block kernels, followed by diagrams/_loop_template.py.",
        f"# kernel sources digest {_sources_digest(out_refs + step_refs)}",
        "import numpy as np",
        "from numba import njit",
        "from slipsim.diagrams._views import row, view",
    ]
    for i, (m, n) in enumerate(out_refs):
        lines.append(f"from {m} import {n} as _o{i}")
    for i, (m, n) in enumerate(step_refs):
        lines.append(f"from {m} import {n} as _s{i}")
    for kind, refs, pre, last in (("output", out_refs, "_o", "y"), ("step", step_refs, "_s", "out")):
        lines += ["", "", "@njit(cache=True)", f"def call_{kind}(fid, t, x, u, p, {last}):"]
        if not refs:
            lines.append("    pass")
        for i in range(len(refs)):
            kw = "if" if i == 0 else "elif"
            lines.append(f"    {kw} fid == {i}:")
            lines.append(f"        {pre}{i}(t, x, u, p, {last})")
    lines += ["", ""]
    return "\n".join(lines) + _TEMPLATE.read_text()


_REG_REFS: dict[tuple[str, ...], tuple[list, list]] = {}


def registry_kernels() -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """(output, step) kernel refs of every registered type, built with its
    default parameters at its default rate and at dt = 0 (types that refuse one
    of the two are skipped for it). Sorted, so the set is the same in every
    process."""
    from slipsim.blocks.core import registry

    reg = registry()
    key = tuple(reg)
    if key not in _REG_REFS:
        outs: set[tuple[str, str]] = set()
        steps: set[tuple[str, str]] = set()
        for name, bt in reg.items():
            for dt in (bt.default_dt, 0.0):
                try:
                    k = bt.factory(name=name, dt=dt).kernel
                    o = _kernel_ref(k.output)
                    s = _kernel_ref(k.step) if k.step is not None else None
                except (ValueError, TypeError):
                    continue
                outs.add(o)
                if s is not None:
                    steps.add(s)
        _REG_REFS[key] = (sorted(outs), sorted(steps))
    o, s = _REG_REFS[key]
    return list(o), list(s)


def diagram_kernels(diagram: Diagram) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """Sorted (output, step) kernel refs for a diagram's compiled module.

    The kernels of its blocks, discrete and continuous, plus every registered
    kernel of the same block modules (so diagrams that differ only in which
    source blocks they use share one module, and one compile).
    """
    outs: set[tuple[str, str]] = set()
    steps: set[tuple[str, str]] = set()
    for blocks in (diagram.blocks, diagram.build_blocks(continuous=True, strict=False)):
        for b in blocks.values():
            outs.add(_kernel_ref(b.kernel.output))
            if b.nstates:
                steps.add(_kernel_ref(b.kernel.step))
    modules = {m for m, _ in outs | steps}
    reg_o, reg_s = registry_kernels()
    outs |= {r for r in reg_o if r[0] in modules}
    steps |= {r for r in reg_s if r[0] in modules}
    return sorted(outs), sorted(steps)


def dispatch_module(out_refs: list[tuple[str, str]], step_refs: list[tuple[str, str]]) -> Any:
    """The compiled loop for this kernel set (generated and imported once)."""
    src = _dispatch_source(out_refs, step_refs)
    key = hashlib.sha1(src.encode()).hexdigest()[:16]
    if key in _MODULES:
        return _MODULES[key]
    d = cache_dir()
    modname = f"slipsim_loop_{key}"
    path = d / f"{modname}.py"
    if not path.exists() or path.read_text() != src:
        tmp = d / f".{modname}.{os.getpid()}.tmp"
        tmp.write_text(src)
        os.replace(tmp, path)  # atomic: concurrent processes see a whole file
    spec = importlib.util.spec_from_file_location(modname, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)  # our generated file: identifiers and numbers only
    _MODULES[key] = mod
    return mod


# ---------------------------------------------------------------------------
# the plan: flat arrays the compiled loop runs on
# ---------------------------------------------------------------------------


@dataclass
class Plan:
    """Everything the compiled loop needs, built once per (diagram, continuous)."""

    names: list[str]
    blocks: dict
    B: np.ndarray
    X0: np.ndarray
    P: np.ndarray
    usrc: np.ndarray
    order: np.ndarray
    rorder: np.ndarray
    dblocks: np.ndarray
    cblocks: np.ndarray
    cidx: np.ndarray
    ny: int
    nu: int
    y_names: list[str]
    x_names: list[str]
    y_index: dict[str, int]
    out_refs: list[tuple[str, str]]
    step_refs: list[tuple[str, str]]
    kept_discrete: list[str]


def build_plan(diagram: Diagram, *, continuous: bool = False) -> Plan:
    """Flatten a diagram into the loop's arrays (``continuous``: every block dt = 0)."""
    blocks = diagram.build_blocks(continuous=True, strict=False) if continuous else diagram.blocks
    kept = list(diagram.kept_discrete) if continuous else []
    names = list(blocks)
    h = diagram.base_step
    # The kernels of this diagram's blocks at their rates and in their continuous
    # forms, sorted: one compiled module serves every diagram with the same
    # block types, run either way. (Not every registered kernel: a dispatcher
    # holding kernels that call other compiled functions costs ~150 ns per call
    # even on its other branches, measured.)
    out_refs, step_refs = diagram_kernels(diagram)
    B = np.zeros((len(names), 11), dtype=np.int64)
    xo = uo = yo = po = 0
    X0, P = [], []
    y_names, x_names = [], []
    y_index: dict[str, int] = {}
    for b, n in enumerate(names):
        k = blocks[n].kernel
        blk = blocks[n]
        oref = _kernel_ref(k.output)
        if oref not in out_refs:
            out_refs.append(oref)
        sf = -1
        if blk.nstates:
            sref = _kernel_ref(k.step)
            if sref not in step_refs:
                step_refs.append(sref)
            sf = step_refs.index(sref)
        ticks = 0 if k.dt == 0 else int(round(k.dt / h))
        B[b] = [xo, blk.nstates, uo, blk.ninputs, yo, blk.noutputs, po, k.p.size, out_refs.index(oref), sf, ticks]
        for j, s in enumerate(blk.output_labels):
            y_index[f"{n}.{s}"] = yo + j
            y_names.append(f"{n}.{s}")
        x_names += [f"{n}.{s}" for s in blk.state_labels]
        X0.append(k.x0)
        P.append(k.p)
        xo += blk.nstates
        uo += blk.ninputs
        yo += blk.noutputs
        po += k.p.size
    usrc = np.zeros(uo, dtype=np.int64)
    for (dst, dsig), c in diagram.drivers.items():
        b = names.index(dst)
        usrc[B[b, 2] + blocks[dst].input_labels.index(dsig)] = y_index[f"{c.src}.{c.src_signal}"]
    groups = _order_groups(blocks, diagram.drivers, diagram.source) if continuous else diagram.output_groups
    order = np.array([names.index(n) for n, _ in groups], dtype=np.int64)
    rorder = np.array([names.index(n) for n, _ in _rhs_groups(blocks, diagram.drivers, groups)], dtype=np.int64)
    dblocks = np.array([b for b in range(len(names)) if B[b, 10] > 0 and B[b, 1] > 0], dtype=np.int64)
    cblocks = np.array([b for b in range(len(names)) if B[b, 10] == 0 and B[b, 1] > 0], dtype=np.int64)
    cidx = np.array([i for b in cblocks for i in range(B[b, 0], B[b, 0] + B[b, 1])], dtype=np.int64)
    return Plan(
        names=names, blocks=blocks, B=B,
        X0=np.concatenate(X0) if X0 else np.zeros(0), P=np.concatenate(P) if P else np.zeros(0),
        usrc=usrc, order=order, rorder=rorder, dblocks=dblocks, cblocks=cblocks, cidx=cidx, ny=yo, nu=uo,
        y_names=y_names, x_names=x_names, y_index=y_index, out_refs=out_refs, step_refs=step_refs,
        kept_discrete=kept,
    )


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------


def _rhs_groups(blocks, drivers, groups):
    """The output calls the continuous right-hand side needs.

    Inside the integration only continuous blocks are re-evaluated, and only
    the outputs that reach an input of a continuous block with states (its
    derivative) matter: e.g. the slider's friction outputs feed only the 500 Hz
    sensor, so its second call of the step is not repeated at every stage.
    """
    cont = {n: b.kernel.dt == 0 for n, b in blocks.items()}
    needed: set[tuple[str, int]] = set()
    stack: list[tuple[str, int]] = []

    def push_inputs(n: str, idxs) -> None:
        b = blocks[n]
        for ui in idxs:
            c = drivers[(n, b.input_labels[ui])]
            if cont[c.src]:
                stack.append((c.src, blocks[c.src].output_labels.index(c.src_signal)))

    for n, b in blocks.items():
        if cont[n] and b.nstates:
            push_inputs(n, range(b.ninputs))
    while stack:
        v = stack.pop()
        if v in needed:
            continue
        needed.add(v)
        push_inputs(v[0], blocks[v[0]].kernel.feedthrough[v[1]])
    return [(n, outs) for n, outs in groups if cont[n] and any((n, j) in needed for j in outs)]


class Result:
    """A simulation's logged signals.

    Attributes
    ----------
    t : ndarray
        Log times (s).
    signals : dict[str, ndarray]
        ``"block.signal"`` -> values at ``t``; ``result["block.signal"]`` too.
    units : dict[str, str]
        SI unit of each signal (from the registry).
    meta : dict
        Diagram text and effective content, resolved parameters, seed, rates,
        solver, versions of slipsim/numpy/numba/control, timings and integrator
        statistics.
    """

    def __init__(self, t: np.ndarray, signals: dict[str, np.ndarray], units: dict[str, str], meta: dict) -> None:
        self.t = t
        self.signals = signals
        self.units = units
        self.meta = meta

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no logged signal '{name}' (logged: {', '.join(self.signals)})") from None

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    def __repr__(self) -> str:
        return f"<Result {len(self.signals)} signals x {self.t.size} samples, t = 0 .. {self.t[-1]:g} s>"

    def at(self, name: str, t: float) -> float:
        """The logged value of ``name`` at the last log time <= ``t``."""
        i = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        return float(self[name][max(i, 0)])

    def save(self, directory: str | os.PathLike) -> dict[str, Path]:
        """Write ``signals.csv``, ``signals.npz`` and ``meta.json`` into ``directory``.

        Returns the paths by kind. The CSV has a header row ``t,block.signal,...``
        (units in ``meta.json``); the NPZ holds ``t`` and one array per signal.
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        names = list(self.signals)
        data = np.column_stack([self.t] + [self.signals[n] for n in names])
        csv = d / "signals.csv"
        np.savetxt(csv, data, delimiter=",", header=",".join(["t"] + names), comments="", fmt="%.10g")
        npz = d / "signals.npz"
        np.savez_compressed(npz, t=self.t, **{n: self.signals[n] for n in names})
        meta = d / "meta.json"
        meta.write_text(json.dumps({**self.meta, "units": self.units}, indent=2, default=_json_default))
        return {"csv": csv, "npz": npz, "meta": meta}


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def versions() -> dict[str, str]:
    """Versions of slipsim and the libraries that shape its numbers."""
    import control
    import numba

    try:
        from importlib.metadata import version

        slip = version("slipsim")
    except Exception:  # pragma: no cover - not installed
        slip = "unknown"
    return {
        "slipsim": slip,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "control": control.__version__,
    }


# ---------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------


class _Progress:
    """A one-line progress bar on stderr (only if the run takes a few seconds)."""

    def __init__(self, enabled: bool, total: float) -> None:
        self.enabled = enabled
        self.total = total
        self.t0 = time.perf_counter()
        self.shown = False

    def update(self, t: float) -> None:
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        if el < 2.0 and not self.shown:
            return
        self.shown = True
        frac = min(1.0, t / self.total) if self.total > 0 else 1.0
        n = int(30 * frac)
        eta = el / frac - el if frac > 0 else 0.0
        sys.stderr.write(f"\r  simulating [{'#' * n}{'.' * (30 - n)}] {t:7.2f}/{self.total:g} s  {el:5.1f} s elapsed, ~{eta:4.1f} s left ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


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
        Show a progress bar on stderr when the run lasts more than ~2 s.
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
    """
    if duration is not None:
        diagram = diagram.replace(duration=duration)
    if inputs:
        from slipsim.diagrams.inputs import with_inputs

        diagram = with_inputs(diagram, inputs)
    t_build = time.perf_counter()
    plan = build_plan(diagram, continuous=continuous)
    mod = dispatch_module(plan.out_refs, plan.step_refs)
    t_mod = time.perf_counter()

    h = diagram.base_step
    nsteps = int(round(diagram.duration / h))
    if abs(nsteps * h - diagram.duration) > 1e-9 * max(1.0, diagram.duration):
        nsteps = int(np.ceil(diagram.duration / h - 1e-9))
    log_every = diagram.log_every
    nlog = nsteps // log_every + 1
    log_names = list(diagram.log)
    log_idx = np.array([plan.y_index[n] for n in log_names], dtype=np.int64)
    _check_log_size(nlog, log_idx.size, diagram)
    LOG = np.zeros((nlog, log_idx.size))

    X = plan.X0.copy()
    XN = np.zeros_like(X)
    DX = np.zeros_like(X)
    U = np.zeros(plan.nu)
    Y = np.zeros(plan.ny)
    A, bw, bh, c, order_low = TABLEAUS.get(diagram.solver.method, TABLEAUS["bs23"])
    nc = plan.cidx.size
    K = np.zeros((bw.size, nc))
    xc = np.zeros(nc)
    xs = np.zeros(nc)
    xn = np.zeros(nc)
    hsug = np.array([h, h])
    stats = np.zeros(5, dtype=np.int64)
    RJ = np.zeros((nc, nc))
    RL = np.zeros((nc, nc))
    piv = np.zeros(nc, dtype=np.int64)
    RV = np.zeros((9, nc))
    x_save = np.zeros(nc)
    solver = diagram.solver
    if solver.method == "auto":
        m0 = 3
    elif solver.method == "ros23":
        m0 = 1
    else:
        m0 = 2 if solver.auto_stiff else 0
    method = np.array([m0, solver.stiff_substeps, 20, 0, 200], dtype=np.int64)
    fail = np.zeros(2, dtype=np.int64)
    rtol, atol = diagram.solver.rtol, diagram.solver.atol
    max_sub = diagram.solver.max_substeps

    # discrete outputs read by continuous blocks (held during the integration)
    cont_b = {b for b in range(len(plan.names)) if plan.B[b, 10] == 0}
    hidx = np.array(sorted({
        int(plan.usrc[i]) for b in cont_b for i in range(plan.B[b, 2], plan.B[b, 2] + plan.B[b, 3])
        if _block_of_y(plan, int(plan.usrc[i])) not in cont_b
    }), dtype=np.int64)
    hprev = np.full(hidx.size, np.nan)
    fsal = np.zeros(2, dtype=np.int64)
    jac = np.array([0, 0, solver.jacobian_age, 0], dtype=np.int64)
    bar = _Progress(progress, diagram.duration)
    chunk = max(1000, (nsteps + 1) // 100)
    k = 0
    t_run = time.perf_counter()
    first_call = None
    code = 0
    while k <= nsteps:
        k1 = min(nsteps + 1, k + chunk)
        tc = time.perf_counter()
        try:
            code = mod.run_chunk(
                k, k1, nsteps, h, plan.order, plan.rorder, plan.B, X, XN, U, plan.P, Y, DX, plan.usrc,
                plan.dblocks, plan.cidx, plan.cblocks, xc, hsug, A, bw, bh, c, float(order_low),
                rtol, atol, max_sub, K, xs, xn, RJ, RL, piv, RV, x_save, method, hidx, hprev, fsal, jac,
                log_idx, log_every, LOG, stats, fail,
            )
        except ZeroDivisionError:  # numba's float division checks (e.g. a duration**2 that underflows)
            raise SimulationError(
                f"{diagram.source}: between t = {k * h:.6g} s and {min(k1, nsteps) * h:.6g} s: a block's equations "
                f"divided by zero (a parameter extremely small or large?)", k * h,
            ) from None
        if first_call is None:
            first_call = time.perf_counter() - tc
        if code != 0:
            break
        k = k1
        bar.update(min(k, nsteps) * h)
    bar.close()
    t_end = time.perf_counter()
    if code != 0:
        raise _failure(code, fail, plan, h, diagram, X, DX)

    signals = {n: LOG[:, i] for i, n in enumerate(log_names)}
    units = {n: diagram.signal_unit(n) for n in log_names}
    tvec = np.arange(nlog) * (h * log_every)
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
        "parameters_given": {n: {k: _plain(v) for k, v in s.params.items()} for n, s in diagram.specs.items()},
        "seed": diagram.seed,
        "duration": diagram.duration,
        "base_step": h,
        "log_step": h * log_every,
        "continuous": continuous,
        "kept_discrete": plan.kept_discrete,  # blocks without a continuous form (continuous=True)
        "solver": dict(vars(diagram.solver)) if hasattr(diagram.solver, "__dict__") else str(diagram.solver),
        "versions": versions(),
        "timing_s": {
            "plan_and_import": t_mod - t_build,
            "first_chunk_including_compile": first_call,
            "run": t_end - t_run,
        },
        "integrator": {
            "substeps": int(stats[0]), "rejected": int(stats[1]), "rhs_evaluations": int(stats[2]),
            "rosenbrock_substeps": int(stats[3]), "rosenbrock_base_steps": int(stats[4]),
        },
    }
    return Result(tvec, signals, units, meta)


def _block_of_y(plan: Plan, yi: int) -> int:
    for b in range(len(plan.names)):
        if plan.B[b, 4] <= yi < plan.B[b, 4] + plan.B[b, 5]:
            return b
    raise IndexError(yi)  # pragma: no cover


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


def _failure(code: int, fail: np.ndarray, plan: Plan, h: float, diagram: Diagram, X: np.ndarray, DX: np.ndarray) -> SimulationError:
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
