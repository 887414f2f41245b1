"""slipsim's one way of writing JSON: strict RFC 8259, numpy-aware, atomic.

Every JSON file slipsim writes (``meta.json`` of a run, ``margins.json`` of an
analysis, ``summary.json`` of the paper's experiments) goes through here, so
they all follow one policy:

* numpy arrays become lists, numpy scalars Python numbers, ``np.bool_`` a
  bool, tuples lists, mapping keys strings;
* JSON has no NaN and no infinity (``json.dumps`` would write the non-JSON
  tokens ``NaN``/``Infinity``; strings like ``"inf"`` break consumers that
  expect numbers). So NaN -> ``null``; ±inf in a mapping -> ``null`` with the
  key listed in that mapping's ``"infinite"`` entry
  (``{"gm": null, "infinite": {"gm": "+inf"}}``); ±inf inside a list or
  array -> ``null`` (the producer documents what ``null`` means there).
  :func:`restore` puts the infinities of mappings back. The key
  ``"infinite"`` is therefore reserved in every mapping written;
* any other object is a ``TypeError`` naming its type, unless the caller gives
  a ``fallback`` (``meta.json`` uses ``str``: its metadata may hold paths,
  dtypes or short descriptions of recorded inputs);
* files are written atomically: a unique temporary file in the target's
  folder, flushed, then renamed over the target. A reader never sees half a
  file; an interrupted write leaves the previous file (or none) and no
  temporary behind; two writers of one file never share a temporary.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable

import numpy as np

from slipsim._atomic import replacing

__all__ = ["plain", "restore", "dumps", "write", "read"]

Fallback = Callable[[Any], Any] | None


def plain(v: Any, fallback: Fallback = None) -> Any:
    """``v`` as plain JSON-able Python, NaN/inf replaced as the module says.

    Parameters
    ----------
    v : any
        Nested dicts, lists, tuples, numpy arrays and scalars, str, None.
    fallback : callable, optional
        Applied to any other object (its result is made plain too); without
        it such an object raises ``TypeError``.
    """
    if isinstance(v, dict):
        out: dict[str, Any] = {}
        inf: dict[str, str] = {}
        for k, x in v.items():
            if isinstance(x, np.ndarray) and x.ndim == 0:
                x = x.item()  # a 0-d array is its number (an infinity in it is listed too)
            if isinstance(x, (float, np.floating)) and math.isinf(float(x)):
                inf[str(k)] = "+inf" if x > 0 else "-inf"
                out[str(k)] = None
            else:
                out[str(k)] = plain(x, fallback)
        if inf:
            prev = out.get("infinite")
            out["infinite"] = {**(prev if isinstance(prev, dict) else {}), **inf}
        return out
    if v is None or isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.ndarray):
        return plain(v.tolist(), fallback)
    if isinstance(v, (list, tuple)):
        return [plain(x, fallback) for x in v]
    if fallback is not None:
        return plain(fallback(v))
    raise TypeError(f"cannot write a {type(v).__name__} as JSON")


def restore(v: Any) -> Any:
    """Inverse of :func:`plain` for mappings: the keys listed in ``"infinite"`` become ±inf."""
    if isinstance(v, dict):
        inf = v.get("infinite")
        if not (isinstance(inf, dict) and all(s in ("+inf", "-inf") for s in inf.values())):
            inf = {}  # not the policy's entry: an ordinary value
        out = {k: restore(x) for k, x in v.items() if k != "infinite" or not inf}
        for k, sign in inf.items():
            out[k] = math.inf if sign == "+inf" else -math.inf
        return out
    if isinstance(v, list):
        return [restore(x) for x in v]
    return v


def dumps(v: Any, *, indent: int | None = 2, fallback: Fallback = None) -> str:
    """Strict JSON text of ``plain(v, fallback)``."""
    return json.dumps(plain(v, fallback), indent=indent, allow_nan=False)


def write(path: str | os.PathLike, v: Any, *, indent: int | None = 2, fallback: Fallback = None) -> Path:
    """Write :func:`dumps` of ``v`` to ``path`` atomically; return the path.

    The text is made before anything is written: a value that cannot be
    written leaves the file system as it was.
    """
    path = Path(path)
    text = dumps(v, indent=indent, fallback=fallback)
    with replacing(path, text=True) as fh:
        fh.write(text)
    return path


def read(path: str | os.PathLike) -> Any:
    """A JSON file written by :func:`write`, infinities restored."""
    return restore(json.loads(Path(path).read_text(encoding="utf-8")))
