"""The :class:`Diagram` object (validated on construction, edited into new diagrams) and :func:`load`."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, replace as dc_replace
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from slipsim.blocks.core import Block, registry

from slipsim.diagrams._yaml import MAX_CHARS, YamlError, clip, parse
from slipsim.diagrams.schema import (
    BLOCK_KEYS, BlockSpec, Connection, DiagramError, list_shipped, Panel, parse_connection, shipped,
    SolverOptions, _Ctx, _NAME, _parse_raw, _seed, _SIG, _time,
)
from slipsim.diagrams.validation import _Validation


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


class Diagram(_Validation):
    """A validated closed-loop diagram.

    Attributes
    ----------
    blocks : dict[str, Block]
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
        if isinstance(block, Block):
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
        if isinstance(block, Block):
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

    def resolved_params(self) -> dict[str, dict[str, Any]]:
        """Per block, every parameter value in force (defaults filled in) and dt."""
        out = {}
        for n, b in self.blocks.items():
            d = {k: _plain(v) for k, v in b.param_values.items()}
            d["dt"] = b.kernel.dt
            out[n] = {"type": b.block_type, **d}
        return out


def _as_block_spec(block: Any) -> Any:
    """A python-control LTI system as an ``lti`` block spec; anything else unchanged."""
    if "control" not in sys.modules:  # then ``block`` is no python-control system (and none is imported)
        return block
    import control

    if isinstance(block, (control.StateSpace, control.TransferFunction)):
        from slipsim.blocks.library.lti import lti_params

        return {"type": "lti", "params": lti_params(block)}
    return block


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
