"""Diagram files: reading, full validation, and the :class:`Diagram` object.

A diagram is a YAML file (read with a ``yaml.SafeLoader`` subclass, see
:mod:`diagrams._yaml`)::

    duration: 25.0            # s, simulated time (required)
    base_step: 0.001          # s, optional: default gcd of the rates (<= 1 ms with continuous blocks)
    seed: 1                   # optional, default 0: seeds every block with a 'seed' parameter
    imports: [my_blocks]      # optional: modules that register block types (found next to the file too)
    solver: {method: auto, rtol: 1.0e-5, atol: 1.0e-8}   # optional: the continuous integrator (SolverOptions)
    shared:                   # optional, free-form: a place for YAML anchors
      contact: &contact {mu: 0.47, delta: 0.0018}
    blocks:
      name:                   # an identifier, unique
        type: slider          # a registry type (``slipsim blocks`` lists them)
        dt: 0.002             # optional: sample time (s), 0 = continuous; default the type's
        params: {<<: *contact, J: 7.4e-4}
    connections:
      - "src.signal -> dst.signal"
      - "src.signal -> a.u, b.u"  # fan-out
    log: [slider.omega, pi]   # optional: block outputs ("block" = all of them); default all
    log_step: 0.002           # optional: logging period (multiple of base_step)
    plots:                    # optional: figure panels
      - {title: Grip force, signals: [gripper.f_n, sum.f_ref]}

Everything is validated before anything runs; each problem raises
:class:`DiagramError` (a ``ValueError``) whose message is one line
``FILE:LINE: field: what is wrong``.
"""

from __future__ import annotations

import importlib
import math
import os
import re
import sys
from dataclasses import dataclass, field, replace as dc_replace
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from slipsim.blocks.core import BlockType, SlipBlock, registry
from slipsim.blocks import units as _units

from slipsim.diagrams._yaml import MAX_CHARS, LineDict, LineList, YamlError, clip, parse

__all__ = [
    "DiagramError",
    "Diagram",
    "BlockSpec",
    "Connection",
    "Panel",
    "SolverOptions",
    "load",
    "validate",
    "shipped",
]

TOP_KEYS = (
    "description",
    "imports",
    "duration",
    "base_step",
    "seed",
    "solver",
    "shared",
    "common",
    "blocks",
    "connections",
    "log",
    "log_step",
    "plots",
)
BLOCK_KEYS = ("type", "dt", "params", "description", "inherit")
PANEL_KEYS = ("title", "signals", "ylabel")
SOLVER_KEYS = ("method", "rtol", "atol", "max_substeps", "auto_stiff", "stiff_substeps", "jacobian_age")
SOLVER_METHODS = ("auto", "bs23", "dopri5", "ros23")

# Default base step when the diagram has continuous blocks: the continuous part is
# integrated adaptively inside it, so it only sets how often outputs are refreshed.
DEFAULT_CONTINUOUS_STEP = 1e-3
_TICK = 1e-9  # s: time resolution used to test "multiple of the base step"
MAX_TIME = 1e9  # s: the longest duration or sample time (1e18 ticks of 1 ns fit an int64)
# sizes: a Figure-6 diagram has 16 blocks and 25 connections; the caps bound validation time
MAX_BLOCKS = 500
MAX_CONNECTIONS = 5000  # connections after fan-out; also log entries
MAX_PANELS = 50
MAX_SEED = 2**52  # seeds are < 2**52, so seed + block index stays exact in a float64 parameter
# integer solver options: far above useful values, below what overflows the loop's int64
SOLVER_INT_MAX = {"max_substeps": 10**9, "stiff_substeps": 10**6, "jacobian_age": 10**6}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_SIG = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*$")


class DiagramError(ValueError):
    """A diagram problem, as one line ``FILE:LINE: field: what is wrong``.

    Attributes ``file``, ``line``, ``field`` and ``problem`` hold the parts.
    """

    def __init__(self, file: str, line: int | None, fld: str, problem: str) -> None:
        self.file = file
        self.line = line
        # one line whatever a (mistyped) key contains
        self.field = _one_line(fld, 80)
        self.problem = _one_line(problem, 260)
        fld = self.field
        where = f"{file}:{line}" if line else f"{file}"
        text = f"{where}: {fld}: {self.problem}" if fld else f"{where}: {self.problem}"
        super().__init__(text)


