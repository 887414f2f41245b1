"""Per-run summaries of logged signals: ``'f_n_peak=peak(finger.f_n)'``.

A metric is ``NAME=REDUCTION(block.signal[, argument])`` (parsed, never
evaluated), computed in the worker from the run's logged signal ``x`` at the
log times ``t`` (s). Reductions, in the signal's unit unless stated:

=====================  =======================================================
``final(s)``           x at the end of the run
``peak(s)``            max x
``min(s)``             min x
``mean(s)``            time average of x (trapezoidal)
``std(s)``             standard deviation of the logged samples
``maxabs(s)``          max |x|
``excursion(s)``       max |x - x(0)|: how far it moved from where it started
``frac_above(s, v)``   fraction of the run (0..1) with x > v
``settle(s, r)``       settling time (s): the last log time at which x is
                       outside final ± r·|final| (r default 0.05), 0 if never
``t_peak(s)``          time (s) of max x
=====================  =======================================================

A failure criterion is ``NAME>VALUE`` or ``NAME<VALUE`` on a metric (a run
*fails*, e.g. slips, when any criterion holds); it is what the probability
figures show.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

__all__ = ["Metric", "Criterion", "parse_metric", "parse_criterion", "Summariser", "REDUCTIONS"]

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_METRIC = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([a-z_]+)\s*\(\s*([A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*)\s*(?:,\s*(" + _NUM + r")\s*)?\)\s*$")
_CRIT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*([<>])\s*(" + _NUM + r")\s*$")


def _settle(t, x, r):
    xf = x[-1]
    band = r * abs(xf)
    out = np.nonzero(np.abs(x - xf) > band)[0]
    return float(t[out[-1]]) if out.size else 0.0


def _mean(t, x):
    if t.size < 2:
        return float(x[0])
    return float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)) / (t[-1] - t[0]))


# name -> (takes an argument?, default argument, f(t, x, arg))
REDUCTIONS = {
    "final": (False, None, lambda t, x, a: float(x[-1])),
    "peak": (False, None, lambda t, x, a: float(np.max(x))),
    "min": (False, None, lambda t, x, a: float(np.min(x))),
    "mean": (False, None, lambda t, x, a: _mean(t, x)),
    "std": (False, None, lambda t, x, a: float(np.std(x))),
    "maxabs": (False, None, lambda t, x, a: float(np.max(np.abs(x)))),
    "excursion": (False, None, lambda t, x, a: float(np.max(np.abs(x - x[0])))),
    "frac_above": (True, None, lambda t, x, a: float(np.mean(x > a))),
    "settle": (True, 0.05, lambda t, x, a: _settle(t, x, a)),
    "t_peak": (False, None, lambda t, x, a: float(t[int(np.argmax(x))])),
}


@dataclass(frozen=True)
class Metric:
    name: str
    reduction: str
    signal: str
    arg: float | None = None

    @property
    def text(self) -> str:
        a = "" if self.arg is None else f",{self.arg:g}"
        return f"{self.name}={self.reduction}({self.signal}{a})"

    def __call__(self, t: np.ndarray, signals: Mapping[str, np.ndarray]) -> float:
        return REDUCTIONS[self.reduction][2](t, signals[self.signal], self.arg)


@dataclass(frozen=True)
class Criterion:
    metric: str
    op: str
    value: float

    @property
    def text(self) -> str:
        return f"{self.metric}{self.op}{self.value:g}"

    def holds(self, v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return v > self.value if self.op == ">" else v < self.value


def parse_metric(text: str) -> Metric:
    """``'NAME=REDUCTION(block.signal[,arg])'`` -> :class:`Metric`; ValueError (one line)."""
    m = _METRIC.match(text) if isinstance(text, str) else None
    if not m:
        raise ValueError(f"--metric '{text}': expected NAME=REDUCTION(block.signal[,number]), e.g. 'f_n_peak=peak(finger.f_n)'")
    name, red, sig, arg = m.groups()
    if red not in REDUCTIONS:
        raise ValueError(f"--metric '{text}': unknown reduction '{red}' (known: {', '.join(REDUCTIONS)})")
    takes, default, _ = REDUCTIONS[red]
    if arg is not None and not takes:
        raise ValueError(f"--metric '{text}': {red} takes no argument")
    a = float(arg) if arg is not None else default
    if takes and a is None:
        raise ValueError(f"--metric '{text}': {red} needs a number, e.g. {red}({sig},1.0)")
    return Metric(name, red, sig, a)


def parse_criterion(text: str) -> Criterion:
    """``'NAME>VALUE'`` / ``'NAME<VALUE'`` -> :class:`Criterion`; ValueError (one line)."""
    m = _CRIT.match(text) if isinstance(text, str) else None
    if not m:
        raise ValueError(f"--fail '{text}': expected METRIC>NUMBER or METRIC<NUMBER, e.g. 'slip_translation>0.001'")
    return Criterion(m.group(1), m.group(2), float(m.group(3)))


@dataclass(frozen=True)
class Summariser:
    """The ``reduce`` of a study's batch: metric name -> value for one run.

    A module-level class, so worker processes (local or Dask) unpickle it.
    """

    metrics: tuple[Metric, ...]

    def __call__(self, t: np.ndarray, signals: Mapping[str, np.ndarray], case) -> dict[str, float]:
        return {m.name: m(t, signals) for m in self.metrics}

    @property
    def signals(self) -> list[str]:
        return sorted({m.signal for m in self.metrics})


def check_metrics(metrics: Sequence[Metric], criteria: Sequence[Criterion], outputs: Sequence[str]) -> None:
    """One-line ValueError for a metric on an unknown signal, a duplicate name,
    or a criterion on an unknown metric."""
    names = [m.name for m in metrics]
    for m in metrics:
        if m.signal not in outputs:
            raise ValueError(f"--metric '{m.text}': the diagram has no output '{m.signal}'")
        if names.count(m.name) > 1:
            raise ValueError(f"--metric '{m.text}': the name '{m.name}' is used twice")
    for c in criteria:
        if c.metric not in names:
            raise ValueError(f"--fail '{c.text}': no metric named '{c.metric}' (metrics: {', '.join(names)})")
