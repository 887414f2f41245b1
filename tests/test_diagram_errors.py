"""Every kind of bad diagram gives one DiagramError line: FILE:LINE: field: problem."""

from __future__ import annotations

import re
import textwrap

import pytest

from slipsim import diagrams
from slipsim.diagrams import DiagramError

# A valid diagram of source blocks only (independent of the Figure-6 blocks).
GOOD = textwrap.dedent(
    """\
    duration: 1.0
    shared:
      lagp: &lagp {tau: 0.2, k: 2.0}
    blocks:
      src:
        type: sine
        params: {amplitude: 1.0, frequency: 2.0}
      stp: {type: step, dt: 0.02, params: {t_step: 0.5}}
      sum: {type: add, params: {k2: -1}}
      lag1: {type: lag, params: *lagp}
      lagd: {type: lag, dt: 0.002, params: {<<: *lagp, tau: 0.1}}
    connections:
      - src.y -> sum.u1
      - lag1.y -> sum.u2
      - stp.y -> lag1.u, lagd.u
    """
)


def _err(text: str, name: str = "bad.yaml") -> DiagramError:
    with pytest.raises(DiagramError) as info:
        diagrams.load(text, name=name)
    return info.value


def _check(text: str, line: int | None, field_part: str, problem_part: str) -> DiagramError:
    e = _err(text)
    msg = str(e)
    assert "\n" not in msg
    assert msg.startswith("bad.yaml:"), msg
    if line is not None:
        assert e.line == line, msg
        assert msg.startswith(f"bad.yaml:{line}: "), msg
    assert field_part in e.field, msg
    assert re.search(problem_part, e.problem), msg
    return e


def test_good_diagram_loads():
    d = diagrams.load(GOOD)
    assert set(d.blocks) == {"src", "stp", "sum", "lag1", "lagd"}
    assert d.base_step == pytest.approx(1e-3)  # continuous blocks: default 1 ms


def test_yaml_syntax_error():
    _check(GOOD + "connections: [a.y -> b.u\n", None, "", "YAML syntax error")


def test_yaml_syntax_error_has_line():
    text = GOOD.replace("  sum: {type: add, params: {k2: -1}}", "  sum: {type: add, params: {k2: -1}")
    e = _check(text, None, "", "YAML syntax error")
    assert e.line is not None and e.line >= 9


def test_empty_file():
    _check("# only a comment\n", 1, "", "empty diagram")


def test_not_a_mapping():
    _check("- a\n- b\n", 1, "", "must be a mapping")


def test_unknown_top_level_key():
    _check(GOOD + "durration: 3\n", 16, "durration", "unknown top-level key")


def test_missing_duration():
    _check(GOOD.replace("duration: 1.0\n", ""), None, "duration", "missing")


def test_duplicate_block_name():
    text = GOOD.replace("  sum: {type: add, params: {k2: -1}}", "  sum: {type: add, params: {k2: -1}}\n  src: {type: constant}")
    _check(text, 10, "src", "duplicate key 'src' \\(first given on line 5\\)")


def test_duplicate_parameter():
    text = GOOD.replace("params: {amplitude: 1.0, frequency: 2.0}", "params: {amplitude: 1.0, amplitude: 2.0}")
    _check(text, 7, "amplitude", "duplicate key")


def test_unsafe_yaml_tag_is_rejected_not_constructed(tmp_path):
    marker = tmp_path / "pwned"
    text = GOOD + f"description: !!python/object/apply:os.system ['touch {marker}']\n"
    _check(text, 16, "", "unsafe or unknown YAML tag")
    assert not marker.exists()


def test_unknown_block_type():
    _check(GOOD.replace("type: sine", "type: sinus"), 5, "blocks.src.type", "unknown block type 'sinus'")


def test_missing_block_type():
    _check(GOOD.replace("    type: sine\n", ""), None, "blocks.src.type", "missing")


def test_unknown_block_field():
    _check(GOOD.replace("    type: sine\n", "    type: sine\n    parms: {}\n"), 7, "blocks.src.parms", "unknown block field")


def test_unknown_parameter():
    _check(GOOD.replace("frequency: 2.0", "freq: 2.0"), 7, "blocks.src.params.freq", "unknown parameter of sine")


def test_out_of_range_parameter():
    _check(GOOD.replace("frequency: 2.0", "frequency: -2.0"), 7, "blocks.src.params.frequency", "outside its range")


def test_out_of_range_parameter_through_anchor():
    # the bad value sits in the anchor; lag1 uses it
    e = _check(GOOD.replace("tau: 0.2", "tau: 0.0"), None, "blocks.lag1.params.tau", "outside its range")
    assert e.line in (3, 11)


def test_non_numeric_parameter():
    _check(GOOD.replace("frequency: 2.0", "frequency: fast"), 7, "blocks.src.params.frequency", "must be a number")


def test_boolean_is_not_a_number():
    _check(GOOD.replace("frequency: 2.0", "frequency: true"), 7, "blocks.src.params.frequency", "must be a number")


def test_non_numeric_duration():
    _check(GOOD.replace("duration: 1.0", "duration: long"), 1, "duration", "must be a number")