def _one_line(text: object, limit: int) -> str:
    """``text`` on one line, at most ``limit`` characters (the end cut with '...')."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


@dataclass(frozen=True)
class BlockSpec:
    """One block as the file gives it: type, the parameters given, dt given."""

    name: str
    type: str
    params: Mapping[str, Any]
    dt: float | None = None  # None: the type's default rate
    line: int = 0
    param_lines: Mapping[str, int] = field(default_factory=dict)
    dt_line: int = 0


@dataclass(frozen=True)
class Connection:
    """``src.src_signal -> dst.dst_signal`` (an output driving an input)."""

    src: str
    src_signal: str
    dst: str
    dst_signal: str
    line: int = 0

    def __str__(self) -> str:
        return f"{self.src}.{self.src_signal} -> {self.dst}.{self.dst_signal}"


@dataclass(frozen=True)
class Panel:
    """A figure panel: a title and the signals (``block.signal``) it plots."""

    title: str
    signals: tuple[str, ...]
    ylabel: str = ""
    line: int = 0


@dataclass(frozen=True)
class SolverOptions:
    """The adaptive integrator of the continuous blocks (inside each base step).

    ``method``:

    ``"auto"`` (default)
        the L-stable Rosenbrock 2(3) of MATLAB's ode23s (``ros23``) with its
        Jacobian (forward differences) kept for up to ``jacobian_age`` base
        steps and refreshed when a step fails; a base step that needs more
        than 200 Rosenbrock substeps (a kink, such as a force limit switching
        on inside the step) is redone with ``bs23``. Stable at the plant's
        stick mode (about -3e3 1/s) and in fast sliding at low grasp force
        (bristle rate up to 1e7 1/s).
    ``"ros23"``
        the Rosenbrock method alone (``jacobian_age: 0``: a new Jacobian at
        every substep, classical ode23s).
    ``"bs23"``, ``"dopri5"``
        explicit embedded Runge-Kutta (Bogacki-Shampine 3(2), Dormand-Prince
        5(4)); with ``auto_stiff`` (default true) a base step that needs more
        than ``stiff_substeps`` substeps is redone with ``ros23``, which then
        runs 20 base steps before the explicit method is tried again.

    Error control per component on ``atol + rtol |x|`` (max norm); at most
    ``max_substeps`` substeps per base step.
    """

    method: str = "auto"
    rtol: float = 1e-5
    atol: float = 1e-8
    max_substeps: int = 100000
    auto_stiff: bool = True
    stiff_substeps: int = 12
    jacobian_age: int = 20


def shipped(name: str) -> Path:
    """Path of a diagram shipped with slipsim (``"slip_avoidance"``, ``"pivoting"``...)."""
    base = Path(__file__).resolve().parent
    stem = name[:-5] if name.endswith(".yaml") else name
    for cand in (base / f"{stem}.yaml", base / "paper" / f"{stem}.yaml"):
        if cand.is_file():
            return cand
    raise OSError(f"no shipped diagram named '{name}' (have: {', '.join(sorted(list_shipped()))})")


def list_shipped() -> list[str]:
    """Names of the diagrams shipped in ``diagrams/`` and ``diagrams/paper/``."""
    base = Path(__file__).resolve().parent
    names = [p.stem for p in base.glob("*.yaml")] + [f"paper/{p.stem}" for p in (base / "paper").glob("*.yaml")]
    return sorted(names)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _ticks(x: float) -> int:
    return int(round(x / _TICK))


class _Ctx:
    """Where errors point: the file name and a raise helper."""

    def __init__(self, file: str) -> None:
        self.file = file

    def err(self, line: int | None, fld: str, problem: str) -> DiagramError:
        return DiagramError(self.file, line, fld, problem)


def _number(
    ctx: _Ctx, value: Any, line: int | None, fld: str, *, positive=False, nonneg=False, integer=False, high=math.inf,
) -> float:
    if not _is_number(value):
        raise ctx.err(line, fld, f"must be a number, got {clip(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise ctx.err(line, fld, f"is too large, got {clip(value)}") from None
    if not math.isfinite(v):
        raise ctx.err(line, fld, f"must be finite, got {clip(value)}")
    if positive and v <= 0:
        raise ctx.err(line, fld, f"must be > 0, got {clip(value)}")
    if nonneg and v < 0:
        raise ctx.err(line, fld, f"must be >= 0, got {clip(value)}")
    if integer and v != int(v):
        raise ctx.err(line, fld, f"must be an integer, got {clip(value)}")
    if v > high:
        raise ctx.err(line, fld, f"must be at most {high:g}, got {clip(value)}")
    return v


def _kind(value: Any) -> str:
    """What a YAML value is, in the file's terms (not Python's class names)."""
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, str):
        return f"the text {clip(value, 40)}"
    return f"the value {clip(value, 40)}"


def _cap(ctx: _Ctx, items: Any, line: int | None, fld: str, limit: int) -> None:
    if len(items) > limit:
        raise ctx.err(line, fld, f"more than {limit} entries (the limit of a diagram), got {len(items)}")


def _seed(ctx: _Ctx, value: Any, line: int | None) -> int:
    v = _number(ctx, value, line, "seed", nonneg=True, integer=True)
    if v >= MAX_SEED:
        raise ctx.err(line, "seed", f"must be an integer in [0, 2^52), got {clip(value)}")
    return int(v)


def _time(ctx: _Ctx, value: Any, line: int | None, fld: str, *, positive: bool = True) -> float:
    """A time in s: finite, > 0 (or >= 0), at most MAX_TIME (the 1 ns tick count fits 64 bits)."""
    v = _number(ctx, value, line, fld, positive=positive, nonneg=not positive)
    if v > MAX_TIME:
        raise ctx.err(line, fld, f"{v:g} s is above the {MAX_TIME:g} s a diagram can represent (1 ns ticks)")
    return v


def _parse_signal(ctx: _Ctx, text: Any, line: int, fld: str) -> tuple[str, str]:
    if not isinstance(text, str):
        raise ctx.err(line, fld, f"expected 'block.signal', got {clip(text)}")
    m = _SIG.match(text)
    if not m:
        raise ctx.err(line, fld, f"expected 'block.signal', got {clip(text)}")
    return m.group(1), m.group(2)


def parse_connection(ctx: _Ctx, text: Any, line: int, fld: str) -> list[Connection]:
    """``"a.y -> b.u"`` or ``"a.y -> b.u, c.u"`` into connections."""
    if not isinstance(text, str) or text.count("->") != 1:
        raise ctx.err(line, fld, f"expected 'src.signal -> dst.signal', got {clip(text)}")
    left, right = text.split("->")
    src, ssig = _parse_signal(ctx, left, line, fld)
    dests = [d for d in right.split(",")]
    out = []
    for d in dests:
        dst, dsig = _parse_signal(ctx, d, line, fld)
        out.append(Connection(src, ssig, dst, dsig, line))
    return out


# ---------------------------------------------------------------------------
# parsing the raw YAML structure into specs (no registry needed yet)
# ---------------------------------------------------------------------------
_MODULE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def import_block_modules(modules: Iterable[str], base_dir: str | os.PathLike | None = None) -> None:
    """Import modules that register block types (a diagram's ``imports:``).

    A module is found on ``sys.path`` or, failing that, next to the diagram
    (``base_dir``), as Python finds a module next to a script. Raises
    ``ImportError`` (or the module's own error) unchanged.
    """
    for mod in modules:
        if mod in sys.modules:
            continue
        added = False
        if base_dir is not None and str(base_dir) not in sys.path:
            sys.path.append(str(base_dir))  # last: an installed module of that name wins
            added = True
        try:
            importlib.import_module(mod)
        finally:
            if added:
                sys.path.remove(str(base_dir))


def _import_modules(ctx: _Ctx, raw: LineDict) -> tuple[str, ...]:
    if raw.get("imports") is None:
        return ()
    items = raw["imports"]
    il = raw.line_of("imports")
    if not isinstance(items, LineList):
        raise ctx.err(il, "imports", "must be a list of module names (e.g. [my_blocks])")
    base = Path(ctx.file).resolve().parent if ctx.file and not ctx.file.startswith("<") else None
    for i, mod in enumerate(items):
        line = items.line_of(i)
        if not isinstance(mod, str) or not _MODULE.match(mod):
            raise ctx.err(line, f"imports[{i}]", f"expected a module name such as my_blocks or pkg.blocks, got {clip(mod)}")
        try:
            import_block_modules([mod], base)
        except Exception as exc:  # the user's module: report whatever it raised, on its line
            raise ctx.err(line, f"imports[{i}]", f"cannot import '{mod}': {type(exc).__name__}: {exc}") from None
    return tuple(items)



def _parse_raw(ctx: _Ctx, raw: Any) -> dict[str, Any]:
    if raw is None:
        raise ctx.err(1, "", "empty diagram (expected a mapping with 'duration', 'blocks', 'connections')")
    if not isinstance(raw, LineDict):
        raise ctx.err(getattr(raw, "line", 1), "", f"a diagram must be a mapping of keys (duration, blocks, ...), got {_kind(raw)}")
    for k in raw:
        if k not in TOP_KEYS:
            raise ctx.err(raw.line_of(k), str(k), f"unknown top-level key (known: {', '.join(TOP_KEYS)})")
    for k in ("duration", "blocks"):
        if k not in raw:
            raise ctx.err(raw.line, k, "missing (required)")
    out: dict[str, Any] = {}
    out["description"] = raw.get("description", "")
    if not isinstance(out["description"], str):
        raise ctx.err(raw.line_of("description"), "description", "must be text")
    out["imports"] = _import_modules(ctx, raw)
    out["duration"] = _time(ctx, raw["duration"], raw.line_of("duration"), "duration")
    out["duration_line"] = raw.line_of("duration")
    out["base_step"] = None
    out["base_step_line"] = raw.line_of("base_step") if "base_step" in raw else raw.line
    if raw.get("base_step") is not None:
        out["base_step"] = _time(ctx, raw["base_step"], raw.line_of("base_step"), "base_step")
    out["seed"] = 0
    if "seed" in raw:
        out["seed"] = _seed(ctx, raw["seed"], raw.line_of("seed"))
    out["seed_line"] = raw.line_of("seed") if "seed" in raw else raw.line

    # solver
    solver = SolverOptions()
    if raw.get("solver") is not None:
        s = raw["solver"]
        sl = raw.line_of("solver")
        if not isinstance(s, LineDict):
            raise ctx.err(sl, "solver", f"must be a mapping ({', '.join(SOLVER_KEYS)}), got {clip(s)}")
        for k in s:
            if k not in SOLVER_KEYS:
                raise ctx.err(s.line_of(k), f"solver.{k}", f"unknown solver option (known: {', '.join(SOLVER_KEYS)})")
        kw: dict[str, Any] = {}
        if "method" in s:
            if s["method"] not in SOLVER_METHODS:
                raise ctx.err(s.line_of("method"), "solver.method", f"must be one of {', '.join(SOLVER_METHODS)}, got {clip(s['method'])}")
            kw["method"] = s["method"]
        for k in ("rtol", "atol"):
            if k in s:
                kw[k] = _number(ctx, s[k], s.line_of(k), f"solver.{k}", positive=True)
        if "rtol" in kw and kw["rtol"] >= 1:
            raise ctx.err(s.line_of("rtol"), "solver.rtol", f"must be < 1, got {clip(kw['rtol'])}")
        for k in ("max_substeps", "stiff_substeps"):
            if k in s:
                kw[k] = int(_number(ctx, s[k], s.line_of(k), f"solver.{k}", positive=True, integer=True, high=SOLVER_INT_MAX[k]))
        if "jacobian_age" in s:
            kw["jacobian_age"] = int(_number(ctx, s["jacobian_age"], s.line_of("jacobian_age"), "solver.jacobian_age", nonneg=True, integer=True, high=SOLVER_INT_MAX["jacobian_age"]))
        if "auto_stiff" in s:
            if not isinstance(s["auto_stiff"], bool):
                raise ctx.err(s.line_of("auto_stiff"), "solver.auto_stiff", f"must be true or false, got {clip(s['auto_stiff'])}")
            kw["auto_stiff"] = s["auto_stiff"]
        solver = SolverOptions(**kw)
    out["solver"] = solver

    # blocks
    blocks_raw = raw["blocks"]
    bl = raw.line_of("blocks")
    if not isinstance(blocks_raw, LineDict) or not blocks_raw:
        raise ctx.err(bl, "blocks", "must be a non-empty mapping of block name -> {type, params, dt}")
    _cap(ctx, blocks_raw, bl, "blocks", MAX_BLOCKS)
    specs: dict[str, BlockSpec] = {}
    for name, b in blocks_raw.items():
        line = blocks_raw.line_of(name)
        fld = f"blocks.{name}"
        if not isinstance(name, str) or not _NAME.match(name):
            raise ctx.err(line, f"blocks.{name}", "a block name must be an identifier (letters, digits, _; not starting with a digit)")
        if not isinstance(b, LineDict):
            raise ctx.err(line, fld, f"must be a mapping with 'type' (and optional 'params', 'dt'), got {clip(b)}")
        for k in b:
            if k not in BLOCK_KEYS:
                raise ctx.err(b.line_of(k), f"{fld}.{k}", f"unknown block field (known: {', '.join(BLOCK_KEYS)})")
        if "type" not in b:
            raise ctx.err(b.line or line, f"{fld}.type", "missing (required)")
        if not isinstance(b["type"], str):
            raise ctx.err(b.line_of("type"), f"{fld}.type", f"must be a block type name, got {clip(b['type'])}")
        dt = None
        dt_line = b.line_of("dt") if "dt" in b else line
        if b.get("dt") is not None:
            dt = _time(ctx, b["dt"], dt_line, f"{fld}.dt", positive=False)
        params = b.get("params")
        pl = b.line_of("params") if "params" in b else line
        if params is None:
            params = LineDict()
            params.line, params.key_lines = pl, {}
        if not isinstance(params, LineDict):
            raise ctx.err(pl, f"{fld}.params", f"must be a mapping of parameter name -> value, got {clip(params)}")
        for k in params:
            if not isinstance(k, str):
                raise ctx.err(params.line_of(k), f"{fld}.params", f"a parameter name must be text, got {clip(k)}")
        specs[name] = BlockSpec(
            name=name,
            type=b["type"],
            params=dict(params),
            dt=dt,
            line=line,
            param_lines={k: params.line_of(k) for k in params},
            dt_line=dt_line,
        )
    out["specs"] = _inherit_common(ctx, raw, specs)

    # connections
    conns: list[Connection] = []
    if raw.get("connections") is not None:
        c = raw["connections"]
        cl = raw.line_of("connections")
        if not isinstance(c, LineList):
            raise ctx.err(cl, "connections", "must be a list of 'src.signal -> dst.signal'")
        for i, text in enumerate(c):
            conns.extend(parse_connection(ctx, text, c.line_of(i), f"connections[{i}]"))
            _cap(ctx, conns, c.line_of(i), "connections", MAX_CONNECTIONS)
    out["connections"] = conns

    # log
    out["log"] = None
    out["log_lines"] = []
    if raw.get("log") is not None:
        lg = raw["log"]
        ll = raw.line_of("log")
        if not isinstance(lg, LineList):
            raise ctx.err(ll, "log", "must be a list of 'block.signal' or 'block'")
        _cap(ctx, lg, ll, "log", MAX_CONNECTIONS)
        for i, item in enumerate(lg):
            if not isinstance(item, str):
                raise ctx.err(lg.line_of(i), f"log[{i}]", f"expected 'block.signal' or 'block', got {clip(item)}")
        out["log"] = [s.strip() for s in lg]
        out["log_lines"] = [lg.line_of(i) for i in range(len(lg))]
    out["log_step"] = None
    out["log_step_line"] = raw.line_of("log_step") if "log_step" in raw else raw.line
    if raw.get("log_step") is not None:
        out["log_step"] = _time(ctx, raw["log_step"], out["log_step_line"], "log_step")

    # plots
    panels: list[Panel] = []
    if raw.get("plots") is not None:
        pr = raw["plots"]
        pl = raw.line_of("plots")
        if not isinstance(pr, LineList):
            raise ctx.err(pl, "plots", "must be a list of panels {title, signals}")
        _cap(ctx, pr, pl, "plots", MAX_PANELS)
        for i, pan in enumerate(pr):
            line = pr.line_of(i)
            fld = f"plots[{i}]"
            if not isinstance(pan, LineDict):
                raise ctx.err(line, fld, "a panel must be a mapping {title, signals, ylabel}")
            for k in pan:
                if k not in PANEL_KEYS:
                    raise ctx.err(pan.line_of(k), f"{fld}.{k}", f"unknown panel field (known: {', '.join(PANEL_KEYS)})")
            sigs = pan.get("signals")
            if not isinstance(sigs, LineList) or not sigs or not all(isinstance(s, str) for s in sigs):
                raise ctx.err(pan.line_of("signals"), f"{fld}.signals", "must be a non-empty list of 'block.signal'")
            title = pan.get("title", "")
            ylabel = pan.get("ylabel", "")
            if not isinstance(title, str) or not isinstance(ylabel, str):
                raise ctx.err(line, fld, "title and ylabel must be text")
            panels.append(Panel(title=title, signals=tuple(s.strip() for s in sigs), ylabel=ylabel, line=line))
    out["plots"] = panels
    return out


# ---------------------------------------------------------------------------
# the Diagram
# ---------------------------------------------------------------------------


def _inherit_common(ctx: _Ctx, raw: LineDict, specs: dict[str, BlockSpec]) -> dict[str, BlockSpec]:
    """Fold the diagram-level ``common:`` parameters into the blocks that declare them.

    ``common`` maps parameter names to values. Every block whose type declares a
    parameter of that name and does not give it in its own ``params`` receives
    it (an explicit value in the block wins), unless the block says
    ``inherit: false``. A name that no block type of the diagram declares is an
    error (a typo would otherwise be silent). Inherited values are checked like
    the block's own, and their errors point at the ``common`` line.
    """
    blocks_raw = raw["blocks"]
    flags: dict[str, bool] = {}
    for name in specs:
        b = blocks_raw[name]
        flags[name] = b.get("inherit", True)
        if not isinstance(flags[name], bool):
            raise ctx.err(b.line_of("inherit"), f"blocks.{name}.inherit", f"must be true or false, got {flags[name]!r}")
        if not flags[name]:  # remembered for check_consistent: this block differs on purpose
            specs[name] = dc_replace(specs[name], param_lines={**specs[name].param_lines, "__inherit__": -1})
    com = raw.get("common")
    if com is None:
        return specs
    cl = raw.line_of("common")
    if not isinstance(com, LineDict):
        raise ctx.err(cl, "common", f"must be a mapping of parameter name -> value, got {com!r}")
    reg = registry()
    used: set[str] = set()
    out: dict[str, BlockSpec] = {}
    for name, spec in specs.items():
        declared = {q.name for q in reg[spec.type].params} if spec.type in reg else set()
        add = {k: com[k] for k in com if k in declared and k not in spec.params} if flags[name] else {}
        used |= {k for k in com if k in declared}
        if add:
            lines = dict(spec.param_lines)
            lines.update({k: com.line_of(k) for k in add})
            spec = dc_replace(spec, params={**spec.params, **add}, param_lines=lines)
        out[name] = spec
    for k in com:
        if k not in used:
            raise ctx.err(com.line_of(k), f"common.{k}", "no block of this diagram declares this parameter")
    return out


def check_consistent(diagram: "Diagram") -> None:
    """Blocks that declare a parameter as *consistent* must use the same value of it.

    A block type lists in ``BlockType.consistent`` the parameters that describe
    one shared model (e.g. every estimator-side block of a loop must use the same
    plant model); the value compared is the one the block's kernels use
    (``SlipBlock.param_values``). A block type that does not list a parameter
    (e.g. the simulated truth, which may differ on purpose) is not compared.
    Raises DiagramError at the line of the second block's value.
    """
    first: dict[str, tuple[str, Any]] = {}
    for name, bt in diagram.block_types.items():
        pv = diagram.blocks[name].param_values
        for k in getattr(bt, "consistent", ()):
            if k not in pv:
                continue
            if k not in first:
                first[k] = (name, pv[k])
                continue
            other, v0 = first[k]
            if pv[k] != v0:
                s = diagram._f.specs[name]
                raise diagram._err(
                    s.param_lines.get(k, s.line), f"blocks.{name}.params.{k}",
                    f"{k} = {pv[k]!r} differs from blocks.{other}'s {v0!r}: both declare it as a shared "
                    "model parameter (give it once under 'common:', or the same value in both)",
                )
    group = set(first)
    for name, bt in diagram.block_types.items():
        s = diagram._f.specs[name]
        pv = diagram.blocks[name].param_values
        mine = group & {q.name for q in bt.params}
        if not mine or mine & set(getattr(bt, "consistent", ())) or mine & set(s.params):
            continue
        if s.param_lines.get("__inherit__") == -1:  # 'inherit: false': differs on purpose
            continue
        for k in sorted(mine):
            if pv.get(k) != first[k][1]:
                raise diagram._err(
                    s.line, f"blocks.{name}.params",
                    f"{k} is left at its default {pv.get(k)!r} while the model blocks use {first[k][1]!r} "
                    f"(blocks.{first[k][0]}): give this block its value on purpose (params, 'common:') "
                    "or 'inherit: false'",
                )


def _gcd_ticks(values: Iterable[int]) -> int:
    g = 0
    for v in values:
        g = math.gcd(g, v)
    return g


@dataclass(frozen=True)
class _Fields:
    """Everything a Diagram is made of (immutable; a change makes a new Diagram)."""

    file: str
    text: str
    description: str
    duration: float
    base_step_given: float | None
    seed: int
    solver: SolverOptions
    specs: Mapping[str, BlockSpec]
    connections: tuple[Connection, ...]
    log_given: tuple[str, ...] | None
    log_step_given: float | None
    plots: tuple[Panel, ...]
    lines: Mapping[str, int]  # line of top-level fields
    imports: tuple[str, ...] = ()
    edited: bool = False  # changed from Python after loading (errors without a line say so)


class Diagram:
    """A validated closed-loop diagram.

    Attributes
    ----------
    blocks : dict[str, SlipBlock]
        Block name -> built block (python-control system with ``.kernel``).
    specs : dict[str, BlockSpec]
        Block name -> what the file gave (type, params, dt).
    connections : tuple[Connection, ...]
        Every ``src.signal -> dst.signal`` (fan-out expanded).
    duration, base_step : float
        Simulated time and base step (s).
    seed : int
        Seed handed to every block with a ``seed`` parameter not set in the file
        (block k, in file order, gets ``seed + k``).
    log : tuple[str, ...]
        The logged signals ``block.signal``.
    log_step : float
        Logging period (s), a multiple of ``base_step``.
    plots : tuple[Panel, ...]
        Figure panels.
    solver : SolverOptions
        The continuous integrator's settings.
    source : str
        The file the diagram was read from (``"<string>"`` for text).
    text : str
        The YAML text it was read from.
    """

    def __init__(self, fields: _Fields) -> None:
        self._f = fields
        self._check()

    # -- public attributes -------------------------------------------------
    @property
    def source(self) -> str:
        return self._f.file

    @property
    def text(self) -> str:
        return self._f.text

    @property
    def description(self) -> str:
        return self._f.description

    @property
    def duration(self) -> float:
        return self._f.duration

    @property
    def seed(self) -> int:
        return self._f.seed

    @property
    def solver(self) -> SolverOptions:
        return self._f.solver

    @property
    def specs(self) -> dict[str, BlockSpec]:
        return dict(self._f.specs)

    @property
    def connections(self) -> tuple[Connection, ...]:
        return self._f.connections

    @property
    def plots(self) -> tuple[Panel, ...]:
        return self._f.plots

    def __repr__(self) -> str:
        return (
            f"<Diagram {self.source}: {len(self.blocks)} blocks, {len(self.connections)} connections, "
            f"duration {self.duration:g} s, base step {self.base_step:g} s>"
        )

    # -- validation ----------------------------------------------------------
    def _err(self, line: int | None, fld: str, problem: str) -> DiagramError:
        # a problem with no line in the file comes from an edit made in Python
        # (add_block, insert, with_params): say so instead of blaming the file
        file = self._f.file
        if not line and self._f.edited:
            file = f"<Python edit of {os.path.basename(file)}>"
        return DiagramError(file, line, fld, problem)

    def _check(self) -> None:
        f = self._f
        reg = registry()
        self.block_types: dict[str, BlockType] = {}
        for name, s in f.specs.items():
            if s.type not in reg:
                raise self._err(s.line, f"blocks.{name}.type", f"unknown block type '{s.type}' (known: {', '.join(reg)})")
            self.block_types[name] = reg[s.type]
        self.effective_params = self._effective_params()
        self.blocks: dict[str, SlipBlock] = self.build_blocks(continuous=False)
        check_consistent(self)
        self._check_time_spans()

        # rates and the base step
        dts = {n: b.kernel.dt for n, b in self.blocks.items()}
        disc = [_ticks(d) for d in dts.values() if d > 0]
        for n, d in dts.items():
            if d > 0 and _ticks(d) == 0:
                s = f.specs[n]
                raise self._err(s.dt_line, f"blocks.{n}.dt", f"{clip(d)} s is below the time resolution {_TICK:g} s")
        has_cont = any(d == 0 for d in dts.values())
        if f.base_step_given is not None:
            h = f.base_step_given
            ht = _ticks(h)
            if ht == 0 or abs(ht * _TICK - h) > 1e-6 * h:
                raise self._err(f.lines["base_step"], "base_step", f"{clip(h)} s is not a multiple of the time resolution {_TICK:g} s")
            for n, d in dts.items():
                if d > 0 and _ticks(d) % ht != 0:
                    s = f.specs[n]
                    raise self._err(
                        s.dt_line, f"blocks.{n}.dt",
                        f"dt = {d:g} s is not a multiple of the base step {h:g} s",
                    )
        else:
            ht = _gcd_ticks(disc + ([_ticks(DEFAULT_CONTINUOUS_STEP)] if has_cont or not disc else []))
        self.base_step = ht * _TICK
        if self.base_step > f.duration * (1 + 1e-12):
            raise self._err(f.lines["base_step"], "base_step", f"the base step {self.base_step:g} s is longer than the duration {f.duration:g} s")
        self.ticks = {n: (_ticks(d) // ht if d > 0 else 0) for n, d in dts.items()}

        # connections: names, directions, drivers
        drivers: dict[tuple[str, str], Connection] = {}
        for c in f.connections:
            for blk, sig, kind in ((c.src, c.src_signal, "output"), (c.dst, c.dst_signal, "input")):
                if blk not in self.blocks:
                    raise self._err(c.line, str(c), f"no block named '{blk}' (blocks: {', '.join(self.blocks)})")
                b = self.blocks[blk]
                names = b.output_labels if kind == "output" else b.input_labels
                if sig not in names:
                    other = b.input_labels if kind == "output" else b.output_labels
                    hint = f"; '{sig}' is an {'input' if kind == 'output' else 'output'}" if sig in other else ""
                    raise self._err(
                        c.line, str(c),
                        f"block '{blk}' ({b.block_type}) has no {kind} '{sig}' ({kind}s: {', '.join(names) or 'none'}){hint}",
                    )
            key = (c.dst, c.dst_signal)
            if key in drivers:
                first = drivers[key]
                raise self._err(
                    c.line, str(c),
                    f"input {c.dst}.{c.dst_signal} has two drivers: {first.src}.{first.src_signal} (line {first.line}) and {c.src}.{c.src_signal}",
                )
            drivers[key] = c
        for n, b in self.blocks.items():
            for sig in b.input_labels:
                if (n, sig) not in drivers:
                    raise self._err(
                        f.specs[n].line, f"blocks.{n}",
                        f"input '{sig}' of block '{n}' ({b.block_type}) is not connected (add a connection '... -> {n}.{sig}')",
                    )
        self.drivers = drivers
        self.units = self._propagate_units()

        # algebraic loops: the signal-level direct-feedthrough graph
        self.output_groups = _order_groups(self.blocks, drivers, self._f.file)
        self.output_order = [n for n, _ in self.output_groups]

        # logging
        if f.log_given is None:
            self.log = tuple(f"{n}.{s}" for n, b in self.blocks.items() for s in b.output_labels)
        else:
            log: list[str] = []
            for i, item in enumerate(f.log_given):
                line = f.lines.get(f"log[{i}]", f.lines.get("log", 0))
                names = self._resolve_signals(item, line, f"log[{i}]")
                log.extend(x for x in names if x not in log)
            self.log = tuple(log)
        if f.log_step_given is not None:
            lt = _ticks(f.log_step_given)
            if lt % ht != 0 or lt == 0:
                raise self._err(f.lines["log_step"], "log_step", f"{f.log_step_given:g} s is not a multiple of the base step {self.base_step:g} s")
            self.log_every = lt // ht
        else:
            self.log_every = 1
        self.log_step = self.log_every * self.base_step
        for i, pan in enumerate(f.plots):
            for s in pan.signals:
                self._resolve_signals(s, pan.line, f"plots[{i}].signals", single=True)

    def _check_time_spans(self) -> None:
        # a block defined only on [first, last] s (a recording) must cover the run
        f = self._f
        for n, b in self.blocks.items():
            span = getattr(b, "time_span", None)
            if span is None:
                continue
            first, last = span
            if first > 1e-9 or f.duration > last + 1e-9:
                raise self._err(
                    f.specs[n].line, f"blocks.{n}",
                    f"its data cover t = {first:.6g} .. {last:.6g} s but the run needs 0 .. {f.duration:.6g} s "
                    f"(shorten 'duration' or give a longer recording)",
                )

    def _resolve_signals(self, item: str, line: int, fld: str, single: bool = False) -> list[str]:
        if "." not in item and not single:
            if item not in self.blocks:
                raise self._err(line, fld, f"no block named '{item}'")
            return [f"{item}.{s}" for s in self.blocks[item].output_labels]
        m = _SIG.match(item)
        if not m:
            raise self._err(line, fld, f"expected 'block.signal', got {clip(item)}")
        blk, sig = m.group(1), m.group(2)
        if blk not in self.blocks:
            raise self._err(line, fld, f"no block named '{blk}' in '{item}'")
        outs = self.blocks[blk].output_labels
        if sig not in outs:
            raise self._err(line, fld, f"block '{blk}' has no output '{sig}' (outputs: {', '.join(outs) or 'none'})")
        return [f"{blk}.{sig}"]

    def _effective_params(self) -> dict[str, dict[str, Any]]:
        """Per block, the parameters handed to its factory (file + diagram seed)."""
        f = self._f
        out: dict[str, dict[str, Any]] = {}
        k = 0
        for name, s in f.specs.items():
            bt = self.block_types[name]
            given = dict(s.params)
            known = {p.name: p for p in bt.params}
            for pname in given:
                if pname not in known:
                    raise self._err(
                        s.param_lines.get(pname, s.line), f"blocks.{name}.params.{pname}",
                        f"unknown parameter of {bt.name} (known: {', '.join(sorted(known)) or 'none'})",
                    )
            for pname, p in known.items():
                if pname in given:
                    try:
                        given[pname] = p.check(given[pname], bt.name)
                    except ValueError as exc:
                        msg = str(exc)
                        pre = f"{bt.name}: parameter '{pname}' "
                        msg = msg[len(pre):] if msg.startswith(pre) else msg
                        raise self._err(s.param_lines.get(pname, s.line), f"blocks.{name}.params.{pname}", msg) from None
                    given[pname] = _relative_to_diagram(given[pname], p.kind, f.file)
                elif p.default is None and p.kind not in ("table", "object", "vector", "matrix", "names", "text"):
                    raise self._err(s.line, f"blocks.{name}.params.{pname}", f"missing required parameter of {bt.name} ({p.doc}, {p.unit})")
            if "seed" in known and "seed" not in s.params:
                given["seed"] = known["seed"].check(f.seed + k, bt.name)
                k += 1
            elif "seed" in known:
                k += 1
            out[name] = given
        return out

    def build_blocks(self, *, continuous: bool = False, strict: bool = True) -> dict[str, SlipBlock]:
        """Build every block from its type's factory (``continuous``: with dt = 0).

        Raises :class:`DiagramError` (line of the block) when a factory rejects
        its parameters or dt. With ``continuous`` and ``strict=False`` a block
        whose type has no continuous form (it refuses dt = 0, e.g. the
        supervisor's mode latch) keeps its own rate; their names are in
        ``self.kept_discrete`` afterwards.
        """
        out = {}
        self.kept_discrete: list[str] = []
        for name, s in self._f.specs.items():
            bt = self.block_types[name]
            own_dt = s.dt if s.dt is not None else bt.default_dt
            dt = 0.0 if continuous else own_dt
            if continuous and not strict and own_dt != 0:
                try:
                    out[name] = bt.factory(name=name, dt=0.0, **self.effective_params[name])
                    continue
                except ValueError:
                    self.kept_discrete.append(name)
                    dt = own_dt
            try:
                blk = bt.factory(name=name, dt=dt, **self.effective_params[name])
            except (ValueError, TypeError, ArithmeticError) as exc:
                # a factory's own cross-parameter checks (ValueError); other kinds
                # are reported the same way, with their type, rather than a traceback
                msg = " ".join(str(exc).split())
                if not isinstance(exc, ValueError):
                    msg = f"{bt.name} rejected its parameters: {type(exc).__name__}: {msg}"
                elif "parameter" not in msg and bt.name not in msg:  # e.g. numpy's "Array must not contain infs"
                    msg = f"{bt.name} could not be built from its parameters: {msg}"
                line, fld = s.line, f"blocks.{name}"
                param = getattr(exc, "param", None)  # a ParamError names its parameter
                if param == "dt":
                    line, fld = s.dt_line, f"blocks.{name}.dt"
                elif param is not None:
                    line, fld = s.param_lines.get(param, s.line), f"blocks.{name}.params.{param}"
                raise self._err(line, fld, msg) from None
            if not isinstance(blk, SlipBlock):
                raise self._err(s.line, f"blocks.{name}", f"factory of '{bt.name}' did not return a SlipBlock")
            out[name] = blk
        return out

    # -- derived diagrams --------------------------------------------------------
    def _new(self, **changes: Any) -> "Diagram":
        return Diagram(dc_replace(self._f, edited=True, **changes))

    def with_params(self, values: Mapping[str, Any]) -> "Diagram":
        """A new validated diagram with some block parameters changed.

        ``values`` maps ``"block.param"`` to a value, e.g. ``{"pi.k_p": 2.0}``;
        ``"block.dt"`` changes a block's sample time.
        """
        specs = dict(self._f.specs)
        for key, v in values.items():
            m = _SIG.match(key) if isinstance(key, str) else None
            if not m:
                raise self._err(None, str(key), "expected 'block.param'")
            blk, pname = m.group(1), m.group(2)
            if blk not in specs:
                raise self._err(None, str(key), f"no block named '{blk}'")
            s = specs[blk]
            if pname == "dt":
                dt = None if v is None else _time(_Ctx(self._f.file), v, None, f"blocks.{blk}.dt", positive=False)
                specs[blk] = dc_replace(s, dt=dt)
            else:
                p = dict(s.params)
                p[pname] = v
                specs[blk] = dc_replace(s, params=p)
        return self._new(specs=specs)

    def replace(self, **changes: Any) -> "Diagram":
        """A new validated diagram with top-level fields changed.

        Accepts ``duration``, ``base_step``, ``seed``, ``solver`` (a
        :class:`SolverOptions` or a dict of its fields), ``log`` (list of
        ``block.signal``/``block``), ``log_step``, ``plots``, ``description``.
        """
        f = self._f
        kw: dict[str, Any] = {}
        for k, v in changes.items():
            if k == "duration":
                kw["duration"] = _time(_Ctx(f.file), v, None, "duration")
            elif k == "base_step":
                kw["base_step_given"] = None if v is None else _time(_Ctx(f.file), v, None, "base_step")
            elif k == "seed":
                kw["seed"] = _seed(_Ctx(f.file), v, None)
            elif k == "solver":
                kw["solver"] = v if isinstance(v, SolverOptions) else dc_replace(f.solver, **dict(v))
            elif k == "log":
                kw["log_given"] = None if v is None else tuple(v)
            elif k == "log_step":
                kw["log_step_given"] = None if v is None else _time(_Ctx(f.file), v, None, "log_step")
            elif k == "plots":
                kw["plots"] = tuple(v)
            elif k == "description":
                kw["description"] = str(v)
            else:
                raise self._err(None, k, f"cannot replace '{k}' (use with_params for block parameters)")
        return self._new(**kw)

    def add_block(
        self,
        name: str,
        block: SlipBlock | Mapping[str, Any],
        connections: Iterable[str] = (),
        *,
        remove: Iterable[str] = (),
    ) -> "Diagram":
        """A new diagram with one more block and connections (``"a.y -> b.u"``).

        ``block`` is a spec ``{"type": ..., "params": {...}, "dt": ...}`` or a
        built :class:`SlipBlock` (its type, ``param_values`` and dt are used: all
        its resolved parameters count as given, so for blocks with presets, such
        as the contact ``object``, pass a spec with only what you set).
        ``remove`` lists existing connections to drop first. A python-control
        ``StateSpace``/``TransferFunction`` (continuous) goes in directly as an
        ``lti`` block (continuous; for a sampled one pass
        ``{"type": "lti", "params": lti_params(sys), "dt": ...}``).
        """
        block = _as_block_spec(block)
        if not isinstance(name, str) or not _NAME.match(name):
            raise self._err(None, f"blocks.{name}", "a block name must be an identifier")
        if name in self._f.specs:
            raise self._err(None, f"blocks.{name}", f"a block named '{name}' already exists")
        if isinstance(block, SlipBlock):
            spec = BlockSpec(name, block.block_type, dict(block.param_values), float(block.kernel.dt))
        else:
            extra = set(block) - set(BLOCK_KEYS)
            if extra or "type" not in block:
                raise self._err(None, f"blocks.{name}", "expected a SlipBlock or {'type': ..., 'params': ..., 'dt': ...}")
            spec = BlockSpec(name, block["type"], dict(block.get("params") or {}), block.get("dt"))
        specs = dict(self._f.specs)
        specs[name] = spec
        ctx = _Ctx(self._f.file)
        drop = set()
        for r in remove:
            for c in parse_connection(ctx, r, None, "remove"):
                key = (c.src, c.src_signal, c.dst, c.dst_signal)
                if not any((x.src, x.src_signal, x.dst, x.dst_signal) == key for x in self._f.connections):
                    raise self._err(None, str(c), "no such connection in the diagram")
                drop.add(key)
        conns = [x for x in self._f.connections if (x.src, x.src_signal, x.dst, x.dst_signal) not in drop]
        for text in connections:
            conns.extend(parse_connection(ctx, text, None, "connection"))
        return self._new(specs=specs, connections=tuple(conns))

    def insert(
        self,
        name: str,
        block: SlipBlock | Mapping[str, Any],
        between: str,
        *,
        input: str | None = None,
        output: str | None = None,
        connections: Iterable[str] = (),
    ) -> "Diagram":
        """A new diagram with ``block`` placed on the connection ``between``.

        ``between = "src.sig -> dst.sig"`` becomes ``src.sig -> name.input`` and
        ``name.output -> dst.sig`` (``input``/``output`` default to the block's
        first input and output). Extra ``connections`` wire its other inputs,
        e.g. to inject a test sinusoid at a loop opening::

            d2 = d.add_block("probe", {"type": "sine", "params": {"amplitude": 0.1, "frequency": 2.0}})
            d2 = d2.insert("inj", {"type": "add"}, between="switch.f_ns -> sum.f_ns",
                           connections=["probe.y -> inj.u2"])

        (the source is added first: every step returns a fully validated
        diagram, and a block output that drives nothing is allowed.)
        """
        ctx = _Ctx(self._f.file)
        (c,) = parse_connection(ctx, between, None, "between")
        block = _as_block_spec(block)
        if isinstance(block, SlipBlock):
            ins, outs = list(block.input_labels), list(block.output_labels)
        else:
            reg = registry()
            t = block.get("type") if isinstance(block, Mapping) else None
            if t not in reg:
                raise self._err(None, f"blocks.{name}.type", f"unknown block type {clip(t)}")
            given = block.get("params") or {}
            ins = list(given.get("inputs") or [s.name for s in reg[t].inputs])
            outs = list(given.get("outputs") or [s.name for s in reg[t].outputs])
        if not ins or not outs:
            raise self._err(None, f"blocks.{name}", "a block inserted on a connection needs an input and an output")
        i = input or ins[0]
        o = output or outs[0]
        new = [f"{c.src}.{c.src_signal} -> {name}.{i}", f"{name}.{o} -> {c.dst}.{c.dst_signal}", *connections]
        return self.add_block(name, block, new, remove=[between])

    # -- export ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The diagram as plain data (what a YAML file with the same content holds)."""
        f = self._f
        blocks = {}
        for n, s in f.specs.items():
            d: dict[str, Any] = {"type": s.type}
            if s.dt is not None:
                d["dt"] = s.dt
            if s.params:
                d["params"] = {k: _plain(v) for k, v in s.params.items()}
            blocks[n] = d
        out: dict[str, Any] = {}
        if f.description:
            out["description"] = f.description
        if f.imports:
            out["imports"] = list(f.imports)
        out["duration"] = f.duration
        if f.base_step_given is not None:
            out["base_step"] = f.base_step_given
        out["seed"] = f.seed
        out["solver"] = dict(vars(f.solver))
        out["blocks"] = blocks
        out["connections"] = [str(c) for c in f.connections]
        if f.log_given is not None:
            out["log"] = list(f.log_given)
        if f.log_step_given is not None:
            out["log_step"] = f.log_step_given
        if f.plots:
            out["plots"] = [
                {"title": p.title, "signals": list(p.signals), **({"ylabel": p.ylabel} if p.ylabel else {})} for p in f.plots
            ]
        return out

    def to_yaml(self) -> str:
        """YAML text of :meth:`to_dict` (loads back to an equal diagram)."""
        import yaml

        return yaml.safe_dump(self.to_dict(), sort_keys=False, allow_unicode=True)

    def signal_unit(self, signal: str) -> str:
        """SI unit of a signal ``block.signal``, propagated through the connections
        (a generic block's ``"="`` takes the unit it is wired to; ``"1"`` when
        nothing fixes it); '' if there is no such signal."""
        return self.units.get(signal, "")

    def _propagate_units(self) -> dict[str, str]:
        """Every signal's unit; a dimension mismatch on a connection is a DiagramError.

        The ``"="`` signals of one block share one unknown unit; each connection
        equates its two ends (union-find), in file order, so the error names the
        connection where the units first disagree.
        """
        parent: dict[str, str] = {}
        bound: dict[str, tuple[str, str]] = {}  # root -> (unit, the declared signal it comes from)

        def unit_of(blk: str, sig: str) -> str:
            return self.blocks[blk].signal_units.get(sig, _units.SAME)

        def node(blk: str, sig: str) -> str:
            u = unit_of(blk, sig)
            if u == _units.SAME:
                return f"={blk}"  # one unknown unit shared by the block's '=' signals
            # '' = not given (e.g. a logged column without a unit): its own unknown
            return f"?{blk}.{sig}" if not u else f"{blk}.{sig}"

        def find(v: str) -> str:
            while parent.get(v, v) != v:
                v = parent[v]
            return v

        def text(end: str, hit: tuple[str, str]) -> str:
            origin = "" if hit[1] == end else f", from {hit[1]}"
            return f"{_units.describe(hit[0])}{origin}"

        for n, b in self.blocks.items():
            for sig in b.signal_units:
                if unit_of(n, sig) not in (_units.SAME, ""):
                    bound[f"{n}.{sig}"] = (unit_of(n, sig), f"{n}.{sig}")
        for c in self.connections:
            a, z = find(node(c.src, c.src_signal)), find(node(c.dst, c.dst_signal))
            if a == z:
                continue
            ua, uz = bound.get(a), bound.get(z)
            if ua and uz and not _units.same_dimension(ua[0], uz[0]):
                src, dst = f"{c.src}.{c.src_signal}", f"{c.dst}.{c.dst_signal}"
                raise self._err(
                    c.line, str(c), f"unit mismatch: {src} is {text(src, ua)} but {dst} expects {text(dst, uz)}"
                )
            parent[z] = a
            if ua is None and uz is not None:
                bound[a] = uz
        out: dict[str, str] = {}
        for n, b in self.blocks.items():
            for sig in b.signal_units:
                hit = bound.get(find(node(n, sig)))
                out[f"{n}.{sig}"] = hit[0] if hit else _units.DIMENSIONLESS
        return out

    def resolved_params(self) -> dict[str, dict[str, Any]]:
        """Per block, every parameter value in force (defaults filled in) and dt."""
        out = {}
        for n, b in self.blocks.items():
            d = {k: _plain(v) for k, v in b.param_values.items()}
            d["dt"] = b.kernel.dt
            out[n] = {"type": b.block_type, **d}
        return out


def _order_calls(blocks: Mapping[str, SlipBlock], drivers: Mapping[tuple[str, str], Connection], file: str) -> list[str]:
    """Block names in output-call order (see :func:`_order_groups`)."""
    return [n for n, _ in _order_groups(blocks, drivers, file)]


def _order_groups(
    blocks: Mapping[str, SlipBlock], drivers: Mapping[tuple[str, str], Connection], file: str
) -> list[tuple[str, tuple[int, ...]]]:
    """Block output calls in a topological order of the feedthrough graph.

    Nodes are (block, output); ``(a, y) -> (b, o)`` when ``a.y`` drives an input
    of ``b`` that ``b.o`` reads at the same instant (the kernels' per-output
    feedthrough). A cycle is an algebraic loop: :class:`DiagramError` names the
    blocks on it. The result lists block names; a block appears twice only when
    some of its outputs must precede another block and others follow it (each
    call recomputes all of a block's outputs, and later calls see complete
    inputs).
    """
    nodes: list[tuple[str, int]] = []
    for n, b in blocks.items():
        nodes.extend((n, j) for j in range(b.noutputs))
    succ: dict[tuple[str, int], list[tuple[tuple[str, int], Connection]]] = {v: [] for v in nodes}
    indeg = {v: 0 for v in nodes}
    for (dst, dsig), c in drivers.items():
        db = blocks[dst]
        ui = db.input_labels.index(dsig)
        si = blocks[c.src].output_labels.index(c.src_signal)
        for j, ft in enumerate(db.kernel.feedthrough):
            if ui in ft:
                succ[(c.src, si)].append(((dst, j), c))
                indeg[(dst, j)] += 1
    # Kahn's algorithm. To call each block as few times as possible, prefer the
    # block just emitted, then nodes whose block has every remaining output
    # ready (a block is split only when the graph forces it).
    ready = [v for v in nodes if indeg[v] == 0]
    order: list[tuple[str, int]] = []
    left = {n: blocks[n].noutputs for n in blocks}
    last = None
    while ready:
        pick = next((i for i, v in enumerate(ready) if v[0] == last), None)
        if pick is None:
            nready: dict[str, int] = {}
            for v in ready:
                nready[v[0]] = nready.get(v[0], 0) + 1
            pick = next((i for i, v in enumerate(ready) if nready[v[0]] == left[v[0]]), 0)
        v = ready.pop(pick)
        left[v[0]] -= 1
        order.append(v)
        last = v[0]
        for w, _ in succ[v]:
            indeg[w] -= 1
            if indeg[w] == 0:
                ready.append(w)
    if len(order) < len(nodes):
        _raise_loop(succ, {v for v in nodes if indeg[v] > 0}, file)
    return _compress(order)


def _raise_loop(succ, remaining, file: str) -> None:
    # Every node Kahn could not emit has a predecessor it could not emit either,
    # so walking backwards from any of them must close a cycle.
    pred: dict = {}
    for v, outs in succ.items():
        for w, c in outs:
            if v in remaining and w in remaining:
                pred.setdefault(w, []).append((v, c))
    v = min(remaining)
    conns: list[Connection] = []
    seen: dict[tuple[str, int], int] = {}
    while v not in seen:
        seen[v] = len(conns)
        u, c = pred[v][0]
        conns.append(c)
        v = u
    conns = conns[seen[v]:][::-1]  # forward direction along the loop
    cyc_conns = conns
    blocks_on: list[str] = []
    for c in cyc_conns:
        if c.src not in blocks_on:
            blocks_on.append(c.src)
    chain = " -> ".join(blocks_on + [blocks_on[0]])
    first = min(cyc_conns, key=lambda c: c.line or 0)
    raise DiagramError(
        file, first.line, str(first),
        f"algebraic loop through blocks {chain} (each passes an input straight to an output at the same "
        f"instant; break the loop with a block that has state or a sample delay)",
    )


def _compress(order: list[tuple[str, int]]) -> list[tuple[str, tuple[int, ...]]]:
    """Block call sequence (block, outputs) from an ordered list of (block, output) nodes."""
    calls: list[tuple[str, list[int]]] = []
    for n, j in order:
        if calls and calls[-1][0] == n:
            calls[-1][1].append(j)
        else:
            calls.append((n, [j]))
    return [(n, tuple(js)) for n, js in calls]


def _as_block_spec(block: Any) -> Any:
    """A python-control LTI system as an ``lti`` block spec; anything else unchanged."""
    import control

    if isinstance(block, (control.StateSpace, control.TransferFunction)):
        from slipsim.blocks.library.lti import lti_params

        return {"type": "lti", "params": lti_params(block)}
    return block


def _relative_to_diagram(value: Any, kind: str, file: str) -> Any:
    """A relative ``path`` parameter is relative to the diagram file that names it."""
    if kind != "path" or not value or os.path.isabs(value):
        return value
    base = Path(file).parent if file and Path(file).is_file() else None
    return str(base / value) if base is not None else value


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _fields_from_text(text: str, file: str) -> _Fields:
    ctx = _Ctx(file)
    try:
        raw = parse(text)
    except YamlError as exc:
        raise ctx.err(exc.line or 1, exc.field, exc.message) from None
    r = _parse_raw(ctx, raw)
    lines = {
        "duration": r["duration_line"],
        "base_step": r["base_step_line"],
        "seed": r["seed_line"],
        "log_step": r["log_step_line"],
        "log": raw.line_of("log") if "log" in raw else raw.line,
    }
    for i, ln in enumerate(r["log_lines"]):
        lines[f"log[{i}]"] = ln
    return _Fields(
        file=file,
        text=text,
        description=r["description"],
        duration=r["duration"],
        base_step_given=r["base_step"],
        seed=r["seed"],
        solver=r["solver"],
        specs=r["specs"],
        connections=tuple(r["connections"]),
        log_given=None if r["log"] is None else tuple(r["log"]),
        log_step_given=r["log_step"],
        plots=tuple(r["plots"]),
        lines=lines,
        imports=r["imports"],
    )


def load(source: str | os.PathLike, *, name: str | None = None) -> Diagram:
    """Read and fully validate a diagram.

    Parameters
    ----------
    source : str or path
        A file path, the name of a shipped diagram (``"slip_avoidance"``), or
        YAML text (a string containing a newline, or a one-line mapping such
        as ``"{duration: 1, ...}"``). The file must be a regular file of at
        most 256 KiB (``diagrams._yaml.MAX_CHARS``).
    name : str, optional
        File name used in error messages for YAML text (default ``"<string>"``);
        given, a string ``source`` is always YAML text.

    Raises
    ------
    DiagramError
        One line ``FILE:LINE: field: what is wrong``.
    OSError
        No such file or shipped diagram, a directory or other non-regular
        file, or the file cannot be read.
    """
    path = None if (name is not None and isinstance(source, str)) else _source_path(source)
    if path is not None:
        return Diagram(_fields_from_text(read_text(path), str(path)))
    if not isinstance(source, str):
        raise TypeError(f"load() takes a path or YAML text, got {type(source).__name__}")
    return Diagram(_fields_from_text(source, name or "<string>"))


def _source_path(source: Any) -> Path | None:
    """The file ``source`` names (a path or a shipped name), or None for YAML text.

    A one-line string is YAML text only if it holds a ':' (a mapping); any other
    one-line string names a file or a shipped diagram, and a missing one is an
    error (never read as YAML text).
    """
    if isinstance(source, os.PathLike):
        return Path(source)
    if not isinstance(source, str) or "\n" in source or not source.strip():
        return None
    if os.path.lexists(source) or source.strip().endswith((".yaml", ".yml")):
        return Path(source)
    stem = source.replace("paper/", "", 1)
    if _NAME.match(stem):
        try:
            return shipped(stem)
        except OSError:
            pass
    if ":" in source:
        return None
    raise FileNotFoundError(
        f"{source}: no such file or shipped diagram (shipped: {', '.join(list_shipped())})"
    )


def read_text(path: Path) -> str:
    """The text of a diagram file: a regular file of at most MAX_CHARS bytes, UTF-8.

    Raises OSError for a missing, unreadable or non-regular file (a directory,
    a FIFO, a device: never opened, so a FIFO cannot block), and
    :class:`DiagramError` (with the line) for a file too large or not UTF-8.
    """
    import stat

    st = os.stat(path)  # follows symlinks: the target must be a regular file
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(f"{path}: is a directory, not a diagram file")
    if not stat.S_ISREG(st.st_mode):
        raise OSError(f"{path}: not a regular file (a device, FIFO or socket), not a diagram file")
    with open(path, "rb") as fh:
        data = fh.read(MAX_CHARS + 1)  # never more, whatever the file grows to
    if len(data) > MAX_CHARS:
        line = data.count(b"\n") + 1
        raise DiagramError(
            str(path), line, "",
            f"file larger than the {MAX_CHARS // 2**10} KiB limit of a diagram (reached on line {line}; a diagram is a small text file)",
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DiagramError(str(path), line, "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None


def validate(source: str | os.PathLike) -> Diagram:
    """Validate a diagram file (same checks as :func:`load`); returns it."""
    return load(source)
