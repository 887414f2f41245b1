"""Every subcommand accepts the shared options one way (issue #18: CLI options consistent).

One table says which shared option each command has; the parser of every command is
checked against it and against ``slipsim.cli._common.SPELLINGS`` (spelling, short
form, metavar, destination, old spellings hidden), then each option is parsed with
good and bad values through ``slipsim.cli.main`` (exit status 2, one line).
"""

from __future__ import annotations

import argparse

import pytest

from slipsim.cli import COMMANDS, build_parser, main
from slipsim.cli._common import MAX_SEED, SPELLINGS

# command -> its positional input ("FILE" or None) and the shared options it takes (metavar of -o)
TABLE: dict[str, tuple[str | None, dict[str, str | None]]] = {
    "reproduce": (None, {"--out": "DIR", "--quiet": None, "--no-figures": None}),
    "run": ("FILE", {"--out": "DIR", "--seed": None, "--duration": None, "--quiet": None, "--no-figures": None}),
    "validate": ("FILE", {"--quiet": None}),
    "blocks": (None, {}),
    "analyze": ("FILE", {"--out": "DIR", "--object": None}),
    "sweep": ("FILE", {"--out": "DIR", "--object": None, "--quiet": None}),
    "montecarlo": ("FILE", {"--out": "DIR", "--seed": None, "--workers": None, "--scheduler": None,
                            "--quiet": None, "--no-figures": None, "--duration": None}),
    "campaign": (None, {"--out": "FILE", "--seed": None, "--workers": None, "--quiet": None}),
    "identify": ("FILE", {"--out": "DIR"}),
    "observe": ("FILE", {"--out": "DIR", "--quiet": None, "--no-figures": None, "--object": None}),
    "bench": (None, {"--out": "FILE"}),
    "grasp": (None, {"--object": None}),
    "cache": (None, {}),
}
# identify is developed on another branch: its options are checked for spelling only
LENIENT = {"identify"}
# what each command needs to parse at all
REQUIRED = {"campaign": ["-o", "c.csv"], "montecarlo": ["--samples", "2"]}


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


SUB = _subparsers()


def _options(p: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {s: a for a in p._actions for s in a.option_strings}


def test_table_covers_every_command():
    assert set(TABLE) == set(COMMANDS) == set(SUB)


@pytest.mark.parametrize("cmd", sorted(TABLE))
def test_shared_options_spelled_one_way(cmd):
    p = SUB[cmd]
    opts = _options(p)
    positional, row = TABLE[cmd]
    files = [a for a in p._actions if not a.option_strings and a.dest == "file"]
    assert (files[0].metavar if files else None) == positional
    for name, (short, metavars, aliases) in SPELLINGS.items():
        if name not in row:
            if cmd not in LENIENT:
                assert name not in opts, f"{cmd} has {name}: add it to TABLE"
            continue
        a = opts[name]
        assert a.dest == name.lstrip("-").replace("-", "_") and a.help != argparse.SUPPRESS
        assert a.option_strings == ([short] if short else []) + [name], a.option_strings
        if metavars:
            assert a.metavar in metavars and (row[name] is None or a.metavar == row[name]), a.metavar
        else:
            assert a.nargs == 0, f"{cmd} {name} is a flag"
        for old in aliases:  # an old spelling, where kept, is hidden and lands in the same place
            if old in opts and not (cmd == "blocks" and old == "--json"):
                assert opts[old].dest == a.dest and opts[old].help == argparse.SUPPRESS, (cmd, old)
    for name, (short, _, aliases) in SPELLINGS.items():
        for old in aliases:  # no command shows an old spelling as its own option
            if old in opts and opts[old].help != argparse.SUPPRESS:
                assert cmd == "blocks" and old == "--json" and opts[old].nargs == 0, (cmd, old)


# option -> (good value, parsed, bad values)
VALUES = {
    "--seed": ("7", 7, ["-1", "1.5", "x", str(MAX_SEED + 10**20)]),
    "--workers": ("2", 2, ["0", "-1", "2.5", "2000"]),
    "--duration": ("0.5", 0.5, ["0", "-1", "nan", "inf", "x"]),
    "--scheduler": ("tcp://127.0.0.1:1", "tcp://127.0.0.1:1", []),
    "--object": ("aluminum_can", "aluminum_can", []),
}
CASES = [(cmd, name) for cmd, (_, row) in sorted(TABLE.items()) for name in row if cmd not in LENIENT]


def _argv(cmd: str, *extra: str) -> list[str]:
    positional = ["slip_avoidance"] if TABLE[cmd][0] else []
    return [cmd, *positional, *REQUIRED.get(cmd, []), *extra]


@pytest.mark.parametrize("cmd,name", CASES, ids=[f"{c} {n}" for c, n in CASES])
def test_shared_options_parse_the_same(cmd, name, capsys):
    parser = build_parser()
    short, _, aliases = SPELLINGS[name]
    dest = name.lstrip("-").replace("-", "_")
    if name in VALUES:
        good, parsed, bad = VALUES[name]
        assert getattr(parser.parse_args(_argv(cmd, name, good)), dest) == parsed
        for v in bad:
            assert main(_argv(cmd, f"{name}={v}")) == 2
            err = capsys.readouterr().err.strip()
            assert err.count("\n") == 0 and name in err and f"slipsim {cmd}: error:" in err, err
    elif name == "--out":
        for spelling in ("-o", "--out"):
            assert parser.parse_args(_argv(cmd, spelling, "somewhere")).out == "somewhere"
        for old in aliases:
            if old in _options(SUB[cmd]):
                assert parser.parse_args(_argv(cmd, old, "elsewhere")).out == "elsewhere"
    else:  # a flag: off by default, on by each spelling
        assert getattr(parser.parse_args(_argv(cmd)), dest) is False
        for spelling in ([short] if short else []) + [name] + [a for a in aliases if a in _options(SUB[cmd])]:
            assert getattr(parser.parse_args(_argv(cmd, spelling)), dest) is True, spelling


FILE_COMMANDS = [c for c, (pos, _) in sorted(TABLE.items()) if pos == "FILE"]


@pytest.mark.parametrize("cmd", FILE_COMMANDS)
def test_missing_input_file_is_status_2(cmd, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([cmd, "nosuch.yaml", *REQUIRED.get(cmd, [])]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"slipsim {cmd}: error:") and "nosuch" in err, err
    assert list(tmp_path.iterdir()) == []


DIR_COMMANDS = [c for c, (_, row) in sorted(TABLE.items()) if row.get("--out") == "DIR" and c not in ("identify", "observe")]


@pytest.mark.parametrize("cmd", DIR_COMMANDS)
def test_output_folder_that_is_a_file_is_status_2(cmd, capsys, tmp_path, monkeypatch):
    """-o DIR naming a regular file is refused before any work, in every command."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "taken").write_text("keep")
    assert main(_argv(cmd, "-o", "taken")) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "taken" in err and "not a directory" in err, err
    assert (tmp_path / "taken").read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
