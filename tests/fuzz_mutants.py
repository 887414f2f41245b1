"""Seeded mutation fuzz of the shipped diagrams (issue #14).

``mutants(n, seed)`` yields ``(cls, name, data)``: a broken (or extreme but
valid) variant of a shipped diagram, ``data`` being the file's bytes. Every
mutant is a pure function of ``(seed, index)``, so a failure is replayed by its
index alone. ``classify(name, data)`` loads and validates it and, if accepted,
simulates a short horizon; the outcome is one of

``rejected``        a :class:`DiagramError` of one line, <= MAX_MESSAGE chars, naming the file and a line
``bad_message``     a :class:`DiagramError` that is not such a line
``accepted_ran``    validated and simulated
``accepted_stopped`` validated; the run stopped with :class:`SimulationError` (one line)
``crash``           any other exception (a traceback for the user)
``hang``            (from the harness) no answer within the time limit

Run ``python tests/fuzz_mutants.py --n 10000 --jobs 2`` for the class x
outcome table (each mutant in a worker process with a time and memory limit).
"""

from __future__ import annotations

import argparse
import collections
import json
import multiprocessing as mp
import os
import random
import re
import sys
import time
import traceback
from pathlib import Path

import yaml

MAX_MESSAGE = 400  # characters: "a few hundred at most"
SIM_HORIZON = 0.05  # s simulated for an accepted mutant (a few base steps of every rate)

SHIPPED = (
    "slip_avoidance", "pivoting", "paper/exp1_big_resin", "paper/exp2_small_resin",
    "paper/exp3_bottle_pivoting", "paper/exp4_can_empty", "paper/exp4_can_full",
)


def _shipped_texts() -> dict[str, str]:
    from slipsim import diagrams

    return {n: diagrams.shipped(n.replace("paper/", "")).read_text(encoding="utf-8") for n in SHIPPED}


_TEXTS: dict[str, str] | None = None


def texts() -> dict[str, str]:
    global _TEXTS
    if _TEXTS is None:
        _TEXTS = _shipped_texts()
    return _TEXTS


# ---------------------------------------------------------------------------
# helpers on the text and the plain structure
# ---------------------------------------------------------------------------

def _lines(text):
    return text.split("\n")


def _value_lines(text):
    """Indices of lines 'key: value' with a scalar value (the places to poke)."""
    out = []
    for i, ln in enumerate(_lines(text)):
        m = re.match(r"^(\s*)([A-Za-z_][A-Za-z0-9_]*):\s+([^\s#{\[][^#]*?)\s*(#.*)?$", ln)
        if m and not m.group(3).startswith(("&", "*", "|", ">")):
            out.append(i)
    return out


def _set_value(text, i, new):
    ls = _lines(text)
    m = re.match(r"^(\s*[A-Za-z_][A-Za-z0-9_]*:\s+)", ls[i])
    ls[i] = m.group(1) + new
    return "\n".join(ls)


def _plain(text):
    return yaml.safe_load(text)


def _dump(d):
    return yaml.safe_dump(d, sort_keys=False, allow_unicode=True)


def _rand_block(rng, d):
    return rng.choice(list(d["blocks"]))


def _rand_conn(rng, d):
    return rng.randrange(len(d["connections"]))


BAD_NUMBERS = [
    ".nan", ".inf", "-.inf", "1e309", "-1e309", "0x" + "f" * 40, "1" + "0" * 30, "-" + "9" * 25, "0", "-0.0",
    "-1", "1e-400", "1e-320", "1_000", "0o17", "0b101", "+.5", "1e21", "1e300", "-1e300", "123456789012345678901234567890.0",
    "4.9e-324", "1.7976931348623157e308", "2**10", "1/2", "1,5", "~", "null", "yes", "no", "on", "''", "'3.0'",
    "5 N", "1e", "e5", "--1", "0.0.1", "1e+", "0x", "∞", "٣",  # arabic-indic digit three
]

TAGS = [
    "!!bool ''", "!!float ''", "!!int abc", "!!int 0o9", "!!int ''", "!!timestamp 2001-02-30", "!!timestamp x",
    "!!map [1]", "!!seq {a: 1}", "!!binary '@@@'", "!!binary aGVsbG8=", "!!set {a, b}", "!!omap [a, b]",
    "!!pairs [1, 2]", "!!omap {a: 1}", "!!null x", "!!str 1.5", "!!float 1.5", "!!int 0xff", "!!int 0xffffffffffffffffffff",
    "!!float 1e999", "!!merge x", "!!value x", "!!yaml x", "!custom 1", "!<tag:example.com,2000:x> 1",
    "!!python/object/apply:os.system ['echo pwned']", "!!python/name:os.system", "!!python/tuple [1, 2]",
    "!!python/object:argparse.Namespace {a: 1}", "!!bool maybe", "!!float 1_0.e", "!!int 1e3", "!!int -0b2",
    "!!timestamp 2001-12-14t21:59:43.10-05:00", "!!int 12:30:00", "!!float 1:20", "!!float .NaN",
]

