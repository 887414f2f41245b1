"""``slipsim grasp`` (analysis/cmd_grasp.py): LS table and quasi-static grasp forces."""

from __future__ import annotations

import pytest

from slipsim import cli
from slipsim.blocks.paper import contact as C


def _rows(out: str) -> dict[str, list[str]]:
    return {line.split()[0] + " " + line.split()[1]: line.split() for line in out.splitlines() if line.strip()}


def test_grasp_command_prints_table_and_paper_forces(capsys):
    assert cli.main(["grasp"]) == 0
    out = capsys.readouterr().out
    # LS table row c~ = 1 matches the module
    f1, t1 = C.ls_functions(1.0)
    row = next(line.split() for line in out.splitlines() if line.split()[:1] == ["1"])
    assert float(row[1]) == pytest.approx(f1, abs=1e-6) and float(row[2]) == pytest.approx(t1, abs=1e-6)
    assert "0.36012/c~" in out  # τ* asymptote b of the paper's shape
    can = C.contact_params("aluminum_can")
    full = C.quasi_static_grasp_force(4.0, 6e-3, can, c_tilde_max=1.5)
    # the command prints the loads the paper's diagrams use (analysis.design_loads):
    # the empty can's "almost zero" torque is a 0.2 mm CoG lever there
    from slipsim.analysis.paper.design_loads import design_exp4

    d_empty = design_exp4(False)
    assert d_empty.f_t == 0.24 and 0.0 < d_empty.tau < 1e-4
    empty = C.quasi_static_grasp_force(d_empty.f_t, d_empty.tau, can, c_tilde_max=1.5)
    lines = [line.split() for line in out.splitlines() if "aluminum_can" in line]
    assert [line[2] for line in lines] == ["full", "empty"]
    assert float(lines[0][6]) == pytest.approx(full, abs=1e-3) and lines[0][7] == "8"
    assert float(lines[1][6]) == pytest.approx(empty, abs=1e-3) and lines[1][7] == "0.32"
    # the exp. 2 row is an implied load: it must reproduce the paper's 5 N and c~ = 0.4
    small = next(line.split() for line in out.splitlines() if "small_resin_block" in line)
    assert float(small[5]) == pytest.approx(5.0, abs=1e-3) and float(small[4]) == pytest.approx(-0.4, abs=1e-3)
    # exp. 3: the load reproduces c~ = 0.3 at the computed force
    bottle = next(line.split() for line in out.splitlines() if "plastic_bottle" in line)
    assert float(bottle[4]) == pytest.approx(-0.3, abs=1e-3)


def test_grasp_command_custom_load_and_errors(capsys):
    assert cli.main(["grasp", "--no-table", "--object", "plastic_bottle", "--f-t", "2", "--tau", "0.003"]) == 0
    out = capsys.readouterr().out
    fn = C.quasi_static_grasp_force(2.0, 0.003, C.contact_params("plastic_bottle"), c_tilde_max=1.5)
    line = next(line.split() for line in out.splitlines() if line.strip().startswith("plastic_bottle"))
    assert float(line[1]) == pytest.approx(fn, rel=1e-3)
    assert "Normalised limit surface" not in out
    assert cli.main(["grasp", "--k", "1"]) == 2
    assert "k = 1.0 must be >= 2" in capsys.readouterr().err
    assert cli.main(["grasp", "--object", "tin_can", "--f-t", "1"]) == 2
    assert "aluminum_can" in capsys.readouterr().err
