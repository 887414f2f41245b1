"""The ``recorded`` block: play a recorded signal into any diagram.

A source with one output per recorded signal, read from a file (CSV/TSV/NPZ, see
:func:`~slipsim.blocks.library.recordings.read_table`) or handed over from Python
as a :class:`~slipsim.blocks.library.recordings.Recording`::

    log:
      type: recorded
      dt: 0.002                     # sample it at 500 Hz (0 = every base step)
      params:
        file: wrench.csv            # relative to the diagram file
        signals: [f_t, tau, f_n]    # the outputs, named as the file's columns
        units: "tau=N*mm"           # only where the header does not say
        interpolation: zoh          # or linear

Semantics (as Simulink's *From File* block):

- ``zoh``: the output at time t is the last sample stamped at or before t (a
  sample stamped within 1e-6 of a period after t counts as current, so that
  stamps written as ``k * h`` by another program meet the simulator's ticks);
- ``linear``: linear interpolation between the samples around t;
- ``align: first_sample`` (default) makes the first sample t = 0;
  ``as_recorded`` keeps the file's stamps;
- the run must lie inside the recording: t = 0 at or after the first sample,
  the run's end at most one period after the last one; otherwise validation
  fails naming the file and both ranges (``block.time_span`` holds the range).

The samples live in the kernel's parameter vector ``p`` (layout
``[n, m, linear, tol, t_0 .. t_{n-1}, values row-major]``), so the block follows
the block contract like every other: no state, no I/O at run time.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.library.recordings import Recording, RecordingError, read_table

__all__ = ["recorded", "RECORDED"]

_HEAD = 4  # p[0:4] = n samples, m signals, linear flag, time tolerance (s)


@njit(cache=True, error_model="numpy")
def _recorded_output(t, x, u, p, y):
    n = int(p[0])
    m = int(p[1])
    ts = p[_HEAD:_HEAD + n]
    i = np.searchsorted(ts, t + p[3], "right") - 1
    if i < 0:
        i = 0
    elif i > n - 1:
        i = n - 1
    v0 = _HEAD + n + i * m
    if p[2] > 0.5 and i < n - 1 and t > ts[i]:
        w = (t - ts[i]) / (ts[i + 1] - ts[i])
        if w > 1.0:
            w = 1.0
        for j in range(m):
            y[j] = (1.0 - w) * p[v0 + j] + w * p[v0 + m + j]
    else:
        for j in range(m):
            y[j] = p[v0 + j]


def _units_map(text: str) -> dict[str, str]:
    out = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, sep, unit = item.partition("=")
        if not sep or not name.strip() or not unit.strip():
            raise param_error("recorded", "units", f"must read 'name=unit, ...', got {item!r}")
        out[name.strip()] = unit.strip()
    return out


def _recording(v: dict[str, Any]) -> Recording:
    data, file = v["data"], v["file"]
    if (data is None) == (not file):
        raise param_error("recorded", "file" if file else "data",
                          "or 'data': give exactly one ('file' a CSV/NPZ path, 'data' a Recording)")
    signals = list(v["signals"]) or None
    max_gap = v["max_gap"] if v["max_gap"] > 0 else None
    if data is not None:
        if not isinstance(data, Recording):
            raise param_error("recorded", "data", f"must be a Recording, got {type(data).__name__}")
        rec = data.select(signals) if signals else data
        return rec.checked(max_gap=max_gap)
    return read_table(os.fspath(file), time=v["time"] or None, columns=signals,
                      units=_units_map(v["units"]), max_gap=max_gap)


def recorded(*, name: str | None = None, dt: float = 0.0, **given: Any):
    """A source playing recorded signals (see the module docstring).

    Parameters
    ----------
    file : str
        CSV/TSV/NPZ file (a relative path in a diagram is relative to the diagram
        file). Exactly one of ``file`` and ``data``.
    data : Recording
        The samples, from Python (``Recording.from_arrays(t, {"f_t": ...})``).
    time : str
        Time column of the file (default: ``t``, ``time``, ``stamp`` or ``timestamp``).
    signals : list of str
        Signals played, one output each, in this order (default: every column).
    units : str
        ``"name=unit, ..."`` for columns whose header gives no unit (converted to SI).
    interpolation : {"zoh", "linear"}
        Zero-order hold (default) or linear interpolation.
    align : {"first_sample", "as_recorded"}
        Time zero of the run: the first sample (default) or the file's t = 0.
    max_gap : float
        Longest accepted interval between samples (s); 0 = five median periods.
    dt : float
        Sample time (s); 0 = evaluated at every base step.

    Returns
    -------
    SlipBlock
        Outputs named as the signals; ``block.recording`` (the samples in run
        time), ``block.time_span`` (first, last stamp, s), ``block.signal_units``.
    """
    v = params(RECORDED, given)
    dt = check_dt(dt, RECORDED)
    if v["interpolation"] not in ("zoh", "linear"):
        raise param_error(RECORDED, "interpolation", "must be zoh or linear")
    try:
        rec = _recording(v)
    except RecordingError as exc:  # pointed at the parameter that gave the recording
        raise param_error(RECORDED, "file" if v["file"] else "data", f"could not be read: {exc}") from None
    if not rec.names:
        raise param_error(RECORDED, "file" if v["file"] else "data", f"gives no signal to play ({rec.source})")
    if v["align"] == "first_sample":
        rec = rec.shifted(float(rec.t[0]))
    n, m = rec.t.size, len(rec.names)
    tol = 1e-6 * rec.period
    p = RECORDED.pack(n=n, m=m, linear=1.0 if v["interpolation"] == "linear" else 0.0, tol=tol,
                      samples=np.concatenate([rec.t, rec.values.reshape(-1)]))
    # param_values keep the Recording itself (a diagram rebuilds the block from
    # them); meta.json shows its short repr (source, samples, span), not the samples
    blk = build_block(
        RECORDED, name=name, dt=dt, p=p, x0=[], output=_recorded_output, step=None,
        feedthrough=None, param_values=v, outputs=list(rec.names),
    )
    blk.recording = rec
    blk.time_span = (float(rec.t[0]), float(rec.t[-1]) + (rec.period if v["interpolation"] == "zoh" else 0.0))
    # a recording's "1" means "no unit given": such a signal takes the unit of
    # what it drives (diagram validation), a stated unit is checked
    blk.signal_units = {n: ("" if u == "1" else u) for n, u in zip(rec.names, rec.units)}
    return blk


RECORDED = declare(
    "recorded",
    factory=recorded,
    summary="plays recorded signals from a CSV/NPZ file or a Recording (zoh or linear)",
    inputs=(),
    outputs=(),
    states=(),
    params=(
        Param("file", "", "-", "CSV/TSV/NPZ file of the recording", kind="path"),
        Param("data", None, "-", "the recording from Python (a Recording)", kind="object"),
        Param("time", "", "-", "time column name (default t/time/stamp/timestamp)", kind="text"),
        Param("signals", (), "-", "signals to play, in order (default every column)", kind="names"),
        Param("units", "", "-", "'name=unit, ...' where the file gives none", kind="text"),
        Param("interpolation", "zoh", "-", "between samples", kind="choice", choices=("zoh", "linear")),
        Param("align", "first_sample", "-", "time zero of the run", kind="choice",
              choices=("first_sample", "as_recorded")),
        Param("max_gap", 0.0, "s", "longest accepted interval between samples (0 = 5 median periods)", low=0.0),
    ),
    layout=("n", "m", "linear", "tol", ("samples", "*")),  # samples: t[n], then values[n, m] row-major
    default_dt=0.0,
)
