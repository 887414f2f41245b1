"""slipsim's one JSON helper (slipsim/jsonio.py): strict, numpy-aware, atomic.

Generated nested values (seeded) of every kind a writer meets: numpy scalars of
each width, arrays of any shape, NaN and ±inf at any depth, tuples, non-string
keys; checked against the standard library's strict parser, and the three
writers that use it (Result.save, write_summary, report.write_json).
"""

from __future__ import annotations

import json
import math
import os
import random
import threading
from pathlib import Path

import numpy as np
import pytest

from slipsim import jsonio

_SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, 5e-324]


def _value(rng: random.Random, depth: int = 0):
    kinds = ["float", "np_float", "int", "np_int", "bool", "str", "none", "special"]
    if depth < 4:
        kinds += ["dict", "list", "tuple", "array"]
    k = rng.choice(kinds)
    if k == "float":
        return rng.uniform(-1e6, 1e6)
    if k == "np_float":
        with np.errstate(over="ignore"):  # 1e308 in float16 is inf
            return rng.choice([np.float64, np.float32, np.float16])(rng.choice(_SPECIAL + [rng.uniform(-9, 9)]))
    if k == "int":
        return rng.randint(-(2**62), 2**62)
    if k == "np_int":
        return rng.choice([np.int64, np.int32, np.uint8, np.int8])(rng.randint(0, 100))
    if k == "bool":
        return rng.choice([True, False, np.bool_(True), np.bool_(False)])
    if k == "str":
        return rng.choice(["", "inf", "NaN", "µ ≤ 1", 'a"b'])
    if k == "none":
        return None
    if k == "special":
        return rng.choice(_SPECIAL)
    if k == "array":
        shape = tuple(rng.randint(0, 3) for _ in range(rng.randint(0, 2)))
        a = np.random.default_rng(rng.getrandbits(32)).normal(size=shape)
        if a.size:
            a.flat[rng.randrange(a.size)] = rng.choice(_SPECIAL)
        with np.errstate(over="ignore"):  # 1e308 in float32 is inf: one more infinity to write
            return a.astype(rng.choice([np.float64, np.float32]))
    n = rng.randint(0, 4)
    if k == "dict":
        return {rng.choice(["a", "b", "gm", 3, "c"]): _value(rng, depth + 1)
                for _ in range(n)}
    items = [_value(rng, depth + 1) for _ in range(n)]
    return items if k == "list" else tuple(items)


def _same(orig, back) -> None:
    """``back`` (parsed and restored) equals ``orig`` under the policy."""
    if isinstance(orig, dict):
        assert isinstance(back, dict)
        for k, v in orig.items():
            _same(v, back[str(k)])
        return
    if isinstance(orig, np.ndarray):
        orig = orig.tolist()
    if isinstance(orig, (list, tuple)):
        assert isinstance(back, list) and len(back) == len(orig)
        for o, b in zip(orig, back):
            o = o.item() if isinstance(o, np.ndarray) and o.ndim == 0 else o
            if isinstance(o, (float, np.floating)) and math.isinf(o):
                assert b is None  # in a list: null
            else:
                _same(o, b)
        return
    if isinstance(orig, (float, np.floating)):
        f = float(orig)
        if math.isnan(f):
            assert back is None
        elif math.isinf(f):
            assert back == f  # in a mapping: restored
        else:
            assert back == f and type(back) is float
        return
    if isinstance(orig, (bool, np.bool_)):
        assert back is bool(orig)
        return
    if isinstance(orig, (int, np.integer)):
        assert back == int(orig) and type(back) is int
        return
    assert back == orig


def _strict_load(text: str):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))


@pytest.mark.parametrize("seed", range(40))
def test_generated_values_are_strict_json_and_round_trip(seed):
    rng = random.Random(seed)
    v = {"x": _value(rng)}
    text = jsonio.dumps(v)
    _same(v, jsonio.restore(_strict_load(text)))


@pytest.mark.slow
def test_many_generated_values_round_trip():
    for seed in range(40, 3000):
        v = {"x": _value(random.Random(seed))}
        _same(v, jsonio.restore(_strict_load(jsonio.dumps(v))))


def test_infinite_keys_listed_per_mapping():
    enc = _strict_load(jsonio.dumps({"gm": np.float32("inf"), "pm": 4.0, "rows": [{"d": -math.inf}],
                                     "grid": np.array([1.0, math.inf])}))
    assert enc == {"gm": None, "pm": 4.0, "rows": [{"d": None, "infinite": {"d": "-inf"}}], "grid": [1.0, None],
                   "infinite": {"gm": "+inf"}}


def test_unknown_objects_need_a_fallback():
    with pytest.raises(TypeError, match=r"cannot write a \w*Path as JSON"):
        jsonio.dumps({"p": Path("/x")})
    assert _strict_load(jsonio.dumps({"p": Path("/x"), "t": np.dtype("f8")}, fallback=str)) == {
        "p": "/x", "t": "float64"}


