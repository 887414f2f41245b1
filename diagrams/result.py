"""The result of a simulation: logged signals, units and metadata.

:class:`Result` is what :func:`slipsim.diagrams.simulate` returns and what
``slipsim run`` saves (CSV, NPZ, JSON).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from slipsim import jsonio

__all__ = ["Result", "versions"]


class Result:
    """A simulation's logged signals.

    Attributes
    ----------
    t : ndarray
        Log times (s).
    signals : dict[str, ndarray]
        ``"block.signal"`` -> values at ``t``; ``result["block.signal"]`` too.
    units : dict[str, str]
        SI unit of each signal (from the registry).
    meta : dict
        Diagram text and effective content, resolved parameters, seed, rates,
        solver, versions of slipsim/numpy/numba/control, timings and integrator
        statistics.
    """

    def __init__(self, t: np.ndarray, signals: dict[str, np.ndarray], units: dict[str, str], meta: dict) -> None:
        self.t = t
        self.signals = signals
        self.units = units
        self.meta = meta

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no logged signal '{name}' (logged: {', '.join(self.signals)})") from None

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    def __repr__(self) -> str:
        return f"<Result {len(self.signals)} signals x {self.t.size} samples, t = 0 .. {self.t[-1]:g} s>"

    def at(self, name: str, t: float) -> float:
        """The logged value of ``name`` at the last log time <= ``t``."""
        i = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        return float(self[name][max(i, 0)])

    def save(self, directory: str | os.PathLike) -> dict[str, Path]:
        """Write ``signals.csv``, ``signals.npz`` and ``meta.json`` into ``directory``.

        Returns the paths by kind. The CSV has a header row ``t,block.signal,...``
        (units in ``meta.json``); the NPZ holds ``t`` and one array per signal.
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        names = list(self.signals)
        data = np.column_stack([self.t] + [self.signals[n] for n in names])
        csv = d / "signals.csv"
        np.savetxt(csv, data, delimiter=",", header=",".join(["t"] + names), comments="", fmt="%.10g")
        npz = d / "signals.npz"
        np.savez_compressed(npz, t=self.t, **{n: self.signals[n] for n in names})
        # strict JSON (slipsim.jsonio): NaN -> null, inf listed under "infinite"; other objects as text
        meta = jsonio.write(d / "meta.json", {**self.meta, "units": self.units}, fallback=str)
        return {"csv": csv, "npz": npz, "meta": meta}


def _dist_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:  # pragma: no cover - not installed
        return "unknown"


def versions() -> dict[str, str]:
    """Versions of slipsim and the libraries that shape its numbers."""
    import numba

    try:
        from importlib.metadata import version

        slip = version("slipsim")
    except Exception:  # pragma: no cover - not installed
        slip = "unknown"
    return {
        "slipsim": slip,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "control": _dist_version("control"),  # without importing it (~1 s)
    }


def _plain(v: Any) -> Any:
    """A parameter value as plain JSON-able Python."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v
