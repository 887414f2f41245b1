"""The multi-panel figure and the summary of a simulation result.

``plot_result`` draws the diagram's ``plots`` panels (or, without them, the
logged signals grouped by unit) against time, with units from the registry;
torques are shown in N·mm (the house rule: SI everywhere, N·mm on plot axes).
``summary`` gives the final and peak values of the logged signals.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from slipsim.diagrams.engine import Result
from slipsim.diagrams.model import Diagram, Panel

__all__ = ["plot_result", "summary", "display_unit"]

_TORQUE_UNITS = {"N*m", "N·m", "N m", "Nm"}


def display_unit(unit: str) -> tuple[str, float]:
    """(unit shown on a plot axis, factor from SI): N·m becomes N·mm."""
    if unit in _TORQUE_UNITS:
        return "N·mm", 1000.0
    if unit in ("1", "", "-"):
        return "-", 1.0
    return unit.replace("*", "·"), 1.0


def _default_panels(diagram: Diagram, result: Result, max_panels: int = 8) -> list[Panel]:
    groups: dict[str, list[str]] = {}
    for name in result.signals:
        groups.setdefault(result.units.get(name, ""), []).append(name)
    panels = [Panel(title=f"signals in {display_unit(u)[0]}", signals=tuple(s[:6])) for u, s in groups.items()]
    return panels[:max_panels]


def plot_result(diagram: Diagram, result: Result, path: str | Path, *, title: str | None = None) -> Path:
    """Write a PNG with one panel per entry of ``diagram.plots`` (shared time axis).

    Signals of a panel that were not logged are skipped (named in the legend
    as missing). Returns the path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = list(diagram.plots) or _default_panels(diagram, result)
    n = max(1, len(panels))
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.8), sharex=True, squeeze=False)
    for ax, pan in zip(axes[:, 0], panels):
        units = []
        for j, s in enumerate(pan.signals):
            if s not in result.signals:
                ax.plot([], [], label=f"{s} (not logged)")
                continue
            u, k = display_unit(result.units.get(s, diagram.signal_unit(s)))
            units.append(u)
            # the first signal of a panel on top (the true one, before noisy estimates)
            ax.plot(result.t, result[s] * k, lw=1.0, label=s, zorder=len(pan.signals) - j)
        if pan.ylabel:
            ylabel = pan.ylabel
        else:
            uniq = sorted(set(units))
            ylabel = f"({uniq[0]})" if len(uniq) == 1 else "(" + ", ".join(uniq) + ")"
        ax.set_ylabel(ylabel)
        ax.set_title(pan.title, fontsize=9, loc="left")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=min(3, len(pan.signals)))
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 0].set_xlim(result.t[0], result.t[-1])
    fig.suptitle(title or diagram.description or Path(diagram.source).name, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def summary(diagram: Diagram, result: Result) -> dict[str, Any]:
    """Final and peak values (SI) of every logged signal, plotted signals first.

    ``key`` lists the signals of the figure panels; ``signals`` holds, per
    signal, ``unit``, ``final``, ``max``, ``min``, ``peak_abs`` and ``t_peak``
    (time of the peak of ``|value|``).
    """
    key: list[str] = []
    for pan in diagram.plots:
        key.extend(s for s in pan.signals if s in result.signals and s not in key)
    out: dict[str, Any] = {}
    for name in key + [s for s in result.signals if s not in key]:
        y = result[name]
        i = int(np.argmax(np.abs(y)))
        out[name] = {
            "unit": result.units.get(name, ""),
            "final": _f(y[-1]),
            "max": _f(y.max()),
            "min": _f(y.min()),
            "peak_abs": _f(abs(y[i])),
            "t_peak": _f(result.t[i]),
        }
    return {
        "source": diagram.source,
        "description": diagram.description,
        "duration": float(result.t[-1]),
        "seed": diagram.seed,
        "continuous": bool(result.meta.get("continuous", False)),
        "run_time_s": result.meta.get("timing_s", {}).get("run"),
        "integrator": result.meta.get("integrator"),
        "key": key,
        "signals": out,
    }


def _f(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None
