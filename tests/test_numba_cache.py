"""The numba cache directory follows the compiled sources (blocks/_numba_cache.py)."""

import os

from slipsim.blocks import _numba_cache


def _tree(tmp_path, kernel: str, figure: str):
    for pkg in ("blocks", "diagrams", "analysis"):
        (tmp_path / pkg).mkdir(exist_ok=True)
    (tmp_path / "blocks" / "k.py").write_text(f"from numba import njit\n{kernel}\n")
    (tmp_path / "analysis" / "fig.py").write_text(figure)
    return _numba_cache._digest(tmp_path)


def test_digest_changes_with_compiled_code_only(tmp_path):
    base = _tree(tmp_path, "X = 1", "A = 1")
    assert _tree(tmp_path, "X = 1", "A = 1") == base  # deterministic
    assert _tree(tmp_path, "X = 1", "A = 2") == base  # no numba in the file: same cache
    assert _tree(tmp_path, "X = 2", "A = 1") != base  # a kernel changed: fresh cache


def test_cache_dir_is_set_and_user_choice_kept(monkeypatch, tmp_path):
    # importing blocks has set it (conftest-free: the package does it itself)
    assert os.environ.get("NUMBA_CACHE_DIR")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    _numba_cache.configure()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")
