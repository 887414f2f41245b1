"""ParamError.problem: the loader shows what is wrong without reading it out of the message (issue #18).

A ParamError's text is ``"<type>: parameter '<name>' <problem>"``; the YAML loader
places it at the parameter's line and shows ``.problem``, set where the error is
built (``Param.check``, ``declare.param_error``, ``check_dt``,
``resolve_params``). Bad values are generated (seeded) for every parameter of
every registered block type; the located message must be today's: the old rule
(the message less that prefix) applied to the direct check's text.
"""

from __future__ import annotations

import math
import random

import pytest
import yaml

from slipsim import diagrams
from slipsim.blocks.core import ParamError, registry
from slipsim.blocks._build import check_dt
from slipsim.blocks.declare import param_error
from slipsim.diagrams import DiagramError
from slipsim.diagrams._yaml import parse as _yaml_parse


def _bad_values(p, rng: random.Random) -> list:
    """Values of the wrong kind or outside the range of parameter ``p``."""
    wrong_kind = ["abc", True, [1, 2], {"a": 1}, None]
    if p.kind in ("float", "int"):
        out = [rng.choice(wrong_kind), math.nan, rng.choice([math.inf, -math.inf])]
        if math.isfinite(p.low):
            out += [p.low - rng.uniform(1e-9, 1e3) * max(1.0, abs(p.low))] + ([p.low] if p.low_open else [])
        if math.isfinite(p.high):
            out += [p.high + rng.uniform(1e-9, 1e3) * max(1.0, abs(p.high))] + ([p.high] if p.high_open else [])
        if p.kind == "int":
            out.append(rng.randint(0, 50) + 0.5)
        return out
    return {
        "choice": [f"no_such_{rng.randint(0, 99)}", rng.randint(0, 9), None],
        "bool": [rng.randint(0, 9), "true", [True]],
        "text": [rng.randint(0, 9), [1], None],
        "path": [rng.uniform(0, 9), ["a"]],
        "names": ["a b, c", [1, 2], f"{rng.randint(0, 9)}x", "ok, not ok"],
        "vector": [["a"], "abc", [1.0, math.nan], [rng.uniform(-1, 1), math.inf], 3.0],
        "matrix": [[[1.0, 2.0], [3.0]], "x", [[1.0, "a"]], [[math.nan]], [1.0, [2.0]]],
        "table": [[[1.0] * (len(p.columns) + 1)], "x", [["a"] * len(p.columns)], [[math.nan] * len(p.columns)], 5],
    }.get(p.kind, [])


def cases(seed: int, per_param: int | None = None) -> list[tuple[str, str, object]]:
    """(block type, parameter, bad value), every parameter of every registered type."""
    rng = random.Random(seed)
    out = []
    for tname, bt in registry().items():
        for p in bt.params:
            values = _bad_values(p, rng)
            if per_param is not None:
                values = rng.sample(values, min(per_param, len(values)))
            out += [(tname, p.name, v) for v in values]
    return out


def _yaml(tname: str, pname: str, value) -> str:
    return yaml.safe_dump({"duration": 1.0, "blocks": {"b": {"type": tname, "params": {pname: value}}}},
                          sort_keys=False)


def _old_trim(message: str, tname: str, pname: str) -> str:
    """What diagrams/validation.py showed before ParamError.problem (its text parsing)."""
    pre = f"{tname}: parameter '{pname}' "
    return message[len(pre):] if message.startswith(pre) else message


def _located(tname: str, pname: str, value) -> DiagramError | None:
    try:
        diagrams.load(_yaml(tname, pname, value), name="bad.yaml")
    except DiagramError as e:
        return e
    return None


def _check_case(tname: str, pname: str, raw) -> bool:
    """One generated case; True if the parameter's own check rejected it."""
    p = registry()[tname].param(pname)
    text = _yaml(tname, pname, raw)
    value = _yaml_parse(text)["blocks"]["b"]["params"][pname]  # as the loader reads it
    try:
        p.check(value, tname)
    except ParamError as direct:
        e = _located(tname, pname, raw)
        line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith(f"      {pname}:"))
        assert e is not None and e.field == f"blocks.b.params.{pname}" and e.line == line
        assert e.problem == direct.problem == _old_trim(str(direct), tname, pname)
        assert str(direct) == f"{tname}: parameter '{pname}' {direct.problem}"
        assert (direct.param, direct.block_type) == (pname, tname)
        return True
    return False


def test_fast_subset_of_generated_bad_parameters():
    cs = cases(seed=18, per_param=1)
    rejected = sum(_check_case(*c) for c in cs)
    assert rejected >= 0.8 * len(cs)  # the generator's values are bad nearly always (object/text may accept some)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_every_generated_bad_parameter(seed):
    cs = cases(seed=seed)
    assert sum(_check_case(*c) for c in cs) >= 0.8 * len(cs)


@pytest.mark.parametrize("tname", ["", "pi_s", "my_block"])
def test_every_constructor_sets_the_problem(tname):
    e = param_error(tname or "x", "k_p", "must be > 0, got -1")
    assert (e.problem, str(e)) == ("must be > 0, got -1", f"{tname or 'x'}: parameter 'k_p' must be > 0, got -1")
    for bad in ("fast", -0.5, math.nan):
        with pytest.raises(ParamError) as info:
            check_dt(bad, tname)
        where = f"{tname}: parameter 'dt'" if tname else "parameter 'dt'"
        assert str(info.value) == f"{where} {info.value.problem}" and info.value.param == "dt"
    e = ParamError("free text", param="x")
    assert e.problem == "free text"  # built without a problem: the whole message


def test_unknown_parameter_error_has_its_problem():
    from slipsim.blocks.core import resolve_params

    bt = registry()["pi_s"]
    with pytest.raises(ParamError) as info:
        resolve_params(bt, {"no_such": 1})
    assert info.value.param == "no_such" and info.value.problem.startswith("unknown parameter")
    assert str(info.value) == f"pi_s: {info.value.problem}"
