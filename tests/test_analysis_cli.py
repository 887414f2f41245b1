"""slipsim analyze / slipsim sweep write their figures and JSON."""

import json

import pytest

from slipsim.cli import main


def test_analyze_writes_margins_and_figures(tmp_path, capsys):
    rc = main(["analyze", "slip_avoidance", "--f-n", "1", "--l-cog", "0.002", "--t", "12",
               "--open", "f_ref", "--kinks", "regularized", "-o", str(tmp_path)])
    assert rc == 0
    for name in ("bode_f_ref.png", "nyquist_f_ref.png", "sensitivity_f_ref.png", "margins.json"):
        assert (tmp_path / name).stat().st_size > 1000
    m = json.loads((tmp_path / "margins.json").read_text())
    loop = m["loops"]["f_ref"]
    assert loop["opening"] == "ref_filter.y -> gripper.f_ref"
    sampled, d2d, cont = loop["by_rule"]["regularized"]
    assert sampled["kind"] == "sampled" and sampled["dt"] == pytest.approx(0.02)
    assert sampled["stable"] and 0 < sampled["pm"] < cont["pm"]
    assert sampled["gm_exact_high"] == pytest.approx(sampled["gm"], rel=1e-3)
    assert m["operating_point"]["finger"]["outputs"]["f_n"] == pytest.approx(1.0, rel=1e-9)
    assert "PM deg" in capsys.readouterr().out


def test_sweep_writes_map(tmp_path):
    rc = main(["sweep", "slip_avoidance", "--f-n", "1", "--l-cog", "0.002", "--t", "12",
               "--kp", "1:30:4", "--ki", "1:50:3", "--no-progress", "-o", str(tmp_path)])
    assert rc == 0
    assert (tmp_path / "map_kp_ki.png").stat().st_size > 1000
    m = json.loads((tmp_path / "map_kp_ki.json").read_text())
    assert m["points"] == 12 and len(m["stable"]) == 4 and len(m["stable"][0]) == 3
    assert m["stable"][0][0] and not m["stable"][3][0]  # k_p = 1 holds, k_p = 30 does not


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["sweep", "slip_avoidance", "--kp", "1:2", "-o", str(tmp_path)]) == 2
    assert "range" in capsys.readouterr().err
    assert main(["analyze", "slip_avoidance", "--open", "pi.nothing", "--kinks", "regularized",
                 "--f-n", "1", "--l-cog", "0.002", "-o", str(tmp_path)]) == 2
    assert "pi.nothing" in capsys.readouterr().err
