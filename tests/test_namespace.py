"""Everything lives under ``slipsim.``: no top-level ``blocks``/``diagrams``/``analysis``.

Run from a folder outside the checkout, so that the checkout's own top-level folders
cannot satisfy an import by accident (pytest runs from the repository root).
"""

import subprocess
import sys
import textwrap


def test_simulate_imports_nothing_at_top_level(tmp_path):
    code = textwrap.dedent(
        """
        import sys
        from slipsim import diagrams
        r = diagrams.simulate(diagrams.load("slip_avoidance").replace(duration=0.01))
        assert r.t.size > 1
        bad = sorted(m for m in sys.modules if m.split(".")[0] in ("blocks", "diagrams", "analysis"))
        assert not bad, bad
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")


def test_python_dash_m_slipsim(tmp_path):
    out = subprocess.run([sys.executable, "-m", "slipsim", "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "usage: slipsim" in out.stdout
