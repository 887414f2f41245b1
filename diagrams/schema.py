"""The diagram language: keys, limits, specs, and parsing a file's YAML into them (no registry needed).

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

from slipsim.blocks.core import registry

from slipsim.diagrams._yaml import LineDict, LineList, clip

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
    """The YAML structure of a diagram checked key by key into plain values and specs."""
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
    out["solver"] = _parse_solver(ctx, raw)
    out["specs"] = _parse_blocks(ctx, raw)
    out["connections"] = _parse_connections(ctx, raw)
    _parse_log(ctx, raw, out)
    out["plots"] = _parse_plots(ctx, raw)
    return out


def _parse_solver(ctx: _Ctx, raw: LineDict) -> SolverOptions:
    """The ``solver:`` options (SolverOptions defaults for what is not given)."""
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
    return solver


def _parse_block(ctx: _Ctx, blocks_raw: LineDict, name: Any, b: Any) -> BlockSpec:
    """One entry of ``blocks:`` (name, type, dt, params; the type is not looked up yet)."""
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
    return BlockSpec(
        name=name,
        type=b["type"],
        params=dict(params),
        dt=dt,
        line=line,
        param_lines={k: params.line_of(k) for k in params},
        dt_line=dt_line,
    )


def _parse_blocks(ctx: _Ctx, raw: LineDict) -> dict[str, BlockSpec]:
    """The ``blocks:`` mapping, then the ``common:`` parameters folded in."""
    blocks_raw = raw["blocks"]
    bl = raw.line_of("blocks")
    if not isinstance(blocks_raw, LineDict) or not blocks_raw:
        raise ctx.err(bl, "blocks", "must be a non-empty mapping of block name -> {type, params, dt}")
    _cap(ctx, blocks_raw, bl, "blocks", MAX_BLOCKS)
    specs = {name: _parse_block(ctx, blocks_raw, name, b) for name, b in blocks_raw.items()}
    return _inherit_common(ctx, raw, specs)


def _parse_connections(ctx: _Ctx, raw: LineDict) -> list[Connection]:
    """The ``connections:`` list, fan-out expanded."""
    conns: list[Connection] = []
    if raw.get("connections") is not None:
        c = raw["connections"]
        cl = raw.line_of("connections")
        if not isinstance(c, LineList):
            raise ctx.err(cl, "connections", "must be a list of 'src.signal -> dst.signal'")
        for i, text in enumerate(c):
            conns.extend(parse_connection(ctx, text, c.line_of(i), f"connections[{i}]"))
            _cap(ctx, conns, c.line_of(i), "connections", MAX_CONNECTIONS)
    return conns


def _parse_log(ctx: _Ctx, raw: LineDict, out: dict[str, Any]) -> None:
    """``log:`` and ``log_step:`` into ``out`` (values and their lines)."""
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


def _parse_plots(ctx: _Ctx, raw: LineDict) -> list[Panel]:
    """The ``plots:`` panels."""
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
    return panels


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

