"""Cleaning slipsim's compiled-code cache: stale entries out, total size bounded.

The cache (:mod:`slipsim.blocks._numba_cache`) holds, per compiled function,
numba's *index* file ``<base>.nbi`` (the source stamp and the data file of
each compiled signature) and its *data* files ``<base>.<n>.nbc``, in one folder
per slipsim module under ``numba-<numba>-py<X.Y>/``. numba never deletes
anything, so a moved module, an edited block or a numba upgrade leaves files
nobody reads again. :func:`prune` removes, inside the cache directory only:

* folders of other numba or Python versions, and files of older slipsim
  layouts (``slipsim_loop_*.py``, ``.write-test``);
* module folders of modules that no longer exist;
* index files whose stamp is not the module's current stamp (numba would ignore
  them: it reads an index only when the stamps match), whose numba version is
  another, or that cannot be read;
* data files no fresh index names (orphans: numba renumbers from 1 after a
  stamp change and never removes the higher numbers);
* temporary files of writers older than :data:`TMP_AGE_S` (a writer that died);
  younger ones belong to a process writing right now and are left alone;
* symbolic links and anything else that is not a cache file, in the version
  folders (slipsim makes neither);

The memo (:mod:`slipsim.blocks._memo`: ``memo/<module>.<function>/<stamp>-<key>.npz``,
one file per entry) follows the same rules: folders of functions whose module
no longer exists, entries whose stamp is not the function's current stamp,
temporaries of dead writers (young ones left alone), anything else that is not
an entry.

Then, while the entries left (compiled and memo together) add up to more than
the size bound, the least recently used entries go (index and data files
together; loading an entry touches its index, a memo hit its file) until they
fit.

Safety: every directory is opened relative to its parent's descriptor with
``O_NOFOLLOW`` and every removal is relative to a directory descriptor, so
nothing outside the cache directory is reached and no symlink is followed (a
symlink is removed as a link). The index is read as pickle *opcodes*
(:mod:`pickletools`), never unpickled. Files that vanish meanwhile (a
concurrent :func:`prune`, numba replacing an index) are skipped; a concurrent
reader whose entry disappears simply recompiles (numba treats a missing file
as a cache miss). At worst an entry a concurrent process rewrites at the very
instant it is judged stale is lost, and compiled again later; nothing can
make a wrong entry load.
"""

from __future__ import annotations

import errno
import functools
import io
import os
import pickletools
import re
import shutil
import stat
import time
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["CacheReport", "DEFAULT_MAX_BYTES", "TMP_AGE_S", "clear", "max_bytes", "prune", "read_index"]

DEFAULT_MAX_BYTES = 1 << 30  # 1 GiB: ~20x a full compile of every shipped block and the loop
TMP_AGE_S = 3600.0  # a temporary file untouched this long belongs to a writer that died
_DATA = re.compile(r"^(?P<base>.+)\.(?P<n>[0-9]+)\.nbc$")
_OLD_ROOT_FILES = re.compile(r"^(slipsim_loop_.*\.py|\.write-test)$")
MEMO = "memo"  # the memo's folder in the cache directory
_MEMO_ENTRY = re.compile(r"^(?P<stamp>[0-9a-f]{24})-[0-9a-f]{24}\.npz$")
_DIR_FLAGS = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)


def max_bytes() -> int:
    """The size bound: ``$SLIPSIM_CACHE_MAX_MB`` (MiB, > 0) or :data:`DEFAULT_MAX_BYTES`."""
    env = os.environ.get("SLIPSIM_CACHE_MAX_MB")
    if not env:
        return DEFAULT_MAX_BYTES
    try:
        mb = float(env)
    except ValueError:
        mb = -1.0
    if not mb > 0:
        raise ValueError(f"SLIPSIM_CACHE_MAX_MB={env!r}: give the cache's size bound in MiB, a number > 0")
    return int(mb * (1 << 20))


@dataclass
class CacheReport:
    """What :func:`prune` found and removed (or would remove, ``dry_run``)."""

    removed_files: int = 0
    removed_bytes: int = 0
    kept_entries: int = 0  # compiled functions and memo entries
    kept_bytes: int = 0
    memo_entries: int = 0  # the memo's share of the kept
    memo_bytes: int = 0
    reasons: dict[str, int] = field(default_factory=dict)

    def _count(self, reason: str, n_files: int, n_bytes: int) -> None:
        self.removed_files += n_files
        self.removed_bytes += n_bytes
        self.reasons[reason] = self.reasons.get(reason, 0) + n_files


