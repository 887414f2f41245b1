"""A diagram flattened into the arrays the compiled loop runs on (DESIGN §6).

:func:`build_plan` is pure Python and compiles nothing; :func:`link` resolves
each block's kernels to compiled addresses (compiling or loading each kernel
on first use, once per process); :func:`new_work` and :func:`settings` make the
loop's mutable arrays and scalars. A batch runner builds and links once, then
for each parameter set makes :func:`new_signals` and :func:`new_work` (or
resets them), copies its values into ``signals.P`` (and ``signals.X``), and
calls :func:`slipsim.diagrams.engine.run`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from slipsim.diagrams._calls import kernel_address
from slipsim.diagrams.integrators import TABLEAUS
from slipsim.diagrams.loop import Layout, Settings, Signals, Work
from slipsim.diagrams.model import Diagram, _order_groups

__all__ = ["Plan", "build_plan", "kernels_of", "link", "new_signals", "new_work", "settings", "step_count"]


@dataclass
class Plan:
    """Everything the compiled loop needs, built once per (diagram, continuous).

    ``B`` is the block table (see :mod:`slipsim.diagrams.loop`), ``X0``/``P``
    the initial states and parameters of every block concatenated, ``y_index``
    the position of ``"block.signal"`` in the output vector.
    """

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
    hidx: np.ndarray
    ny: int
    nu: int
    y_names: list[str]
    x_names: list[str]
    y_index: dict[str, int]
    kept_discrete: list[str]
    #: [y, x] pairs: Y[y] = X[x] inside the right-hand side, for blocks whose
    #: outputs the derivatives need are all state outputs (their kernel is not called)
    rcopy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))


def _block_rows(blocks: dict, h: float):
    """The block table B and the flat name lists / initial vectors."""
    B = np.zeros((len(blocks), 11), dtype=np.int64)
    xo = uo = yo = po = 0
    X0, P, y_names, x_names = [], [], [], []
    for b, (n, blk) in enumerate(blocks.items()):
        k = blk.kernel
        ticks = 0 if k.dt == 0 else int(round(k.dt / h))
        B[b] = [xo, blk.nstates, uo, blk.ninputs, yo, blk.noutputs, po, k.p.size, -1, -1, ticks]
        y_names += [f"{n}.{s}" for s in blk.output_labels]
        x_names += [f"{n}.{s}" for s in blk.state_labels]
        X0.append(k.x0)
        P.append(k.p)
        xo += blk.nstates
        uo += blk.ninputs
        yo += blk.noutputs
        po += k.p.size
    cat = lambda a: np.concatenate(a) if a else np.zeros(0)  # noqa: E731
    return B, cat(X0), cat(P), y_names, x_names, uo, yo


def build_plan(diagram: Diagram, *, continuous: bool = False) -> Plan:
    """Flatten a diagram into the loop's arrays (``continuous``: every block dt = 0)."""
    blocks = diagram.build_blocks(continuous=True, strict=False) if continuous else diagram.blocks
    kept = list(diagram.kept_discrete) if continuous else []
    names = list(blocks)
    B, X0, P, y_names, x_names, nu, ny = _block_rows(blocks, diagram.base_step)
    y_index = {s: i for i, s in enumerate(y_names)}
    usrc = np.zeros(nu, dtype=np.int64)
    for (dst, dsig), c in diagram.drivers.items():
        b = names.index(dst)
        usrc[B[b, 2] + blocks[dst].input_labels.index(dsig)] = y_index[f"{c.src}.{c.src_signal}"]
    groups = _order_groups(blocks, diagram.drivers, diagram.source) if continuous else diagram.output_groups
    order = np.array([names.index(n) for n, _ in groups], dtype=np.int64)
    rgroups, rcopy = _state_copies(blocks, diagram.block_types, B, names, *_rhs_groups(blocks, diagram.drivers, groups))
    rorder = np.array([names.index(n) for n, _ in rgroups], dtype=np.int64)
    dblocks = np.array([b for b in range(len(names)) if B[b, 10] > 0 and B[b, 1] > 0], dtype=np.int64)
    cblocks = np.array([b for b in range(len(names)) if B[b, 10] == 0 and B[b, 1] > 0], dtype=np.int64)
    cidx = np.array([i for b in cblocks for i in range(B[b, 0], B[b, 0] + B[b, 1])], dtype=np.int64)
    return Plan(
        names=names, blocks=blocks, B=B, X0=X0, P=P, usrc=usrc, order=order, rorder=rorder,
        dblocks=dblocks, cblocks=cblocks, cidx=cidx, hidx=_held_inputs(B, usrc), ny=ny, nu=nu,
        y_names=y_names, x_names=x_names, y_index=y_index, kept_discrete=kept, rcopy=rcopy,
    )


def _held_inputs(B: np.ndarray, usrc: np.ndarray) -> np.ndarray:
    """Indices in Y of the discrete outputs that continuous blocks read (held
    during the integration; a change invalidates the FSAL derivative)."""
    owner = np.empty(int(B[:, 4].max() + B[:, 5].max()) + 1 if len(B) else 0, dtype=np.int64)
    for b in range(len(B)):
        owner[B[b, 4]:B[b, 4] + B[b, 5]] = b
    cont = {b for b in range(len(B)) if B[b, 10] == 0}
    held = {int(usrc[i]) for b in cont for i in range(B[b, 2], B[b, 2] + B[b, 3]) if owner[usrc[i]] not in cont}
    return np.array(sorted(held), dtype=np.int64)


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
    return [(n, outs) for n, outs in groups if cont[n] and any((n, j) in needed for j in outs)], needed


