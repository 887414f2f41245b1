"""slipsim's compiled-code cache: where it lives, who may write it, when it is stale.

The cache holds numba's compiled machine code of slipsim's kernels and loops,
with index files that are Python pickles: loading it *executes* what it holds,
so it is trusted like code. Hence one policy, applied before anything is read:

* The directory is ``$SLIPSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/slipsim``, else
  ``~/.cache/slipsim``. It is created private (mode 0700) and used only if it is
  a real directory (not a symlink) owned by the current user and not writable by
  group or others. An unsafe ``$SLIPSIM_CACHE_DIR`` is an error
  (:class:`CacheError`, one line saying why and how to fix it); an unsafe or
  unwritable default location gives a warning and a fresh private temporary
  directory (``tempfile.mkdtemp``: unpredictable name, 0700) removed at exit.
  There is no predictable shared fallback and no write probe.
* Compiled code is stored per function, under ``numba-<numba>-py<X.Y>/<module>/``.
  A function's freshness stamp is a digest of its own source file *and* of every
  slipsim module it imports, transitively (numba alone checks only the defining
  file, so a kernel cached before ``contact.py`` changed would run the old
  contact mechanics). Editing one block recompiles that block's kernels and what
  imports it, nothing else. Folders of other numba or Python versions and the
  layouts of earlier slipsim versions are removed when the cache is opened.
* The cache cleans up after itself (:mod:`slipsim.blocks._cache_clean`): at
  most once a day, when a process that compiled or loaded slipsim code exits,
  :func:`prune` removes stale entries (modules gone, stamps that no longer
  match, orphan data files, abandoned temporary files) and then the least
  recently used entries beyond ``$SLIPSIM_CACHE_MAX_MB`` (default 1 GiB); the
  memo (:mod:`slipsim.blocks._memo`) is pruned by the same rules.
  ``slipsim cache info|prune|clear`` does it on demand.
* Files are written without following symlinks: exclusive create (``O_EXCL |
  O_NOFOLLOW``, mode 0600) of a temporary name, then an atomic rename.
* A miss (no fresh index for a function) is looked up in the compiled code
  shipped with the install, read-only (:mod:`slipsim.blocks._shipped_cache`):
  a fresh shipped entry is copied here and loaded, so a first run on a fresh
  install compiles nothing.
* Only functions of slipsim's own modules are located here (a numba cache
  locator for ``slipsim.*``); importing slipsim sets no environment variable and
  changes nothing for other numba users in the process (their cache files are
  written by numba's own code, as before).
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import importlib.util
import os
import re
import shutil
import stat
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Iterator

from slipsim._atomic import replacing

__all__ = ["CacheError", "cache_dir", "check_private_dir", "clear", "install", "numba_dir", "private_writer", "prune",
           "source_stamp", "write_private"]

PRUNE_EVERY_S = 86400.0  # the automatic prune's period (s); `slipsim cache prune` any time
_MARKER = ".pruned"  # its mtime: the last automatic prune


class CacheError(OSError):
    """The cache directory cannot be trusted (or created); the message says why and what to do."""


# ---------------------------------------------------------------------------
# the directory
# ---------------------------------------------------------------------------

_ROOT: Path | None = None
_ROOT_FROM: str | None = None  # the setting the root was chosen for


def _configured() -> tuple[Path, bool]:
    """(directory, explicitly chosen by $SLIPSIM_CACHE_DIR)."""
    env = os.environ.get("SLIPSIM_CACHE_DIR")
    if env:
        return Path(env).expanduser(), True
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "slipsim", False


def check_private_dir(path: Path) -> None:
    """Raise :class:`CacheError` unless ``path`` is a directory, not a symlink,
    owned by the current user and not writable by group or others."""
    try:
        st = os.lstat(path)
    except OSError as exc:
        raise CacheError(f"slipsim cache {path}: {exc.strerror}") from None
    if stat.S_ISLNK(st.st_mode):
        raise CacheError(f"slipsim cache {path} is a symbolic link: refusing to use it "
                         "(it holds compiled code slipsim executes); set SLIPSIM_CACHE_DIR to a private directory")
    if not stat.S_ISDIR(st.st_mode):
        raise CacheError(f"slipsim cache {path} is not a directory")
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise CacheError(f"slipsim cache {path} is owned by uid {st.st_uid}, not by you (uid {os.getuid()}): "
                         "refusing to use it (it holds compiled code slipsim executes); "
                         "set SLIPSIM_CACHE_DIR to a directory of your own")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise CacheError(f"slipsim cache {path} is writable by others (mode {stat.S_IMODE(st.st_mode):04o}): "
                         f"refusing to use it (it holds compiled code slipsim executes); fix with: chmod 700 {path}")


def _make_private(path: Path) -> Path:
    """Create ``path`` (and missing parents) with mode 0700, then check it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.mkdir(path, 0o700)  # atomic: either we made it, or it existed and is checked below
    except FileExistsError:
        pass
    check_private_dir(path)
    return path


