"""Checked argument types for the command line (argparse ``type=`` callables).

Each rejects a bad value with one line naming the expected range, before the
command starts any work (``--maxiter 0``, ``--t -5``, ``--duration nan`` or an
integer that does not fit are errors, never silently accepted or wrapped).
"""

from __future__ import annotations

import argparse
import math
import os
import stat
from pathlib import Path

__all__ = ["number", "integer", "input_file", "MAX_INPUT_BYTES"]

MAX_INPUT_BYTES = 2 * 2**30  # 2 GiB: a campaign CSV of 1342 manoeuvres is ~60 MB


def _range_text(low, high, low_open, high_open) -> str:
    if high == math.inf:
        return f"> {low:g}" if low_open else f">= {low:g}"
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    return f"in {lo}{low:g}, {high:g}{hi}"


def number(low: float = -math.inf, high: float = math.inf, *, low_open: bool = False, high_open: bool = False):
    """A finite float within the bounds."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        if v < low or v > high or (low_open and v == low) or (high_open and v == high):
            raise argparse.ArgumentTypeError(f"must be {_range_text(low, high, low_open, high_open)}, got {text!r}")
        return v

    parse.__name__ = "number"
    return parse


def integer(low: int = -(2**63), high: int = 2**63 - 1):
    """An integer (digits, no exponent or fraction) within [low, high]."""

    def parse(text: str) -> int:
        try:
            v = int(text.strip().replace("_", ""), 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not low <= v <= high:
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {text!r}")
        return v

    parse.__name__ = "integer"
    return parse


def input_file(path: str | os.PathLike, *, max_bytes: int = MAX_INPUT_BYTES) -> Path:
    """An existing, readable regular file of at most ``max_bytes`` (never opened otherwise:
    a FIFO or device would block or never end). Raises OSError with one line."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such file") from None
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(f"{p}: is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise OSError(f"{p}: not a regular file (a device, FIFO or socket)")
    if st.st_size > max_bytes:
        raise OSError(f"{p}: {st.st_size / 2**30:.1f} GiB, above the {max_bytes / 2**30:g} GiB limit for an input file")
    if not os.access(p, os.R_OK):
        raise PermissionError(f"{p}: not readable (permission denied)")
    return p
