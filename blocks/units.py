"""Units of block signals: parsing into SI dimensions, and the shared-unit marker.

A signal's unit is a product of SI symbols with integer powers, written as in
the block declarations: ``"N"``, ``"N*m"``, ``"rad/s"``, ``"m/s^2"``,
``"N*m*s/rad"``, ``"rad/(N*m*s^2)"``; ``"1"`` (or ``"-"``, ``""``) is
dimensionless. The angle ``rad`` counts as its own dimension here, so a
sliding velocity (rad/s) cannot be wired into a frequency (1/s) or a
dimensionless indicator by mistake.

``"="`` (:data:`SAME`) is the unit of a generic block's signal that takes the
unit of whatever it is connected to: every ``"="`` signal of one block instance
shares one unit (a source takes the unit it drives; ``add``, ``lag`` and an
``lti`` filter pass their input's unit on). The diagram validator propagates
these through the connections and reports a dimension mismatch on a
connection as ``FILE:LINE``.

An empty unit ``""`` is "not given" (a logged column without a unit): that
signal alone takes the unit it is connected to.

A unit this parser does not understand (a non-integer power such as
``m/N^gamma``) is not checked.
"""

from __future__ import annotations

import re
from functools import lru_cache

__all__ = ["SAME", "DIMENSIONLESS", "dimension", "same_dimension", "describe", "SPELLINGS", "spelling_to_si", "spellings_of"]

SAME = "="
DIMENSIONLESS = "1"

# base dimensions: m, kg, s, rad, A, K (the last two only for users' blocks)
_BASE = ("m", "kg", "s", "rad", "A", "K")
_SYMBOLS: dict[str, tuple[int, ...]] = {
    "m": (1, 0, 0, 0, 0, 0),
    "mm": (1, 0, 0, 0, 0, 0),  # a scale, same dimension (plots only)
    "kg": (0, 1, 0, 0, 0, 0),
    "g": (0, 1, 0, 0, 0, 0),
    "s": (0, 0, 1, 0, 0, 0),
    "rad": (0, 0, 0, 1, 0, 0),
    "A": (0, 0, 0, 0, 1, 0),
    "K": (0, 0, 0, 0, 0, 1),
    "N": (1, 1, -2, 0, 0, 0),
    "Hz": (0, 0, -1, 0, 0, 0),
    "J": (2, 1, -2, 0, 0, 0),
    "W": (2, 1, -3, 0, 0, 0),
    "Pa": (-1, 1, -2, 0, 0, 0),
    "V": (2, 1, -3, 0, -1, 0),
}
_ZERO = (0,) * len(_BASE)
_TOKEN = re.compile(r"\s*(?:([A-Za-z_]+)|(-?\d+)|([*/^()·]))")


def _tokens(text: str) -> list[str]:
    out, i = [], 0
    text = text.strip()
    while i < len(text):
        m = _TOKEN.match(text, i)
        if not m or m.end() == i:
            raise ValueError(f"cannot read unit {text!r} at {text[i:]!r}")
        tok = m.group(1) or m.group(2) or m.group(3)
        # a space between two symbols multiplies ("N m")
        if out and out[-1] not in ("*", "/", "^", "(", "·") and tok not in ("*", "/", "^", ")", "·"):
            out.append("*")
        out.append(tok)
        i = m.end()
    return out


def _add(a, b, k=1):
    return tuple(x + k * y for x, y in zip(a, b))


class _Parser:
    def __init__(self, tokens: list[str]) -> None:
        self.t = tokens
        self.i = 0

    def peek(self):
        return self.t[self.i] if self.i < len(self.t) else None

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def expr(self):
        d = self.term()
        while self.peek() in ("*", "/", "·"):
            op = self.take()
            d = _add(d, self.term(), -1 if op == "/" else 1)
        return d

    def term(self):
        tok = self.take()
        if tok == "(":
            d = self.expr()
            if self.take() != ")":
                raise ValueError("unbalanced parentheses")
        elif tok is not None and tok.lstrip("-").isdigit():
            if int(tok) != 1:
                raise ValueError(f"a number {tok} in a unit")
            d = _ZERO
        elif tok in _SYMBOLS:
            d = _SYMBOLS[tok]
        else:
            raise ValueError(f"unknown unit symbol {tok!r}")
        if self.peek() == "^":
            self.take()
            p = self.take()
            if p is None or not p.lstrip("-").isdigit():
                raise ValueError(f"a power must be an integer, got {p!r}")
            d = tuple(x * int(p) for x in d)
        return d


@lru_cache(maxsize=512)
def dimension(unit: str) -> tuple[int, ...] | None:
    """SI dimension exponents (m, kg, s, rad, A, K) of ``unit``; None when unreadable
    (and for :data:`SAME`, which is not a unit)."""
    u = unit.strip()
    if u == SAME:
        return None
    if u in ("", "1", "-", "bool"):
        return _ZERO
    try:
        p = _Parser(_tokens(u))
        d = p.expr()
        if p.peek() is not None:
            return None
        return d
    except ValueError:
        return None


def same_dimension(a: str, b: str) -> bool:
    """True unless both units are readable and their dimensions differ."""
    da, db = dimension(a), dimension(b)
    return da is None or db is None or da == db


def describe(unit: str) -> str:
    """``unit`` for a message: ``"N*m"``, ``"1 (dimensionless)"``."""
    d = dimension(unit)
    return f"{unit} (dimensionless)" if d == _ZERO and unit not in ("",) else unit


# ---------------------------------------------------------------------------
# Unit spellings of data files and options, and their factors to SI (one table:
# recorded logs, blocks.library.recordings; sliding campaigns, analysis.paper.campaign_io)
# ---------------------------------------------------------------------------

#: Accepted spellings (spaces removed, '·' written '*'): spelling -> (factor to SI, SI unit).
SPELLINGS: dict[str, tuple[float, str]] = {
    "N": (1.0, "N"), "mN": (1e-3, "N"), "kN": (1e3, "N"),
    "N*m": (1.0, "N*m"), "Nm": (1.0, "N*m"), "N.m": (1.0, "N*m"),
    "N*mm": (1e-3, "N*m"), "Nmm": (1e-3, "N*m"), "N.mm": (1e-3, "N*m"), "mN*m": (1e-3, "N*m"),
    "s": (1.0, "s"), "ms": (1e-3, "s"),
    "rad/s": (1.0, "rad/s"), "rads^-1": (1.0, "rad/s"), "deg/s": (3.141592653589793 / 180.0, "rad/s"),
    "m": (1.0, "m"), "mm": (1e-3, "m"), "rad": (1.0, "rad"), "1": (1.0, "1"), "-": (1.0, "1"),
}
_SPELLINGS_LOWER = {k.lower(): v for k, v in SPELLINGS.items()}


def _spelling(unit: str) -> str:
    return "".join(unit.split()).replace("·", "*").replace("⋅", "*")


def spelling_to_si(unit: str, *, ignore_case: bool = False) -> tuple[float, str] | None:
    """(factor, SI unit) of a unit spelling from :data:`SPELLINGS` (``"N mm"`` -> (1e-3, ``"N*m"``)), else None.

    ``ignore_case`` also accepts ``"n*mm"``, ``"MN"`` as mN (campaign headers; recorded logs are exact).
    """
    u = _spelling(unit)
    return _SPELLINGS_LOWER.get(u.lower()) if ignore_case else SPELLINGS.get(u)


def spellings_of(si: str) -> tuple[str, ...]:
    """The spellings of :data:`SPELLINGS` whose SI unit is ``si`` (for messages)."""
    return tuple(k for k, (_, s) in SPELLINGS.items() if s == si)
