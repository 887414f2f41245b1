"""slipsim's build backend: setuptools, plus the shipped diagrams' compiled code.

A first run from an empty compiled-code cache spends ~7 s compiling (numba:
type inference and LLVM of ~70 functions) for under a second of simulation.
This backend does that compile once, while the package is built or installed
(``pip install .`` or ``pip install -e .``), exactly as ``slipsim cache warm``
does for every shipped diagram, in a fresh temporary cache, and ships the
result read-only in ``slipsim/_precompiled/`` (the layout and the rules by which a
run uses it: ``blocks/_shipped_cache.py``). The first run on a fresh install
then loads machine code instead of compiling it.

It is machine-specific (numba keys code by CPU and versions: elsewhere it
misses and the run compiles, as without it) and never a reason for the
install to fail: if the compile fails, a warning is printed and the package is
built without it. ``SLIPSIM_BUILD_PRECOMPILE=0`` builds without it (and
without numba, numpy and scipy in the build environment).

Everything else is setuptools' own ``build_meta``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F401,F403 (the hooks not redefined here)

# blocks/_shipped_cache.py's names (the backend cannot import slipsim: it builds it)
FOLDER = "_precompiled"  # inside the slipsim package
ENVIRONMENT_FILE = "environment.json"  # the versions the code was compiled with
NEEDED = ("numba", "numpy", "scipy", "pyyaml")  # what `slipsim cache warm` imports
TIMEOUT_S = 1800

# run in a child Python, with the project root as argv[1]: import slipsim from
# the source tree (its package-dir mapping, as an editable install does; a
# finder, so that the loop's forked compile child sees it too) and warm every
# shipped diagram
_WARM = r"""
import importlib.util, os, sys, tomllib
root = sys.argv[1]
with open(os.path.join(root, "pyproject.toml"), "rb") as fh:
    mapping = tomllib.load(fh)["tool"]["setuptools"]["package-dir"]

class SourceTree:
    @staticmethod
    def find_spec(name, path=None, target=None):
        if name not in mapping:
            return None
        d = os.path.join(root, mapping[name])
        return importlib.util.spec_from_file_location(name, os.path.join(d, "__init__.py"),
                                                      submodule_search_locations=[d])

sys.meta_path.insert(0, SourceTree)
import json
from slipsim.cli import main
from slipsim.blocks import _shipped_cache
status = main(["cache", "warm", *sys.argv[2:]])
with open(os.path.join(os.environ["SLIPSIM_CACHE_DIR"], _shipped_cache.ENVIRONMENT_FILE), "w") as fh:
    json.dump(_shipped_cache.environment(), fh)  # what a run checks before it loads any of it
