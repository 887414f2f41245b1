"""Checks of a whole diagram against the block registry: types, parameters, rates,
connections, units, time spans, shared-model consistency (each problem one DiagramError)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable


from slipsim.blocks.core import Block, BlockType, ParamError, plain_blocks, registry
from slipsim.blocks import units as _units

from slipsim.diagrams._yaml import clip
from slipsim.diagrams.schema import Connection, DEFAULT_CONTINUOUS_STEP, DiagramError, _SIG, _TICK, _ticks
from slipsim.diagrams.graph import _order_groups

if TYPE_CHECKING:
    from slipsim.diagrams.diagram import Diagram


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


def _relative_to_diagram(value: Any, kind: str, file: str) -> Any:
    """A relative ``path`` parameter is relative to the diagram file that names it."""
    if kind != "path" or not value or os.path.isabs(value):
        return value
    base = Path(file).parent if file and Path(file).is_file() else None
    return str(base / value) if base is not None else value


class _Validation:
    """The checks of :class:`~slipsim.diagrams.diagram.Diagram`, run once on construction."""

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
        self.blocks: dict[str, Block] = self.build_blocks(continuous=False)
        check_consistent(self)
        self._check_time_spans()
        self._check_rates()  # base_step, ticks
        self._check_connections()
        self.units = self._propagate_units()
        # algebraic loops: the signal-level direct-feedthrough graph
        self.output_groups = _order_groups(self.blocks, self.drivers, self._f.file)
        self.output_order = [n for n, _ in self.output_groups]
        self._check_log()

    def _check_rates(self) -> None:
        """Sample times on the time grid, the base step, each block's ticks."""
        f = self._f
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
        self._base_ticks = ht
        self.base_step = ht * _TICK
        if self.base_step > f.duration * (1 + 1e-12):
            raise self._err(f.lines["base_step"], "base_step", f"the base step {self.base_step:g} s is longer than the duration {f.duration:g} s")
        self.ticks = {n: (_ticks(d) // ht if d > 0 else 0) for n, d in dts.items()}

    def _check_connections(self) -> None:
        """Connection ends exist and point the right way; every input has one driver."""
        f = self._f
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

    def _check_log(self) -> None:
        """The logged signals, the log step, the plotted signals."""
        f = self._f
        ht = self._base_ticks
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
                    except ParamError as exc:  # the line and field say which parameter: show the problem alone
                        raise self._err(s.param_lines.get(pname, s.line), f"blocks.{name}.params.{pname}",
                                        exc.problem) from None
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

    def build_blocks(self, *, continuous: bool = False, strict: bool = True) -> dict[str, Block]:
        """Build every block from its type's factory (``continuous``: with dt = 0).

        Raises :class:`DiagramError` (line of the block) when a factory rejects
        its parameters or dt. With ``continuous`` and ``strict=False`` a block
        whose type has no continuous form (it refuses dt = 0, e.g. the
        supervisor's mode latch) keeps its own rate; their names are in
        ``self.kept_discrete`` afterwards. The blocks are plain
        :class:`~slipsim.blocks.core.Block` objects (no python-control; their
        ``iosys()`` is the python-control form).
        """
        with plain_blocks():
            return self._build_blocks(continuous, strict)

    def _build_blocks(self, continuous: bool, strict: bool) -> dict[str, Block]:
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
                elif not isinstance(exc, ParamError):  # not the block's own check, e.g. numpy's "Array must not contain infs"
                    msg = f"{bt.name} could not be built from its parameters: {msg}"
                line, fld = s.line, f"blocks.{name}"
                param = getattr(exc, "param", None)  # a ParamError names its parameter
                if param == "dt":
                    line, fld = s.dt_line, f"blocks.{name}.dt"
                elif param is not None:
                    line, fld = s.param_lines.get(param, s.line), f"blocks.{name}.params.{param}"
                raise self._err(line, fld, msg) from None
            if not isinstance(blk, Block):
                raise self._err(s.line, f"blocks.{name}", f"factory of '{bt.name}' did not return a block (SlipBlock)")
            out[name] = blk
        return out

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

