"""Operating points of a diagram: the hold steady state of the paper's Figure 6 loop.

A *hold* is the equilibrium the slip controller settles at once the load is
constant (DESIGN §7): the object sticks (ω = 0, ż = 0), the observer agrees
(ω̂ = 0, ẑ = y/σ0), the PI has driven the slippage indicator to its reference
(S = S̄_a, (37)), the C_d filter is at rest (f_nd = 0, (35)–(36)) and the gripper
applies the reference force. The grasp force there is the quasi-static force of
:func:`blocks.contact.quasi_static_grasp_force` for the load, which we check; the
blocks supply it (role ``QUASI_STATIC``), this module knows no contact mechanics.

Two ways to get it, both returning an :class:`OperatingPoint` with every state,
input and output of every block named (``"block.signal"``):

* :func:`from_simulation` -- the end of a (noiseless) nonlinear run of the diagram,
  polished by :func:`solve`;
* :func:`solve` -- a least-squares solve of the steady-state equations (continuous
  blocks: dx/dt = 0; discrete blocks: x = step(x, u)) with every block's own
  kernels, from a guess; :func:`hold_point` builds the guess from the
  quasi-static grasp force for a chosen object, load and (optionally) target f_n.

States that are clocks (a noise counter ``k``: ``k+ = k + 1`` whatever the rest)
have no steady state and are held; neutral integrators (θ = ∫ω) keep their
guessed value (any value is an equilibrium).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.optimize

from slipsim.blocks import roles
from slipsim.blocks.roles import role_of

__all__ = [
    "NoHoldError",
    "OperatingPoint",
    "evaluate",
    "residual",
    "solve",
    "hold_point",
    "from_simulation",
    "noiseless",
    "with_object",
    "diagram_connections",
    "iosys_point",
    "plant_indicator",
]

Key = tuple[str, str]

# Blocks that take the contact parameter set (object, mu, beta_a, ...) declare
# the role ``blocks.roles.CONTACT``; analysis finds every block by its roles.


class NoHoldError(ValueError):
    """The diagram has no hold (steady state with the object at rest) near the guess.

    A finding, not a malfunction: e.g. a plant whose real friction is below the
    controller's model slips at the force the controller settles at. ``residual``
    is the steady-state residual left, ``where`` the state it is largest at.
    """

    def __init__(self, message: str, residual: float = math.nan, where: str = "") -> None:
        super().__init__(message)
        self.residual = float(residual)
        self.where = where


# --------------------------------------------------------------------------- #
# diagram helpers
# --------------------------------------------------------------------------- #
def diagram_connections(diagram: Any) -> list[tuple[Key, Key]]:
    """Connections of a diagram as ``((src, out), (dst, in))`` pairs."""
    out = []
    for c in diagram.connections:
        if hasattr(c, "src"):
            out.append(((c.src, c.src_signal), (c.dst, c.dst_signal)))
        else:
            a, b = (s.strip() for s in str(c).split("->"))
            out.append((tuple(a.split(".", 1)), tuple(b.split(".", 1))))
    return out


def _types(diagram: Any) -> dict[str, str]:
    return {n: s.type for n, s in diagram.specs.items()}


def noiseless(diagram: Any) -> Any:
    """The diagram with every noise standard deviation (``std_*`` parameters) set to 0.

    Linearisation is of the deterministic loop; noise enters as a separate input.
    """
    changes = {}
    for name, bt in diagram.block_types.items():
        for p in bt.params:
            if p.name.startswith("std_"):
                changes[f"{name}.{p.name}"] = 0.0
    return diagram.with_params(changes) if changes else diagram


def with_object(diagram: Any, obj: str | None = None, **contact: float) -> Any:
    """The diagram with a contact preset (Table 2 object) and/or contact values on
    every contact block (role ``CONTACT``: slider, CoR estimator, observer, slippage indicator)."""
    changes = {}
    for name, t in _types(diagram).items():
        if role_of(t, roles.CONTACT):
            if obj is not None:
                changes[f"{name}.object"] = obj
            for k, v in contact.items():
                changes[f"{name}.{k}"] = float(v)
    return diagram.with_params(changes) if changes else diagram


# --------------------------------------------------------------------------- #
# evaluation of all signals and of the steady-state residual
# --------------------------------------------------------------------------- #
def _call_output(b, t, x, u):
    y = np.empty(b.noutputs)
    b.kernel.output(float(t), x, u, b.kernel.p, y)
    return y


def _call_step(b, t, x, u):
    d = np.empty(b.nstates)
    b.kernel.step(float(t), x, u, b.kernel.p, d)
    return d


def evaluate(
    blocks: Mapping[str, Any],
    connections: Sequence[tuple[Key, Key]],
    x: Mapping[str, np.ndarray],
    t: float,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Every block's inputs and outputs at time ``t`` for the states ``x``.

    Outputs are recomputed until no input changes (the feedthrough graph is
    acyclic, so this ends after at most one pass per block on a chain).
    """
    u = {n: np.zeros(b.ninputs) for n, b in blocks.items()}
    y = {n: np.zeros(b.noutputs) for n, b in blocks.items()}
    idx_in = {n: {s: i for i, s in enumerate(b.input_labels)} for n, b in blocks.items()}
    idx_out = {n: {s: i for i, s in enumerate(b.output_labels)} for n, b in blocks.items()}
    wiring = [(s[0], idx_out[s[0]][s[1]], d[0], idx_in[d[0]][d[1]]) for s, d in connections]
    for _ in range(len(blocks) + 2):
        for n, b in blocks.items():
            y[n] = _call_output(b, t, np.ascontiguousarray(x[n], dtype=float), u[n])
        changed = False
        for sn, si, dn, di in wiring:
            v = y[sn][si]
            if u[dn][di] != v:
                if not (math.isnan(v) and math.isnan(u[dn][di])):
                    changed = True
                u[dn][di] = v
        if not changed:
            break
    return u, y