UNICODE_NAMES = [
    "slideré", "sl\u200bider", "\u202eredils", "滑块", "😀", "a\u0000b", "a\u0007b", "\ufeffslider", "Ａ",
    "sli\nder", "a" * 300, "_" * 5, "1abc", "a-b", "a.b", "a b", "\u0301", "ß", "ǅ", "\ud7ff",
]


def _alias_bomb(levels=9, width=9, head="a"):
    lines = ["bomb:", f"  - &{head}0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, levels):
        refs = ", ".join(f"*{head}{k - 1}" for _ in range(width))
        lines.append(f"  - &{head}{k} [{refs}]")
    return "\n".join(lines), f"*{head}{levels - 1}"


# ---------------------------------------------------------------------------
# the mutation classes: each (rng, text) -> text or bytes
# ---------------------------------------------------------------------------

def m_yaml_syntax(rng, text):
    ls = _lines(text)
    i = rng.randrange(len(ls))
    junk = rng.choice(["{", "[", "]", "}", ": :", "\t- x", "- [a, b", "key: 'unterminated", 'k: "a\\q"', "  ? x", "@", "`",
                       "&", "*", "!", "%YAML 9.9", "--- ...", "a: b: c", "  bad indent: 1", "- -", "|", ">"])
    how = rng.randrange(3)
    if how == 0:
        ls.insert(i, junk)
    elif how == 1:
        ls[i] = ls[i] + " " + junk
    else:
        ls[i] = ls[i][: rng.randrange(len(ls[i]) + 1)] + junk
    return "\n".join(ls)


def m_explicit_tags(rng, text):
    vl = _value_lines(text)
    return _set_value(text, rng.choice(vl), rng.choice(TAGS))


def m_alias_bombs(rng, text):
    bomb, ref = _alias_bomb(levels=rng.choice([6, 8, 9, 10]), width=rng.choice([9, 10, 16]))
    where = rng.randrange(6)
    d = text.replace("\nshared:\n", "\nshared:\n" + "\n".join("  " + ln for ln in bomb.split("\n")) + "\n", 1)
    if "\nshared:\n" not in text:
        d = text + "\nshared:\n" + "\n".join("  " + ln for ln in bomb.split("\n")) + "\n"
    if where == 0:  # a whole block
        return d.replace("\nblocks:\n", f"\nblocks:\n  bombed: {ref}\n", 1)
    if where == 1:  # as a block's params
        return re.sub(r"(\n  [a-z_]+:\s*(#.*)?\n    type: [a-z_]+)", lambda m: m.group(1) + f"\n    params: {ref}", d, count=1)
    if where == 2:  # as a type or a dt
        return re.sub(r"\n    (type|dt): [^\n]+", lambda m: f"\n    {m.group(1)}: {ref}", d, count=1)
    if where == 3:  # as the log
        return re.sub(r"\nlog:\n", f"\nlog: {ref}\nlog_unused:\n", d, count=1) if "\nlog:\n" in d else d + f"\nlog: {ref}\n"
    if where == 4:  # as a mapping key
        return d.replace("\nblocks:\n", f"\nblocks:\n  ? {ref}\n  : {{type: constant}}\n", 1)
    return d + f"\nduration: {ref}\n"


def m_merge_keys(rng, text):
    vl = [i for i in _value_lines(text)]
    choice = rng.randrange(6)
    if choice == 0:
        return text.replace("<<: *contact", rng.choice(["<<: 5", "<<: [*contact, 3]", "<<: *nosuch", "<<: [1, 2]", "<<: {}", "<<: null"]), 1) \
            if "<<: *contact" in text else text.replace("\nblocks:\n", "\nblocks:\n  <<: 7\n", 1)
    if choice == 1:
        return text.replace("\nblocks:\n", "\nblocks:\n  <<: *contact\n", 1)
    if choice == 2:
        return text.replace("*contact", "*" + rng.choice(["contac", "f_start_", "x" * 100]), 1)
    if choice == 3:
        return text.replace("&contact", "&contact &again", 1)
    if choice == 4:
        return text.replace("\nblocks:\n", "\nblocks:\n  <<: [*contact, *contact, *contact]\n", 1)
    return _set_value(text, rng.choice(vl), "*undefined_anchor")


def m_duplicate_keys(rng, text):
    d = _lines(text)
    cands = [i for i, ln in enumerate(d) if re.match(r"^\s*[A-Za-z_][A-Za-z0-9_]*:", ln) and not ln.strip().startswith("#")]
    i = rng.choice(cands)
    ln = d[i]
    indent = len(ln) - len(ln.lstrip())
    key = ln.strip().split(":")[0]
    val = rng.choice(["1.0", "x", "{}", "[]", ""])
    j = i + 1
    while j < len(d) and (not d[j].strip() or len(d[j]) - len(d[j].lstrip()) > indent):
        j += 1
    d.insert(j, " " * indent + f"{key}: {val}")
    return "\n".join(d)


def m_wrong_types(rng, text):
    d = _plain(text)
    alt = rng.choice([[], {}, [1, 2], {"a": 1}, "text", True, None, 3, -2.5, [[1]], "block.signal", ""])
    target = rng.randrange(6)
    if target == 0:
        d[rng.choice(list(d))] = alt
    elif target == 1:
        d["blocks"][_rand_block(rng, d)] = alt
    elif target == 2:
        b = d["blocks"][_rand_block(rng, d)]
        b[rng.choice(["type", "dt", "params", "description"])] = alt
    elif target == 3:
        b = d["blocks"][_rand_block(rng, d)]
        if isinstance(b.get("params"), dict) and b["params"]:
            b["params"][rng.choice(list(b["params"]))] = alt
        else:
            b["params"] = alt
    elif target == 4:
        d["connections"][_rand_conn(rng, d)] = alt
    else:
        d["solver"] = {rng.choice(["method", "rtol", "atol", "max_substeps", "auto_stiff", "stiff_substeps", "jacobian_age"]): alt}
    return _dump(d)


def m_bad_numbers(rng, text):
    return _set_value(text, rng.choice(_value_lines(text)), rng.choice(BAD_NUMBERS))


def m_rates(rng, text):
    d = _plain(text)
    b = d["blocks"][_rand_block(rng, d)]
    b["dt"] = rng.choice([0.0015, 0.0007, -0.002, 1e-12, 1e-9, 3e-9, 1e308, 1e20, 1e6, 0.0, 0.002000001, 1 / 3, 30.0, 1e-10, 2e-3 + 1e-15])
    if rng.random() < 0.3:
        d["base_step"] = rng.choice([0.002, 0.0005, 1e-9, 7e-4, 0.02, 1e308])
    return _dump(d)


def m_durations(rng, text):
    d = _plain(text)
    key = rng.choice(["duration", "base_step", "log_step"])
    d[key] = rng.choice([0.0, -1.0, 1e-9, 1e-12, 1e308, 1e20, 1e6, 0.0005, 0.0013, 1.5e-3, 100.0, 1e-3 * 3, 2.5e-3, 3e-9])
    return _dump(d)


def m_unknown_names(rng, text):
    d = _plain(text)
    k = rng.randrange(5)
    if k == 0:
        d["blocks"][_rand_block(rng, d)]["type"] = rng.choice(["nosuch", "Slider", "slider ", "", "os.system", "__import__"])
    elif k == 1:
        b = d["blocks"][_rand_block(rng, d)]
        b.setdefault("params", {})
        if isinstance(b["params"], dict):
            b["params"][rng.choice(["nosuch", "K_p", "mu ", "__class__", "dt", "name"])] = 1.0
    elif k == 2:
        d[rng.choice(["durration", "Blocks", "connection", "__init__", "logs"])] = 1
    elif k == 3:
        d["blocks"][_rand_block(rng, d)][rng.choice(["typ", "param", "rate", "name"])] = 1
    else:
        d["solver"] = dict(d.get("solver") or {}, **{rng.choice(["methd", "tol", "max_steps"]): 1})
    return _dump(d)


def m_duplicate_blocks(rng, text):
    ls = _lines(text)
    starts = [i for i, ln in enumerate(ls) if re.match(r"^  [A-Za-z_][A-Za-z0-9_]*:\s*(#.*)?$", ln)]
    try:
        bi = ls.index("blocks:")
    except ValueError:
        bi = 0
    starts = [i for i in starts if i > bi]
    i = rng.choice(starts)
    j = i + 1
    while j < len(ls) and (not ls[j].strip() or ls[j].startswith("    ") or ls[j].lstrip().startswith("#")):
        j += 1
    block = ls[i:j]
    k = rng.choice(starts)
    return "\n".join(ls[:k] + block + ls[k:])


def m_bad_connections(rng, text):
    d = _plain(text)
    i = _rand_conn(rng, d)
    c = d["connections"][i]
    d["connections"][i] = rng.choice([
        c.replace("->", "=>"), c.replace("->", "-> ->"), c.replace(".", "", 1), c + ",", c.replace("->", "->,"),
        "-> a.b", "a.b ->", "", " -> ", c.replace(".", ".."), c + " -> x.y", c.upper(), c.replace(" ", ""),
        c + ", nosuch.u", "nosuch.y -> " + c.split("->")[1], c.split("->")[0] + "-> sum.nosuch",
        c.split("->")[1] + " -> " + c.split("->")[0], "a." + "b" * 500 + " -> c.d", c + ", " + c.split("->")[1],
    ])
    return _dump(d)


def m_missing_connections(rng, text):
    d = _plain(text)
    for _ in range(rng.randint(1, 3)):
        if d["connections"]:
            d["connections"].pop(_rand_conn(rng, d))
    if rng.random() < 0.1:
        d.pop("connections")
    return _dump(d)


def _outputs_inputs(d):
    from slipsim.blocks.core import registry

    reg = registry()
    outs, ins = [], []
    for n, b in d["blocks"].items():
        bt = reg.get(b.get("type"))
        if bt is None:
            continue
        outs += [f"{n}.{s.name}" for s in bt.outputs]
        ins += [f"{n}.{s.name}" for s in bt.inputs]
    return outs, ins


def m_algebraic_loops(rng, text):
    """Re-drive an input from a random output (often closing a feedthrough loop)."""
    d = _plain(text)
    outs, _ = _outputs_inputs(d)
    for _ in range(rng.randint(1, 2)):
        i = _rand_conn(rng, d)
        c = d["connections"][i].split("#")[0]
        dst = c.split("->")[1]
        d["connections"][i] = f"{rng.choice(outs)} ->{dst}"
    return _dump(d)


def m_self_connections(rng, text):
    d = _plain(text)
    outs, ins = _outputs_inputs(d)
    blk = rng.choice(sorted({s.split(".")[0] for s in ins}))
    my_out = [s for s in outs if s.startswith(blk + ".")]
    my_in = [s for s in ins if s.startswith(blk + ".")]
    if not my_out:
        return _dump(d)
    src, dst = rng.choice(my_out), rng.choice(my_in)
    d["connections"] = [c for c in d["connections"] if c.split("->")[1].split(",")[0].strip() != dst and dst not in c.split("->")[1]] \
        + [f"{src} -> {dst}"]
    return _dump(d)


def m_unicode_names(rng, text):
    d = _plain(text)
    bad = rng.choice(UNICODE_NAMES)
    k = rng.randrange(4)
    if k == 0:
        n = _rand_block(rng, d)
        d["blocks"] = {(bad if m == n else m): v for m, v in d["blocks"].items()}
    elif k == 1:
        i = _rand_conn(rng, d)
        d["connections"][i] = d["connections"][i].replace(".", "." + bad, 1)
    elif k == 2:
        d["log"] = [bad + ".x", bad]
    else:
        d["plots"] = [{"title": bad, "signals": [bad]}]
    return _dump(d)


def m_document_shape(rng, text):
    return rng.choice([
        "", "# only a comment\n", "---\n", "[]", "- a\n- b\n", "42", "'text'", "null", "~", text + "\n---\nduration: 1\n",
        "---\n" + text + "\n...\n", "\ufeff" + text, text.replace("\n", "\r\n"), text.replace("\n", "\r"),
        text.encode("utf-16"), text.encode("utf-8")[:200] + b"\xff\xfe\x00" + text.encode("utf-8")[200:],
        text.encode("latin-1", "replace") + "é".encode("latin-1"), b"\x00" * 64, text + "\x00", "%TAG ! tag:x,2000:\n" + text,
        "%YAML 1.1\n---\n" + text, "duration", "blocks: []", "{duration: 1, blocks: {}}", text[: len(text) // 2],
    ])


def m_deep_nesting(rng, text):
    depth = rng.choice([50, 500, 5000, 50000])
    kind = rng.randrange(3)
    nest = "[" * depth + "]" * depth if kind == 0 else "{a: " * depth + "1" + "}" * depth if kind == 1 else \
        "\n".join("  " * k + "a:" for k in range(min(depth, 3000))) + " 1"
    where = rng.randrange(3)
    if where == 0:
        return text.replace("\nblocks:\n", f"\nshared_deep: {nest}\nblocks:\n", 1) if kind != 2 else nest + "\n"
    if where == 1:
        return _set_value(text, rng.choice(_value_lines(text)), nest) if kind != 2 else text + "\n" + nest
    return text + "\ndescription: " + nest + "\n" if kind != 2 else text.replace("shared:\n", "shared:\n" + "\n".join("  " + ln for ln in nest.split("\n")) + "\n", 1)


def m_large_files(rng, text):
    k = rng.randrange(5)
    if k == 0:  # a huge comment
        return text + "\n#" + "x" * rng.choice([10 ** 6, 2 * 10 ** 7]) + "\n"
    if k == 1:  # a long single line value
        return text + "\ndescription: '" + "y" * rng.choice([10 ** 5, 10 ** 7]) + "'\n"
    if k == 2:  # a 20,000 fan-out
        d = _plain(text)
        d["connections"].append("mode.y -> " + ", ".join("switch.mode" for _ in range(rng.choice([2000, 20000]))))
        return _dump(d)
    if k == 3:  # many blocks
        d = _plain(text)
        for i in range(rng.choice([2000, 20000])):
            d["blocks"][f"c{i}"] = {"type": "constant", "params": {"value": float(i)}}
        return _dump(d)
    d = _plain(text)  # many logged signals
    d["log"] = ["slider"] * rng.choice([10 ** 4, 10 ** 5])
    return _dump(d)


def m_structure_edits(rng, text):
    d = _plain(text)
    k = rng.randrange(5)
    if k == 0:
        d["blocks"].pop(_rand_block(rng, d))
    elif k == 1:
        d.pop(rng.choice(list(d)))
    elif k == 2:
        n = _rand_block(rng, d)
        new = n + "_renamed"
        d["blocks"] = {(new if m == n else m): v for m, v in d["blocks"].items()}
    elif k == 3:
        b = d["blocks"][_rand_block(rng, d)]
        b.pop(rng.choice(list(b)))
    else:
        n1, n2 = rng.sample(list(d["blocks"]), 2)
        d["blocks"][n1], d["blocks"][n2] = d["blocks"][n2], d["blocks"][n1]
    return _dump(d)


def m_log_plot(rng, text):
    d = _plain(text)
    outs, _ = _outputs_inputs(d)
    k = rng.randrange(8)
    if k == 0:
        d["log"] = rng.choice([[], ["nosuch"], ["slider.nosuch"], [" slider "], ["slider.f_t.x"], "slider", [1], [None], [["a"]]])
    elif k == 1:
        d["plots"] = rng.choice([[], {}, "x", [1], [{"title": "t"}], [{"signals": []}], [{"signals": "slider.f_t"}],
                                 [{"title": 1, "signals": [outs[0]]}], [{"signals": [outs[0]], "color": "red"}]])
    elif k == 2:  # mathtext and odd titles (the figure must not fail after the run)
        d["plots"] = [{"title": rng.choice(["$\\frac{a}{", "$x$", "50%", "{}", "\\", "$" * 3, "a\nb", "é" * 500]),
                       "signals": [rng.choice(outs)], "ylabel": rng.choice(["", "$^", "N"])}]
    elif k == 3:
        d["log_step"] = rng.choice([0.002, 0.0015, 0.0, -1, 1e-12, 25.0, 1e6, "x"])
    elif k == 4:
        d["log"] = rng.sample(outs, min(len(outs), rng.randint(1, 5)))
        d["plots"] = [{"title": "p", "signals": [o]} for o in rng.sample(outs, 2)]
    elif k == 5:
        d["log"] = [o.split(".")[0] + "." for o in outs[:3]]
    elif k == 6:
        d["plots"] = [{"title": "p", "signals": [o.split(".")[0]]} for o in outs[:2]]
    else:
        d["log"] = None
    return _dump(d)


def m_solver_options(rng, text):
    d = _plain(text)
    s = {}
    for _ in range(rng.randint(1, 4)):
        k = rng.choice(["method", "rtol", "atol", "max_substeps", "auto_stiff", "stiff_substeps", "jacobian_age"])
        s[k] = {
            "method": rng.choice(["auto", "bs23", "dopri5", "ros23", "rk4", "", "AUTO"]),
            "rtol": rng.choice([1e-12, 1e-20, 0.5, 0.99, 1.0, 0, -1e-5, 1e-300, 5e-324]),
            "atol": rng.choice([1e-300, 1e-20, 1.0, 1e10, 0, -1, 5e-324, 1e308]),
            "max_substeps": rng.choice([1, 2, 10, 10 ** 9, 2 ** 63, 10 ** 30, 0, -1, 1.5]),
            "auto_stiff": rng.choice([True, False, 1, "yes"]),
            "stiff_substeps": rng.choice([1, 0, 10 ** 30, 2 ** 63 - 1, 2 ** 64, 3]),
            "jacobian_age": rng.choice([0, 1, 10 ** 30, 2 ** 63, -1, 1000]),
        }[k]
    d["solver"] = s
    return _dump(d)


def m_table_params(rng, text):
    d = _plain(text)
    loads = [n for n, b in d["blocks"].items() if b.get("type") == "load"]
    if not loads:
        return _dump(d)
    b = d["blocks"][loads[0]]
    b.setdefault("params", {})
    b["params"]["pulses"] = rng.choice([
        [], [[1.0, 0.1, 1.0]], [[1.0, 0.1, 1.0, 0.0, 5]], [["a", 0.1, 1.0, 0.0]], [[float("nan"), 0.1, 1.0, 0.0]],
        [[1e21, 0.1, 1.0, 0.0]], [[10 ** 21, 1, 1, 0]], [[0.01, 1e300, 1e300, 1e300]], [[-1.0, 0.1, 1.0, 0.0]],
        [[0.01, -0.1, 1.0, 0.0]], 5, "pulses", {"a": 1}, [[[1]]], [[True, 0.1, 1.0, 0.0]], [[1.0, 0.1, 1.0, 0.0]] * 2000,
        [[0.01, 0.01, 1e6, 1e3]], [[None, 0, 0, 0]], [[2 ** 70, 0, 0, 0]],
    ])
    return _dump(d)


def m_seeds(rng, text):
    d = _plain(text)
    val = rng.choice([-1, 1.5, 1e300, 10 ** 30, 2 ** 53, 2 ** 53 + 1, 2 ** 64, "x", True, None, [1], 0, 9007199254740991, 1e16])
    if rng.random() < 0.5:
        d["seed"] = val
    else:
        sensors = [n for n, b in d["blocks"].items() if b.get("type") == "sensor"]
        b = d["blocks"][sensors[0]]
        b["params"] = dict(b.get("params") or {}, seed=val)
    return _dump(d)


def m_extreme_valid(rng, text):
    """Values at (or just inside) the parameters' stated ranges."""
    from slipsim.blocks.core import registry

    reg = registry()
    d = _plain(text)
    for _ in range(rng.randint(1, 3)):
        n = _rand_block(rng, d)
        bt = reg[d["blocks"][n]["type"]]
        ps = [p for p in bt.params if p.kind in ("float", "int")]
        if not ps:
            continue
        p = rng.choice(ps)
        lo = p.low if p.low > -1e300 else -1e12
        hi = p.high if p.high < 1e300 else 1e12
        cands = [lo if not p.low_open else (lo + max(abs(lo), 1.0) * 1e-12 if lo != 0 else 1e-300),
                 hi if not p.high_open else hi - max(abs(hi), 1.0) * 1e-12, 1e-9 * (1 + abs(lo)), min(hi, 1e9)]
        v = rng.choice(cands)
        if p.kind == "int":
            v = int(min(max(round(v), p.low), min(p.high, 2 ** 31)))
        params = d["blocks"][n].get("params")
        if not isinstance(params, dict):
            params = {}
        params[p.name] = v
        d["blocks"][n]["params"] = params
    return _dump(d)


def m_param_values(rng, text):
    """Random magnitudes and signs for a random parameter (often out of range)."""
    d = _plain(text)
    n = _rand_block(rng, d)
    params = d["blocks"][n].get("params")
    if not isinstance(params, dict) or not params:
        params = {}
        from slipsim.blocks.core import registry

        bt = registry()[d["blocks"][n]["type"]]
        if not bt.params:
            return _dump(d)
        key = rng.choice(bt.params).name
    else:
        key = rng.choice(list(params))
    params[key] = rng.choice([-1.0, 1.0, 0.0]) * 10.0 ** rng.uniform(-320, 308)
    d["blocks"][n]["params"] = params
    return _dump(d)


def m_text_noise(rng, text):
    """Generic damage: delete, duplicate or swap lines, flip characters."""
    ls = _lines(text)
    for _ in range(rng.randint(1, 4)):
        k = rng.randrange(4)
        i = rng.randrange(len(ls))
        if k == 0:
            ls.pop(i)
        elif k == 1:
            ls.insert(i, ls[rng.randrange(len(ls))])
        elif k == 2:
            j = rng.randrange(len(ls))
            ls[i], ls[j] = ls[j], ls[i]
        elif ls[i]:
            p = rng.randrange(len(ls[i]))
            ls[i] = ls[i][:p] + chr(rng.choice([0x20, 0x3A, 0x2D, 0x23, 0x7B, 0x5B, 0x22, 0x27, 0x2C, 0x2A, 0x26, 0x21, 0x7C, 0x25, 0x40])) + ls[i][p + 1:]
    return "\n".join(ls)


def m_anchors_misc(rng, text):
    """Anchors and aliases in odd places: recursive, redefined, on keys, unused."""
    return rng.choice([
        text.replace("\nblocks:\n", "\nrec: &r [*r]\nblocks:\n", 1),
        text.replace("\nblocks:\n", "\nshared2: &s {a: 1}\nshared3: &s {b: 2}\nblocks:\n", 1),
        text.replace("\nblocks:\n", "\nblocks:\n  &k lift2: {type: constant}\n", 1),
        text + "\nlog: &l [a.b]\nplots: *l\n",
        text.replace("*contact", "*contact *contact", 1),
        text.replace("&contact", "&" + "a" * 5000, 1).replace("*contact", "*" + "a" * 5000),
    ])


CLASSES = {
    "yaml_syntax": m_yaml_syntax,
    "explicit_tags": m_explicit_tags,
    "alias_bombs": m_alias_bombs,
    "merge_keys": m_merge_keys,
    "duplicate_keys": m_duplicate_keys,
    "wrong_types": m_wrong_types,
    "bad_numbers": m_bad_numbers,
    "rates": m_rates,
    "durations": m_durations,
    "unknown_names": m_unknown_names,
    "duplicate_blocks": m_duplicate_blocks,
    "bad_connections": m_bad_connections,
    "missing_connections": m_missing_connections,
    "algebraic_loops": m_algebraic_loops,
    "self_connections": m_self_connections,
    "unicode_names": m_unicode_names,
    "document_shape": m_document_shape,
    "deep_nesting": m_deep_nesting,
    "large_files": m_large_files,
    "structure_edits": m_structure_edits,
    "log_plot": m_log_plot,
    "solver_options": m_solver_options,
    "table_params": m_table_params,
    "seeds": m_seeds,
    "extreme_valid": m_extreme_valid,
    "param_values": m_param_values,
    "text_noise": m_text_noise,
    "anchors_misc": m_anchors_misc,
}


def mutant(seed: int, index: int) -> tuple[str, str, bytes]:
    """The mutant number ``index`` of the run ``seed``: (class, source name, file bytes)."""
    rng = random.Random(f"{seed}:{index}")
    cls = list(CLASSES)[index % len(CLASSES)]
    src = rng.choice(SHIPPED)
    out = CLASSES[cls](rng, texts()[src])
    data = out if isinstance(out, bytes) else out.encode("utf-8", "surrogatepass")
    return cls, src, data


# ---------------------------------------------------------------------------
# classification
# ---------------------------------------------------------------------------

def message_ok(msg: str, file: str) -> str:
    """'' if ``msg`` is one line <= MAX_MESSAGE chars starting ``FILE:LINE:``, else why not."""
    if "\n" in msg or "\r" in msg:
        return "multi-line"
    if len(msg) > MAX_MESSAGE:
        return f"{len(msg)} chars"
    if not re.match(re.escape(file) + r":\d+: ", msg):
        return "no FILE:LINE"
    return ""


def classify(path: str, simulate: bool = True, horizon: float = SIM_HORIZON, on_loaded=None) -> tuple[str, str]:
    """(outcome, detail) for the diagram file at ``path`` (see the module docstring).

    ``on_loaded()`` is called between validation and simulation (the harness
    gives the run, which may compile a new set of kernels, its own time limit).
    """
    from slipsim import diagrams

    try:
        d = diagrams.load(Path(path))
    except diagrams.DiagramError as exc:
        why = message_ok(str(exc), path)
        return ("bad_message", f"{why}: {str(exc)[:300]!r}") if why else ("rejected", str(exc)[len(path):][:200])
    except Exception as exc:  # noqa: BLE001 - the fuzz records every other kind
        return "crash", _where(exc)
    if not simulate:
        return "accepted_ran", ""
    if on_loaded:
        on_loaded()
    try:
        h = min(d.duration, max(horizon, d.base_step))
        r = diagrams.simulate(d, duration=h)
        if r.t.size == 0:
            return "crash", "empty result"
    except diagrams.SimulationError as exc:
        msg = str(exc)
        if "\n" in msg or len(msg) > MAX_MESSAGE:
            return "bad_message", f"run: {msg[:300]!r}"
        return "accepted_stopped", msg[:200]
    except Exception as exc:  # noqa: BLE001
        return "crash", "run: " + _where(exc)
    return "accepted_ran", ""


def _where(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    frame = tb[-1] if tb else None
    loc = f"{Path(frame.filename).name}:{frame.lineno}" if frame else "?"
    return f"{type(exc).__name__} at {loc}: {' '.join(str(exc).split())[:150]}"


# ---------------------------------------------------------------------------
# the harness: one worker process per core, each mutant bounded in time and memory
# ---------------------------------------------------------------------------

class _Hang(BaseException):
    """Raised by the worker's alarm: a mutant took longer than the time limit."""


def _alarm(signum, frame):
    raise _Hang()


def _worker(conn, tmpdir, mem_bytes, simulate, timeout, sim_timeout):
    import resource
    import signal
    import warnings

    warnings.simplefilter("ignore")
    if mem_bytes:
        resource.setrlimit(resource.RLIMIT_AS, (mem_bytes, mem_bytes))
    from slipsim import diagrams

    # compile (or load from the numba cache) before any timed mutant
    diagrams.simulate(diagrams.load("slip_avoidance"), duration=0.01)
    diagrams.simulate(diagrams.load("slip_avoidance"), duration=0.01, continuous=True)
    conn.send("ready")
    signal.signal(signal.SIGALRM, _alarm)

    while True:
        job = conn.recv()
        if job is None:
            return
        seed, index = job
        cls, src, data = mutant(seed, index)
        path = os.path.join(tmpdir, f"mutant_{index}.yaml")
        with open(path, "wb") as fh:
            fh.write(data)
        t0 = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, timeout)  # interrupts Python code; the parent kills a stuck C call
        stage = ["load + validate", timeout]

        def loaded():  # the run (and a first compile of its kernel set) gets its own limit
            stage[:] = ["simulation", sim_timeout]
            signal.setitimer(signal.ITIMER_REAL, sim_timeout)

        try:
            outcome, detail = classify(path, simulate=simulate, on_loaded=loaded)
        except MemoryError:
            outcome, detail = "crash", "MemoryError"
        except _Hang:
            outcome, detail = "hang", f"{stage[0]}: no answer in {stage[1]:g} s"
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        os.unlink(path)
        conn.send((index, cls, src, outcome, detail, time.perf_counter() - t0))
        if outcome == "hang":
            return  # an interrupted compile leaves numba unusable: the harness starts a fresh worker


def run_fuzz(n: int, seed: int = 0, jobs: int = 2, timeout: float = 10.0, mem_gib: float = 3.0, sim_timeout: float = 300.0,
             simulate: bool = True, start: int = 0, progress=None, log=None) -> list[tuple]:
    """Classify mutants ``start .. start+n-1`` in ``jobs`` worker processes; rows per mutant."""
    import tempfile

    ctx = mp.get_context("fork")
    tmpdir = tempfile.mkdtemp(prefix="slipsim-fuzz-")
    todo = list(range(start, start + n))
    rows: list[tuple] = []
    workers = []

    def spawn():
        a, b = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(b, tmpdir, int(mem_gib * 2 ** 30), simulate, timeout, sim_timeout), daemon=True)
        p.start()
        if not a.poll(600) or a.recv() != "ready":
            raise RuntimeError("fuzz worker did not start")
        return {"p": p, "c": a, "job": None, "t": 0.0}

    workers = [spawn() for _ in range(jobs)]
    while todo or any(w["job"] is not None for w in workers):
        for k, w in enumerate(workers):
            if w["job"] is None and todo:
                w["job"] = todo.pop(0)
                w["t"] = time.perf_counter()
                w["c"].send((seed, w["job"]))
            elif w["job"] is not None:
                if w["c"].poll(0.01):
                    try:
                        rows.append(w["c"].recv())
                        if log:
                            log.write(json.dumps(rows[-1]) + "\n")
                            log.flush()
                    except EOFError:  # the worker died (e.g. the memory limit in C code)
                        cls, src, _ = mutant(seed, w["job"])
                        rows.append((w["job"], cls, src, "crash", "worker died", 0.0))
                        workers[k] = spawn()
                        continue
                    w["job"] = None
                    if rows[-1][3] == "hang":
                        w["p"].join(5)
                        workers[k] = spawn()
                    if progress and len(rows) % 250 == 0:
                        progress(len(rows))
                elif time.perf_counter() - w["t"] > timeout + sim_timeout + 30 or not w["p"].is_alive():
                    cls, src, _ = mutant(seed, w["job"])
                    what = "hang" if w["p"].is_alive() else "crash"
                    rows.append((w["job"], cls, src, what, f"no answer in {timeout:g} s" if what == "hang" else "worker died", timeout))
                    w["p"].kill()
                    w["p"].join()
                    workers[k] = spawn()
    for w in workers:
        w["c"].send(None)
        w["p"].join(5)
    return sorted(rows)


OUTCOMES = ("rejected", "accepted_ran", "accepted_stopped", "bad_message", "crash", "hang")


def table(rows) -> str:
    """The class x outcome table as Markdown."""
    count = collections.Counter((r[1], r[3]) for r in rows)
    lines = ["| class | " + " | ".join(OUTCOMES) + " |", "|---" * (len(OUTCOMES) + 1) + "|"]
    for cls in CLASSES:
        lines.append(f"| {cls} | " + " | ".join(str(count.get((cls, o), 0)) for o in OUTCOMES) + " |")
    tot = collections.Counter(r[3] for r in rows)
    lines.append("| **all** | " + " | ".join(f"**{tot.get(o, 0)}**" for o in OUTCOMES) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=10.0, help="s per load + validate")
    ap.add_argument("--sim-timeout", type=float, default=300.0, help="s per short simulation (may compile)")
    ap.add_argument("--no-sim", action="store_true")
    ap.add_argument("--json", default=None, help="write every row here")
    ap.add_argument("--rows", default=None, help="append each row (JSON lines) as it comes")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    log = open(a.rows, "a") if a.rows else None
    rows = run_fuzz(a.n, a.seed, a.jobs, a.timeout, sim_timeout=a.sim_timeout, simulate=not a.no_sim, log=log,
                    progress=lambda k: print(f"  {k} mutants, {time.perf_counter() - t0:.0f} s", file=sys.stderr))
    print(table(rows))
    bad = [r for r in rows if r[3] in ("crash", "hang", "bad_message")]
    causes = collections.Counter(r[4].split(":")[0] + ":" + (r[4].split(":")[1] if ":" in r[4] else "") for r in bad)
    print(f"\n{len(rows)} mutants in {time.perf_counter() - t0:.0f} s; {len(bad)} crash/hang/bad message; distinct causes:")
    for c, k in causes.most_common(60):
        print(f"  {k:5d}  {c}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=0))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
