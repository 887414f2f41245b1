"""A block declared once: signals, parameters, the layout of ``p``, roles.

:func:`declare` is what a block module writes after its kernels and factory::

    PI_S = declare(
        "pi_s", factory=pi_s,
        summary="PI on the slippage indicator S",
        inputs=(Signal("S", "1", "slippage indicator (37)"), ...),
        outputs=(Signal("f_pi", "N", "static grasp force"),),
        states=(Signal("x_i", "N", "integrator", init="f_init"),),
        params=(Param("k_p", 4.0, "N", "proportional gain", low=0.0), ...),
        layout=("dt", "k_p", "k_i", ...),          # p = [dt, k_p, k_i, ...]
        default_dt=TACTILE_DT,
        feedthrough=("f_pi",),
        roles={roles.OPENING: {"S": "S"}},
    )

From that one declaration:

- the factory's signature is ``factory(*, name=None, dt=default_dt, <every
  parameter>=<default>)`` (``inspect.signature``, ``help``);
- its docstring gains a numpydoc ``Parameters`` section written from the
  parameters (unit, default, range, meaning), so the text cannot drift from the
  checks;
- ``TYPE.pack(dt=dt, k_p=..., ...)`` builds the kernels' ``p`` by name in the
  declared order: a missing, extra or mis-sized slot is an error, and
  ``TYPE.layout.index("k_p")`` is where a kernel reads it (a test perturbs each
  parameter and checks its slot moves);
- ``roles`` say what analysis needs to know of the block (:mod:`blocks.roles`),
  so analysis code looks up roles, never block type names;
- the type is registered under its name (``slipsim blocks`` lists it, YAML
  diagrams may use it).

Adding a block type is one module (kernels, factory, ``declare``) plus its test.
"""

from __future__ import annotations

import inspect
import math
import re
import textwrap
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipsim.blocks.core import BlockType, Param, ParamError, Signal, register

__all__ = ["Layout", "declare", "parameters_section"]


@dataclass(frozen=True)
class Layout:
    """Named slots of a kernel parameter vector ``p``, in order.

    Each slot is a name (one float) or ``(name, size)``; ``size`` ``"*"`` (the
    last slot only) takes a variable-length tail, e.g. a schedule table.
    """

    slots: tuple[tuple[str, int | str], ...]

    @classmethod
    def of(cls, spec: Iterable[str | tuple[str, int | str]]) -> "Layout":
        slots = []
        for s in spec:
            name, size = (s, 1) if isinstance(s, str) else (str(s[0]), s[1])
            if size != "*" and (not isinstance(size, int) or size < 0):
                raise TypeError(f"layout slot '{name}': size must be an int >= 0 or '*', got {size!r}")
            slots.append((name, size))
        names = [n for n, _ in slots]
        if len(set(names)) != len(names):
            raise TypeError(f"layout names a slot twice: {names}")
        if any(sz == "*" for _, sz in slots[:-1]):
            raise TypeError("layout: only the last slot may have variable size '*'")
        return cls(tuple(slots))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.slots)

    def index(self, name: str) -> int:
        """Offset of slot ``name`` in ``p``."""
        off = 0
        for n, size in self.slots:
            if n == name:
                return off
            off += 0 if size == "*" else size
        raise KeyError(f"no slot '{name}' in the layout {list(self.names)}")

    def pack(self, type_name: str, **values: Any) -> np.ndarray:
        """``p`` from one value per slot (floats, bools, or arrays of the slot's size)."""
        missing = [n for n in self.names if n not in values]
        extra = [n for n in values if n not in self.names]
        if missing or extra:
            raise TypeError(
                f"{type_name}: p layout {list(self.names)}: missing {missing}, unexpected {extra}"
            )
        parts = []
        for name, size in self.slots:
            v = np.asarray(values[name], dtype=np.float64).reshape(-1)
            if size != "*" and v.size != size:
                raise TypeError(f"{type_name}: p slot '{name}' holds {size} values, got {v.size}")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{type_name}: p slot '{name}' must be finite, got {values[name]!r}")
            parts.append(v)
        return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(0))

    def unpack(self, p: np.ndarray) -> dict[str, Any]:
        """Slot name -> value (float, or array for a sized slot) of a packed ``p``."""
        out: dict[str, Any] = {}
        off = 0
        for name, size in self.slots:
            if size == "*":
                out[name] = np.asarray(p[off:])
                break
            out[name] = float(p[off]) if size == 1 else np.asarray(p[off:off + size])
            off += size
        return out