def _temporary_root() -> Path:
    d = Path(tempfile.mkdtemp(prefix="slipsim-cache-"))  # 0700, unpredictable name
    atexit.register(shutil.rmtree, d, True)
    return d


def cache_dir() -> Path:
    """The checked, private cache directory (see the module docstring).

    Raises
    ------
    CacheError
        ``$SLIPSIM_CACHE_DIR`` is a symlink, not a directory, owned by someone
        else, writable by group/others, or cannot be created.
    """
    global _ROOT, _ROOT_FROM
    path, explicit = _configured()
    key = f"{explicit}:{path}"
    if _ROOT is not None and _ROOT_FROM == key:
        return _ROOT
    try:
        root = _make_private(path)
    except OSError as exc:
        if explicit:
            raise exc if isinstance(exc, CacheError) else CacheError(f"slipsim cache {path}: {exc}") from None
        root = _temporary_root()
        warnings.warn(f"{' '.join(str(exc).split())}; using the private temporary cache {root} for this run",
                      RuntimeWarning, stacklevel=2)
    _ROOT, _ROOT_FROM = root, key
    _remove_stale(root)
    return root


def numba_dir() -> Path:
    """The folder of this numba and Python version inside :func:`cache_dir`."""
    return cache_dir() / _numba_folder()


def _numba_folder() -> str:
    import numba

    return f"numba-{numba.__version__}-py{sys.version_info[0]}.{sys.version_info[1]}"


def _remove_stale(root: Path) -> None:
    """Remove what earlier layouts and other numba/Python versions left in ``root``.

    Only names this module (or earlier slipsim versions) create: generated loop
    modules ``slipsim_loop_*.py``, the old ``.write-test`` probe, ``numba-*``
    folders other than the current one. ``shutil.rmtree`` does not follow
    symlinks.
    """
    current = _numba_folder()
    try:
        entries = list(os.scandir(root))
    except OSError:
        return
    for e in entries:
        try:
            if e.name.startswith("numba-") and e.name != current and e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            elif (e.name.startswith("slipsim_loop_") and e.name.endswith(".py")) or e.name == ".write-test":
                os.unlink(e.path)
        except OSError:
            pass


def private_writer(path: Path | str):
    """A binary file object whose bytes replace ``path`` atomically on success:
    :func:`slipsim._atomic.replacing` with mode 0600 (exclusive create of a
    temporary without following symlinks, then rename; on an error ``path`` is
    untouched)."""
    return replacing(path, mode=0o600)


