"""Replacing a file atomically: the one way slipsim writes a file a reader may open meanwhile.

Used by the compiled-code cache (:mod:`slipsim.blocks._numba_cache`, private
0600 files) and by every JSON output (:mod:`slipsim.jsonio`).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

__all__ = ["replacing"]


@contextlib.contextmanager
def replacing(path: str | os.PathLike, *, mode: int = 0o666, text: bool = False):
    """A file object whose content replaces ``path`` atomically on success.

    The content goes to a new file created exclusively (``O_CREAT | O_EXCL |
    O_NOFOLLOW``, ``mode`` less the umask) under a unique name next to
    ``path``, then renamed over it (``os.replace`` replaces a symlink itself,
    never its target). On an error the temporary file is removed and ``path``
    is untouched; a process killed meanwhile leaves only ``.NAME.PID.HEX.tmp``.
    No fsync: safe against interrupted processes and concurrent readers, not
    against power loss.
    """
    path = Path(path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(6).hex()}.tmp")
    fd = os.open(tmp, flags, mode)
    try:
        with os.fdopen(fd, "w" if text else "wb", **({"encoding": "utf-8"} if text else {})) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
