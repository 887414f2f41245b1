"""Compiled code shipped with the install (blocks/_shipped_cache.py, _backend/slipsim_build.py).

What must hold: a fresh user cache next to the shipped code compiles nothing
and gives the bits of a run without it; the shipped folder is never written;
an edited source, another numba version or an untrusted folder is not used
(the run compiles, as without it); a build that cannot compile still installs.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import pickle
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import numba
import pytest
from numba.core import caching

from slipsim.blocks import _shipped_cache

ROOT = Path(__file__).resolve().parents[1]

def _digest(r) -> str:
    """The bits of a run's logs."""
    h = hashlib.sha256(r.t.tobytes())
    for name in sorted(r.signals):
        h.update(name.encode() + r.signals[name].tobytes())
    return h.hexdigest()


_RUN = r"""
import json, sys
from slipsim import diagrams
sys.path.insert(0, sys.argv[2])
from test_shipped_cache import _digest
r = diagrams.simulate(diagrams.load(sys.argv[1]))
lowering = [m for m in ("numba.np.linalg", "scipy.linalg", "scipy.optimize") if m in sys.modules]
print(json.dumps({"logs": _digest(r), "lowering": lowering}))
"""


def _backend():
    spec = importlib.util.spec_from_file_location("slipsim_build_under_test", ROOT / "_backend" / "slipsim_build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _env(cache: Path, shipped: Path | str) -> dict:
    return {**os.environ, "SLIPSIM_CACHE_DIR": str(cache), "SLIPSIM_PRECOMPILED": str(shipped)}


def _run(name: str, env: dict) -> tuple[dict, str]:
    out = subprocess.run([sys.executable, "-c", _RUN, name, str(Path(__file__).parent)],
                         env={**env, "NUMBA_DEBUG_CACHE": "1"},
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stdout


def _tree(folder: Path) -> dict[str, tuple[str, int]]:
    return {str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _saved(debug: str) -> list[str]:
    return [line for line in debug.splitlines() if line.startswith("[cache] data saved")]


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """A shipped folder built by the build backend (from the source tree, as pip runs it), for one diagram."""
    tmp = tmp_path_factory.mktemp("shipped")
    folder = _backend().precompile(ROOT, target=tmp / "_precompiled", diagrams=("paper/bench",))
    assert folder is not None
    from slipsim import diagrams

    # the same run in this process: code compiled (or loaded) in the suite's own cache, not the shipped
    return folder, {"logs": _digest(diagrams.simulate(diagrams.load("paper/bench")))}


def test_a_fresh_cache_loads_the_shipped_code_and_compiles_nothing(shipped, tmp_path):
    folder, reference = shipped
    before = _tree(folder)
    r, debug = _run("paper/bench", _env(tmp_path / "user", folder))
    assert _saved(debug) == []  # nothing compiled (numba writes every compile it caches)
    # loading machine code needs none of numba's lowering (its linalg imports scipy.linalg),
    # nor the memoised contact numbers scipy.optimize
    assert r["lowering"] == []
    assert r["logs"] == reference["logs"]  # the bits of the run that compiled them
    assert _tree(folder) == before  # read-only: never written, not even touched
    user = tmp_path / "user" / f"numba-{numba.__version__}-py{sys.version_info[0]}.{sys.version_info[1]}"
    copied = {p.name for p in user.rglob("*.nbi")}
    assert copied and copied <= {p.name for p in folder.rglob("*.nbi")}  # the user's cache now holds them
    assert (tmp_path / "user" / "memo").is_dir() and any((tmp_path / "user" / "memo").rglob("*.npz"))
    # the shipped modes survive: readable by all, written by no one else
    assert all(os.stat(p).st_mode & 0o022 == 0 for p in [folder, *folder.rglob("*")])


def _index(folder: Path, name: str, stamp: str, overloads: dict) -> caching.IndexDataCacheFile:
    folder.mkdir(parents=True, exist_ok=True)
    f = caching.IndexDataCacheFile(cache_path=str(folder), filename_base=name, source_stamp=stamp)
    for data in set(overloads.values()):
        (folder / data).write_bytes(b"machine code of " + data.encode())
    f._save_index(overloads)
    return f


def _seed(user_folder: Path, cache_root: Path, name: str, stamp: str) -> dict:
    user_folder.mkdir(parents=True, exist_ok=True)
    user = caching.IndexDataCacheFile(cache_path=str(user_folder), filename_base=name, source_stamp=stamp)
    writes = []

    def write(path, data):
        writes.append(os.path.basename(path))
        Path(path).write_bytes(data)

    got = _shipped_cache.seed_index(user, cache_root, caching.IndexDataCacheFile._load_index.__wrapped__, write)
    return got, writes


@pytest.fixture()
def layout(tmp_path, monkeypatch):
    """A user cache root and a shipped folder of the same layout, the latter made current."""
    shipped, root = tmp_path / "shipped", tmp_path / "user"
    shipped.mkdir(mode=0o755)
    root.mkdir(mode=0o700)
    (shipped / _shipped_cache.ENVIRONMENT_FILE).write_text(json.dumps(_shipped_cache.environment()))
    monkeypatch.setenv("SLIPSIM_PRECOMPILED", str(shipped))
    monkeypatch.setattr(_shipped_cache, "_CHECKED", {})
    return shipped, root


def test_a_fresh_shipped_index_is_copied_data_first(layout):
    shipped, root = layout
    key = (("float64",), ("cpu",), ("code",))
    _index(shipped / "numba-x" / "slipsim.m", "m.f-3.py311", "stamp A", {key: "m.f-3.py311.1.nbc"})
    got, writes = _seed(root / "numba-x" / "slipsim.m", root, "m.f-3.py311", "stamp A")
    assert got == {key: "m.f-3.py311.1.nbc"}
    assert writes == ["m.f-3.py311.1.nbc"]  # the data through the cache's writer, then numba writes the index
    fresh = caching.IndexDataCacheFile(cache_path=str(root / "numba-x" / "slipsim.m"), filename_base="m.f-3.py311",
                                       source_stamp="stamp A")
    assert caching.IndexDataCacheFile._load_index.__wrapped__(fresh) == got
    assert (root / "numba-x" / "slipsim.m" / "m.f-3.py311.1.nbc").read_bytes() == b"machine code of m.f-3.py311.1.nbc"


@pytest.mark.parametrize("why", ["edited source", "other numba", "no such entry", "other folder"])
def test_a_stale_or_foreign_shipped_index_is_not_used(layout, why):
    shipped, root = layout
    key = (("float64",), ("cpu",), ("code",))
    folder = shipped / "numba-x" / "slipsim.m"
    f = _index(folder, "m.f-3.py311", "stamp A", {key: "m.f-3.py311.1.nbc"})
    if why == "other numba":  # numba writes its version first and refuses another's
        blob = (folder / "m.f-3.py311.nbi").read_bytes()
        version = pickle.dumps(f._version, protocol=-1)
        (folder / "m.f-3.py311.nbi").write_bytes(pickle.dumps("0.0.1", protocol=-1) + blob[len(version):])
    name, stamp, user = "m.f-3.py311", "stamp A", root / "numba-x" / "slipsim.m"
    if why == "edited source":
        stamp = "stamp B"
    elif why == "no such entry":
        name = "m.g-9.py311"
    elif why == "other folder":
        user = root / "numba-y" / "slipsim.m"
    got, writes = _seed(user, root, name, stamp)
    assert got == {} and writes == []


@pytest.mark.parametrize("how", ["group-writable", "symlink", "disabled", "missing"])
def test_an_untrusted_or_absent_shipped_folder_is_ignored(tmp_path, monkeypatch, how):
    real = tmp_path / "real"
    real.mkdir(mode=0o755)
    (real / _shipped_cache.ENVIRONMENT_FILE).write_text(json.dumps(_shipped_cache.environment()))
    path = real
    if how == "group-writable":
        os.chmod(real, 0o775)
    elif how == "symlink":
        path = tmp_path / "link"
        path.symlink_to(real)
    elif how == "missing":
        path = tmp_path / "nothing"
    monkeypatch.setenv("SLIPSIM_PRECOMPILED", "0" if how == "disabled" else str(path))
    monkeypatch.setattr(_shipped_cache, "_CHECKED", {})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert _shipped_cache.shipped_dir() is None
    said = [str(w.message) for w in caught]
    if how in ("group-writable", "symlink"):  # says why, once
        assert len(said) == 1 and ("writable by others" in said[0] or "symbolic link" in said[0])
    else:
        assert said == []
    # a trusted folder, for contrast (checked once per process: a new one)
    os.chmod(real, 0o755)
    monkeypatch.setattr(_shipped_cache, "_CHECKED", {})
    monkeypatch.setenv("SLIPSIM_PRECOMPILED", str(real))
    assert _shipped_cache.shipped_dir() == real


def test_a_group_writable_subfolder_is_not_read(layout):
    shipped, root = layout
    key = (("float64",), ("cpu",), ("code",))
    folder = shipped / "numba-x" / "slipsim.m"
    _index(folder, "m.f-3.py311", "stamp A", {key: "m.f-3.py311.1.nbc"})
    os.chmod(folder, 0o777)
    got, writes = _seed(root / "numba-x" / "slipsim.m", root, "m.f-3.py311", "stamp A")
    assert got == {} and writes == []


@pytest.mark.parametrize("change", ["numpy", "llvmlite", "numba", "missing", "garbled"])
def test_code_compiled_in_another_environment_is_not_used(tmp_path, monkeypatch, change):
    folder = tmp_path / "shipped"
    folder.mkdir(mode=0o755)
    built = _shipped_cache.environment()
    if change in built:
        built[change] = "0.0.1"  # e.g. build isolation took the newest numpy, the run has a pinned one
    env_file = folder / _shipped_cache.ENVIRONMENT_FILE
    if change != "missing":
        env_file.write_text("{not json" if change == "garbled" else json.dumps(built))
    monkeypatch.setenv("SLIPSIM_PRECOMPILED", str(folder))
    monkeypatch.setattr(_shipped_cache, "_CHECKED", {})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert _shipped_cache.shipped_dir() is None
    said = _shipped_cache.describe("numba-x")
    if change in built:  # an expected mismatch: no warning, cache info says why
        assert caught == [] and f"{change} 0.0.1 (now" in said
    elif change == "garbled":
        assert len(caught) == 1 and "unreadable" in str(caught[0].message)
    else:  # built by a backend that wrote none: as if there were no shipped code
        assert caught == [] and f"has no {_shipped_cache.ENVIRONMENT_FILE}" in said


def test_the_package_folder_is_trusted_as_the_package_is(tmp_path):
    """Under umask 002 pip makes 0775 folders: as writable as the package's own, so trusted;
    more writable than the package, or a group-writable file under a private rule, not."""
    d = tmp_path / "d"
    d.mkdir()
    f = d / "x.nbi"
    f.write_bytes(b"")
    me = {0, os.getuid()}
    like_package = _shipped_cache._Trust(me, stat.S_IWGRP)
    strict = _shipped_cache._Trust(me, 0)
    os.chmod(d, 0o775)
    os.chmod(f, 0o664)
    assert like_package.problem(d, directory=True) is None and like_package.problem(f, directory=False) is None
    assert "writable by others" in strict.problem(d, directory=True)
    assert "writable by others" in strict.problem(f, directory=False)
    os.chmod(d, 0o777)
    assert "writable by others" in like_package.problem(d, directory=True)
    assert "not a regular file" in strict.problem(d, directory=False)
    assert _shipped_cache._Trust({12345}, 0).problem(f, directory=False).startswith("is owned by uid")


def test_an_untrusted_file_in_a_trusted_folder_is_not_read(layout):
    shipped, root = layout
    key = (("float64",), ("cpu",), ("code",))
    folder = shipped / "numba-x" / "slipsim.m"
    _index(folder, "m.f-3.py311", "stamp A", {key: "m.f-3.py311.1.nbc"})
    os.chmod(folder / "m.f-3.py311.1.nbc", 0o666)
    got, writes = _seed(root / "numba-x" / "slipsim.m", root, "m.f-3.py311", "stamp A")
    assert got == {} and writes == []


def test_seeding_never_reuses_a_data_name_already_in_the_user_folder(layout):
    """A stale index's data may still be read by a process of another source until its
    index is replaced: the shipped data go under new names, then the index naming them."""
    shipped, root = layout
    key = (("float64",), ("cpu",), ("code",))
    _index(shipped / "numba-x" / "slipsim.m", "m.f-3.py311", "stamp A", {key: "m.f-3.py311.1.nbc"})
    user = root / "numba-x" / "slipsim.m"
    _index(user, "m.f-3.py311", "stamp OLD", {key: "m.f-3.py311.1.nbc"})  # stale, its .1 on disk
    got, writes = _seed(user, root, "m.f-3.py311", "stamp A")
    assert got == {key: "m.f-3.py311.2.nbc"} and writes == ["m.f-3.py311.2.nbc"]
    assert (user / "m.f-3.py311.1.nbc").read_bytes() == b"machine code of m.f-3.py311.1.nbc"  # untouched
    fresh = caching.IndexDataCacheFile(cache_path=str(user), filename_base="m.f-3.py311", source_stamp="stamp A")
    assert caching.IndexDataCacheFile._load_index.__wrapped__(fresh) == got  # the index names the new file


def test_the_build_ships_nothing_when_disabled_or_failing(tmp_path, monkeypatch, capsys):
    backend = _backend()
    project = tmp_path / "project"
    (project / "slipsim" / "_precompiled").mkdir(parents=True)  # a stale one from an earlier build
    (project / "build" / "lib" / "slipsim" / "_precompiled").mkdir(parents=True)  # setuptools would pack it
    monkeypatch.setenv("SLIPSIM_BUILD_PRECOMPILE", "0")
    assert backend.precompile(project) is None
    assert not (project / "slipsim" / "_precompiled").exists()
    assert not (project / "build" / "lib" / "slipsim" / "_precompiled").exists()
    # a source tree whose compile cannot even start: a warning, no folder, no exception
    monkeypatch.setenv("SLIPSIM_BUILD_PRECOMPILE", "1")
    (project / "broken").mkdir()
    (project / "broken" / "__init__.py").write_text("raise ImportError('a source tree that does not import')\n")
    (project / "pyproject.toml").write_text('[tool.setuptools]\npackage-dir = {"slipsim" = "broken"}\n')
    assert backend.precompile(project) is None
    assert not (project / "slipsim" / "_precompiled").exists()
    # whatever goes wrong while shipping (a full disk...): a warning, never a failed install

    def full_disk(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(backend, "_compile_and_ship", full_disk)
    assert backend.precompile(project) is None
    assert "not shipping compiled code (OSError" in capsys.readouterr().err


def test_the_build_requires_what_the_compile_imports_as_the_project_pins_it(monkeypatch):
    monkeypatch.chdir(ROOT)
    backend = _backend()
    wanted = backend._requirements()
    names = {r.split(">")[0].split("<")[0].split("=")[0].strip().lower() for r in wanted}
    assert names == set(backend.NEEDED)
    assert any(r.startswith("numba") and "<" in r for r in wanted)  # the project's upper bound travels
    monkeypatch.setattr(backend._setuptools, "get_requires_for_build_wheel", lambda settings=None: ["wheel"])
    assert backend.get_requires_for_build_wheel() == ["wheel", *wanted]
    monkeypatch.setenv("SLIPSIM_BUILD_PRECOMPILE", "0")
    assert backend.get_requires_for_build_wheel() == ["wheel"]
