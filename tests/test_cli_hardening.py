"""The command line on bad invocations (#14, #19): one line, non-zero, nothing that looks whole.

Every case runs ``slipsim.cli.main`` in-process and checks: exit status non-zero,
stderr exactly one line without a traceback, no new output files (outputs are
staged in a temporary folder and moved into place only when complete).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from slipsim.cli import main
from slipsim.cli._output import staged_dir, staged_file


def _fails(capsys, argv, *, status=2, match=None):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse errors exit through the parser
        rc = exc.code
    cap = capsys.readouterr()
    err = cap.err.strip("\n")
    assert rc == status, (rc, err)
    assert err.count("\n") == 0 and err, repr(err)
    assert "Traceback" not in err and len(err) < 700
    if match:
        assert match in err, err
    return err


def _tree(path: Path) -> dict:
    return {str(p.relative_to(path)): p.stat().st_mtime_ns for p in path.rglob("*")} if path.exists() else {}


@pytest.fixture
def campaign_csv(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0.0,1,1.0,0.1,0.0,0.0\n0.002,1,1.0,0.1,0.0,0.0\n")
    return p


BAD = [
    (["run", "nosuch"], "no such file"),
    (["run", "/dev/zero"], "not a regular file"),
    (["validate", "/dev/null"], "not a regular file"),
    (["run", "slip_avoidance", "--duration", "-1"], "--duration"),
    (["run", "slip_avoidance", "--duration", "nan"], "finite"),
    (["run", "slip_avoidance", "--seed", "1e300"], "--seed"),
    (["run", "slip_avoidance", "--seed", "-3"], "--seed"),
    (["run"], "required"),
    (["nosuchcommand"], "invalid choice"),
    (["run", "slip_avoidance", "--bogus"], "unrecognized"),
    (["analyze", "slip_avoidance", "--t", "-5"], "--t"),
    (["analyze", "nosuch"], "no such file or shipped diagram"),
    (["analyze", "slip_avoidance", "--envelope", "a,b"], "--envelope"),
    (["analyze", "slip_avoidance", "--envelope", "-1,2"], "--envelope"),
    (["analyze", "slip_avoidance", "--mass", "0"], "--mass"),
    (["sweep", "slip_avoidance", "--kp", "1:2:1000000000"], "limit"),
    (["sweep", "slip_avoidance", "--kp", "1:2:1e9"], "numbers"),
    (["sweep", "slip_avoidance", "--kp", "1:inf:3"], "finite"),
    (["sweep", "slip_avoidance", "--kp", "1:40:1000", "--ki", "1:40:1000"], "grid points"),
    (["sweep", "slip_avoidance", "--cd", "--kcd", "0:1:3:log"], "log"),
    (["identify", "nosuch.csv"], "no such file"),
    (["identify", "/dev/zero"], "not a regular file"),
    (["identify", "x.csv", "--maxiter", "0"], "--maxiter"),
    (["identify", "x.csv", "--maxiter", "-1"], "--maxiter"),
    (["identify", "x.csv", "--bound-factor", "0.5"], "--bound-factor"),
    (["campaign", "-o", "c.csv", "--manoeuvres", "0"], "--manoeuvres"),
    (["campaign", "-o", "c.csv", "--f-n-range", "5", "1"], "LO must be"),
    (["grasp", "--object", "nosuch"], "unknown object"),
    (["grasp", "--object", "aluminum_can"], "--f-t"),
    (["grasp", "--s-ref", "1.5"], "--s-ref"),
    (["bench", "--diagram", "nosuch"], "no such file or shipped diagram"),
]


@pytest.mark.parametrize("argv,match", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_invocation_one_line(capsys, tmp_path, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    before = _tree(tmp_path)
    _fails(capsys, argv, match=match)
    assert _tree(tmp_path) == before  # nothing written


def test_manoeuvre_id_beyond_int64(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "big.csv"
    p.write_text("t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0.0,1e300,1.0,0.1,0.0,0.0\n")
    _fails(capsys, ["identify", str(p), "-o", "ident"], match="below 2^53")
    assert not (tmp_path / "ident").exists()


@pytest.mark.parametrize("cmd", [["run", "slip_avoidance", "--duration", "0.01"], ["identify", "c.csv"],
                                 ["analyze", "slip_avoidance"], ["sweep", "slip_avoidance"]])
def test_output_path_that_is_a_file(capsys, tmp_path, monkeypatch, campaign_csv, cmd):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "taken").write_text("mine")
    _fails(capsys, [*cmd, "-o", "taken"], match="not a directory")
    _fails(capsys, [*cmd, "-o", "taken/sub"], match="not a directory")
    assert (tmp_path / "taken").read_text() == "mine"


def test_campaign_output_is_a_directory(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d").mkdir()
    _fails(capsys, ["campaign", "-o", "d", "--manoeuvres", "1"], match="is a directory")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_output_not_writable(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    _fails(capsys, ["run", "slip_avoidance", "--duration", "0.01", "-o", "ro/out"], match="permission denied")


def test_run_log_too_large_refused(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _fails(capsys, ["run", "slip_avoidance", "--duration", "1e6", "-o", "big"], status=3, match="GiB")
    assert "log_step" in err
    assert not (tmp_path / "big").exists()


def test_failing_figure_leaves_the_earlier_run_whole(capsys, tmp_path, monkeypatch):
    """A mathtext error in a panel title: nothing of the failed run, the old run intact."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", "slip_avoidance", "--duration", "0.02", "-o", "out", "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()}
    assert set(before) == {"signals.csv", "signals.npz", "meta.json", "summary.json", "figure.png"}
    text = (Path(__file__).parents[1] / "diagrams" / "slip_avoidance.yaml").read_text()
    bad = tmp_path / "bad_title.yaml"
    bad.write_text(text.replace("{title: Robot lift,", "{title: '$\\frac{$', ", 1))
    capsys.readouterr()
    rc = main(["run", str(bad), "--duration", "0.02", "-o", "out", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "Traceback" not in err
    after = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()}
    assert after == before
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    # a later run without a figure removes the old one: the folder never mixes two runs
    assert main(["run", "slip_avoidance", "--duration", "0.03", "-o", "out", "--quiet", "--no-figure"]) == 0
    assert not (tmp_path / "out" / "figure.png").exists()
    meta = json.loads((tmp_path / "out" / "meta.json").read_text())
    assert meta["duration"] == pytest.approx(0.03)


def test_staged_dir_all_or_nothing(tmp_path):
    out = tmp_path / "res"
    with pytest.raises(RuntimeError):
        with staged_dir(out) as tmp:
            (tmp / "a.txt").write_text("half")
            raise RuntimeError("figure failed")
    assert not out.exists() and list(tmp_path.iterdir()) == []
    with staged_dir(out) as tmp:
        (tmp / "a.txt").write_text("1")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.txt").write_text("1")
    mask = os.umask(0)
    os.umask(mask)
    assert (out / "a.txt").read_text() == "1" and out.stat().st_mode & 0o777 == 0o777 & ~mask
    (out / "keep.txt").write_text("user")
    (out / "old.png").write_text("old")
    with staged_dir(out, stale=("old.png",)) as tmp:
        (tmp / "a.txt").write_text("2")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "c.txt").write_text("2")
    assert (out / "a.txt").read_text() == "2" and (out / "keep.txt").read_text() == "user"
    assert not (out / "old.png").exists()
    assert sorted(p.name for p in (out / "sub").iterdir()) == ["c.txt"]


