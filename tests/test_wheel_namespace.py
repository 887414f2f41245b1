"""The built wheel installs next to a distribution that owns the import name ``diagrams``.

Builds slipsim's wheel and a tiny local fake ``diagrams`` distribution (no
network), installs both into a fresh virtual environment that sees the
system's dependencies, and checks that both packages import and that
``slipsim validate`` works there. Slow (a wheel build and a venv).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{cmd}: {r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    return r


@pytest.mark.slow
def test_wheel_installs_next_to_a_package_owning_diagrams(tmp_path):
    wheels = tmp_path / "wheels"
    # slipsim's own build needs setuptools >= 77 (SPDX license): with build
    # isolation pip fetches it from the package index or its cache
    # built from a copy: an in-tree build would rewrite this checkout's slipsim/_precompiled and build/
    import shutil

    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv*", "build", "_precompiled*", "__pycache__",
                                                              "*.egg-info", ".hypothesis", ".pytest_cache", "slipsim-out*"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(wheels), str(src)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot build the wheel here (setuptools >= 77 unavailable?): {r.stderr[-300:]}")
    fake = tmp_path / "fake"
    (fake / "diagrams").mkdir(parents=True)
    (fake / "diagrams" / "__init__.py").write_text("OWNER = 'the other diagrams'\n")
    (fake / "pyproject.toml").write_text(
        '[build-system]\nrequires = ["setuptools"]\nbuild-backend = "setuptools.build_meta"\n'
        '[project]\nname = "diagrams"\nversion = "0.0.1"\n[tool.setuptools]\npackages = ["diagrams"]\n'
    )
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(wheels), str(fake)])
    ours = next(wheels.glob("slipsim-*.whl"))
    # nothing generic at top level in the wheel
    import zipfile

    tops = {n.split("/")[0] for n in zipfile.ZipFile(ours).namelist()}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"slipsim"}
    assert any(n.endswith("dist-info/licenses/LICENSE") or n.endswith("/LICENSE") for n in zipfile.ZipFile(ours).namelist())
    venv = tmp_path / "venv"
    # the dependencies come from this test's own environment: its site-packages on
    # the new venv's path (a .pth line adds a folder, but runs none of the .pth files in
    # it, so this environment's editable slipsim stays out)
    import site

    _run([sys.executable, "-m", "venv", str(venv)])
    py = venv / "bin" / "python"
    theirs = _run([str(py), "-c", "import site; print(site.getsitepackages()[0])"]).stdout.strip()
    Path(theirs, "test-dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    _run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", str(next(wheels.glob("diagrams-*.whl")))])
    _run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", str(ours)])
    env = {**os.environ, "SLIPSIM_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": ""}
    code = ("import diagrams, slipsim.diagrams as sd, slipsim; "
            "assert diagrams.OWNER == 'the other diagrams'; "
            "assert sd.__file__.startswith(slipsim.__path__[0].rsplit('slipsim', 1)[0]); "
            "print(sd.load('slip_avoidance'))")
    r = _run([str(py), "-c", code], env=env, cwd=tmp_path)
    assert "Diagram" in r.stdout
    r = _run([str(venv / "bin" / "slipsim"), "validate", "slip_avoidance"], env=env, cwd=tmp_path)
    assert "output order" in r.stdout
    _run([str(py), "-m", "slipsim", "blocks", "--brief"], env=env, cwd=tmp_path)
    # the shipped diagrams' compiled code travels in the wheel (the build backend) and
    # answers a fresh cache: a first run there compiles nothing
    assert sum("slipsim/_precompiled/numba-" in n and n.endswith(".nbi") for n in zipfile.ZipFile(ours).namelist()) > 50
    shipped = {**env, "SLIPSIM_CACHE_DIR": str(tmp_path / "fresh"), "NUMBA_DEBUG_CACHE": "1"}
    shipped.pop("SLIPSIM_PRECOMPILED")
    r = _run([str(py), "-m", "slipsim", "run", "slip_avoidance", "-o", str(tmp_path / "out"), "--no-figure", "--quiet"],
             env=shipped, cwd=tmp_path)
    assert "[cache] data saved" not in r.stdout + r.stderr and "[cache] data loaded" in r.stdout + r.stderr
