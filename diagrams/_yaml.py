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
from typing import Any

import yaml

__all__ = ["LineDict", "LineList", "YamlError", "parse"]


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
    """SafeLoader building LineDict/LineList and refusing duplicate keys."""


def _key_text(node: yaml.Node) -> Any:
    return node.value if isinstance(node, yaml.ScalarNode) else repr(node)


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> LineDict:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        k = _key_text(key_node)
        line = key_node.start_mark.line + 1
        if k in seen:
            raise YamlError(line, str(k), f"duplicate key '{k}' (first given on line {seen[k]})")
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
            raise YamlError(key_node.start_mark.line + 1, "", f"a mapping key must be a plain value, got {key!r}")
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


def parse(text: str) -> Any:
    """Parse YAML text safely; raise :class:`YamlError` with a line on any problem.

    Returns ``None`` for an empty document (only comments or whitespace).
    """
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
        raise YamlError(None, "", "YAML nesting too deep") from None
    return data
