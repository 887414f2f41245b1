"""Where numba keeps its compiled kernels: one directory per version of the sources.

numba's on-disk cache checks only the file that defines a function, not the
modules it calls: a block kernel cached before ``contact.py`` changed would keep
running the old contact mechanics. So, unless the user has set
``NUMBA_CACHE_DIR`` themselves, point it at a directory named after a digest of
every source file of ``blocks``, ``diagrams`` and ``analysis`` that uses numba
(and the numba version): an edit of compiled code gives a fresh cache, compiled
once; edits elsewhere (figures, the command line) keep it.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_PACKAGES = ("blocks", "diagrams", "analysis", "slipsim")


def _digest(root: Path) -> str:
    h = hashlib.sha1()
    try:
        from importlib.metadata import version

        h.update(version("numba").encode())
    except Exception:  # numba missing: the import that needs it will say so
        pass
    for pkg in _PACKAGES:
        for p in sorted((root / pkg).rglob("*.py")):
            text = p.read_bytes()
            if b"numba" in text:
                h.update(str(p.relative_to(root)).encode())
                h.update(text)
    return h.hexdigest()[:16]


def configure() -> None:
    """Set ``NUMBA_CACHE_DIR`` (if unset) before any kernel is compiled."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    root = Path(__file__).resolve().parent.parent
    base = os.environ.get("SLIPSIM_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "slipsim"
    )
    target = Path(base) / f"numba-{_digest(root)}"
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # unwritable home: numba falls back to its default locations
    os.environ["NUMBA_CACHE_DIR"] = str(target)
    if "numba" in sys.modules:  # imported before us: make it re-read the variable
        from numba.core import config

        config.reload_config()