def residual(blocks, connections, x, t) -> dict[str, np.ndarray]:
    """Steady-state residual per block: dx/dt (continuous) or step(x, u) - x (discrete)."""
    u, _ = evaluate(blocks, connections, x, t)
    r = {}
    for n, b in blocks.items():
        if b.nstates == 0:
            continue
        d = _call_step(b, t, np.ascontiguousarray(x[n], dtype=float), u[n])
        r[n] = d if b.kernel.dt == 0 else d - x[n]
    return r


# --------------------------------------------------------------------------- #
# the operating point
# --------------------------------------------------------------------------- #
@dataclass
class OperatingPoint:
    """States, inputs and outputs of every block at an equilibrium.

    Attributes
    ----------
    t : float
        Time (s) at which time-dependent blocks (sources, schedules) are evaluated.
    x, u, y : dict[str, ndarray]
        Per block: states, inputs, outputs (SI units of the block's signals).
    names : dict[str, dict[str, list[str]]]
        Per block the names of ``states``, ``inputs``, ``outputs``.
    residual : float
        Largest steady-state residual left (in the states' units per s, or per step).
    held : list[str]
        States held at their guess (clocks such as a noise counter).
    source : str
        How it was obtained (``"simulation"``, ``"solved"``).
    """

    t: float
    x: dict[str, np.ndarray]
    u: dict[str, np.ndarray]
    y: dict[str, np.ndarray]
    names: dict[str, dict[str, list[str]]]
    residual: float = 0.0
    held: list[str] = field(default_factory=list)
    source: str = "solved"
    info: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, signal: str) -> float:
        """Value of ``"block.name"`` (an output, else a state, else an input)."""
        if "." not in signal:
            raise KeyError(f"expected 'block.signal', got {signal!r}")
        blk, s = signal.split(".", 1)
        if blk not in self.names:
            raise KeyError(f"no block '{blk}' in the operating point")
        nm = self.names[blk]
        for kind, arr in (("outputs", self.y), ("states", self.x), ("inputs", self.u)):
            if s in nm[kind]:
                return float(arr[blk][nm[kind].index(s)])
        raise KeyError(f"block '{blk}' has no signal or state '{s}'")

    def rows(self) -> list[tuple[str, str, str, float]]:
        """``(block, kind, name, value)`` for every state, input and output."""
        out = []
        for blk, nm in self.names.items():
            for kind, arr in (("state", self.x), ("input", self.u), ("output", self.y)):
                for i, s in enumerate(nm[kind + "s"]):
                    out.append((blk, kind, s, float(arr[blk][i])))
        return out

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"t": self.t, "residual": self.residual, "source": self.source, "held": self.held}
        for blk, kind, s, v in self.rows():
            d.setdefault(blk, {}).setdefault(kind + "s", {})[s] = v
        d["info"] = {k: v for k, v in self.info.items() if isinstance(v, (int, float, str))}
        return d

    def table(self) -> str:
        """Plain-text table of every named value."""
        return "\n".join(f"{b:>18s} {k:6s} {s:12s} {v: .6g}" for b, k, s, v in self.rows())


