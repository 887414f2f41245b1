"""Property: mutating a valid diagram never raises anything but DiagramError.

Structure-level mutations (delete or rename a key, replace a value by a value of
another type, swap or garble connection signals) and text-level ones (delete,
duplicate or garble a line) of valid diagrams, the sources-only one of
test_diagram_errors and the shipped ones. ``load`` must either return a valid
Diagram or raise DiagramError with a one-line message naming the file.
"""

from __future__ import annotations

import copy

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slipsim import diagrams
from slipsim.diagrams import DiagramError

from test_diagram_errors import GOOD


def _bases() -> list[str]:
    texts = [GOOD]
    for name in ("slip_avoidance", "pivoting"):
        try:
            texts.append(diagrams.shipped(name).read_text())
        except OSError:
            pass
    return texts


BASES = _bases()

values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from(["src.y -> sum.u1", "a.b", "x -> y", "lag1.y", "1e-3", "-0", "  "]),
)


def _paths(obj, prefix=()):
    """Every (path, container) of the nested structure."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.append(prefix + (i,))
            out.extend(_paths(v, prefix + (i,)))
    return out


def _get_parent(obj, path):
    for k in path[:-1]:
        obj = obj[k]
    return obj


def _assert_ok(text: str) -> None:
    try:
        d = diagrams.load(text, name="mut.yaml")
    except DiagramError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith("mut.yaml"), msg
        return
    assert isinstance(d, diagrams.Diagram)


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_structure_mutations(data):
    base = data.draw(st.sampled_from(BASES))
    tree = yaml.safe_load(base)
    tree = copy.deepcopy(tree)
    for _ in range(data.draw(st.integers(1, 3))):
        paths = _paths(tree)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths))
        parent = _get_parent(tree, path)
        key = path[-1]
        op = data.draw(st.sampled_from(["delete", "rename", "value", "swap_signal", "garble"]))
        if op == "delete":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            parent[data.draw(st.text(min_size=1, max_size=8))] = parent.pop(key)
        elif op == "value":
            parent[key] = data.draw(values)
        elif op == "swap_signal" and isinstance(parent[key], str) and "->" in parent[key]:
            left, right = parent[key].split("->", 1)
            parent[key] = f"{right.strip()} -> {left.strip()}"
        elif op == "garble" and isinstance(parent[key], str):
            s = parent[key]
            i = data.draw(st.integers(0, max(len(s) - 1, 0)))
            parent[key] = s[:i] + data.draw(st.sampled_from([".", "->", "", "x", " ", ","])) + s[i + 1:]
    try:
        text = yaml.safe_dump(tree, sort_keys=False)
    except yaml.YAMLError:  # pragma: no cover - unrepresentable mutation
        return
    _assert_ok(text)


@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_text_mutations(data):
    base = data.draw(st.sampled_from(BASES))
    lines = base.splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        op = data.draw(st.sampled_from(["delete", "duplicate", "garble", "indent"]))
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "garble":
            s = lines[i]
            j = data.draw(st.integers(0, max(len(s) - 1, 0)))
            lines[i] = s[:j] + data.draw(st.sampled_from(["{", "]", ":", "&a", "*a", "!!python/object:os.system", "'", "\t", "1e9"])) + s[j:]
        else:
            lines[i] = "  " + lines[i]
        if not lines:
            break
    _assert_ok("\n".join(lines) + "\n")


@pytest.mark.parametrize("text", ["", "\n", "{}", "[]", "3", "duration", "~", "&a [*a]", "a: &a {b: *a}"])
def test_degenerate_documents(text):
    _assert_ok(text)
