"""The block contract: one definition of a block's equations, used three ways.

A slipsim block is defined once, by two numba-compiled *kernels* that act on flat
float64 arrays, and is then used

1. as a python-control system (:class:`SlipBlock` is a
   ``control.NonlinearIOSystem``), so ``interconnect``, ``input_output_response``,
   ``linearize`` work on it directly;
2. inside the multi-rate simulator of :mod:`diagrams`, which calls the very same
   kernels from compiled code at the block's sample time;
3. in batch (sweeps, identification), again through the same kernels.

Kernel signature (both kernels, no return value, no allocation)::

    output(t, x, u, p, y)   # writes the outputs y[:] from time, state, input, params
    step(t, x, u, p, out)   # continuous block (dt == 0): out[:] = dx/dt
                            # discrete block  (dt  > 0): out[:] = x[k+1]

``t`` is a float (s); ``x``, ``u``, ``p``, ``y``/``out`` are 1-D contiguous float64
arrays. Kernels are module-level ``@njit`` functions (no closures): everything a
block instance needs (gains, tables, schedules, seeds) lives in its parameter
vector ``p``. A block whose outputs depend on ``u`` at the same instant declares
those outputs as *direct feedthrough*, per output the indices of the inputs it reads
at the same instant (an input that only drives the state update, such as a tracking
input for bumpless transfer, is not listed and so does not close an algebraic loop);
the simulator orders blocks by that graph.

Discrete semantics (as Simulink's fixed-step discrete blocks): at a sample hit
``t_k`` the simulator evaluates ``y_k = output(t_k, x_k, u_k)`` and then
``x_{k+1} = step(t_k, x_k, u_k)``; between hits the outputs are held (ZOH).

The registry maps a block *type* name (used in YAML diagrams) to a
:class:`BlockType` that lists signals with units, parameters with defaults, ranges
and units, the default rate, and the factory.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from abc import ABCMeta
from dataclasses import dataclass, field
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

if TYPE_CHECKING:
    from slipsim.blocks.iosystem import SlipBlock

__all__ = [
    "Signal",
    "Param",
    "ParamError",
    "BlockType",
    "Kernel",
    "Block",
    "SlipBlock",
    "plain_blocks",
    "register",
    "registry",
    "resolve_params",
]


@dataclass(frozen=True)
class Signal:
    """A named input, output or state with its SI unit."""

    name: str
    unit: str
    doc: str = ""
    #: states only: the parameter that sets this state's initial value ("" = none)
    init: str = ""


class ParamError(ValueError):
    """A parameter a block rejects: ``param`` names it (``"dt"`` for the rate).

    The message stays one readable line (``"pi_s: parameter 'k_p' <problem>"``);
    ``problem`` is what is wrong without that prefix (the whole message when
    built without one). The diagram loader points at the parameter's YAML line
    through ``param`` and shows ``problem``: it never reads the message.
    """

    def __init__(self, message: str, *, param: str, block_type: str = "", problem: str | None = None) -> None:
        super().__init__(message)
        self.param = param
        self.block_type = block_type
        self.problem = message if problem is None else problem


_NON_NUMERIC = ("text", "path", "names", "object")


@dataclass(frozen=True)
class Param:
    """A block parameter: default, SI unit, meaning and admissible range.

    ``kind`` is ``"float"`` (a finite real number), ``"int"``, ``"bool"``,
    ``"table"`` (a list of equal-length rows of reals, e.g. a disturbance
    schedule; ``columns`` names them), ``"choice"`` (one of the strings in
    ``choices``, e.g. a discretisation method), ``"text"`` (any string),
    ``"vector"`` (a list of reals), ``"matrix"`` (a list of equal-length rows) or
    ``"names"`` (a list of distinct identifiers, or None).
    ``low``/``high`` bound floats and ints; ``low_open``/``high_open`` make the
    bound strict. Errors are :class:`ParamError` (a ``ValueError`` naming the
    parameter).
    """

    name: str
    default: Any
    unit: str
    doc: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    kind: str = "float"
    columns: tuple[str, ...] = ()
    choices: tuple[str, ...] = ()

    def range_text(self) -> str:
        if self.kind == "choice":
            return "{" + ", ".join(self.choices) + "}"
        if self.kind in _NON_NUMERIC:
            return self.kind
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        return f"{lo}{self.low:g}, {self.high:g}{hi}"

    def check(self, value: Any, block_type: str = "") -> Any:
        """Return ``value`` converted to this parameter's kind, or raise ValueError.

        The message names the block type and the parameter, so a user (or the
        YAML loader, which adds file and line) knows exactly what to fix; a
        :class:`ParamError` with the ``problem`` alone.
        """
        try:
            return self._check(value)
        except ValueError as exc:  # the problems _check states, without the parameter's name
            where = f"{block_type}: parameter '{self.name}'" if block_type else f"parameter '{self.name}'"
            raise ParamError(f"{where} {exc}", param=self.name, block_type=block_type, problem=str(exc)) from None

    def _check(self, value: Any) -> Any:
        if self.kind == "bool":
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            raise ValueError(f"must be true or false, got {_short(value)}")
        if self.kind == "table":
            return self._check_table(value)
        if self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
            raise ValueError(f"must be one of {', '.join(self.choices)}, got {_short(value)}")
        if self.kind in ("text", "path"):
            if not isinstance(value, str):
                raise ValueError(f"must be a string, got {type(value).__name__}")
            return value
        if self.kind == "names":
            if value is None and self.default is None:
                return None  # not given (e.g. an lti block's default signal names)
            items = value.split(",") if isinstance(value, str) else value
            if not isinstance(items, (list, tuple)) or not all(isinstance(s, str) for s in items):
                raise ValueError(f"must be a list of names, got {type(value).__name__}")
            names = tuple(s.strip() for s in items if s.strip())
            for s in names:
                if not s.isidentifier():
                    raise ValueError(f"holds {s[:40]!r}, which is not a name (letters, digits, _)")
            return names
        if self.kind == "object":
            return value
        if self.kind == "vector":
            return self._check_vector(value)
        if self.kind == "matrix":
            return self._check_matrix(value)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"must be a number ({self.unit}), got {_short(value)}")
        v = _finite_float(value)
        if v is None:
            raise ValueError(f"must be finite, got {_short(value)}")
        if self.kind == "int":
            if v != int(v):
                raise ValueError(f"must be an integer, got {_short(value)}")
        bad_low = v < self.low or (self.low_open and v == self.low)
        bad_high = v > self.high or (self.high_open and v == self.high)
        if bad_low or bad_high:
            raise ValueError(
                f"= {_short(value)} is outside its range {self.range_text()} {self.unit}".rstrip()
            )
        return int(v) if self.kind == "int" else v

    @staticmethod
    def _real(x: Any, part: str = "") -> float:
        """``x`` as a finite float; ``part`` places it in the value (``"row 2 "``)."""
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise ValueError(f"{part}must hold numbers, got {x!r}")
        if not math.isfinite(float(x)):
            raise ValueError(f"{part}must be finite, got {x!r}")
        return float(x)

    def _check_vector(self, value: Any, part: str = "") -> np.ndarray | None:
        if value is None:
            return None  # not given (a parameter that is optional)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{part}must be a list of numbers, got {value!r}")
        return np.asarray([self._real(x, part) for x in value], dtype=float)

    def _check_matrix(self, value: Any) -> np.ndarray | None:
        if value is None:
            return None
        if isinstance(value, np.ndarray):
            value = np.atleast_2d(value).tolist() if value.size else []
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"must be a list of rows (a matrix), got {value!r}")
        rows = [self._check_vector(r, f"row {i} ") if isinstance(r, (list, tuple)) else
                np.asarray([self._real(r)]) for i, r in enumerate(value)]
        if rows and any(r.size != rows[0].size for r in rows):
            raise ValueError(f"rows must all have the same length, got {[r.size for r in rows]}")
        return np.asarray(rows, dtype=float).reshape(len(rows), rows[0].size if rows else 0)

    def _check_table(self, value: Any) -> np.ndarray:
        if value is None:
            value = []
        if not isinstance(value, (list, tuple, np.ndarray)):
            raise ValueError(f"must be a list of rows {list(self.columns)}, got {_short(value)}")
        rows = []
        for i, row in enumerate(value):
            if not isinstance(row, (list, tuple, np.ndarray)) or len(row) != len(self.columns):
                raise ValueError(
                    f"row {i} must have {len(self.columns)} numbers {list(self.columns)}, got {_short(row)}"
                )
            out = []
            for c, x in zip(self.columns, row):
                if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
                    raise ValueError(f"row {i} column '{c}' must be a number, got {_short(x)}")
                if _finite_float(x) is None:
                    raise ValueError(f"row {i} column '{c}' must be finite, got {_short(x)}")
                out.append(float(x))
            rows.append(out)
        return np.asarray(rows, dtype=float).reshape(len(rows), len(self.columns))


def _finite_float(value: Any) -> float | None:
    """``float(value)``, or None when it is not finite (an int beyond float range too)."""
    try:
        v = float(value)
    except OverflowError:
        return None
    return v if math.isfinite(v) else None


def _short(value: Any) -> str:
    """repr of a (possibly huge) value, cut to about 60 characters for a message."""
    import reprlib

    r = reprlib.Repr()
    r.maxstring = r.maxother = 60
    text = r.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


@dataclass(frozen=True)
class BlockType:
    """What the registry knows of a block type, without building one."""

    name: str
    factory: Callable[..., "SlipBlock"]
    summary: str
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]
    states: tuple[Signal, ...]
    params: tuple[Param, ...]
    default_dt: float
    feedthrough: tuple[str, ...] = ()  # names of outputs with some direct feedthrough
    #: named layout of the kernels' parameter vector ``p`` (:class:`blocks.declare.Layout`)
    layout: Any = None
    #: what analysis needs to know of the block (``blocks.roles``): role -> value
    roles: Mapping[str, Any] = field(default_factory=dict)
    # parameters that must take one value across the blocks of a diagram declaring
    # them here (one shared model; diagrams.model.check_consistent enforces it)
    consistent: tuple[str, ...] = ()
    #: output -> state: the output is that state's value at every instant (y = x);
    #: the loop copies it where a derivative needs only such outputs of the block
    state_outputs: Mapping[str, str] = field(default_factory=dict)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def role(self, role: str, default: Any = None) -> Any:
        """The value of ``role`` for this type (``default`` when it has not that role)."""
        return self.roles.get(role, default)

    def pack(self, **values: Any) -> np.ndarray:
        """The kernels' ``p`` from named values, in the declared layout (checked)."""
        if self.layout is None:
            raise TypeError(f"{self.name}: no parameter layout declared")
        return self.layout.pack(self.name, **values)