sys.exit(status)
"""


def _enabled() -> bool:
    return os.environ.get("SLIPSIM_BUILD_PRECOMPILE", "1") != "0"


def _requirements() -> list[str]:
    """The runtime requirements the compile needs, as ``[project].dependencies`` states them."""
    from packaging.requirements import Requirement

    with open("pyproject.toml", "rb") as fh:
        deps = tomllib.load(fh)["project"]["dependencies"]
    return [dep for dep in deps if Requirement(dep).name.lower() in NEEDED]


def _say(text: str) -> None:
    print(f"slipsim build: {text}", file=sys.stderr, flush=True)


def _set_modes(folder: Path) -> None:
    """Readable by all, writable by its owner only (pip installs with the umask applied; the
    run trusts the folder as it trusts the package's own: blocks/_shipped_cache.py)."""
    for dirpath, dirnames, filenames in os.walk(folder):
        os.chmod(dirpath, 0o755)
        for f in filenames:
            os.chmod(os.path.join(dirpath, f), 0o644)


def ship(cache: Path, target: Path) -> bool:
    """Copy a filled cache's compiled code and memo into ``target`` (replaced), read-only to others.

    Returns False (and leaves no ``target``) if the cache holds no compiled code.
    """
    folders = [p for p in cache.glob("numba-*") if p.is_dir()] if cache.is_dir() else []
    shutil.rmtree(target, ignore_errors=True)
    if not folders:
        return False
    stage = target.with_name(target.name + ".tmp")
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    for p in folders + [cache / "memo"]:
        if p.is_dir():
            shutil.copytree(p, stage / p.name, ignore=shutil.ignore_patterns("*.tmp*", ".*"))
    if (cache / ENVIRONMENT_FILE).is_file():
        shutil.copy2(cache / ENVIRONMENT_FILE, stage / ENVIRONMENT_FILE)
    _set_modes(stage)
    os.replace(stage, target)
    return True


def precompile(root: Path | str = ".", target: Path | str | None = None, diagrams: tuple[str, ...] = ()) -> Path | None:
    """Compile the shipped diagrams' code (``slipsim cache warm``, from the source tree
    at ``root``) into ``target`` (default ``<root>/slipsim/_precompiled``); ``diagrams``:
    only these (names or files), not every shipped one.

    Returns the folder, or None (disabled, or the compile failed: then no
    folder, and a warning on stderr). Never raises: an install does not fail for it.
    """
    root = Path(root).resolve()
    # a stale one would only miss, but none is clearer; in the tree, setuptools also
    # packs what an earlier build left in build/lib into the wheel
    stale = [Path(target)] if target is not None else [root / "slipsim" / FOLDER,
                                                        *root.glob(f"build/lib*/slipsim/{FOLDER}")]
    target = stale[0]
    for old in stale:
        shutil.rmtree(old, ignore_errors=True)
    if not _enabled():
        _say("SLIPSIM_BUILD_PRECOMPILE=0: not compiling the shipped diagrams")
        return None
    try:
        return _compile_and_ship(root, target, diagrams)
    except Exception as exc:  # noqa: BLE001 (the package installs without it: say so)
        shutil.rmtree(target, ignore_errors=True)
        _say(f"warning: not shipping compiled code ({type(exc).__name__}: {exc}); first runs will compile")
        return None


def _compile_and_ship(root: Path, target: Path, diagrams: tuple[str, ...]) -> Path | None:
    with tempfile.TemporaryDirectory(prefix="slipsim-build-") as tmp:
        cache = Path(tmp) / "cache"
        # numba's settings from the environment (NUMBA_OPT, NUMBA_BOUNDSCHECK...) shape the
        # code but are not in its cache key: the compile runs with numba's defaults
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env.update(SLIPSIM_CACHE_DIR=str(cache), SLIPSIM_PRECOMPILED="0",
                   SLIPSIM_CACHE_MAX_MB="100000")  # nothing pruned while it fills
        _say("compiling the shipped diagrams' code (first runs then load it; SLIPSIM_BUILD_PRECOMPILE=0 skips)")
        try:
            r = subprocess.run([sys.executable, "-c", _WARM, str(root), *diagrams], env=env, cwd=tmp, timeout=TIMEOUT_S,
                               capture_output=True, text=True, errors="replace")
        except subprocess.TimeoutExpired:
            _say(f"warning: the compile took over {TIMEOUT_S} s: not shipping compiled code; first runs will compile")
            return None
        for line in (r.stdout + r.stderr).splitlines()[-40:]:
            _say(f"  {line}")
        if not (cache / ENVIRONMENT_FILE).is_file() or not ship(cache, target):
            _say(f"warning: nothing compiled (status {r.returncode}): not shipping compiled code; "
                 "first runs will compile")
            return None
        if r.returncode != 0:  # a diagram that did not warm: its first run compiles, the others' do not
            _say(f"warning: not every shipped diagram compiled (status {r.returncode}): shipping the rest")
    _say(f"shipped compiled code: {target}")
    return target


def get_requires_for_build_wheel(config_settings=None):
    extra = _requirements() if _enabled() else []
    return _setuptools.get_requires_for_build_wheel(config_settings) + extra


def get_requires_for_build_editable(config_settings=None):
    extra = _requirements() if _enabled() else []
    return _setuptools.get_requires_for_build_editable(config_settings) + extra


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    precompile()
    return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    precompile()
    return _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
