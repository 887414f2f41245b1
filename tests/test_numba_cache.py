"""slipsim's compiled-code cache (blocks/_numba_cache.py): private, checked, fresh.

The cache holds pickles and machine code that slipsim loads and runs, so a
directory someone else could write is refused before anything in it is read.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import types
import warnings

import numpy as np
import pytest

from slipsim.blocks import _numba_cache as nc


@pytest.fixture
def fresh_root(monkeypatch):
    """Forget the process's chosen root so cache_dir() decides again."""
    monkeypatch.setattr(nc, "_ROOT", None)
    monkeypatch.setattr(nc, "_ROOT_FROM", None)


def _mode(p) -> int:
    return stat.S_IMODE(os.lstat(p).st_mode)


def test_created_private_0700(tmp_path, monkeypatch, fresh_root):
    target = tmp_path / "deep" / "cache"
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(target))
    assert nc.cache_dir() == target
    assert _mode(target) == 0o700
    assert _mode(nc.numba_dir().parent) == 0o700


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o722, 0o702, 0o1777])
def test_group_or_world_writable_refused(tmp_path, monkeypatch, fresh_root, mode):
    planted = tmp_path / "shared"
    planted.mkdir()
    os.chmod(planted, mode)
    (planted / "slipsim_loop_0123.py").write_text("raise SystemExit('planted code ran')\n")
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(planted))
    with pytest.raises(nc.CacheError, match="writable by others"):
        nc.cache_dir()
    assert (planted / "slipsim_loop_0123.py").exists()  # refused before touching anything


def test_foreign_owner_refused(tmp_path, monkeypatch, fresh_root):
    if os.getuid() == 0:
        planted = tmp_path / "theirs"
        planted.mkdir(mode=0o700)
        os.chown(planted, 54321, 54321)
        expect_uid = 54321
    else:  # a directory root owns and nobody else may write
        planted, expect_uid = "/usr", 0
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(planted))
    with pytest.raises(nc.CacheError, match=f"owned by uid {expect_uid}"):
        nc.cache_dir()


def test_symlink_refused(tmp_path, monkeypatch, fresh_root):
    real = tmp_path / "real"
    real.mkdir(mode=0o700)
    link = tmp_path / "link"
    link.symlink_to(real)
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(link))
    with pytest.raises(nc.CacheError, match="symbolic link"):
        nc.cache_dir()


def test_file_instead_of_directory_refused(tmp_path, monkeypatch, fresh_root):
    f = tmp_path / "afile"
    f.write_text("")
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(f))
    with pytest.raises(nc.CacheError, match="not a directory"):
        nc.cache_dir()


def test_unsafe_default_falls_back_to_fresh_private_temp(tmp_path, monkeypatch, fresh_root):
    monkeypatch.delenv("SLIPSIM_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    planted = tmp_path / "slipsim"
    planted.mkdir()
    os.chmod(planted, 0o777)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        root = nc.cache_dir()
    assert any("writable by others" in str(x.message) for x in w)
    assert root != planted and _mode(root) == 0o700 and os.lstat(root).st_uid == os.getuid()
    assert os.path.basename(root).startswith("slipsim-cache-") and len(os.path.basename(root)) > 16
    assert not list(root.iterdir())  # fresh: nothing planted can be in it


def test_stale_layouts_removed(tmp_path, monkeypatch, fresh_root):
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(tmp_path / "c"))
    root = nc.cache_dir()
    old = [root / "numba-0123456789abcdef", root / "numba-0.1.0-py3.9"]
    for d in old:
        (d / "m").mkdir(parents=True)
    (root / "slipsim_loop_feed.py").write_text("")
    (root / ".write-test").write_text("")
    keep = root / "notes.txt"
    keep.write_text("mine")
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious").write_text("x")
    (root / "numba-link").symlink_to(victim)
    monkeypatch.setattr(nc, "_ROOT", None)
    nc.cache_dir()
    assert not any(d.exists() for d in old)
    assert not (root / "slipsim_loop_feed.py").exists() and not (root / ".write-test").exists()
    assert keep.exists() and (victim / "precious").exists()  # symlinks are never followed