@dataclass
class _Entry:
    """One compiled function (its index and the data files it names) or one memo entry (no data files)."""

    folder: str  # relative to the cache directory
    index: str
    size: int
    used: float  # mtime of the index: written, or touched on load
    data: list[tuple[str, int]]
    memo: bool = False


# ---------------------------------------------------------------------------
# descriptor-relative file system helpers (never follow a link)
# ---------------------------------------------------------------------------

def _open_dir(name: str, dir_fd: int | None = None) -> int | None:
    try:
        return os.open(name, _DIR_FLAGS, dir_fd=dir_fd)
    except OSError:  # gone, a symlink (ELOOP), not a directory: not ours to enter
        return None


def _unlink(name: str, dir_fd: int) -> bool:
    try:
        os.unlink(name, dir_fd=dir_fd)
        return True
    except FileNotFoundError:
        return False
    except IsADirectoryError:
        return _rmtree(name, dir_fd)
    except OSError as exc:
        if exc.errno in (errno.EISDIR, errno.EPERM):
            return _rmtree(name, dir_fd)
        return False


def _rmtree(name: str, dir_fd: int) -> bool:
    try:  # descriptor based on Linux (shutil.rmtree.avoids_symlink_attacks): never leaves the tree
        shutil.rmtree(name, dir_fd=dir_fd)
        return True
    except OSError:
        return False


def _tree_size(name: str, dir_fd: int) -> tuple[int, int]:
    """(files, bytes) under ``name`` (a directory entry of ``dir_fd``), links not followed."""
    fd = _open_dir(name, dir_fd)
    if fd is None:
        return 0, 0
    files = size = 0
    try:
        for e in os.scandir(fd):
            try:
                if e.is_dir(follow_symlinks=False):
                    f, s = _tree_size(e.name, fd)
                    files, size = files + f, size + s
                else:
                    files, size = files + 1, size + e.stat(follow_symlinks=False).st_size
            except OSError:
                pass
    finally:
        os.close(fd)
    return files, size


def _read_head(name: str, dir_fd: int, limit: int = 1 << 20) -> bytes | None:
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0), dir_fd=dir_fd)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as fh:
        return fh.read(limit)


# ---------------------------------------------------------------------------
# numba's index, read as opcodes
# ---------------------------------------------------------------------------

def _strings(stream: io.BytesIO) -> list[str]:
    """The string constants of one pickle in ``stream`` (stops at its STOP)."""
    return [arg for op, arg, _ in pickletools.genops(stream) if isinstance(arg, str) and "UNICODE" in op.name]


def read_index(raw: bytes) -> tuple[str, str, list[str]] | None:
    """(numba version, source stamp, data file names) of an index file's bytes, or None.

    numba writes ``pickle(version)`` then ``pickle((stamp, {signature: data name}))``;
    the stamp is the second pickle's first string, the data names are its
    strings ending in ``.nbc``. Nothing is unpickled.
    """
    try:
        f = io.BytesIO(raw)
        version = _strings(f)
        rest = _strings(f)
    except Exception:  # truncated or not a pickle
        return None
    if len(version) != 1 or not rest:
        return None
    return version[0], rest[0], [s for s in rest[1:] if s.endswith(".nbc")]


# ---------------------------------------------------------------------------
# the scan and the policy
# ---------------------------------------------------------------------------

def _is_tmp(name: str) -> bool:
    return name.endswith(".tmp") or ".tmp." in name


def _regular_files(fd: int, report: CacheReport, dry_run: bool) -> dict[str, os.stat_result]:
    """The regular files of the folder ``fd``; links and folders in it are removed (slipsim makes neither)."""
    files: dict[str, os.stat_result] = {}
    for e in os.scandir(fd):
        try:
            st = e.stat(follow_symlinks=False)
        except OSError:
            continue
        if stat.S_ISREG(st.st_mode):
            files[e.name] = st
        else:
            n, s = _tree_size(e.name, fd) if stat.S_ISDIR(st.st_mode) else (1, 0)
            _remove(e.name, fd, "not a cache file", n, s, report, dry_run)
    return files


