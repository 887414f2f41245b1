"""Issue #10 part 5: every numeric command-line option states its unit, and grasp echoes it."""

import argparse
import re

import pytest

from slipsim import cli

# a unit, or a statement that the quantity has none
_UNIT = re.compile(r"\b(N|N\*m|N\*s/rad|N/s|N per unit|rad/s|rad|s|m|kg|Hz|1/\(kg\*m\^2\)|dimensionless)\b"
                   r"|\(N\)|\(s\)|\(m\)|\(kg\)|\(rad/s\)|\(N·m\)|\(N\*m\)")


def _numeric_options():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings and a.type in (float,):
                yield name, a


@pytest.mark.parametrize("cmd, action", list(_numeric_options()),
                         ids=lambda v: v if isinstance(v, str) else v.option_strings[-1])
def test_float_options_state_their_unit(cmd, action):
    assert action.help and _UNIT.search(action.help), f"slipsim {cmd} {action.option_strings[-1]}: {action.help!r}"


def test_grasp_reads_and_echoes_si(capsys):
    """--tau is N*m and is printed back in N*m: 6 N*mm on the can is --tau 0.006 (8.90 N)."""
    assert cli.main(["grasp", "--no-table", "--object", "aluminum_can", "--f-t", "4", "--tau", "0.006"]) == 0
    out = capsys.readouterr().out
    assert "tau = 0.006 N*m" in out and "N·mm" not in out and "N*mm" not in out
    f_n = float(out.splitlines()[-1].split()[1])
    assert f_n == pytest.approx(8.90, abs=0.01)