def _names(blocks) -> dict[str, dict[str, list[str]]]:
    return {
        n: {"states": list(b.state_labels), "inputs": list(b.input_labels), "outputs": list(b.output_labels)}
        for n, b in blocks.items()
    }


# Coordinates of an equilibrium family (any value is a hold; role
# HOLD_COORDINATES, e.g. the object's rotation in the hand and its slip
# distance): held at their guess; their residual (ω, ω c) is enforced anyway by
# the slider's own (z, ω) equations.


def _clock_states(blocks, connections, x, t) -> set[tuple[str, int]]:
    """States whose residual is a nonzero constant whatever any state does (clocks,
    counters such as a noise sample index): they have no steady state and are held."""
    r0 = residual(blocks, connections, x, t)
    cand = {(n, i) for n, r in r0.items() for i in range(r.size) if abs(r[i]) > 1e-12}
    if not cand:
        return set()
    for n, b in blocks.items():
        for j in range(b.nstates):
            if not cand:
                return cand
            xx = {k: v.copy() for k, v in x.items()}
            xx[n][j] += 1e-3 * (1.0 + abs(xx[n][j]))
            r1 = residual(blocks, connections, xx, t)
            cand = {(m, i) for (m, i) in cand if abs(r1[m][i] - r0[m][i]) <= 1e-12 * max(1.0, abs(r0[m][i]))}
    return cand


def solve(
    blocks: Mapping[str, Any],
    connections: Sequence[tuple[Key, Key]],
    x_guess: Mapping[str, Sequence[float]],
    t: float,
    *,
    tol: float = 1e-10,
    max_nfev: int = 400,
    source: str = "solved",
) -> OperatingPoint:
    """Steady state of the diagram near ``x_guess`` (least squares on the residual).

    Parameters
    ----------
    blocks : mapping name -> SlipBlock
    connections : sequence of ((src, out), (dst, in))
    x_guess : mapping name -> state vector
        Starting guess (e.g. the end of a simulation); blocks missing use their x0.
    t : float
        Evaluation time (s) of time-dependent blocks.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    NoHoldError
        When no steady state is found (the residual stays above ``1e-6``).
    """
    x0 = {n: np.asarray(x_guess.get(n, b.x0), dtype=float).copy() for n, b in blocks.items()}
    clocks = _held_states(blocks, connections, x0, t)
    free = [(n, i) for n, b in blocks.items() for i in range(b.nstates) if (n, i) not in clocks]
    # scale: states of very different sizes (z ~ 1e-3 rad, x_i ~ 5 N)
    scale = np.array([max(abs(x0[n][i]), 1e-3) for n, i in free])

    def unpack(v):
        xx = {k: a.copy() for k, a in x0.items()}
        for (n, i), val in zip(free, v * scale):
            xx[n][i] = val
        return xx

    # residual scaling: continuous residuals (per s) times a reference time step
    def F(v):
        r = residual(blocks, connections, unpack(v), t)
        out = []
        for n, i in free:
            ri = r[n][i]
            if blocks[n].kernel.dt == 0:
                ri = ri * 1e-3
            out.append(ri / max(abs(x0[n][i]), 1e-3))
        return np.asarray(out)

    v0 = np.array([x0[n][i] for n, i in free]) / scale
    x = unpack(_root(F, v0, max_nfev)) if free else x0
    res = _hold_residual(blocks, connections, x, t, clocks)
    u, y = evaluate(blocks, connections, x, t)
    return OperatingPoint(
        t=float(t), x=x, u=u, y=y, names=_names(blocks), residual=res,
        held=[f"{n}.{blocks[n].state_labels[i]}" for n, i in sorted(clocks)], source=source,
    )


