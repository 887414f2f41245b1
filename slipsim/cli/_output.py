"""All-or-nothing outputs for the command line.

A command checks its output path before any work (:func:`check_out_dir`,
:func:`check_out_file`), writes its results into a fresh private folder next to
the destination (:func:`staged_dir`) or a temporary file (:func:`staged_file`),
and moves them into place only when everything was written. A command that fails
half way (a figure that cannot be drawn, an interrupted run) leaves the
destination as it was: no new ``signals.csv`` next to an old ``figure.png``.

When the destination folder does not exist it appears in one rename, complete.
When it exists (an earlier run) the new files replace the old ones one by one
(each an atomic ``os.replace``), and files of the earlier run that this run does
not produce (``stale``, e.g. ``figure.png`` after ``--no-figure``) are removed,
so the folder never mixes two runs.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterable, Iterator

__all__ = ["check_out_dir", "check_out_file", "staged_dir", "staged_file"]


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_writable_dir(ancestor: Path, what: Path) -> None:
    if not ancestor.is_dir():
        raise OSError(f"{what}: cannot be created: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise PermissionError(f"{what}: cannot write in {ancestor} (permission denied)")


def check_out_dir(path: str | os.PathLike) -> Path:
    """The output folder ``path``, checked before any work: an existing folder or
    creatable, and writable. Raises OSError with one line otherwise."""
    out = Path(path)
    if str(path).strip() == "":
        raise ValueError("the output folder is an empty name")
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"{out}: exists and is not a directory (the output must be a folder)")
    _check_writable_dir(_nearest_existing(out), out)
    return out


def check_out_file(path: str | os.PathLike) -> Path:
    """The output file ``path``, checked before any work: not a folder, its folder
    existing or creatable, and writable."""
    out = Path(path)
    if str(path).strip() == "" or out.name == "":
        raise ValueError(f"{path!r}: not a file name")
    if out.is_dir():
        raise IsADirectoryError(f"{out}: is a directory (the output must be a file)")
    if out.exists() and not out.is_file():
        raise OSError(f"{out}: exists and is not a regular file")
    _check_writable_dir(_nearest_existing(out.parent), out)
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def staged_dir(path: str | os.PathLike, *, stale: Iterable[str] = (), keep_partial: bool = False) -> Iterator[Path]:
    """Yield an empty folder to write results into; on success they replace ``path``'s.

    On an exception ``path`` is left untouched and the staged folder deleted, or
    with ``keep_partial`` (results that are worth having even when a later step,
    such as a figure, fails) renamed ``NAME.incomplete-*`` beside ``path``, named
    in the error's one line: never where a complete result would be.
    ``stale`` names files an earlier run may have left in ``path`` that must go
    if this run does not write them.
    """
    out = check_out_dir(path)
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=parent))
    os.chmod(tmp, 0o777 & ~_umask())  # as a plain mkdir would make it
    try:
        yield tmp
    except (ValueError, OSError) as exc:
        if keep_partial and any(tmp.iterdir()):
            kept = Path(tempfile.mkdtemp(prefix=f"{out.name}.incomplete-", dir=parent))
            os.replace(tmp, kept)
            raise type(exc)(f"{exc} (what was written before the failure is in {kept}/)") from exc
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        _commit(tmp, out, stale)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _commit(tmp: Path, out: Path, stale: Iterable[str]) -> None:
    try:
        os.rename(tmp, out)  # a new folder appears complete, in one step
        return
    except OSError:
        if not out.is_dir():
            raise
    produced = {p.name for p in tmp.iterdir()}
    for name in stale:
        old = out / name
        if name not in produced and (old.is_file() or old.is_symlink()):
            old.unlink()
    for item in sorted(tmp.iterdir()):
        dest = out / item.name
        if dest.is_dir() and not dest.is_symlink():
            shutil.rmtree(dest)
        os.replace(item, dest)


@contextlib.contextmanager
def staged_file(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary file name next to ``path``; on success it replaces ``path``."""
    out = check_out_file(path)
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{out.name}.partial-", dir=parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
