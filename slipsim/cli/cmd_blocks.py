"""``slipsim blocks``: every registered block type with its signals, units, params, rate.

The listing comes from :func:`blocks.registry` (each block module registers its
:class:`~blocks.core.BlockType`), so it is what a YAML diagram may name: the type,
its input/output/state signal names with SI units, which outputs have direct
feedthrough, the default sample time, and every parameter with its default, unit,
admissible range and meaning.
"""

from __future__ import annotations

import argparse
import math

HELP = "list the block types a diagram can use (signals, units, parameters, rates)"
DESCRIPTION = """\
List every registered block type: its inputs, outputs and states with SI units,
which outputs have direct feedthrough, its default sample time, and its parameters
with default, unit, range and meaning. Give type names to show only those;
--brief prints one line per type; --json prints the same information as JSON."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("types", nargs="*", metavar="TYPE", help="block types to show (default: all)")
    parser.add_argument("--brief", action="store_true", help="one line per block type")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def _rate(dt: float) -> str:
    if dt == 0:
        return "continuous (dt = 0)"
    return f"dt = {dt:g} s ({1.0 / dt:g} Hz)"


def _default_text(p) -> str:
    d = p.default
    if p.kind == "table":
        from slipsim import jsonio

        return jsonio.dumps([list(map(float, r)) for r in (d or [])], indent=None)
    if p.kind == "bool":
        return "true" if d else "false"
    if p.kind == "choice":
        return str(d)
    if p.kind in ("text", "path"):
        return repr(d)
    if p.kind == "names":
        return "[" + ", ".join(d) + "]"
    if isinstance(d, float):
        return f"{d:.6g}"
    return str(d)


def _range_text(p) -> str:
    if p.kind in ("bool",):
        return ""
    if p.kind == "table":
        return "rows [" + ", ".join(p.columns) + "]"
    if p.kind in ("text", "path", "names", "object"):
        return {"text": "a string", "path": "a file", "names": "a list of names", "object": "from Python"}[p.kind]
    if p.kind != "choice" and math.isinf(p.low) and math.isinf(p.high):
        return "any"
    return p.range_text()


def _role_value(v):
    """A role's value as JSON/text: tuples as lists, functions by their dotted name."""
    if callable(v):
        return f"{v.__module__}.{v.__qualname__}"
    if isinstance(v, dict):
        return {k: _role_value(x) for k, x in v.items()}
    return [_role_value(x) for x in v] if isinstance(v, (tuple, list)) else v


def _as_dict(bt) -> dict:
    return {
        "type": bt.name,
        "summary": bt.summary,
        "default_dt": bt.default_dt,
        "inputs": [{"name": s.name, "unit": s.unit, "doc": s.doc} for s in bt.inputs],
        "outputs": [
            {"name": s.name, "unit": s.unit, "doc": s.doc, "feedthrough": s.name in bt.feedthrough}
            for s in bt.outputs
        ],
        "states": [{"name": s.name, "unit": s.unit, "doc": s.doc} for s in bt.states],
        "params": [
            {
                "name": p.name,
                "kind": p.kind,
                "default": (
                    [list(map(float, r)) for r in (p.default or [])] if p.kind == "table" else p.default
                ),
                "unit": p.unit,
                "range": _range_text(p),
                "doc": p.doc,
            }
            for p in bt.params
        ],
        "p_layout": [] if bt.layout is None else [[n, sz] for n, sz in bt.layout.slots],
        "roles": {k: _role_value(v) for k, v in bt.roles.items()},
    }


def format_block(bt) -> str:
    """Multi-line text description of one block type."""
    lines = [f"{bt.name}: {bt.summary}", f"  rate: {_rate(bt.default_dt)}"]

    def sig(title, sigs, ft=False):
        if not sigs:
            lines.append(f"  {title}: none")
            return
        lines.append(f"  {title}:")
        for s in sigs:
            mark = "  [feedthrough]" if ft and s.name in bt.feedthrough else ""
            doc = f"  {s.doc}" if s.doc else ""
            lines.append(f"    {s.name:<14} [{s.unit}]{mark}{doc}")

    sig("inputs", bt.inputs)
    sig("outputs", bt.outputs, ft=True)
    sig("states", bt.states)
    if bt.params:
        lines.append("  params:")
        for p in bt.params:
            rng = _range_text(p)
            rng = f" in {rng}" if rng else ""
            lines.append(f"    {p.name:<20} = {_default_text(p):<12} [{p.unit}]{rng}  {p.doc}")
    else:
        lines.append("  params: none")
    if bt.layout is not None:
        slots = ", ".join(n if sz == 1 else f"{n}[{sz}]" for n, sz in bt.layout.slots)
        lines.append(f"  kernel p: [{slots}]")
    if bt.roles:
        lines.append("  roles: " + "; ".join(f"{k} {_role_value(v)}" if v is not True else k
                                             for k, v in bt.roles.items()))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from slipsim import jsonio
    from slipsim.blocks import registry

    reg = registry()
    names = list(args.types) or list(reg)
    unknown = [n for n in names if n not in reg]
    if unknown:
        raise ValueError(f"unknown block type(s) {', '.join(unknown)} (known: {', '.join(reg)})")
    if args.json:
        print(jsonio.dumps([_as_dict(reg[n]) for n in names]))  # strict: an infinite bound is null + "infinite"
        return 0
    if args.brief:
        w = max(len(n) for n in names)
        for n in names:
            bt = reg[n]
            ins = ",".join(s.name for s in bt.inputs) or "-"
            outs = ",".join(s.name for s in bt.outputs) or "-"
            rate = "cont." if bt.default_dt == 0 else f"{bt.default_dt:g} s"
            print(f"{n:<{w}}  {rate:>8}  ({ins}) -> ({outs})  {bt.summary}")
        return 0
    print("\n\n".join(format_block(reg[n]) for n in names))
    return 0