def _held_states(blocks, connections, x, t) -> set[tuple[str, int]]:
    """States kept at their guess by :func:`solve`: clocks (counters) and the
    coordinates a block declares free at a hold (``roles.HOLD_COORDINATES``)."""
    held = _clock_states(blocks, connections, x, t)
    for n, b in blocks.items():
        for s in role_of(b, roles.HOLD_COORDINATES) or ():
            if s in b.state_labels:
                held.add((n, b.state_labels.index(s)))
    return held


def _root(F, v0: np.ndarray, max_nfev: int) -> np.ndarray:
    """A zero of the square system ``F``: Powell's hybrid Newton first, least squares as fallback."""
    sol = scipy.optimize.root(F, v0, method="hybr", options={"xtol": 1e-14, "maxfev": max_nfev * 10})
    best = sol.x
    if not np.all(np.isfinite(best)) or np.max(np.abs(F(best))) > 1e-10:
        ls = scipy.optimize.least_squares(F, v0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=max_nfev,
                                          method="trf", x_scale="jac")
        if not np.all(np.isfinite(best)) or np.max(np.abs(F(ls.x))) < np.max(np.abs(F(best))):
            best = ls.x
    return best


def _hold_residual(blocks, connections, x, t, held) -> float:
    """Largest residual of the states not held; NoHoldError above 1e-6, naming the worst state."""
    r = residual(blocks, connections, x, t)
    live = [(n, i, abs(v[i])) for n, v in r.items() for i in range(v.size) if (n, i) not in held]
    res = float(max((a[2] for a in live), default=0.0))
    if not np.isfinite(res) or res > 1e-6:
        worst = max(live, key=lambda a: a[2])
        where = f"{worst[0]}.{blocks[worst[0]].state_labels[worst[1]]}"
        raise NoHoldError(f"no steady state found near the guess: residual {res:.3g} at {where}", res, where)
    return res


# --------------------------------------------------------------------------- #
# guesses: per-block steady state, the end of a run, the quasi-static force
# --------------------------------------------------------------------------- #
def block_steady_state(b: Any, u: Sequence[float], t: float, x_guess: Sequence[float] | None = None,
                       targets: Mapping[str, float] | None = None, use_residual: bool = True) -> np.ndarray:
    """State of one block at rest for the held input ``u`` (least squares).

    Equations: dx/dt = 0 (continuous) or x = step(x, u) (discrete), plus
    ``output[name] = value`` for each of ``targets`` (e.g. a logged output, or the
    grasp force the finger must apply). Clock states (counters) keep their guess.
    ``use_residual=False`` solves the targets alone (a guess for an integrator
    whose inputs are not yet consistent).
    """
    x = np.asarray(b.x0 if x_guess is None else x_guess, dtype=float).copy()
    if b.nstates == 0:
        return x
    u = np.ascontiguousarray(np.asarray(u, dtype=float))
    tg = [(b.output_labels.index(k), float(v)) for k, v in (targets or {}).items() if k in b.output_labels]
    cont = b.kernel.dt == 0

    def res_of(xx):
        d = _call_step(b, t, np.ascontiguousarray(xx), u)
        return d if cont else d - xx

    r0 = res_of(x)
    moved = _responding_states(b, x, u, t, r0)
    free = [i for i in range(b.nstates) if moved[i] or abs(r0[i]) <= 1e-12]
    if not free:
        return x
    sc = np.array([max(abs(x[i]), 1e-3) for i in free])

    def F(v):
        xx = x.copy()
        xx[free] = v * sc
        r = res_of(xx)[free] * (1e-3 if cont else 1.0) * (1.0 if use_residual else 0.0)
        y = _call_output(b, t, np.ascontiguousarray(xx), u)
        e = [(y[j] - val) / max(abs(val), 1e-3) for j, val in tg]
        return np.concatenate([r / sc, np.asarray(e, dtype=float)])

    # a clipped output (PI at its lower clamp) is flat: if the first guess lands
    # there, restart from the block's initial state and from the target value
    starts = [x[free] / sc, np.asarray(b.x0, dtype=float)[free] / sc]
    if np.max(np.abs(F(starts[0])), initial=0.0) < 1e-14:
        return x  # already at rest for these inputs (a later Gauss-Seidel sweep)
    if tg:
        starts.append(np.full(len(free), tg[0][1]) / sc)
    x[free] = _best_fit(F, starts) * sc
    return x


