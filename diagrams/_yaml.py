"""Safe YAML reading that remembers line numbers and rejects duplicate keys.

The loader is a subclass of ``yaml.SafeLoader``: only the safe YAML tags are
constructed (``!!python/object`` and friends raise ``ConstructorError`` and are
never built). Mappings become :class:`LineDict` (a ``dict`` that also records the
line of each key) and sequences :class:`LineList` (a ``list`` recording the line
of each item), so the validator can point at ``FILE:LINE``. A key repeated in one
mapping is an error (plain ``safe_load`` silently keeps the last one); keys merged
in with ``<<: *anchor`` may be overridden, as YAML intends.
"""

from __future__ import annotations

import re
import reprlib
from typing import Any

import yaml

__all__ = ["LineDict", "LineList", "YamlError", "parse", "clip", "MAX_CHARS", "MAX_EXPANDED", "MAX_DEPTH"]

# Limits (a shipped diagram is ~10 kB, about 2,000 nodes, 4 levels deep); far
# above any real diagram, far below what exhausts memory or time.
MAX_CHARS = 256 * 2**10  # characters of YAML text (the file size limit, 256 KiB): PyYAML reads ~0.1-1 MB/s
MAX_EXPANDED = 2 * MAX_CHARS  # nodes + scalar characters with every alias expanded
MAX_DEPTH = 64  # nesting levels of lists and mappings


class YamlError(Exception):
    """A YAML-level problem at a line (1-based); ``field`` may be empty."""

    def __init__(self, line: int | None, field: str, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.field = field
        self.message = message


class LineDict(dict):
    """``dict`` with ``line`` (of the mapping) and ``key_lines`` (key -> line)."""

    line: int = 0
    key_lines: dict

    def line_of(self, key: Any) -> int:
        return self.key_lines.get(key, self.line) if hasattr(self, "key_lines") else self.line


class LineList(list):
    """``list`` with ``line`` (of the sequence) and ``item_lines`` (index -> line)."""

    line: int = 0
    item_lines: list

    def line_of(self, index: int) -> int:
        lines = getattr(self, "item_lines", [])
        return lines[index] if 0 <= index < len(lines) else self.line


class _Loader(yaml.SafeLoader):
    """SafeLoader building LineDict/LineList and refusing duplicate keys.

    Before anything is constructed the node graph is measured (:func:`_measure`):
    its nesting depth and its size with every alias expanded are capped, so an
    alias bomb ("billion laughs") is refused at its anchor's line instead of
    being expanded by the validator or echoed in a message. A value that a YAML
    tag cannot construct (``!!int abc``, ``!!bool ''``) is an error at its line.
    """

    def construct_document(self, node: yaml.Node) -> Any:
        _measure(node)
        return super().construct_document(node)

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (YamlError, yaml.YAMLError, RecursionError):
            raise
        except Exception as exc:  # the tag constructors' KeyError, ValueError, ...
            what = clip(node.value) if isinstance(node, yaml.ScalarNode) else f"a {node.id}"
            raise YamlError(
                node.start_mark.line + 1, "", f"{what} is not a valid {_short_tag(node.tag)} value"
            ) from None


def _short_tag(tag: str) -> str:
    return "!!" + tag.rsplit(":", 1)[1] if tag.startswith("tag:yaml.org,2002:") else tag


def clip(value: Any, n: int = 80) -> str:
    """``repr(value)`` cut to about ``n`` characters, for error messages.

    Values read from a file can be megabytes long; a message shows their start.
    """
    if isinstance(value, str) and len(value) > n:
        return repr(value[:n]) + f"... ({len(value):,} characters)"
    r = reprlib.Repr()
    r.maxstring, r.maxother, r.maxlong, r.maxlist, r.maxtuple, r.maxdict, r.maxset, r.maxlevel = n, n, 40, 6, 6, 6, 6, 3
    text = r.repr(value)
    return text if len(text) <= n + 20 else text[:n] + "..."


def _measure(root: yaml.Node) -> None:
    """Refuse a node graph nested deeper than MAX_DEPTH, recursive, or whose
    size with aliases expanded (nodes + scalar characters) exceeds MAX_EXPANDED.

    Iterative, memoised per node: linear in the graph, whatever the aliases do.
    """
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 0, False)]
    while stack:
        node, depth, done = stack.pop()
        key = id(node)
        line = node.start_mark.line + 1
        if done:
            on_path.discard(key)
            total = 1 + sum(size[id(c)] for c in _children(node))
            if total > MAX_EXPANDED:
                raise YamlError(
                    line, "",
                    f"aliases of this anchor expand to more than {MAX_EXPANDED:,} nodes and characters "
                    f"(an alias bomb?); a diagram needs far fewer",
                )
            size[key] = total
            continue
        if key in size:
            continue
        if key in on_path:
            raise YamlError(line, "", "an alias refers to a node that contains it (a recursive structure)")
        if depth > MAX_DEPTH:
            raise YamlError(line, "", f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, yaml.ScalarNode):
            size[key] = 1 + len(node.value)
            continue
        on_path.add(key)
        stack.append((node, depth, True))
        stack.extend((c, depth + 1, False) for c in _children(node))