def _state_copies(blocks, types, B, names, rgroups, needed):
    """(rhs groups, [y, x] copies): a block whose outputs the right-hand side
    needs are all declared state outputs (``BlockType.state_outputs``, y = x)
    leaves the groups; its outputs are copied from the states instead (the
    slider's θ for the load: its output kernel solves the CoR, ~30 % of a run)."""
    copies, skip = [], set()
    for n in dict(rgroups):
        blk, so = blocks[n], getattr(types.get(n), "state_outputs", None) or {}
        outs = [j for j in range(blk.noutputs) if (n, j) in needed]
        if not so or not all(blk.output_labels[j] in so for j in outs):
            continue
        b = names.index(n)
        copies += [(B[b, 4] + j, B[b, 0] + blk.state_labels.index(so[blk.output_labels[j]])) for j in outs]
        skip.add(n)
    rcopy = np.array(copies, dtype=np.int64).reshape(-1, 2)
    return [(n, outs) for n, outs in rgroups if n not in skip], rcopy


def kernels_of(plan: Plan) -> list[Any]:
    """The distinct kernels of a plan's blocks, in link order."""
    kernels: list[Any] = []
    for blk in plan.blocks.values():
        for f in (blk.kernel.output, blk.kernel.step if blk.nstates else None):
            if f is not None and f not in kernels:
                kernels.append(f)
    return kernels


def link(plan: Plan, log_idx: np.ndarray, *, on_kernel: Callable[[int, int, str], None] | None = None,
         resolve: bool = True) -> Layout:
    """The loop's :class:`~slipsim.diagrams.loop.Layout`: the plan's index arrays
    and every block's kernel addresses.

    Each distinct kernel is compiled (or loaded from the cache) on first use;
    ``on_kernel(i, n, name)`` is called before the i-th of n distinct kernels
    (for a progress display). ``resolve=False`` leaves every address 0 and
    compiles nothing: a layout of the right types, to compile the loop for.
    """
    kernels = kernels_of(plan)
    address: dict[int, int] = {id(f): 0 for f in kernels}
    for i, f in enumerate(kernels if resolve else ()):
        if on_kernel is not None:
            on_kernel(i, len(kernels), f"{f.py_func.__module__}.{f.py_func.__qualname__}")
        address[id(f)] = kernel_address(f)
    fout = np.array([address[id(b.kernel.output)] for b in plan.blocks.values()], dtype=np.int64)
    fstep = np.array([address[id(b.kernel.step)] if b.nstates else 0 for b in plan.blocks.values()], dtype=np.int64)
    return Layout(plan.B, plan.usrc, plan.order, plan.rorder, plan.dblocks, plan.cblocks, plan.cidx,
                  plan.hidx, np.ascontiguousarray(log_idx, dtype=np.int64), fout, fstep, plan.rcopy,
                  np.zeros(2, dtype=np.int64))  # the integrators' addresses: engine.link_integrator


def step_count(diagram: Diagram) -> int:
    """Number of base steps covering the diagram's duration."""
    h = diagram.base_step
    nsteps = int(round(diagram.duration / h))
    if abs(nsteps * h - diagram.duration) > 1e-9 * max(1.0, diagram.duration):
        nsteps = int(np.ceil(diagram.duration / h - 1e-9))
    return nsteps


def settings(diagram: Diagram) -> Settings:
    """The loop's scalars: base step, step count, tolerances, explicit tableau."""
    s = diagram.solver
    A, bw, bh, c, order_low = TABLEAUS.get(s.method, TABLEAUS["bs23"])
    return Settings(float(diagram.base_step), step_count(diagram), float(s.rtol), float(s.atol),
                    int(s.max_substeps), int(diagram.log_every), A, bw, bh, c, float(order_low))


def new_signals(plan: Plan) -> Signals:
    """Fresh block signals: states at X0, the plan's parameters (copies), zeros."""
    nx = plan.X0.size
    return Signals(X=plan.X0.copy(), U=np.zeros(plan.nu), P=plan.P.copy(), Y=np.zeros(plan.ny), DX=np.zeros(nx))


def new_work(plan: Plan, diagram: Diagram, log_shape: tuple[int, int]) -> Work:
    """Fresh integrator work arrays, modes from the diagram's solver options, and
    a log of ``log_shape`` (rows, signals)."""
    s = diagram.solver
    nc, nx = plan.cidx.size, plan.X0.size
    nstages = TABLEAUS.get(s.method, TABLEAUS["bs23"])[1].size
    if s.method == "auto":
        m0 = 3
    elif s.method == "ros23":
        m0 = 1
    else:
        m0 = 2 if s.auto_stiff else 0
    z = np.zeros
    return Work(
        XN=z(nx),
        xc=z(nc), xs=z(nc), xn=z(nc), x_save=z(nc), K=z((nstages, nc)), RJ=z((nc, nc)), RL=z((nc, nc)),
        piv=z(nc, dtype=np.int64), RV=z((9, nc)), hsug=np.full(2, float(diagram.base_step)),
        hprev=np.full(plan.hidx.size, np.nan), fsal=z(2, dtype=np.int64),
        jac=np.array([0, 0, s.jacobian_age, 0], dtype=np.int64),
        method=np.array([m0, s.stiff_substeps, 20, 0, 200, 0], dtype=np.int64),
        stats=z(5, dtype=np.int64), fail=z(2, dtype=np.int64), LOG=z(log_shape),
    )