def test_negative_duration():
    _check(GOOD.replace("duration: 1.0", "duration: -1"), 1, "duration", "must be > 0")


def test_negative_dt():
    _check(GOOD.replace("dt: 0.02", "dt: -0.02"), 8, "blocks.stp.dt", "must be >= 0")


def test_dt_not_multiple_of_base_step():
    text = GOOD.replace("duration: 1.0", "duration: 1.0\nbase_step: 0.003")
    _check(text, 9, "blocks.stp.dt", "not a multiple of the base step")


def test_bad_connection_syntax():
    _check(GOOD.replace("- src.y -> sum.u1", "- src.y => sum.u1"), 13, "connections[0]", "expected 'src.signal -> dst.signal'")


def test_connection_not_a_string():
    _check(GOOD.replace("- src.y -> sum.u1", "- {src.y: sum.u1}"), 13, "connections[0]", "expected 'src.signal -> dst.signal'")


def test_unknown_block_in_connection():
    _check(GOOD.replace("- src.y -> sum.u1", "- sirc.y -> sum.u1"), 13, "sirc.y -> sum.u1", "no block named 'sirc'")


def test_bad_signal_name():
    _check(GOOD.replace("- src.y -> sum.u1", "- src.out -> sum.u1"), 13, "src.out -> sum.u1", "has no output 'out'")


def test_input_used_as_source():
    _check(GOOD.replace("- src.y -> sum.u1", "- sum.u2 -> sum.u1"), 13, "sum.u2 -> sum.u1", "is an input")


def test_two_drivers_on_one_input():
    _check(GOOD + "  - src.y -> sum.u2\n", 16, "src.y -> sum.u2", "two drivers")


def test_unconnected_input():
    _check(GOOD.replace("  - lag1.y -> sum.u2\n", ""), 9, "blocks.sum", "input 'u2' of block 'sum' \\(add\\) is not connected")


def test_algebraic_loop_names_blocks():
    text = GOOD.replace(
        "      - src.y -> sum.u1\n".replace("      ", "  "), "  - add2.y -> sum.u1\n"
    ) + "  - sum.y -> add2.u1\n  - src.y -> add2.u2\n"
    text = text.replace("  lag1: {type: lag", "  add2: {type: add}\n  lag1: {type: lag")
    e = _check(text, None, "", "algebraic loop through blocks")
    assert "sum" in e.problem and "add2" in e.problem
    assert e.line is not None


def test_loop_through_state_is_not_algebraic():
    # sum.y -> lag -> sum.u2: the lag has no feedthrough, so no algebraic loop
    text = GOOD.replace("  - stp.y -> lag1.u, lagd.u\n", "  - sum.y -> lag1.u\n  - stp.y -> lagd.u\n")
    d = diagrams.load(text)
    assert d.output_order.index("lag1") < d.output_order.index("sum")


def test_bad_log_signal():
    _check(GOOD + "log: [src.y, lag1.z]\n", 16, "log[1]", "has no output 'z'")


def test_bad_plot_signal():
    _check(GOOD + "plots:\n  - {title: a, signals: [src.q]}\n", 17, "plots[0]", "has no output 'q'")


def test_bad_block_name():
    _check(GOOD.replace("  sum: {type", "  2sum: {type"), 9, "blocks.2sum", "identifier")


def test_params_not_a_mapping():
    _check(GOOD.replace("params: {t_step: 0.5}", "params: [0.5]"), 8, "blocks.stp.params", "must be a mapping")


def test_bad_solver_option():
    _check(GOOD + "solver: {method: euler}\n", 16, "solver.method", "must be one of")


def test_log_step_not_multiple():
    _check(GOOD + "log_step: 0.0015\n", 16, "log_step", "not a multiple of the base step")


def test_base_step_longer_than_duration():
    _check(GOOD.replace("duration: 1.0", "duration: 0.001\nbase_step: 0.002"), 2, "base_step", "longer than the duration")


def test_factory_rejects_dt_of_continuous_only_block():
    pytest.importorskip("blocks.slider")
    text = textwrap.dedent(
        """\
        duration: 1.0
        blocks:
          c: {type: constant, params: {value: 1.0}}
          s:
            type: slider
            dt: 0.002
        connections:
          - c.y -> s.f_ext, s.tau_ext, s.f_n
        """
    )
    _check(text, 6, "blocks.s.dt", "must be 0")


def test_file_errors_name_the_file(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(GOOD.replace("type: sine", "type: sinus"))
    with pytest.raises(DiagramError) as info:
        diagrams.validate(p)
    assert str(info.value).startswith(f"{p}:5: blocks.src.type:")


def test_missing_file_is_oserror(tmp_path):
    with pytest.raises(OSError):
        diagrams.load(tmp_path / "nope.yaml")


def test_binary_file(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(DiagramError, match="not a UTF-8 text file"):
        diagrams.load(p)


def test_distinct_kinds_count():
    """At least 15 distinct kinds of error are covered above (a guard for this file)."""
    kinds = [n for n in globals() if n.startswith("test_") and n not in (
        "test_good_diagram_loads", "test_loop_through_state_is_not_algebraic", "test_distinct_kinds_count",
        "test_missing_file_is_oserror")]
    assert len(kinds) >= 15
