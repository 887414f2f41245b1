"""`slipsim run`, `slipsim validate` and `slipsim bench --help` through the dispatcher."""

from __future__ import annotations

import json
import math
import textwrap

import numpy as np
import pytest

from slipsim.cli import main

SMALL = textwrap.dedent(
    """\
    description: a lag driven by a step
    duration: 0.5
    seed: 3
    blocks:
      stp: {type: step, params: {t_step: 0.1, final: 2.0}}
      g: {type: lag, params: {tau: 0.05}}
      hold: {type: lag, dt: 0.01, params: {tau: 0.05}}
    connections:
      - stp.y -> g.u, hold.u
    plots:
      - {title: response, signals: [g.y, hold.y]}
      - {title: input, signals: [stp.y]}
    """
)


@pytest.fixture()
def small(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL)
    return p


def test_run_writes_signals_figure_and_summary(small, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(small), "-o", str(out)]) == 0
    for f in ("signals.csv", "signals.npz", "meta.json", "summary.json", "figure.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    summ = json.loads((out / "summary.json").read_text())
    assert summ["key"] == ["g.y", "hold.y", "stp.y"]
    g = summ["signals"]["g.y"]
    assert g["final"] == pytest.approx(2.0 * (1 - math.exp(-0.4 / 0.05)), rel=1e-6)
    assert g["max"] == pytest.approx(g["final"]) and g["t_peak"] == pytest.approx(0.5)
    assert summ["signals"]["stp.y"]["peak_abs"] == 2.0
    data = np.load(out / "signals.npz")
    assert data["t"][-1] == pytest.approx(0.5)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["seed"] == 3 and meta["diagram_text"] == SMALL
    text = capsys.readouterr().out
    assert "simulated 0.5 s" in text and "g.y" in text


def test_run_overrides_duration_seed_and_continuous(small, tmp_path):
    out = tmp_path / "o2"
    assert main(["run", str(small), "-o", str(out), "--duration", "0.2", "--seed", "9", "--continuous", "--quiet", "--no-figure"]) == 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["seed"] == 9 and meta["continuous"] is True and meta["duration"] == 0.2
    data = np.load(out / "signals.npz")
    # continuous idealisation: the 100 Hz lag becomes the continuous one
    assert np.allclose(data["hold.y"], data["g.y"], atol=1e-9)
    assert not (out / "figure.png").exists()


def test_validate_ok_and_bad(small, tmp_path, capsys):
    assert main(["validate", str(small)]) == 0
    assert "valid: 3 blocks" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.replace("tau: 0.05}}\n  hold", "tau: -0.05}}\n  hold"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert f"{bad}:6: blocks.g.params.tau:" in err and "outside its range" in err


def test_run_bad_file_is_one_line_exit_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "missing.yaml" in err and "no such file" in err
    unsafe = tmp_path / "u.yaml"
    unsafe.write_text("duration: !!python/object/apply:os.getcwd []\nblocks: {}\n")
    assert main(["run", str(unsafe)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "unsafe or unknown YAML tag" in err


def test_validate_shipped_diagrams(capsys):
    assert main(["validate", "slip_avoidance", "pivoting"]) == 0
    out = capsys.readouterr().out
    assert out.count("valid:") == 2 and "50 Hz" in out and "500 Hz" in out


@pytest.mark.parametrize("cmd, words", [("run", "multi-rate"), ("validate", "algebraic"), ("bench", "python-control")])
def test_help_explains_each_command(cmd, words, capsys):
    with pytest.raises(SystemExit) as info:
        main([cmd, "--help"])
    assert info.value.code == 0
    assert words in capsys.readouterr().out


def test_run_that_blows_up_exits_3_naming_block_and_signal(tmp_path, capsys):
    p = tmp_path / "nan.yaml"
    p.write_text(textwrap.dedent(
        """\
        duration: 0.1
        blocks:
          big: {type: constant, params: {value: 1.0e308}}
          s: {type: add, params: {k1: 10.0}}
        connections:
          - big.y -> s.u1, s.u2
        """
    ))
    assert main(["run", str(p), "-o", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "block 's' output 'y' is not finite" in err and "t = 0 s" in err
