"""Compiled code shipped with the install: read-only, consulted when the user's cache misses.

Installing slipsim (``pip install``, editable or not: the build backend in
``_backend/``) compiles what the shipped diagrams' runs link, as ``slipsim
cache warm`` would, into ``slipsim/_precompiled/`` inside the installed package:
the same layout as the user's cache (``numba-<numba>-py<X.Y>/<module>/`` and
``memo/``). A first run on a fresh install then loads instead of compiling.

The shipped folder is never written, pruned or cleared. It is used only if
its ``environment.json`` (written by the build) names this numba, llvmlite,
numpy and Python: numba's own cache key holds the signature, the CPU, the
bytecode and numba's version, but its typing and lowering also depend on the
numpy version, so code compiled in a build environment with another numpy is
not loaded. When the user's cache (:mod:`slipsim.blocks._numba_cache`) has no
fresh index for a function, the shipped index of the same name is read with
numba's own checks (numba version, source stamp: the function's file and every
slipsim module it imports, by content, so it holds wherever the package is
installed; an edited block just misses), and if it is fresh its data files and
an index naming them are written into the user's cache, where everything else
(the size bound, the prune, ``cache info``) treats them as the user's own.
Entries for another CPU are copied but never match numba's key (CPU name and
features are in it): they compile as without the shipped code. Memoised
results (:mod:`slipsim.blocks._memo`) likewise.

The shipped files are pickles numba executes, trusted like the package's own
Python files: every folder and file read must be a real one (not a symlink),
owned by the current user, root or the owner of the ``slipsim`` package
folder, and no more writable by group or others than that package folder (an
install under umask 002 has 0775 folders); a folder named by
``$SLIPSIM_PRECOMPILED`` must be as private as the cache (owned by you or root,
writable by no one else). Otherwise a warning says why and it is ignored.

``$SLIPSIM_PRECOMPILED``: unset, the package's folder; ``0``, none (every
miss compiles: the test suite runs so); a path, that folder instead.
"""

from __future__ import annotations

import json
import os
import stat
import sys
import warnings
from pathlib import Path

__all__ = ["FOLDER", "ENVIRONMENT_FILE", "describe", "environment", "memo_file", "seed_index", "shipped_dir"]

FOLDER = "_precompiled"  # inside the installed ``slipsim`` package (the build backend names it too)
ENVIRONMENT_FILE = "environment.json"  # what the code was compiled with: see environment()

_CHECKED: dict[str, tuple[Path | None, str, "_Trust | None"]] = {}  # path -> (usable folder, why not, rule)


class _Trust:
    """Who may own, and who besides the owner may write, what is read as code."""

    def __init__(self, owners: set[int], writable_bits: int) -> None:
        self.owners, self.writable_bits = owners, writable_bits

    def problem(self, path: Path, directory: bool) -> str | None:
        """Why ``path`` may not be read as code (None: it may). Raises OSError if it cannot be read."""
        st = os.lstat(path)
        if stat.S_ISLNK(st.st_mode):
            return "is a symbolic link"
        if directory != stat.S_ISDIR(st.st_mode) or not (directory or stat.S_ISREG(st.st_mode)):
            return "is not a directory" if directory else "is not a regular file"
        if hasattr(os, "getuid") and st.st_uid not in self.owners:
            return f"is owned by uid {st.st_uid}, not by you, root or the package's owner"
        if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH) & ~self.writable_bits:
            return f"is writable by others (mode {stat.S_IMODE(st.st_mode):04o})"
        return None


def environment() -> dict[str, str]:
    """What compiled code depends on beyond numba's cache key (signature, CPU, bytecode, numba's
    version): numba's typing and lowering branch on the numpy version, LLVM is llvmlite's."""
    import llvmlite
    import numba
    import numpy

    return {"numba": numba.__version__, "llvmlite": llvmlite.__version__, "numpy": numpy.__version__,
            "python": "%d.%d" % sys.version_info[:2]}