def _judge_unnamed(name: str, st: os.stat_result, fd: int, *, now: float, report: CacheReport,
                   dry_run: bool) -> None:
    """A file that is no entry: a young temporary (a writer at work) stays, anything else goes."""
    if _is_tmp(name):
        if now - st.st_mtime > TMP_AGE_S:
            _remove(name, fd, "abandoned temporary", 1, st.st_size, report, dry_run)
    else:  # an orphan data file, or something else
        _remove(name, fd, "orphan data" if _DATA.match(name) else "not a cache file", 1, st.st_size,
                report, dry_run)


def _scan_module(folder: str, fd: int, *, version: str, stamp: str | None, now: float,
                 report: CacheReport, dry_run: bool) -> list[_Entry]:
    """Remove what is stale in one module folder (``folder``, relative to the root); return its fresh entries."""
    files = _regular_files(fd, report, dry_run)
    entries: list[_Entry] = []
    named: set[str] = set()
    for name, st in files.items():
        if not name.endswith(".nbi"):
            continue
        head = _read_head(name, fd)
        info = read_index(head) if head is not None else None
        if info is None or info[0] != version or stamp is None or info[1] != stamp:
            why = "unreadable index" if info is None else ("other numba" if info[0] != version else "stale stamp")
            _remove(name, fd, why, 1, st.st_size, report, dry_run)
            continue
        data = [(d, files[d].st_size) for d in info[2] if d in files]
        named.update(d for d, _ in data)
        entries.append(_Entry(folder, name, st.st_size + sum(s for _, s in data), st.st_mtime, data))
    for name, st in files.items():
        if not (name.endswith(".nbi") or name in named):
            _judge_unnamed(name, st, fd, now=now, report=report, dry_run=dry_run)
    return entries


def _scan_memo_function(folder: str, fd: int, *, stamp: str, now: float, report: CacheReport,
                        dry_run: bool) -> list[_Entry]:
    """Remove what is stale in one function's memo folder; return its fresh entries."""
    entries: list[_Entry] = []
    for name, st in _regular_files(fd, report, dry_run).items():
        m = _MEMO_ENTRY.match(name)
        if m is None:
            _judge_unnamed(name, st, fd, now=now, report=report, dry_run=dry_run)
        elif m["stamp"] != stamp:
            _remove(name, fd, "stale stamp", 1, st.st_size, report, dry_run)
        else:
            entries.append(_Entry(folder, name, st.st_size, st.st_mtime, [], memo=True))
    return entries


def _remove(name: str, dir_fd: int, reason: str, n_files: int, n_bytes: int, report: CacheReport,
            dry_run: bool) -> None:
    if dry_run or _unlink(name, dir_fd):
        report._count(reason, n_files, n_bytes)


def _scan_folders(parent: str, fd: int, *, stamp_of: Callable[[str], str | None],
                  scan: Callable[..., list[_Entry]], report: CacheReport, dry_run: bool) -> list[_Entry]:
    """The per-module (numba) or per-function (memo) folders of ``parent`` (relative to the root, open as ``fd``).

    ``stamp_of(folder name)`` is the current stamp of what the folder holds, None
    if its module is gone; ``scan(folder, fd, stamp=...)`` judges the files of one.
    """
    entries: list[_Entry] = []
    for e in list(os.scandir(fd)):
        mfd = _open_dir(e.name, fd) if e.is_dir(follow_symlinks=False) else None
        if mfd is None:  # a link or a file where the folders belong
            _remove(e.name, fd, "not a cache file", 1, 0, report, dry_run)
            continue
        try:
            try:
                stamp = stamp_of(e.name)
            except Exception:  # a module being edited (syntax error...): judge it another time
                continue
            if stamp is None:  # the module no longer exists
                n, s = _tree_size(e.name, fd)
                os.close(mfd)
                mfd = None
                _remove(e.name, fd, "module gone", n, s, report, dry_run)
                continue
            entries += scan(os.path.join(parent, e.name), mfd, stamp=stamp)
        finally:  # the folder of a module that exists stays, even empty: a writer may be about to write in it
            if mfd is not None:
                os.close(mfd)
    return entries


