"""The progress display of a simulation on stderr: compiling, then simulating.

Compiling (numba compiles each block kernel and the loop on first use, then
loads them from the cache) and simulating are separate phases with separate
clocks, so a long first compile never inflates the simulation's estimate of
the time left. Nothing is shown for a phase that ends within ``delay`` seconds.
"""

from __future__ import annotations

import contextlib
import sys
import time

__all__ = ["Progress"]


class Progress:
    """A one-line display per phase (only if ``enabled`` and the phase lasts)."""

    def __init__(self, enabled: bool, total: float, *, delay: float = 1.0, stream=None) -> None:
        self.enabled = enabled
        self.total = total
        self.delay = delay
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.shown = False
        self.phase = "compiling"

    def _write(self, text: str) -> None:
        self.stream.write("\r" + text)
        self.stream.flush()
        self.shown = True

    def _elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def compiling(self, i: int, n: int, name: str) -> None:
        """Before kernel ``i`` of ``n`` (``name``) is compiled or loaded."""
        if self.enabled and (self.shown or self._elapsed() >= self.delay):
            self._write(f"  compiling  [{i + 1:3d}/{n} kernels] {name[-40:]:40s} {self._elapsed():5.1f} s ")

    def waiting(self, what: str) -> None:
        """Waiting for ``what`` (e.g. the run loop compiling in a second process)."""
        if self.enabled and self.shown:
            self._write(f"  compiling  {what[-56:]:56s} {self._elapsed():5.1f} s ")

    def start_simulating(self) -> float:
        """End the compile phase; returns its duration (s)."""
        spent = self._elapsed()
        if self.shown:
            self._write(f"  compiled in {spent:.1f} s{' ' * 60}\n")
        self.shown = False
        self.phase = "simulating"
        self.t0 = time.perf_counter()
        return spent

    @contextlib.contextmanager
    def compiling_midway(self, what: str):
        """A compile during the run (``what``): shown as such, and its time left
        out of the simulating phase's elapsed time and estimate."""
        if self.enabled:
            self._write(f"  compiling  {what[-56:]:56s}{' ' * 18}")
        t = time.perf_counter()
        try:
            yield
        finally:
            self.t0 += time.perf_counter() - t

    def update(self, t: float) -> None:
        """Simulated time ``t`` (s) reached."""
        if not self.enabled:
            return
        el = self._elapsed()
        if el < self.delay and not self.shown:
            return
        frac = min(1.0, t / self.total) if self.total > 0 else 1.0
        n = int(30 * frac)
        eta = el / frac - el if frac > 0 else 0.0
        self._write(f"  simulating [{'#' * n}{'.' * (30 - n)}] {t:7.2f}/{self.total:g} s  "
                    f"{el:5.1f} s elapsed, ~{eta:4.1f} s left ")

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False