def resolve_params(block_type: BlockType, given: dict[str, Any]) -> dict[str, Any]:
    """Defaults overlaid with ``given``, every value checked; unknown names rejected."""
    known = {p.name: p for p in block_type.params}
    for k in given:
        if k not in known:
            problem = f"unknown parameter '{k}' (known: {', '.join(sorted(known))})"
            raise ParamError(f"{block_type.name}: {problem}", param=str(k), block_type=block_type.name, problem=problem)
    return {n: p.check(given.get(n, p.default), block_type.name) for n, p in known.items()}


@dataclass(frozen=True)
class Kernel:
    """The compiled definition of one block instance (see module docstring)."""

    type: str
    output: Any  # numba dispatcher output(t, x, u, p, y)
    step: Any  # numba dispatcher step(t, x, u, p, out), or None for a static block
    p: np.ndarray
    x0: np.ndarray
    dt: float
    feedthrough: tuple[tuple[int, ...], ...]  # per output: input indices it reads directly
    ninputs: int
    noutputs: int

    def has_feedthrough(self, output_index: int) -> bool:
        """True when the output reads some input at the same instant."""
        return bool(self.feedthrough[output_index])


class Block(metaclass=ABCMeta):
    """A block instance: its :class:`Kernel` and named signals, without python-control.

    What the simulator, the diagram language and the linear analysis read of a
    block (the signal labels and counts, ``dt``, ``kernel``, ``block_type``,
    ``param_values``, ``signal_units``, ``remake``, ``x0``). Diagrams build
    their blocks in this form (:func:`plain_blocks`): importing python-control
    (with scipy.signal and matplotlib, ~1 s) is then left to the code that
    needs a python-control system, through :meth:`iosys`. A factory called
    directly returns the python-control form, :class:`SlipBlock`, which is
    registered as a virtual subclass: ``isinstance(b, Block)`` holds for both.
    """

    def __init__(self, kernel: Kernel, *, name: str | None, inputs: list[str], outputs: list[str],
                 states: list[str], param_values: dict[str, Any]) -> None:
        self.kernel = kernel
        self.block_type = kernel.type
        self.name = name
        self.input_labels, self.output_labels, self.state_labels = list(inputs), list(outputs), list(states)
        self.param_values = dict(param_values)
        #: the factory call that made this block (set by ``build_block``)
        self.remake: Callable[[dict[str, Any]], Any] | None = None
        #: unit of every input and output (``blocks.units``; "=" = the block's shared unit)
        self.signal_units: dict[str, str] = {}
        #: attributes only the python-control form has (e.g. an LTI block's ``.lti``),
        #: made on demand by :meth:`iosys` so a plain block needs no python-control
        self.python_control_extras: Callable[[], dict[str, Any]] | None = None
        self._iosys: Any = None

    ninputs = property(lambda self: len(self.input_labels), doc="Number of inputs.")
    noutputs = property(lambda self: len(self.output_labels), doc="Number of outputs.")
    nstates = property(lambda self: len(self.state_labels), doc="Number of states.")
    dt = property(lambda self: self.kernel.dt, doc="Sample time (s); 0 = continuous.")

    @property
    def x0(self) -> np.ndarray:
        """Initial state (copy)."""
        return self.kernel.x0.copy()

    def iosys(self) -> "SlipBlock":
        """The same block as a python-control system (:class:`SlipBlock`, made once)."""
        if self._iosys is None:
            from slipsim.blocks.iosystem import SlipBlock

            self._iosys = SlipBlock.of(self)
        return self._iosys


