"""Analysis results as strict JSON (RFC 8259: no NaN, no Infinity, no strings for numbers).

A margin that does not exist is infinite (no phase crossover: the gain can grow
without bound) or undefined (no gain crossover with |L| > 1 everywhere: NaN).
The policy is slipsim's one JSON policy (:mod:`slipsim.jsonio`): NaN -> ``null``;
±inf in a mapping -> ``null`` with the key listed in that mapping's
``"infinite"`` entry (``{"gm": null, "infinite": {"gm": "+inf"}}``); ±inf inside
an array (maps) -> ``null``, the producer documenting the meaning of ``null``
per array (``"null_means"``). ``json.loads`` then gives numbers or ``None``
everywhere, and :func:`from_json` restores the infinities of mappings.

The names here are the analysis' names for :mod:`slipsim.jsonio`'s functions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from slipsim import jsonio

__all__ = ["json_ready", "from_json", "write_json"]

json_ready = jsonio.plain
from_json = jsonio.restore


def write_json(path: str | Path, data: Any, *, indent: int | None = 2) -> Path:
    """Write ``data`` as strict JSON, atomically (:func:`slipsim.jsonio.write`)."""
    return jsonio.write(path, data, indent=indent)