def write_private(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` through :func:`private_writer`."""
    with private_writer(path) as fh:
        fh.write(data)


# ---------------------------------------------------------------------------
# freshness: a function's own file and every slipsim module it imports
# ---------------------------------------------------------------------------

_IMPORTS: dict[tuple[str, int, int], tuple[str, ...]] = {}
_DIGESTS: dict[tuple[str, int, int], bytes] = {}
_PACKAGE_PATHS: dict[str, list[str]] = {}


def _module_file(name: str) -> str | None:
    """Source file of slipsim module ``name``, without importing anything."""
    mod = sys.modules.get(name)
    if mod is not None and getattr(mod, "__file__", None):
        return mod.__file__
    parent, _, last = name.rpartition(".")
    if not parent:
        return None
    pmod = sys.modules.get(parent)
    paths = list(getattr(pmod, "__path__", None) or [])
    if not paths:
        pf = _module_file(parent)
        paths = [os.path.dirname(pf)] if pf and pf.endswith("__init__.py") else []
    if not paths and pmod is None:
        # a package not imported yet (the package-dir mapping puts slipsim's
        # subpackages outside slipsim/): let the import system locate it
        if parent not in _PACKAGE_PATHS:
            try:
                spec = importlib.util.find_spec(parent)
            except (ImportError, ValueError):
                spec = None
            _PACKAGE_PATHS[parent] = list(spec.submodule_search_locations or []) if spec else []
        paths = _PACKAGE_PATHS[parent]
    for d in paths:
        for cand in (os.path.join(d, last + ".py"), os.path.join(d, last, "__init__.py")):
            if os.path.isfile(cand):
                return cand
    return None


def _file_key(path: str) -> tuple[str, int, int]:
    st = os.stat(path)
    return path, st.st_mtime_ns, st.st_size


# the first line of an import statement, at any indentation
_IMPORT_RE = re.compile(r"^[ \t]*(?:import[ \t]+(?P<mods>.*)|from[ \t]+(?P<base>\.*[\w.]*)[ \t]+import[ \t]+(?P<names>.*))$",
                        re.M)


def _import_statements(text: str) -> Iterator[tuple[str | None, list[str]]]:
    """(base of ``from base import``, or None for ``import``; the names) of every
    import-like line, a parenthesised or continued list followed over lines."""
    lines = text.splitlines()
    index = {m.start(): m for m in _IMPORT_RE.finditer(text)}
    pos = 0
    for i, line in enumerate(lines):
        m = index.get(pos)
        pos += len(line) + 1
        if m is None:
            continue
        rest = (m.group("mods") if m.group("mods") is not None else m.group("names")).split("#", 1)[0]
        j = i
        if rest.lstrip().startswith("("):
            while ")" not in rest and j + 1 < len(lines):
                j += 1
                rest += " " + lines[j].split("#", 1)[0]
            rest = rest.split(")", 1)[0].replace("(", " ")
        while rest.rstrip().endswith("\\") and j + 1 < len(lines):
            j += 1
            rest = rest.rstrip()[:-1] + " " + lines[j].split("#", 1)[0]
        names = [item.split(" as ", 1)[0].strip() for item in rest.split(",")]
        yield m.group("base"), [n for n in names if n and all(p.isidentifier() for p in n.split("."))]


def _imported_modules(path: str, module: str) -> tuple[str, ...]:
    """The ``slipsim.*`` modules a source file imports.

    Read line by line rather than from the syntax tree (``ast.parse`` of every
    slipsim module cost ~0.2 s of each process's start): a line that only looks
    like an import (in a docstring) adds a dependency, which can only make a
    stamp stricter, never miss one.
    """
    key = _file_key(path)
    if key not in _IMPORTS:
        package = module if path.endswith("__init__.py") else module.rpartition(".")[0]
        found: set[str] = set()
        for base, names in _import_statements(Path(path).read_text(encoding="utf-8", errors="replace")):
            if base is None:
                found.update(names)
                continue
            level = len(base) - len(base.lstrip("."))
            if level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - level + 1] + ([base[level:]] if base[level:] else []))
            for a in names:
                # ``from pkg import submodule`` depends on the submodule, not on
                # pkg/__init__.py; ``from module import name`` on the module
                sub = f"{base}.{a}"
                found.add(sub if _module_file(sub) is not None else base)
            if not names:
                found.add(base)
        _IMPORTS[key] = tuple(sorted(n for n in found if n == "slipsim" or n.startswith("slipsim.")))
    return _IMPORTS[key]


def _file_digest(path: str) -> bytes:
    key = _file_key(path)
    if key not in _DIGESTS:
        _DIGESTS[key] = hashlib.sha256(Path(path).read_bytes()).digest()
    return _DIGESTS[key]


def source_stamp(module: str, path: str) -> str:
    """Digest of ``path`` and of every slipsim module it imports, transitively.

    Files are read (and parsed) once per process and version of the file.
    """
    seen: dict[str, str] = {}
    todo = [(module, path)]
    while todo:
        name, f = todo.pop()
        if name in seen:
            continue
        seen[name] = f
        for dep in _imported_modules(f, name):
            df = _module_file(dep)
            if df is not None and dep not in seen:
                todo.append((dep, df))
    h = hashlib.sha256()
    for name in sorted(seen):
        h.update(name.encode() + b"\0" + _file_digest(seen[name]))
    return h.hexdigest()


def module_stamp(module: str) -> str | None:
    """The current stamp of slipsim module ``module``, None if it does not exist."""
    if not (module == "slipsim" or module.startswith("slipsim.")):
        return None
    f = _module_file(module)
    return source_stamp(module, f) if f is not None else None


# ---------------------------------------------------------------------------
# cleaning up (the policy is in _cache_clean)
# ---------------------------------------------------------------------------

def prune(*, dry_run: bool = False, limit: int | None = None):
    """Remove the stale entries of :func:`cache_dir` (compiled code and memo), then bound its size.

    Parameters
    ----------
    dry_run : bool
        Only count what would be removed.
    limit : int, optional
        Size bound (bytes); default ``$SLIPSIM_CACHE_MAX_MB`` or 1 GiB.

    Returns
    -------
    slipsim.blocks._cache_clean.CacheReport
    """
    import numba

    from slipsim.blocks import _cache_clean, _memo

    return _cache_clean.prune(cache_dir(), _numba_folder(), version=numba.__version__, stamp_of=module_stamp,
                              limit=_cache_clean.max_bytes() if limit is None else limit, dry_run=dry_run,
                              memo_stamp_of=_memo.folder_stamp)


def clear():
    """Remove everything in :func:`cache_dir` (the directory itself stays)."""
    from slipsim.blocks import _cache_clean

    return _cache_clean.clear(cache_dir())


def _prune_at_exit() -> None:
    """The automatic prune: at most every PRUNE_EVERY_S, in the root this process used."""
    if _ROOT is None:
        return
    try:
        marker = _ROOT / _MARKER
        try:
            if time.time() - os.lstat(marker).st_mtime < PRUNE_EVERY_S:
                return
        except FileNotFoundError:
            pass
        write_private(marker, b"")  # claim this period first: concurrent exits do not all prune
        prune()
    except Exception:  # cleaning is never worth a failing exit
        pass


# ---------------------------------------------------------------------------
# the numba cache locator for slipsim's functions
# ---------------------------------------------------------------------------

_INSTALLED = False


def install() -> None:
    """Make numba cache every ``slipsim.*`` function here (idempotent).

    Must run before slipsim's kernels are decorated (``slipsim.blocks`` does it
    on import). Other modules' functions keep numba's own locators.
    """
    global _INSTALLED
    if _INSTALLED:
        return
    from numba.core import caching

    locator = _locator_class(caching)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")  # renamed in numba 0.6x
    impl._locator_classes.insert(0, locator)
    _route_writes(caching)
    _route_loads(caching, locator)
    atexit.register(_prune_at_exit)
    _INSTALLED = True


def _locator_class(caching):
    """numba's cache locator for slipsim's functions (a class made once numba is imported)."""

    class SlipsimCacheLocator(caching._CacheLocator):
        """Private per-module folders; stamp = the module and its slipsim imports."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._module = py_func.__module__
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(numba_dir() / self._module)

        def ensure_cache_path(self):
            _make_private(numba_dir())
            _make_private(Path(self._cache_path))

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return source_stamp(self._module, self._py_file)

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            mod = getattr(py_func, "__module__", "") or ""
            if not (mod == "slipsim" or mod.startswith("slipsim.")) or not os.path.isfile(py_file):
                return None
            self = cls(py_func, py_file)
            self.ensure_cache_path()  # a CacheError here is the user's to see, not a silent fallback
            return self

    return SlipsimCacheLocator


def _under_root(path: str) -> bool:
    return _ROOT is not None and os.path.abspath(path).startswith(str(_ROOT) + os.sep)


def _route_writes(caching) -> None:
    """numba writes its cache files with a plain open(); under slipsim's root they
    go through private_writer instead (other numba users' files as before)."""
    numba_open = caching.IndexDataCacheFile._open_for_write

    def _open_for_write(self, filepath):
        return private_writer(filepath) if _under_root(filepath) else numba_open(self, filepath)

    caching.IndexDataCacheFile._open_for_write = _open_for_write


def _route_loads(caching, locator) -> None:
    """Loads under slipsim's root: LRU touch, the shipped code on a miss, no full refresh."""
    # a loaded entry's index is touched: the size bound drops the least recently *used*
    numba_load = caching.IndexDataCacheFile.load

    def load(self, key):
        out = numba_load(self, key)
        if out is not None and _under_root(self._index_path):
            with contextlib.suppress(OSError):
                os.utime(self._index_path, follow_symlinks=False)
        return out

    caching.IndexDataCacheFile.load = load

    # a miss in the user's cache is looked up in the compiled code shipped with the
    # install (read-only; fresh entries are copied here: _shipped_cache)
    numba_load_index = caching.IndexDataCacheFile._load_index

    def _load_index(self):
        overloads = numba_load_index(self)
        if overloads or not _under_root(self._index_path):
            return overloads
        from slipsim.blocks import _shipped_cache

        return _shipped_cache.seed_index(self, _ROOT, numba_load_index, write_private) or overloads

    _load_index.__wrapped__ = numba_load_index  # (functools' convention: numba's own, for tests)
    caching.IndexDataCacheFile._load_index = _load_index

    # Loading slipsim's cached code without numba's full refresh of its target
    # context: that refresh imports and installs every lowering registry (numba's
    # numpy, linalg — hence scipy.linalg — typed containers...), ~0.5 s of a warm
    # start, and loading machine code uses none of it. It needs only the runtime's
    # symbols (NRT: kernels that allocate) and the context's C helpers, installed
    # when the context was created. A miss compiles, and numba's compiler refreshes
    # the context itself before compiling; other numba users' caches load as before.
    numba_load_overload = caching.Cache.load_overload
    if not all(hasattr(caching.Cache, n) for n in ("_load_overload", "_guard_against_spurious_io_errors")):
        return  # numba's loader is not what this was written against (checked up to 0.68): keep it whole

    def load_overload(self, sig, target_context):
        if not isinstance(getattr(getattr(self, "_impl", None), "locator", None), locator):
            return numba_load_overload(self, sig, target_context)
        from numba.core.runtime import rtsys

        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    caching.Cache.load_overload = load_overload
