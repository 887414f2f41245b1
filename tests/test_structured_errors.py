"""Errors carry their parts as attributes; no caller reads them back out of the text (issue #18).

``RecordingError.where/.problem`` place a bad log sample; ``ParamError.param`` names
the parameter a factory rejects (the YAML loader points at its line from it);
``DiagramError.field/.problem`` for ``simulate(inputs=...)``. Cases are generated
(seeded): random bad samples, both kinds of stamp error, NaN at random places.
"""

from __future__ import annotations

import textwrap

import control
import numpy as np
import pytest

from slipsim import diagrams
from slipsim.blocks.core import ParamError
from slipsim.blocks.library.lti import sample
from slipsim.blocks.library.recordings import Recording, RecordingError, as_recording


def _bad_series(rng: np.random.Generator):
    n = int(rng.integers(3, 40))
    t = np.cumsum(rng.uniform(0.001, 0.01, n))
    y = rng.normal(size=n)
    i = int(rng.integers(1, n))
    kind = rng.choice(["repeat", "back", "nan"])
    if kind == "repeat":
        t[i] = t[i - 1]
    elif kind == "back":
        t[i] = t[i - 1] - 0.5 * (t[i - 1] - (t[i - 2] if i > 1 else 0.0)) - 1e-6
    else:
        y[i] = np.nan
    return t, y, i, kind


@pytest.mark.parametrize("seed", range(12))
def test_recording_error_parts(seed):
    rng = np.random.default_rng(seed)
    t, y, i, kind = _bad_series(rng)
    with pytest.raises(RecordingError) as info:
        as_recording((t, y), name="u", source="feed")
    e = info.value
    assert str(e) == f"{e.where}: {e.problem}"
    assert e.where == f"feed: sample {i}"  # the place alone, the sample index exact
    assert "feed" not in e.problem and ("not increasing" in e.problem if kind != "nan" else "nan" in e.problem)


def test_recording_error_without_a_place_is_its_problem():
    e = RecordingError("no data")
    assert (str(e), e.where, e.problem) == ("no data", "", "no data")


@pytest.mark.parametrize("seed", range(6))
def test_simulate_inputs_error_fields(seed):
    rng = np.random.default_rng(100 + seed)
    t, y, i, _ = _bad_series(rng)
    d = diagrams.load("slip_avoidance")
    with pytest.raises(diagrams.DiagramError) as info:
        diagrams.simulate(d, inputs={"gripper.f_ref": (t, y)})
    e = info.value
    assert e.field == f"inputs['gripper.f_ref']: sample {i}" and "sample" not in e.problem
    with pytest.raises(diagrams.DiagramError) as info:
        diagrams.simulate(d, inputs={"gripper.f_ref": "not a series"})
    assert info.value.field == "inputs['gripper.f_ref']" and "expected (t, values)" in info.value.problem


def test_sample_names_the_block_parameter():
    mimo = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    for block_type in ("lti", "cd_filter"):
        with pytest.raises(ParamError) as info:
            sample(mimo, 0.01, "matched", block_type)
        assert info.value.param == "method" and info.value.block_type == block_type
        with pytest.raises(ParamError) as info:
            sample(mimo, 0.01, "nosuch", block_type)
        assert info.value.param == "method" and str(info.value).startswith(f"{block_type}: parameter 'method'")


@pytest.mark.parametrize("cells", [4, 8, 20])
def test_factory_param_error_points_at_its_yaml_line(tmp_path, cells):
    p = tmp_path / "d.yaml"
    p.write_text(textwrap.dedent(f"""\
        duration: 0.1
        blocks:
          src: {{type: constant, params: {{value: 1.0}}}}
          plant:
            type: distributed_slider
            params:
              mu: 0.8
              cells: {cells}
        connections:
          - src.y -> plant.f_n
        """))
    with pytest.raises(diagrams.DiagramError) as info:
        diagrams.load(p)
    e = info.value
    assert e.line == 8 and e.field == "blocks.plant.params.cells" and "must be odd" in e.problem
    assert "could not be built" not in e.problem  # the block's own check: no "foreign error" preface