def _kind_text(p: Param) -> str:
    return {"float": "float", "int": "int", "bool": "bool", "table": "list of rows", "choice": "str",
            "text": "str", "vector": "list of float", "matrix": "list of rows"}.get(p.kind, p.kind)


def parameters_section(params: Iterable[Param], default_dt: float) -> str:
    """The numpydoc ``Parameters`` section of a declared factory."""
    lines = ["Parameters", "----------"]
    for p in params:
        default = "none (required)" if p.default is None else repr(p.default)
        lines.append(f"{p.name} : {_kind_text(p)}, default {default}")
        unit = "" if p.unit in ("", "-", "bool") else f" ({p.unit})"
        unit = " (in the unit of the connected signals)" if p.unit == "=" else unit
        if p.kind == "choice":
            rng = f" One of {p.range_text()}."
        elif p.kind in ("float", "int") and (p.low > -math.inf or p.high < math.inf):
            rng = f" Range {p.range_text()}."
        else:
            rng = ""
        text = f"{p.doc[:1].upper()}{p.doc[1:]}{unit}.{rng}"
        lines.extend(textwrap.wrap(text, 84, initial_indent="    ", subsequent_indent="    "))
    lines.append("name : str or None, default None")
    lines.append("    Block name (python-control system name).")
    rate = "0 (continuous)" if default_dt == 0 else f"{default_dt:g}"
    lines.append(f"dt : float, default {rate}")
    lines.append("    Sample time (s); 0 = continuous.")
    return "\n".join(lines)


_SECTION_HEAD = re.compile(r"^\w[\w ]*\n-{3,}$", re.M)


def documented_names(doc: str | None) -> list[str] | None:
    """Names in a numpydoc ``Parameters`` section (None when there is none)."""
    doc = inspect.cleandoc(doc or "")
    i = f"\n{doc}".find("\nParameters\n----------")
    if i < 0:
        return None
    body = doc[i + len("Parameters\n----------"):]
    m = _SECTION_HEAD.search(body)
    body = body[:m.start()] if m else body
    names: list[str] = []
    for line in body.splitlines():
        hit = re.match(r"^([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*(?::.*)?$", line)
        if hit:
            names.extend(n.strip() for n in hit.group(1).split(","))
    return names


def _with_parameters(doc: str | None, section: str, type_name: str, params: Iterable[Param]) -> str:
    doc = inspect.cleandoc(doc or "")
    written = documented_names(doc)
    if written is not None:
        # written by hand (with the reasoning behind the defaults): it may not
        # name a parameter the declaration lacks; declared ones it leaves out
        # (a shared set, such as the contact parameters) are generated into it
        params = tuple(params)
        declared = {p.name for p in params} | {"name", "dt"}
        if set(written) - declared:
            raise TypeError(
                f"{type_name}: the factory's Parameters section documents {sorted(set(written) - declared)}, "
                "which the declaration does not have"
            )
        left = [p for p in params if p.name not in written]
        if not left:
            return doc
        extra = "\n".join(parameters_section(left, 0.0).splitlines()[2:-4])
        i = doc.index("Parameters\n----------") + len("Parameters\n----------")
        m = _SECTION_HEAD.search(doc, i)
        j = m.start() if m else len(doc)
        return f"{doc[:j].rstrip()}\n{extra}\n\n{doc[j:]}" if m else f"{doc.rstrip()}\n{extra}"
    # the generated section goes before Returns/Raises/Notes when there are any
    for head in ("Returns\n-------", "Raises\n------", "Notes\n-----", "Examples\n--------"):
        i = doc.find(head)
        if i >= 0:
            return f"{doc[:i]}{section}\n\n{doc[i:]}"
    return f"{doc}\n\n{section}" if doc else section


def _signature(params: Iterable[Param], default_dt: float) -> inspect.Signature:
    kw = inspect.Parameter.KEYWORD_ONLY
    ps = [inspect.Parameter("name", kw, default=None), inspect.Parameter("dt", kw, default=default_dt)]
    ps.extend(inspect.Parameter(p.name, kw, default=p.default) for p in params if p.name not in ("name", "dt"))
    return inspect.Signature(ps)