_PLAIN = contextvars.ContextVar("slipsim_plain_blocks", default=False)


@contextlib.contextmanager
def plain_blocks() -> Iterator[None]:
    """Inside: block factories return :class:`Block` instead of :class:`SlipBlock`
    (the diagram builder uses it: no python-control on the simulation path)."""
    token = _PLAIN.set(True)
    try:
        yield
    finally:
        _PLAIN.reset(token)


def building_plain() -> bool:
    """Are factories to return plain :class:`Block` objects here (:func:`plain_blocks`)?"""
    return _PLAIN.get()


def __getattr__(name: str) -> Any:
    # SlipBlock subclasses control.NonlinearIOSystem: imported on first use only
    if name == "SlipBlock":
        from slipsim.blocks.iosystem import SlipBlock

        return SlipBlock
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_REGISTRY: dict[str, BlockType] = {}


def register(block_type: BlockType) -> BlockType:
    """Add a block type to the registry (called once per block module)."""
    if block_type.name in _REGISTRY and _REGISTRY[block_type.name] is not block_type:
        raise ValueError(f"block type '{block_type.name}' registered twice")
    _REGISTRY[block_type.name] = block_type
    return block_type


#: Entry-point group of distributions that add block types: each entry names a
#: module (or an object in one) whose import registers its types.
ENTRY_POINT_GROUP = "slipsim.blocks"
_PLUGINS_LOADED = False


def _load_plugins() -> None:
    global _PLUGINS_LOADED
    if _PLUGINS_LOADED:
        return
    _PLUGINS_LOADED = True
    import warnings
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            ep.load()
        except Exception as exc:  # a broken plug-in must not hide the shipped blocks
            warnings.warn(
                f"slipsim: block plug-in '{ep.name}' ({ep.value}) failed to load: {type(exc).__name__}: {exc}",
                RuntimeWarning,
                stacklevel=3,
            )


def registry() -> dict[str, BlockType]:
    """Every block type by name: the shipped ones, those of installed plug-ins
    (entry-point group ``slipsim.blocks``) and any registered since."""
    from slipsim.blocks import catalog  # noqa: F401  (imports every block module, which register)

    _load_plugins()
    return dict(sorted(_REGISTRY.items()))
