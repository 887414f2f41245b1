"""``slipsim reproduce`` end to end: runs the experiments, writes figures and summary."""

from __future__ import annotations

import json

from slipsim.cli import main


def test_reproduce_writes_figures_and_summary(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["reproduce", "-o", str(out), "-q"])
    data = json.loads((out / "summary.json").read_text())
    # exit status 1 exactly when some experiment failed to run (reported, not hidden)
    assert rc == (1 if data["errors"] else 0)
    ran = set(data["measures"])
    assert {"exp1", "exp2", "exp4_full", "exp4_empty"} <= ran
    expected = {"fig11.png": "exp1" in ran, "fig13.png": "exp2" in ran, "fig15.png": "exp3" in ran,
                "fig17.png": {"exp4_full", "exp4_empty"} <= ran}
    for name, made in expected.items():
        assert (out / name).exists() == made, name
        if made:
            head = (out / name).read_bytes()[:8]
            assert head == b"\x89PNG\r\n\x1a\n"
            assert (out / name).stat().st_size > 20_000  # a real multi-panel figure
    md = (out / "summary.md").read_text()
    printed = capsys.readouterr().out
    table = md[md.index("| experiment"):].strip()
    assert table in printed  # the Markdown table is printed at the end
    assert len(data["rows"]) == table.count("\n| ")
    # per experiment the paper's force, the simulated one and their relative difference
    rows = {(r["experiment"], r["quantity"]): r for r in data["rows"]}
    r = rows[("exp2", "f_n")]
    assert r["paper"] == 5.0 and abs(r["rel_diff"] - (r["sim"] / 5.0 - 1.0)) < 1e-12
    assert ("exp4", "ratio") in rows


def test_reproduce_help_lists_outputs(capsys):
    try:
        main(["reproduce", "--help"])
    except SystemExit as exc:
        assert exc.code == 0
    assert "summary" in capsys.readouterr().out
