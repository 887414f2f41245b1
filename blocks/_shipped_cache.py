"""Compiled code shipped with the install: read-only, consulted when the user's cache misses.

Installing slipsim (``pip install``, editable or not: the build backend in
``_backend/``) compiles what the shipped diagrams' runs link, as ``slipsim
cache warm`` would, into ``slipsim/_precompiled/`` inside the installed package:
the same layout as the user's cache (``numba-<numba>-py<X.Y>/<module>/`` and
``memo/``). A first run on a fresh install then loads instead of compiling.

The shipped folder is never written, pruned or cleared. When the user's cache
(:mod:`slipsim.blocks._numba_cache`) has no fresh index for a function, the
shipped index of the same name is read with numba's own checks (numba version,
source stamp: the function's file and every slipsim module it imports, by
content, so it holds wherever the package is installed; an edited block just
misses), and if it is fresh its index and data files are copied into the
user's cache, where everything else (the size bound, the prune, ``cache info``)
treats them as the user's own. Entries for another CPU are copied but never
match numba's key (CPU name and features are in it): they compile as without
the shipped code. Memoised results (:mod:`slipsim.blocks._memo`) likewise.

The shipped files are pickles numba executes, trusted like the package's own
Python files: the folder is used only if it is a real directory (not a
symlink) owned by the current user or by root and not writable by group or
others; otherwise a warning says why and it is ignored.

``$SLIPSIM_PRECOMPILED``: unset, the package's folder; ``0``, none (every
miss compiles: the test suite runs so); a path, that folder instead.
"""

from __future__ import annotations

import os
import stat
import warnings
from pathlib import Path

__all__ = ["FOLDER", "describe", "memo_file", "seed_index", "shipped_dir"]

FOLDER = "_precompiled"  # inside the installed ``slipsim`` package

_CHECKED: dict[str, Path | None] = {}


def _configured() -> Path | None:
    env = os.environ.get("SLIPSIM_PRECOMPILED")
    if env == "0":
        return None
    if env:
        return Path(env).expanduser()
    import slipsim

    return Path(slipsim.__file__).resolve().parent / FOLDER


def _untrusted(path: Path) -> str | None:
    """Why ``path`` may not be read as code (None: it may)."""
    st = os.lstat(path)
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a directory"
    if hasattr(os, "getuid") and st.st_uid not in (0, os.getuid()):
        return f"is owned by uid {st.st_uid}, neither you nor root"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by others (mode {stat.S_IMODE(st.st_mode):04o})"
    return None


def shipped_dir() -> Path | None:
    """The trusted shipped folder, None if there is none (or it is disabled or untrusted)."""
    path = _configured()
    if path is None:
        return None
    key = str(path)
    if key not in _CHECKED:
        found = None
        try:
            why = _untrusted(path)
        except FileNotFoundError:
            why = ""  # not built (e.g. installed with SLIPSIM_BUILD_PRECOMPILE=0): silently none
        except OSError as exc:
            why = exc.strerror or str(exc)
        if why is None:
            found = path
        elif why:
            warnings.warn(f"slipsim's shipped compiled code {path} {why}: ignoring it (runs compile instead)",
                          RuntimeWarning, stacklevel=3)
        _CHECKED[key] = found
    return _CHECKED[key]


def _shipped_folder(user_folder: str, cache_root: Path) -> Path | None:
    """The shipped counterpart of a folder inside the user's cache root."""
    base = shipped_dir()
    if base is None:
        return None
    try:
        rel = Path(user_folder).relative_to(cache_root)
    except ValueError:
        return None
    folder = base / rel
    for d in [folder] + [p for p in folder.parents if p != base and base in p.parents]:
        try:
            if _untrusted(d) is not None:
                return None
        except OSError:
            return None
    return folder


def seed_index(cache_file, cache_root: Path, load_index, write) -> dict:
    """Fill a user cache index that has no fresh entries from the shipped one.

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
        The shipped overloads now in the user's cache, ``{}`` if none is fresh.
    """
    from numba.core import caching

    folder = _shipped_folder(cache_file._cache_path, cache_root)
    if folder is None:
        return {}
    name = os.path.basename(cache_file._index_path)
    if not (folder / name).is_file():
        return {}
    shipped = caching.IndexDataCacheFile(cache_path=str(folder), filename_base=name[: -len(".nbi")],
                                         source_stamp=cache_file._source_stamp)
    try:
        overloads = load_index(shipped)
        blobs = {data: (folder / data).read_bytes() for data in set(overloads.values())}
        index = (folder / name).read_bytes()
    except Exception:  # noqa: BLE001 (an unreadable shipped entry: compile as without it)
        return {}
    if not overloads:
        return {}
    try:
        for data, blob in blobs.items():  # data first: an index never names a missing file
            write(os.path.join(cache_file._cache_path, data), blob)
        write(cache_file._index_path, index)
    except OSError:
        return {}
    return overloads


def memo_file(user_file: Path, cache_root: Path) -> Path | None:
    """The shipped counterpart of a memo entry of the user's cache, if it exists."""
    folder = _shipped_folder(str(user_file.parent), cache_root)
    if folder is None:
        return None
    f = folder / user_file.name
    return f if f.is_file() else None


def describe(numba_folder: str) -> str:
    """One line for ``slipsim cache info``: where the shipped code is and how much of it fits this numba."""
    path = shipped_dir()
    if path is None:
        if os.environ.get("SLIPSIM_PRECOMPILED") == "0":
            return "none (SLIPSIM_PRECOMPILED=0)"
        return f"none ({_configured()} does not exist or is not trusted)"
    n = sum(1 for _ in (path / numba_folder).glob("*/*.nbi"))
    memo = sum(1 for _ in (path / "memo").glob("*/*.npz"))
    return (f"{path} (read-only): {n} compiled functions for {numba_folder}, {memo} memoised results; "
            "a miss in this cache is looked up there")
