"""Linearisation of slipsim diagrams into python-control objects.

Two linear models of the same closed loop, side by side:

(a) **continuous idealisation** (all rates -> infinity): every block in its
    continuous form (``dt = 0``), Jacobians at the operating point, interconnected
    as one ``StateSpace`` (``dt = 0``);
(b) **sampled-data loop**: every discrete block at its own sample time, the
    continuous blocks (plant, finger) integrated exactly over the base step
    (ZOH discretisation, exact because every input they receive from a discrete
    block is held between base steps), the multi-rate schedule resolved *exactly*
    by lifting: the periodic one-base-step maps ``X+ = P_k X + Q_k w`` of phases
    ``k = 0..N-1`` are multiplied over the period ``N h`` of the slowest block on
    the loop (20 ms for the 50 Hz gripper). For a loop opened at an input of the
    slowest block this lifted model *is* the loop at 50 Hz (no approximation: the
    fast subsystem driven by a held slow input is ``A^10, sum A^i B``). For an
    opening at a faster signal the injected signal is held over the slow period
    (ZOH toward the slowest rate, as Simulink's rate conversion does) and the
    response sampled at the slow hits; the exact alternative there is the
    fundamental-harmonic response :meth:`LinearDiagram.harmonic_response` (what a
    sinusoid test measures), and the exact gain margin at any opening is
    :meth:`LinearDiagram.gain_margin_exact` (the multi-rate closed loop's monodromy
    with a gain on the opened connection). The Simulink-style alternative (every
    block converted by itself, ``c2d``/``d2d`` with ZOH, to the slowest rate, then
    interconnected) is available as ``method="d2d"`` for comparison: it turns each
    500 Hz block with state into a 20 ms delay and underestimates the margins.

Decoupled states are dropped: structurally (a noise counter nobody reads), per
opening (states on no path from the opening's input to its output, e.g. the
object's angle when the load does not depend on it) and for closed-loop poles
(states on no feedback cycle). They change no loop transfer and no feedback pole.

Sign convention of a loop opening ``src.out -> dst.in``: the connection is cut, an
input ``w`` replaces ``dst.in`` and the output ``v`` is ``src.out``; the loop closes
with ``w = v``. The returned loop transfer is **L = -dv/dw**, i.e. the loop is
written as negative feedback ``w = -L w`` and the closed loop is stable iff
``1 + L`` has no unstable zeros (Nyquist around -1): what ``stability_margins`` and
``disk_margins`` of python-control assume.

Non-smooth points (a stated rule). Jacobians are taken by one-sided finite
differences of the block kernels (the very equations the simulator runs):

* where the left and right slopes agree the central difference is used;
* a **kink** (``|.|`` at 0, slopes -1 / +1): in the plant (1), the observer (21)
  and everywhere except the controller's absolute value of (35), the
  *regularised* slope is used (``|w| ~ sqrt(w^2 + eps^2)``, slope 0 at stick:
  pre-sliding is linear). For the absolute value of (35) (the ``abs`` block, or
  the ``mode_switch`` that applies it to ``f_cd``) the caller chooses
  ``kinks="regularized"`` (slope 0: the ``C_d`` path drops out at a hold; also the
  describing-function gain of |.| for an oscillation centred on the kink, which
  only makes even harmonics), ``"plus"`` (slope +1) or ``"minus"`` (slope -1);
  ``slipsim analyze`` reports all three and the worse;
* a **jump** (``sign(w)`` while sticking, detected because the one-sided
  difference grows as 1/h when the step shrinks): the signum is held at its
  sticking value, slope 0.

Every non-smooth point met is recorded in :attr:`LinearBlock.nonsmooth`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import reduce
from typing import Any, Callable, Iterable, Mapping, Sequence

import control
import numpy as np
import scipy.linalg

from slipsim.blocks import roles
from slipsim.blocks.roles import role_of

__all__ = [
    "LinearBlock",
    "LinearDiagram",
    "block_jacobians",
    "linearize_block",
    "KINK_RULES",
    "NEUTRAL_TOL",
    "spectral_radius",
]

# Blocks whose kink at 0 follows the caller's ``kinks`` rule declare the role
# ``blocks.roles.KINK``; every other kink is regularised (slope of |x| at 0 taken as 0).
KINK_RULES = ("regularized", "plus", "minus")

Key = tuple[str, str]  # (block name, signal name)


# --------------------------------------------------------------------------- #
# Jacobians of one block
# --------------------------------------------------------------------------- #
def _evaluator(sys: Any):
    """Return f(t, x, u) -> (next-or-derivative, y) for a slipsim or python-control block."""
    kernel = getattr(sys, "kernel", None)
    nx, ny = sys.nstates, sys.noutputs
    if kernel is not None:
        p = kernel.p

        def f(t, x, u):
            y = np.empty(ny)
            kernel.output(float(t), x, u, p, y)
            if nx:
                d = np.empty(nx)
                kernel.step(float(t), x, u, p, d)
            else:
                d = np.empty(0)
            return d, y

        return f

    def f(t, x, u):  # plain python-control system (used by the tests)
        y = np.asarray(sys.output(t, x, u), dtype=float).reshape(-1)
        d = np.asarray(sys.dynamics(t, x, u), dtype=float).reshape(-1) if nx else np.empty(0)
        return d, y

    return f


@dataclass
class NonSmooth:
    """A non-smooth point met while differentiating (see module docstring)."""

    block: str
    row: str  # the state derivative / next state / output differentiated
    col: str  # the state or input perturbed
    kind: str  # "kink" or "jump"
    left: float
    right: float
    used: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def block_jacobians(
    sys: Any,
    x: Sequence[float],
    u: Sequence[float],
    t: float = 0.0,
    *,
    kink: str = "regularized",
    rel_step: float = 1e-6,
    abs_step: float = 1e-7,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[NonSmooth]]:
    """Jacobians ``A, B, C, D`` of one block at ``(t, x, u)``.

    For a continuous block ``A = d(dx/dt)/dx``; for a discrete block
    ``A = d(x[k+1])/dx``. Non-smooth points follow the rule of the module
    docstring: ``kink`` is ``"regularized"`` (mean of the slopes, i.e. 0 for
    ``|.|`` at 0), ``"plus"`` (right slope) or ``"minus"`` (left slope); a jump
    contributes slope 0.

    Parameters
    ----------
    sys : SlipBlock or control.NonlinearIOSystem
        The block; a :class:`~blocks.core.SlipBlock` is differentiated through its
        compiled kernels.
    x, u : array_like
        Operating state and input (SI units of the block).
    t : float
        Time (s) at which time-dependent blocks are evaluated.
    kink : str
        Rule at kinks (see above).
    rel_step, abs_step : float
        Finite-difference step ``h = rel_step * |v| + abs_step`` for a variable of
        value ``v``.

    Returns
    -------
    A, B, C, D : ndarray
    nonsmooth : list of NonSmooth
    """
    if kink not in KINK_RULES:
        raise ValueError(f"kink rule must be one of {KINK_RULES}, got {kink!r}")
    f = _evaluator(sys)
    x = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1))
    u = np.ascontiguousarray(np.asarray(u, dtype=float).reshape(-1))
    nx, nu = x.size, u.size
    if nx != sys.nstates or nu != sys.ninputs:
        raise ValueError(
            f"block '{sys.name}': operating point has {nx} states / {nu} inputs, "
            f"block has {sys.nstates} / {sys.ninputs}"
        )
    v0 = np.concatenate([x, u])
    rows = list(sys.state_labels) + list(sys.output_labels)
    cols = list(sys.state_labels) + list(sys.input_labels)

    def ev(v):
        d, y = f(t, np.ascontiguousarray(v[:nx]), np.ascontiguousarray(v[nx:]))
        return np.concatenate([d, y])

    J = np.zeros((len(rows), v0.size))
    events: list[NonSmooth] = []
    for j in range(v0.size):
        h = rel_step * abs(v0[j]) + abs_step
        s = _slopes(ev, v0, j, h)
        J[:, j] = s.column(kink)
        events += [NonSmooth(sys.name, rows[i], cols[j], kind, float(s.left[i]), float(s.right[i]), float(used))
                   for i, kind, used in s.events(kink)]
    return J[:nx, :nx], J[:nx, nx:], J[nx:, :nx], J[nx:, nx:], events


def _shifted(ev: Callable, v0: np.ndarray, j: int, h: float) -> dict[int, np.ndarray]:
    """``ev(v0 + k h e_j)`` for k = -2, -1, 1, 2."""
    out = {}
    for k in (-2, -1, 1, 2):
        v = v0.copy()
        v[j] += k * h
        out[k] = ev(v)
    return out


@dataclass(frozen=True)
class _Slopes:
    """The finite-difference slopes of every output along one variable, classified.

    ``kinked``: the one-sided slopes differ (and keep differing when the step
    shrinks); ``jumped``: the central difference disagrees with both (a step in
    the value); ``floor``: the finite-difference noise of each slope (its own
    units) below which a derivative is not resolved.
    """

    central: np.ndarray
    left: np.ndarray
    right: np.ndarray
    kinked: np.ndarray
    jumped: np.ndarray
    floor: np.ndarray

    def used(self, i: int, kink: str) -> float:
        if self.jumped[i]:
            return 0.5 * (self.right[i] + self.left[i])
        return self.right[i] if kink == "plus" else self.left[i] if kink == "minus" else 0.5 * (self.right[i] + self.left[i])

    def events(self, kink: str) -> list[tuple[int, str, float]]:
        """(output index, "kink" or "jump", slope used) of each non-smooth output."""
        return [(int(i), "jump" if self.jumped[i] else "kink", self.used(i, kink))
                for i in np.nonzero(self.kinked | self.jumped)[0]]

    def column(self, kink: str) -> np.ndarray:
        col = self.central.copy()
        for i, _, used in self.events(kink):
            col[i] = used
        # below the finite-difference noise floor a derivative is not resolved:
        # structural zero (e.g. d sin(phi)/d theta at phi = pi/2), so that pruning
        # sees the true coupling pattern
        col[np.abs(col) < self.floor] = 0.0
        return col


def _slopes(ev: Callable, v0: np.ndarray, j: int, h: float) -> _Slopes:
    """Slopes of ``ev`` along variable ``j`` at ``v0`` with step ``h``, kinks and jumps told apart."""
    f_at = _shifted(ev, v0, j, h)
    # one-sided slopes measured *beside* the point, so that a kink or jump
    # lying within one step of it (|w| ~ 1e-12 at a hold) does not pollute them
    right = (f_at[2] - f_at[1]) / h
    left = (f_at[-1] - f_at[-2]) / h
    central = (f_at[1] - f_at[-1]) / (2.0 * h)
    tol = 1e-4 * (np.abs(right) + np.abs(left)) + 1e-8
    kinked = np.abs(right - left) > tol
    if kinked.any():
        # curvature also separates the offset slopes (by 3 h f''): a true kink
        # keeps its slope jump when the step shrinks, curvature does not
        g_at = _shifted(ev, v0, j, 0.1 * h)
        r2 = (g_at[2] - g_at[1]) / (0.1 * h)
        l2 = (g_at[-1] - g_at[-2]) / (0.1 * h)
        kinked &= np.abs(r2 - l2) > 0.5 * np.abs(right - left)
    jumped = ~kinked & (np.abs(central - 0.5 * (right + left)) > tol + 1e-4 * np.abs(central))
    floor = 100.0 * np.finfo(float).eps * np.max(np.abs(np.stack(list(f_at.values()))), axis=0) / h
    return _Slopes(central, left, right, kinked, jumped, floor)


# --------------------------------------------------------------------------- #
# Linear blocks and their interconnection
# --------------------------------------------------------------------------- #
@dataclass
class LinearBlock:
    """A block linearised at an operating point.

    ``dt = 0``: ``dx/dt = A x + B u``; ``dt > 0``: ``x[k+1] = A x + B u`` at the
    block's hits (every ``dt`` s); ``y = C x + D u`` always. Deviations from the
    operating point; ``x0, u0, y0`` are the operating values.
    """

    name: str
    type: str
    dt: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: list[str]
    outputs: list[str]
    states: list[str]
    x0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    nonsmooth: list[NonSmooth] = field(default_factory=list)

    @property
    def nx(self) -> int:
        return self.A.shape[-1]

    def ss(self) -> control.StateSpace:
        """This block as a named python-control ``StateSpace``."""
        kw = dict(inputs=self.inputs, outputs=self.outputs, name=self.name, dt=self.dt)
        if self.nx:
            kw["states"] = self.states
        return control.ss(self.A, self.B, self.C, self.D, **kw)


def linearize_block(
    sys: Any,
    x: Sequence[float],
    u: Sequence[float],
    t: float = 0.0,
    *,
    name: str | None = None,
    kinks: str = "regularized",
    dt: float | None = None,
) -> LinearBlock:
    """:func:`block_jacobians` wrapped as a :class:`LinearBlock` (named signals).

    The kink rule applies only to blocks that declare the role
    ``blocks.roles.KINK``; every other kink is regularised.
    """
    btype = getattr(sys, "block_type", type(sys).__name__)
    rule = kinks if role_of(sys, roles.KINK) else "regularized"
    if isinstance(sys, control.StateSpace) and not isinstance(sys, control.NonlinearIOSystem):
        A, B, C, D, ev = sys.A, sys.B, sys.C, sys.D, []
        d0, y0 = np.zeros(0), sys.C @ np.asarray(x, float) + sys.D @ np.asarray(u, float)
    else:
        A, B, C, D, ev = block_jacobians(sys, x, u, t, kink=rule)
        _, y0 = _evaluator(sys)(t, np.ascontiguousarray(np.asarray(x, float)), np.ascontiguousarray(np.asarray(u, float)))
    return LinearBlock(
        name=name or sys.name,
        type=btype,
        dt=float(sys.dt if dt is None else dt),
        A=np.asarray(A, float),
        B=np.asarray(B, float),
        C=np.asarray(C, float),
        D=np.asarray(D, float),
        inputs=list(sys.input_labels),
        outputs=list(sys.output_labels),
        states=list(sys.state_labels),
        x0=np.asarray(x, float).copy(),
        u0=np.asarray(u, float).copy(),
        y0=np.asarray(y0, float).copy(),
        nonsmooth=ev,
    )


def _ratio(dt: float, h: float) -> int:
    n = dt / h
    r = int(round(n))
    if r < 1 or abs(n - r) > 1e-6 * max(1.0, n):
        raise ValueError(f"sample time {dt:g} s is not an integer multiple of the base step {h:g} s")
    return r


def base_step(dts: Iterable[float]) -> float:
    """Largest common divisor (s) of the positive sample times ``dts``."""
    fr = [Fraction(d).limit_denominator(10**7) for d in dts if d > 0]
    if not fr:
        raise ValueError("no discrete block: a base step needs at least one sample time > 0")
    num = reduce(math.gcd, [f.numerator for f in fr])
    den = reduce(lambda a, b: a * b // math.gcd(a, b), [f.denominator for f in fr])
    return num / den


@dataclass
class _Group:
    """A block or the continuous aggregate, as one discrete element of the schedule."""

    name: str
    period: int  # in base steps
    A: np.ndarray  # (..., nx, nx)
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: list[Key]
    outputs: list[Key]
    states: list[str]



@dataclass
class _Layout:
    """Where each group's states, held outputs, inputs and outputs sit in the lifted vectors.

    ``xo``: first state; ``ho``: first held output (groups slower than the base
    step hold their outputs between their ticks); ``uo``/``yo``: first input/output.
    """

    xo: dict[str, int]
    ho: dict[str, int]
    uo: dict[str, int]
    yo: dict[str, int]
    nX: int
    nU: int
    nY: int
    in_keys: list[Key]
    out_keys: list[Key]

    @classmethod
    def of(cls, groups: list[_Group]) -> "_Layout":
        xo, ho, uo, yo = {}, {}, {}, {}
        nX = nU = nY = 0
        in_keys: list[Key] = []
        out_keys: list[Key] = []
        for g in groups:
            xo[g.name] = nX
            nX += g.A.shape[-1]
        for g in groups:
            if g.period > 1:
                ho[g.name] = nX
                nX += len(g.outputs)
        for g in groups:
            uo[g.name] = nU; nU += len(g.inputs); in_keys += g.inputs
            yo[g.name] = nY; nY += len(g.outputs); out_keys += g.outputs
        return cls(xo, ho, uo, yo, nX, nU, nY, in_keys, out_keys)

    def phase(self, groups: list[_Group], k: int, batch: tuple[int, ...]):
        """Block-diagonal ``A, B, C, D`` and the hold map ``H`` of base step ``k``: a group
        updates on its ticks and holds its state and outputs in between."""
        nX, nU, nY = self.nX, self.nU, self.nY
        Ab = np.zeros(batch + (nX, nX)); Bb = np.zeros(batch + (nX, nU))
        Cb = np.zeros(batch + (nY, nX)); Db = np.zeros(batch + (nY, nU)); Hb = np.zeros((nX, nY))
        for g in groups:
            nx, nu, ny = g.A.shape[-1], len(g.inputs), len(g.outputs)
            i, j, r = self.xo[g.name], self.uo[g.name], self.yo[g.name]
            if k % g.period == 0:
                Ab[..., i:i + nx, i:i + nx] = g.A
                Bb[..., i:i + nx, j:j + nu] = g.B
                Cb[..., r:r + ny, i:i + nx] = g.C
                Db[..., r:r + ny, j:j + nu] = g.D
                if g.period > 1:
                    Hb[self.ho[g.name]:self.ho[g.name] + ny, r:r + ny] = np.eye(ny)
            else:
                Ab[..., i:i + nx, i:i + nx] = np.eye(nx)
                hh = self.ho[g.name]
                Ab[..., hh:hh + ny, hh:hh + ny] = np.eye(ny)
                Cb[..., r:r + ny, hh:hh + ny] = np.eye(ny)
        return Ab, Bb, Cb, Db, Hb


def _inv(X: np.ndarray) -> np.ndarray:
    return np.linalg.inv(X)


class LinearDiagram:
    """Linear blocks of a diagram plus its connections; builds loop transfers.

    Parameters
    ----------
    blocks : sequence of LinearBlock
        Every block of the diagram, linearised (continuous ones with ``dt = 0``).
    connections : sequence of ((src, out), (dst, in))
        Signal connections by name.
    op : object, optional
        The operating point the blocks were linearised at (kept for reports).
    """

    def __init__(self, blocks: Sequence[LinearBlock], connections: Sequence[tuple[Key, Key]], op: Any = None):
        self.blocks = {b.name: b for b in blocks}
        self.connections = [(tuple(s), tuple(d)) for s, d in connections]
        self.op = op
        self.driver: dict[Key, Key] = {}
        for s, d in self.connections:
            if s[0] not in self.blocks or d[0] not in self.blocks:
                raise ValueError(f"connection {s} -> {d} names a block not in the diagram")
            if s[1] not in self.blocks[s[0]].outputs:
                raise ValueError(f"connection {s[0]}.{s[1]}: block '{s[0]}' has no output '{s[1]}'")
            if d[1] not in self.blocks[d[0]].inputs:
                raise ValueError(f"connection -> {d[0]}.{d[1]}: block '{d[0]}' has no input '{d[1]}'")
            self.driver[d] = s
        self.removed_states: list[str] = []
        self._cache: dict[tuple, Any] = {}  # schedules of the base blocks (never of an override)
        self._prune()

    def _graph(self) -> dict[tuple, set]:
        """Structural graph: nodes ("x", blk, i), ("u", blk, sig), ("y", blk, sig)."""
        succ: dict[tuple, set] = {}

        def edge(a, b):
            succ.setdefault(a, set()).add(b)

        for b in self.blocks.values():
            A = b.A - (np.eye(b.nx) if b.dt > 0 else 0.0)  # discrete: the self-loop is not a coupling
            for i in range(b.nx):
                for j in range(b.nx):
                    if i != j and A[i, j] != 0:
                        edge(("x", b.name, j), ("x", b.name, i))
                for m, s in enumerate(b.inputs):
                    if b.B[i, m] != 0:
                        edge(("u", b.name, s), ("x", b.name, i))
                for k, s in enumerate(b.outputs):
                    if b.C[k, i] != 0:
                        edge(("x", b.name, i), ("y", b.name, s))
            for k, so in enumerate(b.outputs):
                for m, si in enumerate(b.inputs):
                    if b.D[k, m] != 0:
                        edge(("u", b.name, si), ("y", b.name, so))
        for s, d in self.connections:
            edge(("y",) + s, ("u",) + d)
        return succ

    @staticmethod
    def _closure(starts, graph, skip=None):
        seen, stack = set(starts), list(starts)
        while stack:
            n = stack.pop()
            for m in graph.get(n, ()):
                if skip is not None and (n, m) == skip:
                    continue
                if m not in seen:
                    seen.add(m)
                    stack.append(m)
        return seen

    def _keep_override(self, keep: set, names: list[str]) -> dict[str, np.ndarray]:
        idx = {}
        for name in names:
            b = self.blocks[name]
            k = [i for i in range(b.nx) if ("x", name, i) in keep]
            if len(k) < b.nx:
                idx[name] = np.asarray(k, dtype=int)
        return idx

    def _merge(self, names: list[str], idx: Mapping[str, np.ndarray],
               override: Mapping[str, LinearBlock] | None) -> dict[str, LinearBlock]:
        """Blocks (user override or base) with the states ``idx`` kept."""
        out = dict(override or {})
        for name, k in idx.items():
            b = out.get(name, self.blocks[name])
            out[name] = LinearBlock(b.name, b.type, b.dt, b.A[..., k[:, None], k[None, :]], b.B[..., k, :],
                                    b.C[..., :, k], b.D, b.inputs, b.outputs, [b.states[i] for i in k],
                                    b.x0, b.u0, b.y0, b.nonsmooth)
        return out

    def path_override(self, src: Key, dst: Key, names: list[str]) -> dict[str, np.ndarray]:
        """Blocks reduced to the states on some path ``dst.in -> ... -> src.out``
        (with the opened connection removed): the only states L depends on. A
        state driven by the loop but feeding nothing back (the object's angle θ
        when the load ignores it) would otherwise add a spurious pole at 0 / 1."""
        g = self._graph()
        pred: dict[tuple, set] = {}
        for a, bs in g.items():
            for c in bs:
                pred.setdefault(c, set()).add(a)
        cut = (("y",) + tuple(src), ("u",) + tuple(dst))
        fwd = self._closure([("u",) + tuple(dst)], g, skip=cut)
        bwd = self._closure([("y",) + tuple(src)], pred, skip=(cut[1], cut[0]))
        return self._keep_override(fwd & bwd, names)

    def cycle_override(self, names: list[str]) -> dict[str, np.ndarray]:
        """Blocks reduced to the states that lie on a feedback cycle (the closed
        loop's poles; tails driven by a loop, or driving it, keep their own modes)."""
        g = self._graph()
        pred: dict[tuple, set] = {}
        for a, bs in g.items():
            for c in bs:
                pred.setdefault(c, set()).add(a)
        keep = set()
        states = [("x", n, i) for n in names for i in range(self.blocks[n].nx)]
        for s in states:
            if s in keep:
                continue
            f = self._closure([m for m in g.get(s, ())], g)
            if s in f:  # s reaches itself through other nodes
                keep |= {t for t in f if t[0] == "x" and s in self._closure([t], g)} | {s}
        return self._keep_override(keep, names)

    def _cycle_blocks(self) -> set[str]:
        """Blocks on a cycle of the block-level connection graph."""
        succ: dict[str, set[str]] = {n: set() for n in self.blocks}
        for s, d in self.connections:
            succ[s[0]].add(d[0])
        on = set()
        for n in self.blocks:
            if n in self._closure(list(succ[n]), succ):
                on.add(n)
        return on

    def _prune(self) -> None:
        """Drop states no connected input reaches or no connected output sees.

        Such states (a noise counter, the slip distance nobody reads) are modes
        decoupled from every loop: they change no loop transfer and no closed-loop
        pole of the interconnection (their own eigenvalue, often 1 for a counter
        or an integrator, would otherwise show as a spurious marginal pole).
        Structural test on the nonzero pattern of A, B, C, D and the wiring.
        """
        used_out = {s for s, _ in self.connections}
        used_in = {d for _, d in self.connections}
        succ = self._graph()
        pred: dict[tuple, set] = {}
        for a, bs in succ.items():
            for c in bs:
                pred.setdefault(c, set()).add(a)
        reached = self._closure([("u",) + d for d in used_in], succ)
        seen = self._closure([("y",) + s for s in used_out], pred)
        for name, b in list(self.blocks.items()):
            keep = [i for i in range(b.nx) if ("x", name, i) in reached and ("x", name, i) in seen]
            if len(keep) == b.nx:
                continue
            self.removed_states += [f"{name}.{b.states[i]}" for i in range(b.nx) if i not in keep]
            k = np.asarray(keep, dtype=int)
            self.blocks[name] = LinearBlock(
                b.name, b.type, b.dt, b.A[np.ix_(k, k)], b.B[k, :], b.C[:, k], b.D, b.inputs, b.outputs,
                [b.states[i] for i in keep], b.x0[k] if b.x0.size == b.nx else b.x0, b.u0, b.y0, b.nonsmooth,
            )

    # -- helpers --------------------------------------------------------------
    @property
    def nonsmooth(self) -> list[NonSmooth]:
        return [e for b in self.blocks.values() for e in b.nonsmooth]

    def _parse_opening(self, opening: str | tuple[Key, Key]) -> tuple[Key, Key]:
        """``"src.out -> dst.in"``, ``"dst.in"`` or ``"src.out"`` (if it drives one input)."""
        if isinstance(opening, tuple):
            return tuple(opening[0]), tuple(opening[1])
        text = str(opening).strip()
        if "->" in text:
            a, b = (s.strip() for s in text.split("->", 1))
            src, dst = tuple(a.split(".", 1)), tuple(b.split(".", 1))
            if self.driver.get(dst) != src:
                raise ValueError(f"loop opening '{text}': no connection {a} -> {b} in the diagram")
            return src, dst
        if "." not in text:
            raise ValueError(f"loop opening '{text}' must be 'block.signal' or 'src.out -> dst.in'")
        key = tuple(text.split(".", 1))
        if key in self.driver:
            return self.driver[key], key
        dsts = [d for d, s in self.driver.items() if s == key]
        if len(dsts) == 1:
            return key, dsts[0]
        if not dsts:
            raise ValueError(f"loop opening '{text}': no such connected signal (give 'src.out -> dst.in')")
        raise ValueError(
            f"loop opening '{text}' drives {len(dsts)} inputs "
            f"({', '.join(a + '.' + b for a, b in dsts)}): name one as 'src.out -> dst.in'"
        )

    def loop_blocks(self, src: Key, dst: Key) -> list[str]:
        """Blocks on the loop: reachable from ``dst`` and reaching ``src`` (inclusive)."""
        fwd: dict[str, set[str]] = {n: set() for n in self.blocks}
        for s, d in self.connections:
            if (s, d) == (src, dst):
                continue
            fwd[s[0]].add(d[0])
        def reach(start: str, graph: dict[str, set[str]]) -> set[str]:
            seen, stack = {start}, [start]
            while stack:
                n = stack.pop()
                for m in graph[n]:
                    if m not in seen:
                        seen.add(m)
                        stack.append(m)
            return seen
        bwd: dict[str, set[str]] = {n: set() for n in self.blocks}
        for a, bs in fwd.items():
            for b in bs:
                bwd[b].add(a)
        on = reach(dst[0], fwd) & reach(src[0], bwd)
        return [n for n in self.blocks if n in on]

    # -- continuous idealisation ---------------------------------------------
    def _continuous(self, names: list[str], w_keys: list[Key], v_keys: list[Key], cut: set[Key],
                    require_continuous: bool = True, override: Mapping[str, LinearBlock] | None = None):
        """LFT of continuous blocks ``names``: returns A, Bw, Cv, Dv, the list of
        outputs, and the list of unresolved inputs (driven from outside ``names``)."""
        blocks = [(override or {}).get(n, self.blocks[n]) for n in names]
        if require_continuous:
            for b in blocks:
                if b.dt != 0 and b.nx:
                    raise ValueError(f"block '{b.name}' is discrete (dt={b.dt}); use its continuous form")
        xo, uo, yo = {}, {}, {}
        nX = nU = nY = 0
        in_keys: list[Key] = []
        out_keys: list[Key] = []
        for b in blocks:
            xo[b.name] = nX
            uo[b.name] = nU
            yo[b.name] = nY
            nX += b.nx
            nU += len(b.inputs)
            nY += len(b.outputs)
            in_keys += [(b.name, s) for s in b.inputs]
            out_keys += [(b.name, s) for s in b.outputs]
        A = np.zeros((nX, nX)); B = np.zeros((nX, nU)); C = np.zeros((nY, nX)); D = np.zeros((nY, nU))
        for b in blocks:
            i, j, k = xo[b.name], uo[b.name], yo[b.name]
            A[i:i + b.nx, i:i + b.nx] = b.A
            B[i:i + b.nx, j:j + len(b.inputs)] = b.B
            C[k:k + len(b.outputs), i:i + b.nx] = b.C
            D[k:k + len(b.outputs), j:j + len(b.inputs)] = b.D
        yidx = {key: n for n, key in enumerate(out_keys)}
        M = np.zeros((nU, nY))
        ext: list[Key] = []
        for n, key in enumerate(in_keys):
            s = self.driver.get(key)
            if key in cut:
                ext.append(key)
            elif s is not None and s in yidx:
                M[n, yidx[s]] = 1.0
            elif s is not None:
                ext.append(key)
        allw = list(w_keys) + [k for k in ext if k not in w_keys]
        E = np.zeros((nU, len(allw)))
        for c, key in enumerate(allw):
            if key in in_keys:
                E[in_keys.index(key), c] = 1.0
        K = _inv(np.eye(nY) - D @ M)
        Acl = A + B @ M @ K @ C
        Bcl = B @ M @ K @ D @ E + B @ E
        Ccl = K @ C
        Dcl = K @ D @ E
        return Acl, Bcl, Ccl, Dcl, out_keys, allw

    def continuous_loop(self, opening: str | tuple[Key, Key]) -> control.StateSpace:
        """Loop transfer ``L = -dv/dw`` of the continuous idealisation (``dt = 0``).

        Every block must be continuous (``LinearDiagram`` built from continuous
        forms, see :func:`analysis.operating_point.linearize_diagram`).
        """
        src, dst = self._parse_opening(opening)
        names = self.loop_blocks(src, dst)
        over = self._merge(names, self.path_override(src, dst, names), None)
        A, B, C, D, out_keys, allw = self._continuous(names, [dst], [src], cut={dst}, override=over)
        # inputs driven from outside the loop are constant at the operating point
        r = out_keys.index(src)
        L = control.ss(A, -B[:, :1], C[r:r + 1], -D[r:r + 1, :1], dt=0,
                       inputs=["w"], outputs=["v"], name="L")
        return L

    def static_gain(self, source: Key, read: Key, *, omega: float = 1e-6) -> float:
        """Total static gain d(read)/d(source) of the continuous idealisation, with
        the output ``source`` (``(block, signal)``) cut from every input it drives
        and replaced by one injected signal: every path counts, the loop through
        ``source`` is open. Evaluated at ``omega`` (rad/s) rather than at 0, where a
        neutral state (the object's angle) can make the DC matrix singular; the
        real part is returned.
        """
        source, read = tuple(source), tuple(read)
        dsts = [d for d, s in self.driver.items() if s == source]
        if not dsts:
            raise ValueError(f"static_gain: {source[0]}.{source[1]} drives no input")
        succ: dict[str, set[str]] = {n: set() for n in self.blocks}
        pred: dict[str, set[str]] = {n: set() for n in self.blocks}
        for s_, d_ in self.connections:
            if s_ != source:
                succ[s_[0]].add(d_[0])
                pred[d_[0]].add(s_[0])
        fwd = self._closure([d[0] for d in dsts], succ)
        bwd = self._closure([read[0]], pred)
        names = [n for n in self.blocks if n in fwd and n in bwd]
        if read[0] not in names:
            return 0.0
        A, B, C, D, out_keys, allw = self._continuous(names, [d for d in dsts if d[0] in names], [read],
                                                      cut=set(dsts))
        ncol = sum(1 for d in dsts if d[0] in names)
        r = out_keys.index(read)
        b = B[:, :ncol].sum(axis=1)
        g = D[r, :ncol].sum()
        if A.size:
            g = g + C[r] @ np.linalg.solve(1j * omega * np.eye(A.shape[0]) - A, b)
        return float(np.real(g))

    def continuous_closed_loop_poles(self) -> np.ndarray:
        """Eigenvalues (1/s) of the whole closed loop, continuous idealisation."""
        names = list(self.blocks)
        over = self._merge(names, self.cycle_override(names), None)
        A, *_ = self._continuous(names, [], [], cut=set(), override=over)
        return np.linalg.eigvals(A) if A.size else np.zeros(0)

    # -- sampled data ---------------------------------------------------------
    def _groups(self, names: list[str], h: float, override: Mapping[str, LinearBlock] | None = None,
                cut: set[Key] = frozenset()) -> list[_Group]:
        """Discrete groups at base step ``h``: each discrete block, plus the
        continuous blocks aggregated and ZOH-discretised over ``h``."""
        over = dict(override or {})
        blocks = [over.get(n, self.blocks[n]) for n in names]
        cont = [b.name for b in blocks if b.dt == 0]
        groups: list[_Group] = []
        if cont:
            A, B, C, D, out_keys, in_keys = self._continuous(cont, [], [], cut=set(cut), override=over)
            # inputs of the aggregate: its inputs driven by discrete blocks (held)
            nx = A.shape[0]
            Phi, Gam = _zoh(A, B, h)
            groups.append(_Group("<continuous>", 1, Phi, Gam, C, D, list(in_keys), list(out_keys),
                                 [f"{k}" for k in range(nx)]))
        for b in blocks:
            if b.dt == 0:
                continue
            groups.append(_Group(b.name, _ratio(b.dt, h), b.A, b.B, b.C, b.D,
                                 [(b.name, s) for s in b.inputs], [(b.name, s) for s in b.outputs],
                                 list(b.states)))
        return groups

    def _phase_maps(self, groups: list[_Group], w_key: Key | None, v_key: Key | None, N: int,
                    batch: tuple[int, ...] = (), gains: Mapping[Key, float] | None = None):
        """Per-phase maps ``X+ = P_k X + Q_k w``, ``v = R_k X + S_k w`` (k = 0..N-1)."""
        groups = self._reduced(groups, w_key, v_key)
        lay = _Layout.of(groups)
        M, E, F = self._wiring(lay, w_key, v_key, gains)
        maps = []
        eyeY = np.eye(lay.nY)
        for k in range(N):
            Ab, Bb, Cb, Db, Hb = lay.phase(groups, k, batch)
            K = _inv(eyeY - Db @ M)
            G = Bb @ M + Hb
            KC = K @ Cb
            KDE = K @ Db @ E
            P = Ab + G @ KC
            Q = G @ KDE + Bb @ E
            R = F @ KC
            S = F @ KDE
            maps.append((P, Q, R, S))
        return maps, lay.nX

    def _reduced(self, groups: list[_Group], w_key: Key | None, v_key: Key | None) -> list[_Group]:
        """``groups`` keeping only outputs that drive an input here (or are v) and inputs
        that are driven here (or are w): the others carry zero deviation."""
        all_out = {k for g in groups for k in g.outputs}
        needed_out = {self.driver[k] for g in groups for k in g.inputs if k in self.driver and k != w_key}
        needed_out = (needed_out & all_out) | ({v_key} if v_key is not None else set())
        red = []
        for g in groups:
            ro = [i for i, k in enumerate(g.outputs) if k in needed_out]
            ri = [i for i, k in enumerate(g.inputs) if k == w_key or (k in self.driver and self.driver[k] in all_out)]
            red.append(_Group(g.name, g.period, g.A, g.B[..., :, ri], g.C[..., ro, :], g.D[..., ro, :][..., :, ri],
                              [g.inputs[i] for i in ri], [g.outputs[i] for i in ro], g.states))
        return red

    def _wiring(self, lay: "_Layout", w_key: Key | None, v_key: Key | None,
                gains: Mapping[Key, float] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``u = M y + E w`` (the connections, with ``gains`` on their inputs) and ``v = F y``."""
        yidx = {k: i for i, k in enumerate(lay.out_keys)}
        M = np.zeros((lay.nU, lay.nY))
        for n, key in enumerate(lay.in_keys):
            if key == w_key:
                continue
            s = self.driver.get(key)
            if s is not None and s in yidx:
                M[n, yidx[s]] = float((gains or {}).get(key, 1.0))
        E = np.zeros((lay.nU, 1))
        if w_key is not None:
            if w_key not in lay.in_keys:
                raise ValueError(f"opening input {w_key} not on the loop")
            E[lay.in_keys.index(w_key), 0] = 1.0
        F = np.zeros((1, lay.nY))
        if v_key is not None:
            F[0, yidx[v_key]] = 1.0
        return M, E, F

    def _period(self, groups: list[_Group]) -> int:
        return reduce(lambda a, b: a * b // math.gcd(a, b), [g.period for g in groups], 1)

    def sampled_loop(self, opening: str | tuple[Key, Key], *, h: float | None = None,
                     method: str = "lifted", override: Mapping[str, LinearBlock] | None = None,
                     batch: tuple[int, ...] = (), raw: bool = False):
        """Loop transfer ``L = -dv/dw`` of the sampled-data loop, as a discrete
        ``StateSpace`` at the period of the slowest block on the loop.

        Parameters
        ----------
        opening : str
            ``"src.out -> dst.in"`` (or ``"dst.in"``).
        h : float, optional
            Base step (s); default: largest common divisor of the loop's sample times.
        method : {"lifted", "d2d"}
            ``"lifted"``: exact periodic schedule multiplied over the period (see
            module docstring). ``"d2d"``: each block converted alone to the
            slowest rate (ZOH), then interconnected (Simulink's rate conversion).
        override : mapping, optional
            Blocks replacing those of the diagram (sweeps: new gains).
        batch : tuple of int
            Leading batch shape of the override matrices (sweeps).
        raw : bool
            Return the matrices ``(A, B, C, D, T)`` (with batch dims) instead of a
            ``StateSpace``.
        """
        src, dst = self._parse_opening(opening)
        names = self.loop_blocks(src, dst)
        over = self._merge(names, self.path_override(src, dst, names), override)
        dts = [over.get(n, self.blocks[n]).dt for n in names]
        if h is None:
            h = base_step(dts)
        if method == "d2d":
            A, B, C, D, T = self._d2d_loop(names, src, dst, h, over)
        elif method == "lifted":
            groups = self._groups(names, h, over, cut={dst})
            N = self._period(groups)
            maps, nX = self._phase_maps(groups, dst, src, N, batch)
            # w held over the period, v sampled at phase 0
            Phi = np.broadcast_to(np.eye(nX), batch + (nX, nX)).copy()
            Gam = np.zeros(batch + (nX, 1))
            for (P, Q, R, S) in maps:
                Gam = P @ Gam + Q
                Phi = P @ Phi
            A, B, C, D, T = Phi, Gam, maps[0][2], maps[0][3], N * h
            # states overwritten within the period before they are read (the hold
            # of an output recomputed at phase 0) have zero columns: drop them
            # (exactly; they would be poles at z = 0 that confuse polynomial
            # margin routines)
            keep = np.nonzero(np.any(np.abs(np.concatenate([A, C], axis=-2)) > 0,
                                     axis=tuple(range(A.ndim - 2)) + (A.ndim - 2,)))[0]
            while keep.size < A.shape[-1]:
                A = A[..., keep[:, None], keep[None, :]]
                B = B[..., keep, :]
                C = C[..., :, keep]
                keep = np.nonzero(np.any(np.abs(np.concatenate([A, C], axis=-2)) > 0,
                                         axis=tuple(range(A.ndim - 2)) + (A.ndim - 2,)))[0]
        else:
            raise ValueError(f"method must be 'lifted' or 'd2d', got {method!r}")
        if raw:
            return A, -B, C, -D, T
        return control.ss(_snap_integrators(A), -B, C, -D, dt=T, inputs=["w"], outputs=["v"], name="L")

    def harmonic_response(self, opening: str | tuple[Key, Key], omega: np.ndarray, *, h: float | None = None,
                          override: Mapping[str, LinearBlock] | None = None) -> tuple[np.ndarray, float]:
        """Fundamental-harmonic loop response ``L_00(jω)`` at any opening (exact).

        The multi-rate loop is periodically time varying when the opening is read
        faster than the loop's period (S at 500 Hz inside the 50 Hz loop). A
        sinusoid injected at the reader's rate then returns the injected frequency
        plus aliases; ``L_00`` is the part at the injected frequency, i.e. exactly
        what a Fourier correlation of a sinusoid test measures. From the lifted
        system ``G`` (inputs and outputs at every reader hit of one period)::

            L_00(ω) = -(1/M) Σ_r Σ_k e^{-jω t_r} G_rk(e^{jω N h}) e^{jω t_k}

        over the ``M`` reader hits ``t_r, t_k`` of the period. At an opening read by
        the slowest block (M = 1) it equals the lifted ``L`` of :meth:`sampled_loop`.

        Returns ``(L_00 at omega, reader sample time)``.
        """
        src, dst = self._parse_opening(opening)
        key = ("harmonic", src, dst, h) if override is None else None
        if key is not None and key in self._cache:
            return self._harmonic_eval(*self._cache[key], omega)
        names = self.loop_blocks(src, dst)
        over = self._merge(names, self.path_override(src, dst, names), override)
        dts = [over.get(n, self.blocks[n]).dt for n in names]
        if h is None:
            h = base_step(dts)
        groups = self._groups(names, h, over, cut={dst})
        N = self._period(groups)
        maps, nX = self._phase_maps(groups, dst, src, N)
        reader = over.get(dst[0], self.blocks[dst[0]])
        nr = _ratio(reader.dt, h) if reader.dt > 0 else 1
        hits = list(range(0, N, nr))
        M = len(hits)
        # propagate: state at phase r from X_0 and from the injections before r
        P = [m[0] for m in maps]
        Q = [m[1] for m in maps]
        R = [m[2] for m in maps]
        S = [m[3] for m in maps]

        def prod(a, b):  # P_{b-1} ... P_a
            out = np.eye(nX)
            for i in range(a, b):
                out = P[i] @ out
            return out

        Phi = prod(0, N)
        Bl = np.column_stack([prod(k + 1, N) @ Q[k] for k in hits]) if nX else np.zeros((0, M))
        Cl = np.vstack([R[r] @ prod(0, r) for r in hits]) if nX else np.zeros((M, 0))
        Dl = np.zeros((M, M))
        for a, r in enumerate(hits):
            for b, k in enumerate(hits):
                if k < r:
                    Dl[a, b] = float((R[r] @ prod(k + 1, r) @ Q[k])[0, 0])
                elif k == r:
                    Dl[a, b] = float(S[r][0, 0])
        lifted = (Phi, Bl, Cl, Dl, N * h, np.array(hits) * h, nr * h)
        if key is not None:
            self._cache[key] = lifted
        return self._harmonic_eval(*lifted, omega)

    @staticmethod
    def _harmonic_eval(Phi, Bl, Cl, Dl, T, t, reader_dt, omega) -> tuple[np.ndarray, float]:
        """L_00 at ``omega`` from the lifted system (see :meth:`harmonic_response`)."""
        w = np.asarray(omega, dtype=float)
        nX, M = Phi.shape[0], Dl.shape[0]
        out = np.empty(w.size, dtype=complex)
        eye = np.eye(nX)
        for i, wi in enumerate(w):
            z = np.exp(1j * wi * T)
            G = Dl + (Cl @ np.linalg.solve(z * eye - Phi, Bl) if nX else 0.0)
            e = np.exp(1j * wi * t)
            out[i] = -(np.conj(e) @ G @ e) / M
        return out, reader_dt

    def _d2d_loop(self, names, src, dst, h, over):
        blocks = [over.get(n, self.blocks[n]) for n in names]
        T = max([b.dt for b in blocks if b.dt > 0], default=h)
        cont = [b.name for b in blocks if b.dt == 0]
        conv = self._groups(cont, T, over, cut={dst}) if cont else []  # aggregate, ZOH at T
        for b in blocks:
            if b.dt == 0:
                continue
            n = _ratio(T, b.dt)
            if b.nx:
                Phi = np.linalg.matrix_power(b.A, n)
                Gam = sum((np.linalg.matrix_power(b.A, i) @ b.B for i in range(n)), np.zeros_like(b.B))
            else:
                Phi, Gam = b.A, b.B
            conv.append(_Group(b.name, 1, Phi, Gam, b.C, b.D, [(b.name, s) for s in b.inputs],
                               [(b.name, s) for s in b.outputs], list(b.states)))
        maps, nX = self._phase_maps(conv, dst, src, 1)
        P, Q, R, S = maps[0]
        return P, Q, R, S, T

    def gain_margin_exact(self, opening: str | tuple[Key, Key], *, k_max: float = 1e4,
                          rtol: float = 1e-4) -> tuple[float, float]:
        """Exact gain margins of the sampled-data loop at ``opening``: the factors
        ``(k_low, k_high)`` (``k_low < 1 < k_high``) on the opened connection at
        which the multi-rate closed loop (monodromy over the period) loses
        stability; ``0`` / ``inf`` when none is found in ``[1/k_max, k_max]``.
        Exact for any opening (no rate conversion at the opening).
        """
        src, dst = self._parse_opening(opening)

        def radius(k):
            Phi, _ = self.monodromy(gains={dst: k})
            return float(spectral_radius(Phi))

        if radius(1.0) >= 1.0:
            return math.nan, math.nan

        def edge(a, b):  # a stable, b unstable
            while abs(math.log(b / a)) > rtol:
                m = math.sqrt(a * b)
                if radius(m) < 1.0:
                    a = m
                else:
                    b = m
            return math.sqrt(a * b)

        grid_up = np.geomspace(1.0, k_max, 25)[1:]
        k_high = math.inf
        prev = 1.0
        for k in grid_up:
            if radius(k) >= 1.0:
                k_high = edge(prev, k)
                break
            prev = k
        k_low = 0.0
        prev = 1.0
        for k in np.geomspace(1.0, 1.0 / k_max, 25)[1:]:
            if radius(k) >= 1.0:
                k_low = edge(prev, k)
                break
            prev = k
        return k_low, k_high

    def monodromy(self, *, h: float | None = None, override: Mapping[str, LinearBlock] | None = None,
                  batch: tuple[int, ...] = (), names: list[str] | None = None,
                  gains: Mapping[Key, float] | None = None):
        """Closed-loop state transition over one period ``(Phi, T)``: the sampled-data
        loop is stable iff every eigenvalue of ``Phi`` lies inside the unit circle."""
        names = list(names or self.blocks)
        # the schedule (and the ZOH of the continuous aggregate, an expm) does not
        # depend on ``gains``: cached for the base blocks (gain_margin_exact's search)
        key = ("monodromy", tuple(names), h) if override is None else None
        if key is not None and key in self._cache:
            groups, h = self._cache[key]
        else:
            idx = self.cycle_override(names)
            # blocks with no state on a cycle and no output on one add nothing
            onc = self._cycle_blocks()
            names = [n for n in names if n in onc]
            over = self._merge(names, {k: v for k, v in idx.items() if k in names}, override)
            dts = [over.get(n, self.blocks[n]).dt for n in names]
            if h is None:
                h = base_step(dts)
            groups = self._groups(names, h, over)
            if key is not None:
                self._cache[key] = (groups, h)
        N = self._period(groups)
        maps, nX = self._phase_maps(groups, None, None, N, batch, gains=gains)
        Phi = np.broadcast_to(np.eye(nX), batch + (nX, nX)).copy()
        for (P, Q, R, S) in maps:
            Phi = P @ Phi
        return Phi, N * h


#: A closed-loop eigenvalue this close to z = 1 is *neutral*: a direction along a
#: family of equilibria (the object's angle θ at a hold from a simulation, where
#: the load depends on it: any angle is a hold), not an instability.
NEUTRAL_TOL = 1e-9


def spectral_radius(Phi: np.ndarray) -> np.ndarray:
    """Largest |eigenvalue| of the (batched) monodromy ``Phi`` over the modes that
    are not neutral (within :data:`NEUTRAL_TOL` of z = 1); < 1: asymptotically
    stable apart from the neutral directions, which the loop cannot move."""
    Phi = np.asarray(Phi)
    if Phi.shape[-1] == 0:
        return np.zeros(Phi.shape[:-2]) if Phi.ndim > 2 else np.float64(0.0)
    ev = np.linalg.eigvals(Phi)
    mag = np.where(np.abs(ev - 1.0) < NEUTRAL_TOL, 0.0, np.abs(ev))
    return mag.max(axis=-1)


def _snap_integrators(A: np.ndarray, tol: float = 1e-8) -> np.ndarray:
    """``A`` with its real eigenvalues within ``tol`` of z = 1 moved to exactly 1.

    Such a pole (a time constant above 2e6 s at 50 Hz) is an integrator (the PI's)
    blurred by the rounding of the finite-difference Jacobians and of the lifting
    product (1 - 1.7e-10 on slip_avoidance). Left there it makes L finite at
    z = 1 and drags python-control's default Bode range down to 1e-9 rad/s. Each
    one is moved by a rank-one change ``(1 - λ) v w^T / (w^T v)`` (right and left
    eigenvectors), which leaves every other eigenvalue where it is.
    """
    if A.ndim != 2 or A.shape[0] == 0:
        return A
    lam, wl, vr = scipy.linalg.eig(A, left=True, right=True)
    out = A.astype(float).copy()
    for i, li in enumerate(lam):
        if abs(li.imag) < tol and 0 < abs(1.0 - li.real) < tol:
            v, w = vr[:, i:i + 1], wl[:, i:i + 1]
            out = out + ((1.0 - li) * (v @ w.conj().T) / (w.conj().T @ v)[0, 0]).real
    return out


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation ``(e^{Ah}, int_0^h e^{As} ds B)``."""
    n, m = A.shape[0], B.shape[1]
    if n == 0:
        return A.copy(), B.copy()
    Mx = np.zeros((n + m, n + m))
    Mx[:n, :n] = A * h
    Mx[:n, n:] = B * h
    E = scipy.linalg.expm(Mx)
    return E[:n, :n], E[:n, n:]


# --------------------------------------------------------------------------- #
# a whole diagram
# --------------------------------------------------------------------------- #
def linearize_diagram(diagram: Any, op: Any, *, continuous: bool = False, kinks: str = "regularized",
                      blocks: Mapping[str, Any] | None = None) -> LinearDiagram:
    """Every block of ``diagram`` linearised at the operating point ``op``.

    Parameters
    ----------
    diagram : Diagram
        The (noiseless) diagram ``op`` was computed for.
    op : OperatingPoint
        From :mod:`analysis.operating_point`.
    continuous : bool
        Linearise the blocks' continuous forms (``dt = 0``: the continuous
        idealisation); their states at rest are solved for the same inputs and
        outputs as ``op`` (a discretised filter's state is not the continuous one).
    kinks : {"regularized", "plus", "minus"}
        Rule at the kink of the controller's absolute value (35) (module docstring).
    blocks : mapping, optional
        Prebuilt blocks (name -> SlipBlock) replacing ``diagram.build_blocks``.

    Returns
    -------
    LinearDiagram
    """
    from slipsim.analysis.linear.operating_point import block_steady_state, diagram_connections

    if kinks not in KINK_RULES:
        raise ValueError(f"kinks must be one of {KINK_RULES}, got {kinks!r}")
    if blocks is not None:
        built = dict(blocks)
    elif not continuous:
        built = diagram.build_blocks()
    else:
        # every block in its continuous form; a block that has none (the
        # supervisor's mode latch is discrete by nature) stays as it is: its
        # states must then drop out of the loops (they are mode logic at a hold)
        built = {}
        discrete = diagram.build_blocks()
        for name in discrete:
            bt = diagram.block_types[name]
            try:
                built[name] = bt.factory(name=name, dt=0.0, **diagram.effective_params[name])
            except ValueError:
                built[name] = discrete[name]
    lin = []
    for name, b in built.items():
        x, u = op.x[name], op.u[name]
        if continuous and b.nstates != len(x) or (continuous and b.kernel.dt == 0 and b.nstates):
            targets = dict(zip(op.names[name]["outputs"], op.y[name]))
            guess = x if b.nstates == len(x) else None
            x = block_steady_state(b, u, op.t, guess, targets)
        lin.append(linearize_block(b, x, u, op.t, name=name, kinks=kinks))
    return LinearDiagram(lin, diagram_connections(diagram), op=op)
