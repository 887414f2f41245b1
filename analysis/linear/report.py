"""Analysis results as strict JSON (RFC 8259: no NaN, no Infinity, no strings for numbers).

A margin that does not exist is infinite (no phase crossover: the gain can grow
without bound) or undefined (no gain crossover with |L| > 1 everywhere: NaN).
JSON has neither; writing them as the strings ``"inf"`` breaks every consumer
that expects a number. The rule here:

* NaN -> ``null``;
* ±inf in a mapping -> ``null``, and the key is listed in that mapping's
  ``"infinite"`` entry (``{"gm": null, "infinite": {"gm": "+inf"}}``);
* ±inf inside an array (maps) -> ``null``; the producer documents the meaning
  of ``null`` per array (``"null_means"``).

``json.loads`` then gives numbers or ``None`` everywhere, and
:func:`from_json` restores the infinities of mappings.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["json_ready", "from_json", "write_json"]


def _number(v: Any) -> Any:
    f = float(v)
    return f if math.isfinite(f) else None


def json_ready(v: Any) -> Any:
    """``v`` with numpy types converted, NaN/inf replaced as the module says."""
    if isinstance(v, dict):
        out: dict[str, Any] = {}
        inf: dict[str, str] = {}
        for k, x in v.items():
            if isinstance(x, (float, np.floating)) and math.isinf(float(x)):
                inf[str(k)] = "+inf" if x > 0 else "-inf"
                out[str(k)] = None
            else:
                out[str(k)] = json_ready(x)
        if inf:
            prev = out.get("infinite")
            out["infinite"] = {**(prev if isinstance(prev, dict) else {}), **inf}
        return out
    if isinstance(v, np.ndarray):
        return json_ready(v.tolist())
    if isinstance(v, (list, tuple)):
        return [json_ready(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return _number(v)
    return v


def from_json(v: Any) -> Any:
    """Inverse of :func:`json_ready` for mappings: the listed keys become ±inf again."""
    if isinstance(v, dict):
        inf = v.get("infinite") if isinstance(v.get("infinite"), dict) else {}
        out = {k: from_json(x) for k, x in v.items() if k != "infinite" or not inf}
        for k, sign in inf.items():
            out[k] = math.inf if sign == "+inf" else -math.inf
        return out
    if isinstance(v, list):
        return [from_json(x) for x in v]
    return v


def write_json(path: str | Path, data: Any, *, indent: int | None = 2) -> Path:
    """Write ``json_ready(data)`` as strict JSON, atomically (temporary file, then
    rename: a reader never sees half a file, an interrupted run leaves the old one)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(json_ready(data), indent=indent, allow_nan=False))
    os.replace(tmp, path)
    return path