def _responding_states(b: Any, x: np.ndarray, u: np.ndarray, t: float, r0: np.ndarray) -> np.ndarray:
    """Mask of the states whose residual moves when a state or an input is nudged
    (a clock's update ignores the state and every input: it never moves)."""
    cont = b.kernel.dt == 0
    moved = np.zeros(b.nstates, dtype=bool)
    for j in range(b.nstates + b.ninputs):
        xx, uu = x.copy(), u.copy()
        if j < b.nstates:
            xx[j] += 1e-3 * (1.0 + abs(x[j]))
        else:
            uu[j - b.nstates] += 1e-3 * (1.0 + abs(u[j - b.nstates]))
        d = _call_step(b, t, np.ascontiguousarray(xx), np.ascontiguousarray(uu))
        rr = d if cont else d - xx
        moved |= np.abs(rr - r0) > 1e-12 * np.maximum(1.0, np.abs(r0))
    return moved


def _best_fit(F, starts: list[np.ndarray]) -> np.ndarray:
    """The least-squares solution of ``F`` of lowest cost over ``starts`` (stops at a zero)."""
    best = None
    for v0 in starts:
        sol = scipy.optimize.least_squares(F, v0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
        if best is None or sol.cost < best.cost:
            best = sol
        if best.cost < 1e-20:
            break
    return best.x


def all_outputs(diagram: Any) -> list[str]:
    """Every block output of the diagram as ``"block.signal"``."""
    return [f"{n}.{s}" for n, b in diagram.blocks.items() for s in b.output_labels]


def from_simulation(diagram: Any, *, duration: float | None = None, result: Any = None,
                    continuous: bool = False) -> OperatingPoint:
    """The hold at the end of a noiseless nonlinear run, polished by :func:`solve`.

    Each block's state is reconstructed from the logged signals at the last log
    time (its inputs held, its logged outputs matched, at rest), then the whole
    diagram is solved for the steady state from there.

    Parameters
    ----------
    diagram : Diagram
        Noise is switched off (:func:`noiseless`) before running.
    duration : float, optional
        Run length (s); default the diagram's.
    result : Result, optional
        A run already made with every output logged (skips the simulation).
    continuous : bool
        Blocks in their continuous forms (the operating point of the continuous
        idealisation).
    """
    import slipsim.diagrams as _dg

    d = noiseless(diagram)
    d = d.replace(log=all_outputs(d))
    if result is None:
        result = _dg.simulate(d, duration=duration, continuous=continuous)
    t_end = float(result.t[-1])
    blocks = d.build_blocks(continuous=continuous)
    conns = diagram_connections(d)
    end = {k: float(v[-1]) for k, v in result.signals.items()}
    xg = {}
    for n, b in blocks.items():
        u = np.zeros(b.ninputs)
        for (s, dst) in conns:
            if dst[0] == n:
                u[b.input_labels.index(dst[1])] = end.get(f"{s[0]}.{s[1]}", 0.0)
        targets = {s: end[f"{n}.{s}"] for s in b.output_labels if f"{n}.{s}" in end}
        xg[n] = block_steady_state(b, u, t_end, b.x0, targets)
    op = solve(blocks, conns, xg, t_end, source="simulation")
    op.info["t_end"] = t_end
    op.info["end_of_run"] = end
    return op


# --------------------------------------------------------------------------- #
# direct solution at a chosen object, load and grasp force
# --------------------------------------------------------------------------- #
def _all(diagram: Any, role: str) -> list[str]:
    """The blocks (file order) with ``role`` (``blocks.roles``)."""
    return [n for n, s in diagram.specs.items() if role_of(s.type, role) is not None]


def _first(diagram: Any, role: str) -> str | None:
    """The first block (file order) with ``role`` (``blocks.roles``), or None."""
    names = _all(diagram, role)
    return names[0] if names else None


def _quasi_static(diagram: Any, name: str | None, what: str) -> tuple[Any, Any]:
    """(block, its ``roles.QUASI_STATIC`` callable ``what``); ValueError if it has none."""
    if name is None:
        raise ValueError("the diagram has no contact plant (role PLANT): no contact to read")
    b = diagram.blocks[name]
    qs = role_of(b, roles.QUASI_STATIC)
    if not qs or what not in qs:
        raise ValueError(f"block {name!r} ({b.block_type}) declares no quasi-static contact model "
                         f"(role QUASI_STATIC with {what!r})")
    return b, qs[what]


def contact_of(diagram: Any, block: str | None = None):
    """The contact model of a diagram's plant (or of ``block``), as its declaration's
    ``roles.QUASI_STATIC["contact"]`` gives it (the paper's blocks: a ContactParams)."""
    b, contact = _quasi_static(diagram, block or _first(diagram, roles.PLANT), "contact")
    return contact(b)


def load_at_rest(diagram: Any, t: float) -> tuple[float, float]:
    """(f_ext, tau_ext) of the diagram's load block at time ``t`` with the object at
    rest in the fingers (θ = 0 and the lift's acceleration at ``t``)."""
    blocks = diagram.blocks
    x = {n: b.x0.copy() for n, b in blocks.items()}
    _, y = evaluate(blocks, diagram_connections(diagram), x, t)
    name = _first(diagram, roles.LOAD)
    if name is None:
        raise ValueError("the diagram has no load block")
    b, io = blocks[name], role_of(blocks[name], roles.LOAD)
    return float(y[name][b.output_labels.index(io["f_t"])]), float(y[name][b.output_labels.index(io["tau"])])


def quasi_static_force(diagram: Any, t: float) -> float:
    """The grasp force (N) holding the diagram's load at ``t`` with S = S̄_a: the
    controller model's ``roles.QUASI_STATIC["grasp_force"]`` (the paper's indicator:
    quasi-static grasp force of the contact mechanics), S̄_a of the slip regulator,
    c~_max of the CoR estimate."""
    f_t, tau = load_at_rest(diagram, t)
    # the force the *controller* settles at: its own contact model (the
    # indicator's), which may differ from the plant's (uncertainty studies)
    model = next((n for n in _all(diagram, roles.CONTROLLER_MODEL) if role_of(diagram.blocks[n], roles.QUASI_STATIC)),
                 None)
    b, grasp_force = _quasi_static(diagram, model or _first(diagram, roles.PLANT), "grasp_force")
    pi = _first(diagram, roles.SLIP_REGULATOR)
    s_ref = diagram.blocks[pi].param_values[role_of(diagram.blocks[pi], roles.SLIP_REGULATOR)["reference"]] if pi else 0.8
    cor = _first(diagram, roles.COR)
    cmax = diagram.blocks[cor].param_values.get(role_of(diagram.blocks[cor], roles.COR)["limit"]) if cor else None
    return float(grasp_force(b, f_t, tau, s_ref, cmax))


def plant_indicator(diagram: Any, f_n: float, t: float) -> float:
    """The *plant's* slippage indicator S for the diagram's load at rest under the
    grasp force ``f_n`` (N): ``roles.QUASI_STATIC["indicator"]`` of the plant (the
    paper's slider: S = σ0|z|/g (37) with its own contact, which may differ from the
    controller's in uncertainty studies, and its c~_max). S >= 1: the object cannot
    stay at rest. NaN without a contact plant (role ``PLANT``) or a load."""
    plant = _first(diagram, roles.PLANT)
    if plant is None or _first(diagram, roles.LOAD) is None:
        return math.nan
    b, indicator = _quasi_static(diagram, plant, "indicator")
    f_t, tau = load_at_rest(diagram, t)
    return float(indicator(b, f_t, tau, f_n))


def mass_for_force(diagram: Any, f_n: float, t: float) -> float:
    """Object mass (kg) of the diagram's load block for which the hold needs ``f_n`` (N)."""
    if not (isinstance(f_n, (int, float)) and f_n > 0 and math.isfinite(f_n)):
        raise ValueError(f"f_n must be a positive force (N), got {f_n!r}")
    name = _first(diagram, roles.LOAD)
    if name is None:
        raise ValueError("the diagram has no load block: cannot set a load for f_n")
    mass = role_of(diagram.blocks[name], roles.LOAD)["mass"]

    def gap(logm):
        return math.log(quasi_static_force(diagram.with_params({f"{name}.{mass}": math.exp(logm)}), t)) - math.log(f_n)

    lo, hi = math.log(1e-4), math.log(50.0)
    if gap(lo) > 0 or gap(hi) < 0:
        raise NoHoldError(f"f_n = {f_n:g} N is out of reach with masses 1e-4..50 kg for this load")
    return math.exp(scipy.optimize.brentq(gap, lo, hi, xtol=1e-12))


def default_hold_time(diagram: Any) -> float:
    """Where a hold is sought by default: the end of the run, or, in a diagram
    that pivots (a ``supervisor`` with ``t_pivot >= 0``), just before pivoting
    starts (the hold in slipping-avoidance mode)."""
    t = float(diagram.duration)
    for n, s in diagram.specs.items():
        sched = role_of(s.type, roles.SCHEDULE)
        if sched:
            tp = float(diagram.blocks[n].param_values.get(sched["start"], -1.0))
            if 0.0 <= tp < t:
                t = max(tp - 0.01, 0.0)
    return t


# Outputs that a hold fixes at the quasi-static grasp force f*: role HOLD_FORCE.


def hold_point(
    diagram: Any,
    *,
    obj: str | None = None,
    mass: float | None = None,
    l_cog: float | None = None,
    f_n: float | None = None,
    t: float | None = None,
    params: Mapping[str, Any] | None = None,
) -> tuple[Any, OperatingPoint]:
    """Solve the hold of ``diagram`` directly, at a chosen object, load and grasp force.

    Steps: noise off; the object's contact preset on every contact block; the
    load's ``mass``/``l_cog`` (or the mass for which the hold needs ``f_n``); the
    quasi-static grasp force f* of the load (S = S̄_a, (37)); a guess with every
    force-carrying block at f* and every other block at rest for its inputs
    (Gauss-Seidel over the blocks); a least-squares polish of the whole diagram.

    Parameters
    ----------
    diagram : Diagram
    obj : str, optional
        Contact preset (``big_resin_block``, ..., or ``cardboard``).
    mass, l_cog : float, optional
        Load block parameters (kg, m).
    f_n : float, optional
        Target grasp force (N): the load's mass is solved for it (overrides ``mass``).
    t : float, optional
        Evaluation time (s) of the time-dependent blocks; default
        :func:`default_hold_time` (the end of the run, after the lift and the
        scheduled pushes, or just before a scheduled pivot).
    params : mapping, optional
        Extra ``"block.param"`` changes (gains...).

    Returns
    -------
    (Diagram, OperatingPoint)
        The modified diagram the point belongs to, and the point (``info``
        carries ``f_star`` the quasi-static force, ``mass``, ``S_plant`` the
        plant's own indicator at the hold).

    Raises
    ------
    NoHoldError
        No steady state, no mass for ``f_n``, or the plant's own indicator is
        >= 1 at the force the controller settles at (the real object slips).
    """
    d, load, lr = _loaded(diagram, obj, mass, l_cog, params)
    t_op = float(default_hold_time(d) if t is None else t)
    if f_n is not None:
        d = d.with_params({f"{load}.{lr['mass']}": mass_for_force(d, float(f_n), t_op)})
    f_star = quasi_static_force(d, t_op)
    # the controller settles at f*; if the *plant* is past its limit surface there
    # the object cannot rest (the solver may still meet its tolerance at
    # breakaway, where the sliding is that slow, or fail on it): no hold
    s_plant = plant_indicator(d, f_star, t_op)
    if s_plant >= 1.0:
        raise NoHoldError(f"it slips: the plant's slippage indicator is {s_plant:.4f} >= 1 at the "
                          f"{f_star:.4g} N the controller settles at (the object is past breakaway)")
    blocks, conns, types = d.blocks, diagram_connections(d), _types(d)
    op = solve(blocks, conns, _hold_guess(blocks, conns, types, f_star, t_op), t_op, source="solved")
    op.info["f_star"] = f_star
    fin = _first(d, roles.GRASP_FORCE)
    op.info["f_n"] = float(op[f"{fin}.{role_of(types[fin], roles.GRASP_FORCE)}"]) if fin else f_star
    op.info["S_plant"] = plant_indicator(d, op.info["f_n"], t_op)
    op.info["mass"] = float(blocks[load].param_values[lr["mass"]]) if load else float("nan")
    op.info["object"] = obj or "diagram"
    return d, op


def _loaded(diagram: Any, obj: str | None, mass: float | None, l_cog: float | None,
            params: Mapping[str, Any] | None) -> tuple[Any, str | None, dict[str, str]]:
    """The noiseless diagram with ``params``, the object and the load's mass and
    lever set; the load block's name and its role map (``mass``, ``lever``)."""
    d = noiseless(diagram)
    if params:
        d = d.with_params(dict(params))
    if obj is not None:
        d = with_object(d, obj)
    load = _first(d, roles.LOAD)
    lr = role_of(d.blocks[load], roles.LOAD) if load else {"mass": "mass", "lever": "l_cog"}
    ch = {}
    if l_cog is not None:
        ch[f"{load}.{lr['lever']}"] = float(l_cog)
    if mass is not None:
        ch[f"{load}.{lr['mass']}"] = float(mass)
    return (d.with_params(ch) if ch else d), load, lr


def _hold_guess(blocks, conns, types, f_star: float, t: float) -> dict[str, np.ndarray]:
    """Every force-carrying block (role HOLD_FORCE) at ``f_star``, every other at rest
    for its inputs: three Gauss-Seidel sweeps over the blocks."""
    x = {n: b.x0.copy() for n, b in blocks.items()}
    for _sweep in range(3):
        for n, b in blocks.items():
            u, _ = evaluate(blocks, conns, x, t)
            seed = role_of(types[n], roles.HOLD_FORCE)
            targets = {seed: f_star} if seed else None
            x[n] = block_steady_state(b, u[n], t, x[n], targets, use_residual=seed is None)
    return x


# --------------------------------------------------------------------------- #
# bridge to python-control's interconnection of the diagram
# --------------------------------------------------------------------------- #
def iosys_point(diagram: Any, op: OperatingPoint, sys: Any) -> tuple[np.ndarray, np.ndarray]:
    """The hold ``op`` as ``(x, u)`` vectors of ``sys = slipsim.diagrams.to_iosys(diagram, ...)``.

    ``to_iosys`` interconnects the blocks' continuous forms, whose states at rest
    are not always a discrete block's (a discretised filter's state is scaled
    differently): each block's continuous state is solved at rest for the hold's
    inputs and outputs, as :func:`analysis.linear.linearize.linearize_diagram`
    does for the continuous idealisation, and stacked in the order of
    ``sys.state_labels``. ``u`` holds, for each external input of ``sys`` (a cut
    ``"block.signal"``), the hold's value of that input. With these,
    ``control.linearize(sys, x, u)`` is the continuous idealisation at the hold.

    Raises
    ------
    ValueError
        ``sys`` does not come from ``to_iosys(diagram)`` (state or input names
        that are not the diagram's).
    """
    blocks = diagram.build_blocks(continuous=True)
    xs: dict[str, np.ndarray] = {}
    for name, b in blocks.items():
        x = np.asarray(op.x[name], dtype=float)
        if not b.nstates:
            x = np.zeros(0)
        else:
            targets = dict(zip(op.names[name]["outputs"], op.y[name]))
            guess = x if b.nstates == x.size else None
            x = block_steady_state(b, op.u[name], op.t, guess, targets)
        xs[name] = x
    x_vec = np.concatenate([xs[n] for n in blocks]) if blocks else np.zeros(0)
    if x_vec.size != sys.nstates:
        raise ValueError(f"iosys_point: the system has {sys.nstates} states, the diagram's continuous blocks "
                         f"{x_vec.size}: pass the system to_iosys built from this diagram")
    back = {v: k for k, v in getattr(sys, "signal_names", {}).items()}
    u_vec = []
    for lab in sys.input_labels:
        key = back.get(lab)
        if key is None or "." not in key:
            raise ValueError(f"iosys_point: input '{lab}' of the system is not a cut 'block.signal' of the diagram")
        blk, sig = key.split(".", 1)
        u_vec.append(float(op.u[blk][op.names[blk]["inputs"].index(sig)]))
    return x_vec, np.asarray(u_vec, dtype=float)