def test_staged_file(tmp_path):
    out = tmp_path / "d.csv"
    out.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with staged_file(out) as tmp:
            tmp.write_text("partial")
            raise KeyboardInterrupt
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["d.csv"]
    with staged_file(out) as tmp:
        tmp.write_text("new")
    assert out.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["d.csv"]


def test_out_means_the_same_in_every_command():
    """-o is --out everywhere (reproduce keeps --output as an alias)."""
    import argparse

    from slipsim.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        opts = {s: a for a in p._actions for s in a.option_strings}
        if "-o" in opts:
            assert "--out" in opts[opts["-o"].option_strings[0]].option_strings, name
            assert opts["-o"] is opts["--out"], name


@pytest.mark.parametrize("content", [b"", b"t [s],manoeuvre\n", b"\xff\xfe\x00garbage\n",
                                     b"t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0,1,x,0,0,0\n",
                                     b"t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0,1,nan,0,0,0\n"],
                         ids=["empty", "header-only", "binary", "text-cell", "nan"])
def test_bad_csv_one_line(capsys, tmp_path, monkeypatch, content):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.csv").write_bytes(content)
    err = _fails(capsys, ["identify", "bad.csv", "-o", "ident"])
    assert "bad.csv" in err
    assert not (tmp_path / "ident").exists()