def test_write_private_replaces_a_symlink_not_its_target(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    target = tmp_path / "entry"
    target.symlink_to(victim)
    nc.write_private(target, b"new")
    assert victim.read_text() == "precious"
    assert not target.is_symlink() and target.read_bytes() == b"new"
    assert _mode(target) == 0o600
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_concurrent_first_use_never_falls_back(tmp_path):
    """Many processes creating the cache at once all get the same private directory."""
    target = tmp_path / "race" / "cache"
    # the module alone (stdlib at import), not the package: many cheap processes
    code = ("import importlib.util as u; s = u.spec_from_file_location('cache_probe', %r); "
            "c = u.module_from_spec(s); s.loader.exec_module(c); print(c.cache_dir())" % nc.__file__)
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(target))
    procs = [subprocess.Popen([sys.executable, "-W", "error", "-c", code], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(4)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    assert {o.strip() for o, _ in outs} == {str(target)}
    assert _mode(target) == 0o700


def test_cli_refuses_planted_cache_with_one_line(tmp_path):
    planted = tmp_path / "planted"
    planted.mkdir()
    os.chmod(planted, 0o777)
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(planted))
    r = subprocess.run([sys.executable, "-m", "slipsim", "run", "slip_avoidance", "-o", str(tmp_path / "o"), "--quiet"],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "writable by others" in lines[0] and "chmod 700" in lines[0]
    assert not (tmp_path / "o").exists()


def test_import_has_no_process_wide_side_effects():
    code = (
        "import os, numba\n"
        "before = numba.config.CACHE_DIR\n"
        "import slipsim.blocks, slipsim.diagrams\n"
        "assert 'NUMBA_CACHE_DIR' not in os.environ, os.environ.get('NUMBA_CACHE_DIR')\n"
        "assert numba.config.CACHE_DIR == before\n"
        "from numba import njit\n"
        "def f(x):\n    return x + 1\n"
        "d = njit(cache=False)(f)\n"
        "from numba.core.caching import FunctionCache\n"
        "import tempfile, pathlib\n"
        "p = pathlib.Path(tempfile.mkdtemp()) / 'user_mod.py'\n"
        "p.write_text('def g(x):\\n    return x\\n')\n"
        "import importlib.util\n"
        "spec = importlib.util.spec_from_file_location('user_mod', p); m = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(m)\n"
        "loc = FunctionCache(m.g)._impl.locator\n"
        "assert type(loc).__name__ != 'SlipsimCacheLocator', type(loc)\n"
        "print('ok')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


# ---------------------------------------------------------------------------
# freshness: a function's stamp follows its file and its slipsim imports only
# ---------------------------------------------------------------------------


def _fake_package(tmp_path, monkeypatch):
    pkg = types.ModuleType("slipsim._stamp_probe")
    pkg.__path__ = [str(tmp_path)]
    monkeypatch.setitem(sys.modules, "slipsim._stamp_probe", pkg)
    files = {
        "kernel": "from slipsim._stamp_probe.helper import h\nfrom . import constants\n",
        "helper": "import slipsim._stamp_probe.deep\nX = 1\n",
        "deep": "Y = 2\n",
        "constants": "K = 3\n",
        "unrelated": "Z = 4\n",
        "__init__": "W = 5\n",  # the package itself: `from . import constants` needs only the submodule
    }
    for name, text in files.items():
        (tmp_path / f"{name}.py").write_text(text)
    return lambda: nc.source_stamp("slipsim._stamp_probe.kernel", str(tmp_path / "kernel.py"))


@pytest.mark.parametrize("edited, changes", [
    ("kernel", True), ("helper", True), ("deep", True), ("constants", True), ("unrelated", False),
    ("__init__", False),
])
def test_stamp_follows_imports_transitively(tmp_path, monkeypatch, edited, changes):
    stamp = _fake_package(tmp_path, monkeypatch)
    before = stamp()
    assert stamp() == before  # deterministic
    f = tmp_path / f"{edited}.py"
    f.write_text(f.read_text() + "# an edited comment\n")
    assert (stamp() != before) == changes


def test_real_block_stamp_excludes_unrelated_blocks():
    import slipsim.blocks.paper.pi as pi
    import slipsim.blocks.paper.slider as slider

    deps = set()
    todo = [pi.__name__]
    while todo:
        m = todo.pop()
        if m in deps:
            continue
        deps.add(m)
        f = nc._module_file(m)
        if f:
            todo += [d for d in nc._imported_modules(f, m) if nc._module_file(d)]
    assert slider.__name__ not in deps and "slipsim.blocks.paper.contact" not in deps
    assert nc.source_stamp(pi.__name__, pi.__file__) == nc.source_stamp(pi.__name__, pi.__file__)


def test_kernels_are_cached_in_the_private_root():
    from slipsim.blocks.paper.pi import pi_s
    from slipsim.diagrams._calls import kernel_address

    k = pi_s(dt=0.002).kernel
    assert kernel_address(k.output) > 0
    path = k.output._cache._cache_path
    assert path.startswith(str(nc.numba_dir())) and path.endswith("slipsim.blocks.paper.pi")
    assert _mode(path) == 0o700
    assert np.isfinite(k.p).all()


def test_numba_writes_cache_files_privately(tmp_path, monkeypatch):
    """numba's own index and data files under the root are exclusive-created 0600 files."""
    import importlib.util
    import shutil

    src = tmp_path / "probe_mod.py"
    src.write_text("from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    spec = importlib.util.spec_from_file_location("slipsim._probe_mod", src)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "slipsim._probe_mod", mod)
    spec.loader.exec_module(mod)
    assert mod.twice(1.5) == 3.0
    folder = nc.numba_dir() / "slipsim._probe_mod"
    try:
        files = sorted(folder.iterdir())
        assert {f.suffix for f in files} == {".nbi", ".nbc"}
        assert all(_mode(f) == 0o600 for f in files), [(f.name, oct(_mode(f))) for f in files]
        assert not [f for f in files if f.name.endswith(".tmp")]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