def _configured() -> tuple[Path | None, _Trust]:
    """(the folder, the rule it is trusted by)."""
    me = {0, os.getuid()} if hasattr(os, "getuid") else set()
    env = os.environ.get("SLIPSIM_PRECOMPILED")
    if env == "0":
        return None, _Trust(me, 0)
    if env:
        return Path(env).expanduser(), _Trust(me, 0)  # a folder of your choosing: private, as the cache
    import slipsim

    package = Path(slipsim.__file__).resolve().parent
    # installed with the package: trusted as its Python files are (pip keeps the umask,
    # e.g. 0775 folders under umask 002): no more writable, by no other owner
    st = os.stat(package)
    return package / FOLDER, _Trust(me | {st.st_uid}, st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def _check(path: Path, trust: _Trust) -> tuple[Path | None, str]:
    """(path if it may be used, else None; why not, "" if it simply is not there)."""
    try:
        why = trust.problem(path, directory=True) or trust.problem(path / ENVIRONMENT_FILE, directory=False)
    except FileNotFoundError:  # not built (SLIPSIM_BUILD_PRECOMPILE=0), or by a build that did not finish
        return None, ""
    except OSError as exc:
        return None, exc.strerror or str(exc)
    if why is not None:
        return None, why
    try:
        built = json.loads((path / ENVIRONMENT_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        return None, f"has an unreadable {ENVIRONMENT_FILE} ({exc})"
    now = environment()
    if built != now:
        diff = ", ".join(f"{k} {built.get(k)} (now {now[k]})" for k in now if built.get(k) != now[k])
        return None, f"was compiled with another environment: {diff or built}"
    return path, ""


def _usable() -> tuple[Path, _Trust] | None:
    """(the shipped folder, the rule its contents are read by) if it may be used, else None."""
    path, trust = _configured()
    if path is None:
        return None
    key = str(path)
    if key not in _CHECKED:
        found, why = _check(path, trust)
        if found is None and why and not why.startswith("was compiled with another"):
            warnings.warn(f"slipsim's shipped compiled code {path} {why}: ignoring it (runs compile instead)",
                          RuntimeWarning, stacklevel=4)
        _CHECKED[key] = (found, why, trust)
    found, _, trust = _CHECKED[key]
    return None if found is None else (found, trust)


def shipped_dir() -> Path | None:
    """The shipped folder if it may be used: it exists, is trusted and was compiled in this environment."""
    usable = _usable()
    return None if usable is None else usable[0]


def _shipped_folder(user_folder: str, cache_root: Path) -> tuple[Path, _Trust] | None:
    """The shipped counterpart of a folder inside the user's cache root, with its rule (None if none or untrusted)."""
    usable = _usable()
    if usable is None:
        return None
    base, trust = usable
    try:
        rel = Path(user_folder).relative_to(cache_root)
    except ValueError:
        return None
    folder = base / rel
    for d in [folder] + [p for p in folder.parents if p != base and base in p.parents]:
        try:
            if trust.problem(d, directory=True) is not None:
                return None
        except OSError:
            return None
    return folder, trust


def _checked_file(path: Path, trust: _Trust) -> Path:
    """``path`` if it may be read as code (else OSError, FileNotFoundError if it is not there)."""
    why = trust.problem(path, directory=False)
    if why is not None:
        raise PermissionError(f"{path} {why}")
    return path


def seed_index(cache_file, cache_root: Path, load_index, write) -> dict:
    """Fill a user cache index that has no fresh entries from the shipped one.

    The shipped data files are written under names no file in the user's folder
    has (a stale index's data may still be read by a process of another source
    until its index is replaced), then the index naming them, through numba's
    own index writer: a reader never sees an index naming a missing or foreign file.

    Parameters
    ----------
    cache_file : numba.core.caching.IndexDataCacheFile
        The user's index (its ``_cache_path`` under ``cache_root``).
    cache_root : Path
        The user's cache directory.
    load_index : callable
        numba's own ``IndexDataCacheFile._load_index`` (version and stamp checks).
    write : callable
        ``write(path, data)``: the user cache's private atomic writer.

    Returns
    -------
    dict
        The overloads now in the user's cache, ``{}`` if no shipped one is fresh.
    """
    from numba.core import caching

    found = _shipped_folder(cache_file._cache_path, cache_root)
    if found is None:
        return {}
    folder, trust = found
    name = os.path.basename(cache_file._index_path)
    shipped = caching.IndexDataCacheFile(cache_path=str(folder), filename_base=name[: -len(".nbi")],
                                         source_stamp=cache_file._source_stamp)
    try:
        _checked_file(folder / name, trust)  # before numba unpickles it (absent: the usual miss)
        overloads = load_index(shipped)
        blobs = {data: _checked_file(folder / data, trust).read_bytes() for data in set(overloads.values())}
    except Exception:  # noqa: BLE001 (an unreadable or untrusted shipped entry: compile as without it)
        return {}
    if not overloads:
        return {}
    try:
        taken = set(os.listdir(cache_file._cache_path))
        renamed, number = {}, 0
        for data in sorted(blobs):
            number += 1
            while cache_file._data_name(number) in taken:
                number += 1
            renamed[data] = cache_file._data_name(number)
            write(os.path.join(cache_file._cache_path, renamed[data]), blobs[data])
        mine = {key: renamed[data] for key, data in overloads.items()}
        cache_file._save_index(mine)
    except OSError:
        return {}
    return mine


def memo_file(user_file: Path, cache_root: Path) -> Path | None:
    """The shipped counterpart of a memo entry of the user's cache, if it exists."""
    found = _shipped_folder(str(user_file.parent), cache_root)
    if found is None:
        return None
    folder, trust = found
    try:
        return _checked_file(folder / user_file.name, trust)
    except OSError:
        return None


def describe(numba_folder: str) -> str:
    """One line for ``slipsim cache info``: where the shipped code is and how much of it fits this numba."""
    path = shipped_dir()
    if path is None:
        configured, _ = _configured()
        if configured is None:
            return "none (SLIPSIM_PRECOMPILED=0)"
        why = _CHECKED.get(str(configured), (None, "", None))[1]
        if not why:
            why = f"has no {ENVIRONMENT_FILE}" if configured.is_dir() else "does not exist"
        return f"none ({configured} {why})"
    n = sum(1 for _ in (path / numba_folder).glob("*/*.nbi"))
    memo = sum(1 for _ in (path / "memo").glob("*/*.npz"))
    return (f"{path} (read-only): {n} compiled functions for {numba_folder}, {memo} memoised results; "
            "a miss in this cache is looked up there")