def declare(
    name: str,
    *,
    factory: Callable[..., Any],
    summary: str,
    inputs: Iterable[Signal] = (),
    outputs: Iterable[Signal] = (),
    states: Iterable[Signal] = (),
    params: Iterable[Param] = (),
    layout: Iterable[str | tuple[str, int | str]] | None = None,
    default_dt: float = 0.0,
    feedthrough: Iterable[str] = (),
    roles: Mapping[str, Any] | None = None,
    consistent: Iterable[str] = (),
    state_outputs: Mapping[str, str] | None = None,
) -> BlockType:
    """Declare, document and register a block type (see the module docstring).

    Parameters
    ----------
    name : str
        Type name, as YAML diagrams write it.
    factory : callable
        ``factory(*, name=None, dt=default_dt, **params) -> SlipBlock``; its
        ``__signature__`` and docstring are completed from this declaration.
    summary : str
        One line for ``slipsim blocks``.
    inputs, outputs, states : iterable of Signal
        In kernel array order, with SI units (``"="``: the block's shared unit,
        see :mod:`blocks.units`); a state's ``init`` names the parameter that
        sets its initial value.
    params : iterable of Param
        Every parameter the factory accepts besides ``name`` and ``dt``.
    layout : iterable, optional
        The slots of ``p`` (see :class:`Layout`); ``TYPE.pack(...)`` fills them.
    default_dt : float
        Default sample time (s), 0 = continuous.
    feedthrough : iterable of str
        Outputs that may read an input at the same instant.
    roles : mapping, optional
        Role -> value for analysis (:mod:`blocks.roles`).
    consistent : iterable of str
        Parameters that must take one value across the blocks of a diagram that
        declare them here (one shared model; ``diagrams.model.check_consistent``).
    state_outputs : mapping, optional
        Output -> state for outputs that equal a state at every instant (y = x,
        no feedthrough): inside the integration the simulator copies the state
        instead of calling the output kernel when only such outputs are needed.

    Returns
    -------
    BlockType
        The registered type.
    """
    params, states, outputs, feedthrough = tuple(params), tuple(states), tuple(outputs), tuple(feedthrough)
    _check_declaration(name, params, states, outputs, feedthrough, dict(state_outputs or {}))
    bt = BlockType(
        name=name,
        factory=factory,
        summary=summary,
        inputs=tuple(inputs),
        outputs=outputs,
        states=states,
        params=params,
        default_dt=float(default_dt),
        feedthrough=tuple(feedthrough),
        layout=None if layout is None else Layout.of(layout),
        roles=dict(roles or {}),
        consistent=tuple(consistent),
        state_outputs=dict(state_outputs or {}),
    )
    factory.__signature__ = _signature(params, bt.default_dt)
    factory.__doc__ = _with_parameters(factory.__doc__, parameters_section(params, bt.default_dt), name, params)
    factory.block_type = bt
    return register(bt)


def _check_declaration(name: str, params: tuple[Param, ...], states: tuple[Signal, ...], outputs: tuple[Signal, ...],
                       feedthrough: tuple[str, ...], state_outputs: dict[str, str]) -> None:
    """A state's ``init`` names a parameter; ``state_outputs`` maps outputs without feedthrough to states."""
    pnames = {p.name for p in params}
    for s in states:
        if s.init and s.init not in pnames:
            raise TypeError(f"{name}: state '{s.name}' init names unknown parameter '{s.init}'")
    for y, x in state_outputs.items():
        if y not in {o.name for o in outputs} or x not in {s.name for s in states} or y in feedthrough:
            raise TypeError(f"{name}: state_outputs {y!r}: {x!r} must map an output without feedthrough to a state")


def param_error(block_type: str | BlockType, param: str, problem: str) -> ParamError:
    """A :class:`ParamError` ``"<type>: parameter '<param>' <problem>"`` for a factory's own checks."""
    tname = block_type.name if isinstance(block_type, BlockType) else str(block_type)
    return ParamError(f"{tname}: parameter '{param}' {problem}", param=param, block_type=tname, problem=problem)