def _scan_subfolder(rfd: int, name: str, report: CacheReport, dry_run: bool, **scan_folders) -> list[_Entry]:
    """:func:`_scan_folders` of the root's folder ``name`` (a link there is removed, never entered)."""
    fd = _open_dir(name, rfd)
    if fd is None:
        _remove(name, rfd, "not a cache file", 1, 0, report, dry_run)
        return []
    try:
        return _scan_folders(name, fd, report=report, dry_run=dry_run, **scan_folders)
    finally:
        os.close(fd)


def prune(root: str | os.PathLike, current: str, *, version: str, stamp_of: Callable[[str], str | None],
          limit: int | None = None, now: float | None = None, dry_run: bool = False,
          memo_stamp_of: Callable[[str], str | None] | None = None) -> CacheReport:
    """Apply the module docstring's policy to the cache directory ``root``.

    Parameters
    ----------
    root : path
        The cache directory (already checked private by the caller).
    current : str
        The folder of this numba and Python version (``numba-<v>-py<X.Y>``).
    version : str
        numba's version, as numba writes it in index files.
    stamp_of : callable
        Module name -> its current source stamp, or None if it no longer exists.
    limit : int, optional
        Size bound in bytes of the entries kept (None: no bound).
    now : float, optional
        The time (s since the epoch) ages are measured from.
    dry_run : bool
        Count what would be removed, remove nothing.
    memo_stamp_of : callable, optional
        Memo folder name (``<module>.<function>``) -> the current stamp of its
        entries, or None if the module no longer exists. None: the memo is left
        alone and not counted.
    """
    now = time.time() if now is None else now
    report = CacheReport()
    rfd = _open_dir(os.fspath(root))
    if rfd is None:
        return report
    common = dict(report=report, dry_run=dry_run)
    try:
        entries: list[_Entry] = []
        for e in list(os.scandir(rfd)):
            if e.name == current:
                scan = functools.partial(_scan_module, version=version, now=now, **common)
                entries += _scan_subfolder(rfd, e.name, stamp_of=stamp_of, scan=scan, **common)
            elif e.name == MEMO and memo_stamp_of is not None:
                scan = functools.partial(_scan_memo_function, now=now, **common)
                entries += _scan_subfolder(rfd, e.name, stamp_of=memo_stamp_of, scan=scan, **common)
            elif e.name.startswith("numba-"):
                n, s = _tree_size(e.name, rfd) if e.is_dir(follow_symlinks=False) else (1, 0)
                _remove(e.name, rfd, "other numba or Python", n, s, report, dry_run)
            elif _OLD_ROOT_FILES.match(e.name) and not e.is_dir(follow_symlinks=False):
                _remove(e.name, rfd, "older slipsim layout", 1, 0, report, dry_run)
        _bound(entries, root, limit, report, dry_run)
    finally:
        os.close(rfd)
    return report


def _bound(entries: list[_Entry], root, limit: int | None, report: CacheReport, dry_run: bool) -> None:
    """Drop the least recently used entries while the total exceeds ``limit``."""
    total = sum(e.size for e in entries)
    kept = sorted(entries, key=lambda e: e.used, reverse=True)
    while limit is not None and kept and total > limit:
        e = kept.pop()
        total -= e.size
        fd = _open_dir(os.path.join(os.fspath(root), e.folder))  # not below a link: see _open_dir
        if fd is None:
            continue
        try:
            _remove(e.index, fd, "size bound", 1, e.size - sum(s for _, s in e.data), report, dry_run)
            for d, s in e.data:  # the index first: a reader then misses, never finds half an entry
                _remove(d, fd, "size bound", 1, s, report, dry_run)
        finally:
            os.close(fd)
    report.kept_entries = len(kept)
    report.kept_bytes = sum(e.size for e in kept)
    report.memo_entries = sum(e.memo for e in kept)
    report.memo_bytes = sum(e.size for e in kept if e.memo)


def clear(root: str | os.PathLike) -> CacheReport:
    """Remove every entry of the cache directory ``root`` (not ``root`` itself)."""
    report = CacheReport()
    rfd = _open_dir(os.fspath(root))
    if rfd is None:
        return report
    try:
        for e in list(os.scandir(rfd)):
            n, s = _tree_size(e.name, rfd) if e.is_dir(follow_symlinks=False) else (1, 0)
            _remove(e.name, rfd, "cleared", n, s, report, False)
    finally:
        os.close(rfd)
    return report