def test_write_is_atomic_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "a.json"
    jsonio.write(target, {"v": 1})
    with pytest.raises(TypeError):
        jsonio.write(target, {"v": object()})  # fails before anything is written
    assert jsonio.read(target) == {"v": 1} and os.listdir(tmp_path) == ["a.json"]
    old = os.umask(0o027)
    try:
        jsonio.write(target, {"v": 2})
    finally:
        os.umask(old)
    assert (target.stat().st_mode & 0o777) == 0o640  # the umask applies, as for open()
    (tmp_path / "link.json").symlink_to(tmp_path / "victim")
    jsonio.write(tmp_path / "link.json", [1])  # replaces the link, never writes through it
    assert not (tmp_path / "victim").exists() and not (tmp_path / "link.json").is_symlink()


def test_concurrent_writers_never_leave_half_a_file(tmp_path):
    target = tmp_path / "c.json"
    big = {f"k{i}": list(range(200)) for i in range(50)}
    seen: list[object] = []

    def writer(n):
        for _ in range(20):
            jsonio.write(target, {**big, "n": n})

    def reader():
        for _ in range(200):
            if target.exists():
                seen.append(json.loads(target.read_text())["n"])  # must always parse

    threads = [threading.Thread(target=writer, args=(n,)) for n in range(3)] + [threading.Thread(target=reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert set(seen) <= {0, 1, 2} and os.listdir(tmp_path) == ["c.json"]


def test_result_meta_json_is_strict(tmp_path):
    from slipsim.diagrams.result import Result

    meta = {"gain": np.float32(2.5), "limit": math.inf, "missing": math.nan, "path": Path("/d.yaml"),
            "grid": np.array([1, 2], dtype=np.int32)}
    r = Result(np.array([0.0, 0.002]), {"a.y": np.array([1.0, 2.0])}, {"a.y": "N"}, meta)
    out = r.save(tmp_path)
    m = _strict_load(out["meta"].read_text())
    assert m["gain"] == 2.5 and m["limit"] is None and m["infinite"] == {"limit": "+inf"}
    assert m["missing"] is None and m["path"] == "/d.yaml" and m["grid"] == [1, 2] and m["units"] == {"a.y": "N"}


def test_experiment_summary_is_strict(tmp_path):
    from slipsim.analysis.paper.experiments import write_summary

    measures = {"exp3_pivoting": {"decay_time_constant": math.inf, "decay_r2": math.nan,
                                  "f_n_min_after": np.float64(0.5)}}
    out = write_summary(tmp_path, measures)
    s = _strict_load(out["json"].read_text())
    m = s["measures"]["exp3_pivoting"]
    assert m["decay_time_constant"] is None and m["infinite"] == {"decay_time_constant": "+inf"}
    assert m["decay_r2"] is None and m["f_n_min_after"] == 0.5


def test_report_names_are_the_helper():
    from slipsim.analysis.linear import report

    assert report.json_ready is jsonio.plain and report.from_json is jsonio.restore


_SMALL = """\
duration: 0.1
blocks:
  stp: {type: step, params: {t_step: 0.05, final: 2.0}}
  g: {type: lag, params: {tau: 0.05}}
connections:
  - stp.y -> g.u
"""


@pytest.mark.parametrize("cmd", ["run"])
def test_cli_summary_with_nan_is_strict(tmp_path, monkeypatch, cmd):
    """A NaN or an infinity in a command's summary gives strict JSON (null, listed under "infinite")."""
    from slipsim.cli import main
    from slipsim.diagrams import figure

    real = figure.summary

    def poisoned(d, result):
        s = real(d, result)
        s["signals"]["g.y"]["final"] = math.nan
        s["signals"]["g.y"]["max"] = np.float32(np.inf)
        return s

    monkeypatch.setattr(figure, "summary", poisoned)
    p = tmp_path / "small.yaml"
    p.write_text(_SMALL)
    assert main([cmd, str(p), "-o", str(tmp_path / "out"), "--quiet", "--no-figures"]) == 0
    g = _strict_load((tmp_path / "out" / "summary.json").read_text())["signals"]["g.y"]
    assert g["final"] is None and g["max"] is None and g["infinite"] == {"max": "+inf"}


def test_no_json_writer_besides_the_helper():
    """Every JSON file is written by slipsim.jsonio (``json.dump`` elsewhere writes NaN tokens).

    ``slipsim blocks --json`` prints to stdout through ``jsonio.dumps``; the identification
    files are another branch's (listed until they switch)."""
    import re

    root = Path(__file__).resolve().parents[1]
    allowed = {"slipsim/jsonio.py", "slipsim/cli/cmd_identify.py", "analysis/paper/identification.py",
               "analysis/paper/campaign_io.py", "analysis/paper/campaign.py"}
    found = []
    for folder in ("blocks", "diagrams", "analysis", "slipsim"):
        for f in (root / folder).rglob("*.py"):
            rel = f.relative_to(root).as_posix()
            if rel not in allowed and re.search(r"\bjson\.dumps?\(", f.read_text(encoding="utf-8")):
                found.append(rel)
    assert found == []