def _check_flow_depth(text: str) -> None:
    """Refuse ``[[[[...`` / ``{a: {a: ...`` nested deeper than MAX_DEPTH before
    PyYAML's scanner sees it (its cost grows with the square of the depth).

    Counts every bracket, quoted or not: conservative (a text with more than
    MAX_DEPTH unclosed brackets inside strings is refused too).
    """
    depth = 0
    for m in _BRACKET.finditer(text):
        depth += 1 if m.group() in "[{" else -1
        if depth > MAX_DEPTH:
            line = text.count("\n", 0, m.start()) + 1
            raise YamlError(line, "", f"nested deeper than {MAX_DEPTH} levels")


_BRACKET = re.compile(r"[\[\]{}]")


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _key_text(node: yaml.Node) -> Any:
    # a complex key (list, mapping) is never a duplicate: it is refused below as unhashable
    return node.value if isinstance(node, yaml.ScalarNode) else (node.id, id(node))


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> LineDict:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        k = _key_text(key_node)
        line = key_node.start_mark.line + 1
        if k in seen:
            raise YamlError(line, clip(k, 60), f"duplicate key {clip(k, 60)} (first given on line {seen[k]})")
        seen[k] = line
    loader.flatten_mapping(node)  # resolves '<<: *anchor' merges; explicit keys win
    result = LineDict()
    result.line = node.start_mark.line + 1
    result.key_lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise YamlError(key_node.start_mark.line + 1, "", f"a mapping key must be a plain value, got {clip(key)}")
        result[key] = loader.construct_object(value_node, deep=True)
        # a key merged from an anchor keeps the anchor's line; explicit keys come last
        result.key_lines[key] = key_node.start_mark.line + 1
    return result


def _construct_sequence(loader: _Loader, node: yaml.SequenceNode) -> LineList:
    result = LineList(loader.construct_object(child, deep=True) for child in node.value)
    result.line = node.start_mark.line + 1
    result.item_lines = [child.start_mark.line + 1 for child in node.value]
    return result


# YAML 1.1 (PyYAML) reads '1e-3' as a string; engineers write it for a number, so
# resolve exponent floats without a dot too (as YAML 1.2 does).
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:seq", _construct_sequence)


def _construct_int(loader: _Loader, node: yaml.ScalarNode) -> int:
    value = yaml.SafeLoader.construct_yaml_int(loader, node)
    try:
        float(value)
    except OverflowError:
        raise YamlError(node.start_mark.line + 1, "", f"integer {clip(node.value, 40)} is too large for a number") from None
    return value


def _construct_text(loader: _Loader, node: yaml.ScalarNode) -> str:
    # a date is text to a diagram (a description); as a timestamp it would be a datetime
    return loader.construct_scalar(node)


def _refuse(loader: _Loader, node: yaml.Node) -> None:
    raise YamlError(
        node.start_mark.line + 1, "",
        f"the YAML tag {_short_tag(node.tag)} has no use in a diagram (numbers, text, true/false, lists and mappings only)",
    )


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_Loader.add_constructor("tag:yaml.org,2002:timestamp", _construct_text)
for _tag in ("binary", "set", "omap", "pairs"):
    _Loader.add_constructor(f"tag:yaml.org,2002:{_tag}", _refuse)


def parse(text: str) -> Any:
    """Parse YAML text safely; raise :class:`YamlError` with a line on any problem.

    Returns ``None`` for an empty document (only comments or whitespace).
    Text longer than :data:`MAX_CHARS`, nesting deeper than :data:`MAX_DEPTH`
    and aliases expanding beyond :data:`MAX_EXPANDED` are refused.
    """
    if len(text) > MAX_CHARS:
        line = text.count("\n", 0, MAX_CHARS) + 1
        raise YamlError(line, "", f"longer than the {MAX_CHARS // 2**10} KiB limit of a diagram (the limit is reached on line {line})")
    _check_flow_depth(text)
    try:
        loader = _Loader(text)
        try:
            data = loader.get_single_data()
        finally:
            loader.dispose()
    except YamlError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or "invalid YAML"
        if isinstance(exc, yaml.constructor.ConstructorError) and "constructor for the tag" in (exc.problem or ""):
            problem = f"unsafe or unknown YAML tag {exc.problem.split('tag', 1)[1].strip()} (only plain YAML is allowed)"
        elif exc.context:
            problem = f"YAML syntax error: {exc.context}, {problem}"
        else:
            problem = f"YAML syntax error: {problem}"
        raise YamlError(line, "", " ".join(problem.split())) from None
    except yaml.YAMLError as exc:
        raise YamlError(None, "", "YAML error: " + " ".join(str(exc).split())) from None
    except RecursionError:
        raise YamlError(None, "", f"nested deeper than the YAML reader can follow (diagrams allow {MAX_DEPTH} levels)") from None
    return data
