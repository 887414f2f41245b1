"""Recorded time series: read, check and hold signals logged elsewhere.

A :class:`Recording` is what a log of a real gripper holds once read: strictly
increasing time stamps ``t`` (s) and one column per signal, with names and SI
units. The readers here turn files into recordings and refuse bad logs with one
line that names the file and the place (line of a CSV, row of an NPZ, topic and
message index of a bag):

- :func:`read_table`: CSV/TSV/whitespace text with a header line, or NPZ;
- :func:`read_bag`: ROS 1 bags and ROS 2 bag folders through the pure-Python
  ``rosbags`` package (``geometry_msgs/WrenchStamped`` or a plain
  ``std_msgs/Float64MultiArray`` layout, optional ground-truth velocity topic).

The checks every recording passes (:meth:`Recording.checked`): finite numbers,
strictly increasing stamps, no gap longer than ``max_gap`` (default: five times
the median sample period), at least two samples.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from slipsim.blocks.units import SPELLINGS, spelling_to_si

__all__ = [
    "Recording", "RecordingError", "read_table", "write_table", "read_bag", "write_wrench_bag", "as_recording", "plausible_wrench", "to_si",
    "TORQUE_UNITS", "FORCE_UNITS",
]

#: Unit spellings accepted in headers and options, with their factor to SI (from the one table,
#: :data:`slipsim.blocks.units.SPELLINGS`).
FORCE_UNITS = {u: f for u, (f, si) in SPELLINGS.items() if si == "N"}
TORQUE_UNITS = {u: f for u, (f, si) in SPELLINGS.items() if si == "N*m"}

_HEADER_UNIT = re.compile(r"^\s*([A-Za-z_][A-Za-z_0-9]*)\s*(?:[\[(]\s*([^\])]*?)\s*[\])])?\s*$")


class RecordingError(ValueError):
    """A recorded log that cannot be used; the message is one line naming the place.

    ``str(exc)`` is ``"<where>: <problem>"``; ``where`` (file, ``FILE:LINE``, topic
    and message, or the caller's label) and ``problem`` are kept apart so a caller
    can re-place the problem (the diagram's ``inputs[...]``) without reading the text.
    """

    def __init__(self, problem: str, *, where: object = "") -> None:
        self.where = str(where)
        self.problem = problem
        super().__init__(f"{self.where}: {problem}" if self.where else problem)


def _one_line(text: str, limit: int = 300) -> str:
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def to_si(unit: str, *, where: str) -> tuple[float, str]:
    """Factor and SI unit of a unit spelling (``N*mm`` -> (1e-3, ``N*m``))."""
    hit = spelling_to_si(unit)
    if hit is not None:
        return hit
    known = ", ".join(sorted(SPELLINGS))
    raise RecordingError(f"unknown unit {unit!r} (known: {known})", where=where)


@dataclass(frozen=True, eq=False)
class Recording:
    """A recorded multichannel signal.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time stamps (s), strictly increasing.
    values : ndarray, shape (n, m)
        One column per signal, in SI units.
    names : tuple of str
        Signal names (identifiers), one per column.
    units : tuple of str
        SI unit of each column (``"1"`` when unknown).
    source : str
        Where it came from (file name), used in every error message.
    places : callable, optional
        Maps a sample index to a human place (``"line 12"``, ``"message 3"``).
    """

    t: np.ndarray
    values: np.ndarray
    names: tuple[str, ...]
    units: tuple[str, ...]
    source: str = "<array>"
    places: Any = field(default=None, repr=False)

    # -- construction ------------------------------------------------------------
    @classmethod
    def from_arrays(cls, t: Any, columns: Mapping[str, Any], *, units: Mapping[str, str] | None = None,
                    source: str = "<array>") -> "Recording":
        """A recording from a time vector and named columns (each of the same length)."""
        if not isinstance(columns, Mapping) or not columns:
            raise RecordingError("expected named columns (a mapping name -> array)", where=source)
        tv = np.asarray(t, dtype=float).reshape(-1)
        cols = []
        for n, v in columns.items():
            a = np.asarray(v, dtype=float).reshape(-1)
            if a.size != tv.size:
                raise RecordingError(f"column '{n}' has {a.size} samples for {tv.size} time stamps", where=source)
            cols.append(a)
        units = dict(units or {})
        return cls(tv, np.column_stack(cols), tuple(columns), tuple(units.get(n, "1") for n in columns), source)

    # -- queries -------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.t.size)

    def __repr__(self) -> str:
        span = f"{self.t[0]:g}..{self.t[-1]:g} s" if self.t.size else "empty"
        return f"Recording({self.source}, {self.t.size} samples, {span}, signals {list(self.names)})"

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(f"{self.source}: no signal '{name}' (signals: {', '.join(self.names)})")
        return self.values[:, self.names.index(name)]

    @property
    def period(self) -> float:
        """Median sample period (s)."""
        return float(np.median(np.diff(self.t))) if self.t.size > 1 else math.nan

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    def place(self, i: int) -> str:
        return self.places(i) if self.places is not None else f"sample {i}"

    def where(self, i: int) -> str:
        """``FILE:LINE`` for a text file's row, ``FILE: topic ... message k`` otherwise."""
        pl = self.place(i)
        return f"{self.source}:{pl[5:]}" if pl.startswith("line ") else f"{self.source}: {pl}"

    def select(self, names: Sequence[str]) -> "Recording":
        """The same recording with only ``names`` (in that order)."""
        for n in names:
            if n not in self.names:
                raise RecordingError(f"no signal '{n}' (signals: {', '.join(self.names)})", where=self.source)
        idx = [self.names.index(n) for n in names]
        return Recording(self.t, self.values[:, idx], tuple(names), tuple(self.units[i] for i in idx),
                         self.source, self.places)

    def shifted(self, offset: float) -> "Recording":
        """Time stamps minus ``offset`` (s): ``shifted(rec.t[0])`` starts at 0."""
        return Recording(self.t - offset, self.values, self.names, self.units, self.source, self.places)

    # -- checks --------------------------------------------------------------------
    def checked(self, *, max_gap: float | None = None) -> "Recording":
        """This recording, or :class:`RecordingError` naming the first bad place.

        ``max_gap`` (s): the longest allowed interval between two stamps; default
        five times the median period. ``math.inf`` allows any gap.
        """
        src, t, v = self.source, self.t, self.values
        if t.ndim != 1 or v.ndim != 2 or v.shape[0] != t.size:
            raise RecordingError(f"time and values disagree in length ({t.shape} vs {v.shape})", where=src)
        if t.size < 2:
            raise RecordingError(f"needs at least two samples, got {t.size}", where=src)
        for n in self.names:
            if not isinstance(n, str) or not re.match(r"^[A-Za-z_][A-Za-z_0-9]*$", n):
                raise RecordingError(f"signal name {n!r} is not an identifier", where=src)
        bad = ~np.isfinite(t)
        if bad.any():
            i = int(np.argmax(bad))
            raise RecordingError(f"time stamp is {float(t[i])}", where=self.where(i))
        bad = ~np.isfinite(v)
        if bad.any():
            i, j = (int(a[0]) for a in np.nonzero(bad))
            raise RecordingError(f"'{self.names[j]}' is {float(v[i, j])} (t = {t[i]:.6g} s)", where=self.where(i))
        dt = np.diff(t)
        if (dt <= 0).any():
            i = int(np.argmax(dt <= 0)) + 1
            what = "repeats" if dt[i - 1] == 0 else "goes back from"
            raise RecordingError(
                f"time stamps not increasing: t = {t[i]:.9g} s {what} {t[i - 1]:.9g} s", where=self.where(i)
            )
        limit = 5.0 * float(np.median(dt)) if max_gap is None else float(max_gap)
        if dt.max() > limit:
            i = int(np.argmax(dt)) + 1
            raise RecordingError(
                f"gap of {dt[i - 1]:.6g} s after t = {t[i - 1]:.9g} s "
                f"(median period {np.median(dt):.3g} s; allowed {limit:.3g} s: set max_gap to accept it)", where=self.where(i)
            )
        return self


# ---------------------------------------------------------------------------
# tables: CSV/TSV and NPZ
# ---------------------------------------------------------------------------

_TIME_NAMES = ("t", "time", "stamp", "timestamp", "t_s")


def _parse_header(cells: list[str], where: str) -> tuple[list[str], list[str]]:
    names, units = [], []
    for c in cells:
        m = _HEADER_UNIT.match(c)
        if not m:
            raise RecordingError(f"header cell {c.strip()!r} is not 'name' or 'name [unit]'", where=where)
        names.append(m.group(1))
        units.append(m.group(2) or "")
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise RecordingError(f"header names {sorted(dup)} more than once", where=where)
    return names, units


def _sniff(line: str) -> str | None:
    for d in (",", ";", "\t"):
        if d in line:
            return d
    return None  # whitespace


def _read_text(path: Path) -> tuple[list[str], list[str], np.ndarray, Any]:
    src = str(path)
    with open(path, "rb") as fh:
        head_lines = []
        for _ in range(200):
            raw = fh.readline()
            if not raw:
                break
            head_lines.append(raw)
            if raw.strip() and not raw.lstrip().startswith(b"#"):
                break
    header_no = len(head_lines)
    if not head_lines or not head_lines[-1].strip() or head_lines[-1].lstrip().startswith(b"#"):
        raise RecordingError("no header line (expected names such as 't,f_t,tau,f_n')", where=src)
    try:
        header = head_lines[-1].decode("utf-8").strip()
    except UnicodeDecodeError:
        raise RecordingError(f"{src}:{header_no}: header is not UTF-8 text") from None
    delim = _sniff(header)
    cells = header.split(delim) if delim else header.split()
    names, units = _parse_header([c.strip().strip('"') for c in cells], f"{src}:{header_no}")
    data = _read_fast(path, header_no, delim, len(names))
    if data is not None:
        return names, units, data, _line_place(path, header_no)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "no data": reported below as one line
            data = np.loadtxt(path, delimiter=delim, skiprows=header_no, comments="#", ndmin=2, dtype=float,
                              encoding="utf-8")
    except ValueError:
        raise RecordingError(_first_bad_line(path, header_no, delim, len(names))) from None
    except UnicodeDecodeError:
        raise RecordingError(f"not UTF-8 text after line {header_no}", where=src) from None
    if data.size == 0:
        raise RecordingError(f"no data rows after the header (line {header_no})", where=src)
    if data.shape[1] != len(names):
        raise RecordingError(f"{src}:{header_no}: {len(names)} header names for {data.shape[1]} columns of data")

    return names, units, data, _line_place(path, header_no)


def _first_bad_line(path: Path, header_no: int, delim: str | None, ncol: int) -> str:
    """``FILE:LINE: problem`` for the first data line that is not ``ncol`` numbers."""
    with open(path, "rb") as fh:
        for line_no, raw in enumerate(fh, start=1):
            if line_no <= header_no:
                continue
            s = raw.decode("utf-8", errors="replace").strip()
            if not s or s.startswith("#"):
                continue
            cells = s.split(delim) if delim else s.split()
            if len(cells) != ncol:
                return f"{path}:{line_no}: {len(cells)} values for {ncol} columns"
            for k, c in enumerate(cells):
                try:
                    float(c)
                except ValueError:
                    return f"{path}:{line_no}: column {k + 1}: {c.strip()[:40]!r} is not a number"
    return f"{path}: cannot be read as a table of numbers"


def _line_place(path: Path, header_no: int):
    def place(i: int) -> str:
        # exact line of data row i (comment or blank lines may sit between rows)
        return f"line {_data_line(path, header_no, i)}"

    return place


def _read_fast(path: Path, header_no: int, delim: str | None, ncol: int) -> np.ndarray | None:
    """The numbers of a plain delimited table by pyarrow's CSV reader, else None.

    Any irregularity (comments, whitespace delimiters, a non-number) returns None and
    the exact, slower reader finds and names the line.
    """
    if delim is None:
        return None
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv

        opts = pacsv.ReadOptions(skip_rows=header_no, autogenerate_column_names=True)
        conv = pacsv.ConvertOptions(column_types={f"f{i}": pa.float64() for i in range(ncol)})
        tbl = pacsv.read_csv(path, read_options=opts, parse_options=pacsv.ParseOptions(delimiter=delim), convert_options=conv)
    except Exception:  # malformed for the fast path: the exact reader reports it
        return None
    if tbl.num_columns != ncol or tbl.num_rows == 0:
        return None
    cols = [tbl.column(i).to_numpy(zero_copy_only=False) for i in range(ncol)]
    return np.column_stack(cols).astype(float, copy=False)


def _data_line(path: Path, header_no: int, i: int) -> int:
    with open(path, "rb") as fh:
        for _ in range(header_no):
            fh.readline()
        line, k = header_no, -1
        for raw in fh:
            line += 1
            s = raw.strip()
            if s and not s.startswith(b"#"):
                k += 1
                if k == i:
                    return line
    return line


def _read_npz(path: Path) -> tuple[list[str], list[str], np.ndarray, Any]:
    src = str(path)
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:  # zip/format errors of every kind: one line
        raise RecordingError(f"not a readable NPZ file ({type(exc).__name__}: {_one_line(exc, 120)})", where=src) from None
    with z:
        keys = list(z.files)
        cols, names = [], []
        for k in keys:
            a = z[k]
            if a.dtype.kind not in "fiu" or a.ndim != 1:
                continue  # metadata arrays (e.g. unit strings) are skipped
            names.append(k)
            cols.append(a.astype(float))
        units = [""] * len(names)
        if "units" in keys and z["units"].dtype.kind == "U":
            ulist = [str(u) for u in z["units"]]
            if len(ulist) == len(names):
                units = ulist
    if not names:
        raise RecordingError("no 1-D numeric arrays (expected one per signal, e.g. t, f_t, tau, f_n)", where=src)
    sizes = {len(c) for c in cols}
    if len(sizes) != 1:
        raise RecordingError(f"arrays of different lengths ({dict(zip(names, map(len, cols)))})", where=src)
    return names, units, np.column_stack(cols), lambda i: f"row {i}"


def read_table(path: str | os.PathLike, *, time: str | None = None, columns: Sequence[str] | None = None,
               units: Mapping[str, str] | None = None, max_gap: float | None = None,
               rename: Mapping[str, str] | None = None) -> Recording:
    """Read a CSV/TSV/whitespace table (``.csv``, ``.tsv``, ``.txt``) or an ``.npz``.

    Parameters
    ----------
    path : path
        The file. Text files have one header line of names, optionally with units
        (``t [s], f_t [N], tau [N*mm], f_n [N]``), ``#`` comment lines allowed; the
        delimiter (``,`` ``;`` tab or spaces) is taken from the header. NPZ files
        hold one 1-D array per signal.
    time : str, optional
        Name of the time column (s, or the unit in its header); default the first
        of ``t``, ``time``, ``stamp``, ``timestamp``.
    columns : sequence of str, optional
        Signals to keep (default: every column but time), in this order.
    units : mapping, optional
        Unit of a column when the file does not say (``{"tau": "N*mm"}``); values are
        converted to SI. A unit in the header and a different one here is an error.
    max_gap : float, optional
        See :meth:`Recording.checked`.
    rename : mapping, optional
        File column name -> signal name (alternative spellings, e.g. ``{"Fn": "f_n"}``).

    Raises
    ------
    RecordingError
        One line naming the file and line/row: unreadable file, bad header, a
        non-number, NaN, non-increasing stamps, a gap, an unknown unit or column.
    """
    p = Path(path)
    src = str(p)
    if not p.exists():
        raise RecordingError("no such file", where=src)
    if not p.is_file():
        raise RecordingError("not a regular file", where=src)
    reader = _read_npz if p.suffix.lower() == ".npz" else _read_text
    names, file_units, data, place = reader(p)
    if rename:
        names = [rename.get(n, n) for n in names]
    tname, keep = _time_and_columns(names, time, columns, src)
    given = dict(units or {})
    for c in given:
        if c not in names:
            raise RecordingError(f"unit given for '{c}', which is not a column (columns: {', '.join(names)})", where=src)

    def column(name: str) -> tuple[np.ndarray, str]:
        i = names.index(name)
        return _si_column(data[:, i], name, file_units[i], given.get(name), src)

    t, _ = column(tname)
    cols = [column(c) for c in keep]
    rec = Recording(t, np.column_stack([c for c, _ in cols]) if cols else np.zeros((t.size, 0)),
                    tuple(keep), tuple(u for _, u in cols), src, place)
    return rec.checked(max_gap=max_gap)


def _time_and_columns(names: list[str], time: str | None, columns: Sequence[str] | None,
                      src: str) -> tuple[str, list[str]]:
    """The time column (``time``, else the first of the usual names) and the kept columns."""
    tname = time or next((n for n in _TIME_NAMES if n in names), None)
    if tname is None or tname not in names:
        raise RecordingError(f"no time column {time or ' / '.join(_TIME_NAMES)!r} (columns: {', '.join(names)})",
                             where=src)
    keep = list(columns) if columns is not None else [n for n in names if n != tname]
    for c in keep:
        if c not in names:
            raise RecordingError(f"no column '{c}' (columns: {', '.join(names)})", where=src)
    return tname, keep


def _si_column(values: np.ndarray, name: str, file_unit: str, given_unit: str | None,
               src: str) -> tuple[np.ndarray, str]:
    """A column in SI and its SI unit, from the header's unit or the one given (both: they must agree)."""
    if file_unit and given_unit and to_si(file_unit, where=src) != to_si(given_unit, where=src):
        raise RecordingError(f"column '{name}' is in {file_unit} by its header but {given_unit} was given", where=src)
    u = given_unit or file_unit
    if not u:
        return values, "1"
    factor, si = to_si(u, where=f"{src}: column '{name}'")
    return values * factor, si


# ---------------------------------------------------------------------------
# ROS bags
# ---------------------------------------------------------------------------

_AXES = {"x": 0, "y": 1, "z": 2}


def _stamp(msg: Any, t_recv_ns: int, use_header: bool) -> float:
    h = getattr(msg, "header", None)
    if use_header and h is not None:
        s = h.stamp
        return float(getattr(s, "sec", getattr(s, "secs", 0))) + 1e-9 * float(getattr(s, "nanosec", getattr(s, "nsecs", 0)))
    return 1e-9 * float(t_recv_ns)


def _wrench_row(msg: Any, normal: int, tangential: str) -> tuple[float, float, float]:
    w = getattr(msg, "wrench", msg)
    f = (w.force.x, w.force.y, w.force.z)
    tq = (w.torque.x, w.torque.y, w.torque.z)
    tang = [f[i] for i in range(3) if i != normal]
    if tangential == "norm":
        ft = math.hypot(tang[0], tang[1])
    else:
        ft = f[_AXES[tangential]]
    return ft, tq[normal], abs(f[normal])


def _open_bag(path: Path):
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:  # declared dependency: say so plainly if it is missing
        raise RecordingError(f"reading bags needs the 'rosbags' package ({exc})", where=path) from None
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def read_bag(
    path: str | os.PathLike,
    *,
    wrench_topic: str | None = None,
    array_topic: str | None = None,
    layout: Sequence[str] = ("f_t", "tau", "f_n"),
    omega_topic: str | None = None,
    normal_axis: str = "z",
    tangential: str = "norm",
    header_stamps: bool = True,
    units: Mapping[str, str] | None = None,
    max_gap: float | None = None,
    progress: Any = None,
) -> Recording:
    """Read a tactile wrench stream from a ROS 1 bag or a ROS 2 bag folder.

    Exactly one of ``wrench_topic`` (``geometry_msgs/WrenchStamped`` or
    ``geometry_msgs/Wrench``) and ``array_topic`` (``std_msgs/Float64MultiArray``
    whose ``data`` holds the signals named by ``layout``, e.g. ``f_t, tau, f_n``)
    gives the signals ``f_t`` (N), ``tau`` (N·m), ``f_n`` (N).

    Parameters
    ----------
    normal_axis : {"x", "y", "z"}
        Sensor axis along the grasp normal: ``f_n = |F_n|``, ``tau`` the torque
        about it (signed, right-handed about the normal pointing into the object).
    tangential : {"norm", "x", "y", "z"}
        ``f_t`` as the norm of the tangential force (default; c̃'s side then comes
        from the torque's sign alone) or one signed axis.
    omega_topic : str, optional
        Ground-truth rotational velocity: ``std_msgs/Float64`` (rad/s),
        ``geometry_msgs/TwistStamped`` or ``Twist`` (angular component about
        ``normal_axis``); resampled (linear) onto the wrench stamps as ``omega``.
    header_stamps : bool
        Use the message header stamps where the type has one (default), else the
        bag's receive times.
    units : mapping, optional
        Units of the array layout's entries when not SI (``{"tau": "N*mm"}``).
    progress : callable, optional
        Called as ``progress(done, total)`` while messages are read.
    """
    p = Path(path)
    src = str(p)
    _check_bag_request(p, wrench_topic, array_topic, normal_axis, tangential)
    topic = wrench_topic or array_topic
    reader = _opened_bag(p)
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        _check_topics(topics, topic, omega_topic, "wrench" if wrench_topic else "array", src)
        t, rows = _read_stream(reader, topic, src, normal=_AXES[normal_axis], tangential=tangential,
                               array_layout=None if wrench_topic else list(layout), header_stamps=header_stamps,
                               progress=progress)
        names = ["f_t", "tau", "f_n"] if wrench_topic else list(layout)
        values = np.asarray(rows, dtype=float).reshape(len(rows), len(names))
        out_units = ["N", "N*m", "N"] if wrench_topic else ["1"] * len(names)
        if array_topic:
            _array_to_si(values, names, out_units, units, f"{src}: topic '{topic}'")
        if omega_topic:
            tw, w = _read_omega(reader, omega_topic, topics[omega_topic], src, _AXES[normal_axis], header_stamps)
            if tw.size < 2 or tw[0] > t[0] + 1e-6 or tw[-1] < t[-1] - 1e-6:
                raise RecordingError(f"topic '{omega_topic}' does not cover the wrench stream's time range", where=src)
            values = np.column_stack([values, np.interp(t, tw, w)])
            names.append("omega")
            out_units.append("rad/s")
    finally:
        reader.close()
    places = (lambda i, _tp=topic: f"topic '{_tp}' message {i}")
    return Recording(np.asarray(t, dtype=float), values, tuple(names), tuple(out_units), src, places).checked(max_gap=max_gap)


def _check_bag_request(p: Path, wrench_topic: str | None, array_topic: str | None, normal_axis: str,
                       tangential: str) -> None:
    """The arguments of :func:`read_bag`, checked before the bag is opened."""
    src = str(p)
    if not p.exists():
        raise RecordingError("no such bag", where=src)
    if (wrench_topic is None) == (array_topic is None):
        raise RecordingError("give exactly one of a wrench topic and an array topic", where=src)
    if normal_axis not in _AXES:
        raise RecordingError(f"normal axis must be x, y or z, got {normal_axis!r}", where=src)
    if tangential != "norm" and (tangential not in _AXES or tangential == normal_axis):
        raise RecordingError(f"tangential must be 'norm' or an axis other than the normal, got {tangential!r}", where=src)


def _opened_bag(p: Path):
    """The bag's reader, opened; an unreadable bag is a RecordingError (rosbags raises its own)."""
    try:
        reader = _open_bag(p)
        reader.open()
    except RecordingError:
        raise
    except Exception as exc:  # rosbags raises its own errors for unreadable bags
        raise RecordingError(f"not a readable ROS bag ({type(exc).__name__}: {_one_line(exc, 160)})",
                             where=str(p)) from None
    return reader


def _check_topics(topics: Mapping[str, str], topic: str, omega_topic: str | None, kind: str, src: str) -> None:
    """The topics read are in the bag, ``topic`` of the message type ``kind`` ("wrench" or "array") needs."""
    for tp in [topic] + ([omega_topic] if omega_topic else []):
        if tp not in topics:
            listing = ", ".join(f"{k} ({v})" for k, v in sorted(topics.items())) or "none"
            raise RecordingError(f"no topic '{tp}' (topics: {listing})", where=src)
    mtype = topics[topic]
    if kind == "wrench" and mtype not in ("geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Wrench"):
        raise RecordingError(f"topic '{topic}' is {mtype}, expected geometry_msgs/WrenchStamped or Wrench", where=src)
    if kind == "array" and mtype != "std_msgs/msg/Float64MultiArray":
        raise RecordingError(f"topic '{topic}' is {mtype}, expected std_msgs/Float64MultiArray", where=src)


def _array_to_si(values: np.ndarray, names: list[str], out_units: list[str], units: Mapping[str, str] | None,
                 where: str) -> None:
    """An array layout's columns converted to SI in place (``units`` given, else the usual
    unit of a known signal name); ``out_units`` receives the SI units."""
    for k, n in enumerate(names):
        u = (units or {}).get(n) or {"f_t": "N", "tau": "N*m", "f_n": "N", "omega": "rad/s"}.get(n, "")
        if u:
            factor, si = to_si(u, where=f"{where} '{n}'")
            values[:, k] *= factor
            out_units[k] = si


def _fast_wrench(raws: list[bytes], ros2: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """Header stamps and the 6 wrench numbers of WrenchStamped messages, vectorised.

    Valid when every message has the same length (one frame_id), which a sensor
    driver's stream has; ``None`` otherwise (the caller deserialises one by one).
    Layouts: ROS 1 = seq u32, stamp u32 u32, frame_id u32 + bytes, 6 packed f64;
    ROS 2 CDR = 4-byte encapsulation, stamp i32 u32, frame_id u32 + bytes + NUL,
    6 f64 aligned to 8 from the end of the encapsulation.
    """
    if not raws or len({len(r) for r in raws}) != 1:
        return None
    buf = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), len(raws[0]))
    first = raws[0]
    if ros2:
        if first[1] != 1:  # big-endian CDR: rare; take the general path
            return None
        base, n_id = 4, int.from_bytes(first[12:16], "little")
        off = 16 + n_id
        off = base + ((off - base + 7) // 8) * 8
        sec = buf[:, 4:8].copy().view("<i4")[:, 0].astype(float)
    else:
        n_id = int.from_bytes(first[12:16], "little")
        off = 16 + n_id
        sec = buf[:, 4:8].copy().view("<u4")[:, 0].astype(float)
    if off + 48 != len(first):
        return None
    nsec = buf[:, 8:12].copy().view("<u4")[:, 0].astype(float)
    wrench = buf[:, off:off + 48].copy().view("<f8")
    return sec + 1e-9 * nsec, wrench


def _read_stream(reader, topic, src, *, normal, tangential, array_layout, header_stamps, progress):
    conns = [c for c in reader.connections if c.topic == topic]
    total = sum(c.msgcount for c in conns)
    if array_layout is None and conns[0].msgtype == "geometry_msgs/msg/WrenchStamped" and header_stamps:
        raws = []
        for k, (_, _, raw) in enumerate(reader.messages(connections=conns)):
            raws.append(raw)
            if progress is not None and k % 50000 == 0:
                progress(k, total)
        fast = _fast_wrench(raws, bool(getattr(reader, "is2", False)))
        if fast is not None:
            ts, w = fast
            check = reader.deserialize(raws[-1], conns[0].msgtype)  # the layout read agrees with rosbags'
            if _wrench_row(check, normal, tangential) == _rows_of(w[-1:], normal, tangential)[0]:
                return list(ts), _rows_of(w, normal, tangential)
    t, rows = [], []
    for k, (conn, stamp, raw) in enumerate(reader.messages(connections=conns)):
        try:
            msg = reader.deserialize(raw, conn.msgtype)
        except Exception as exc:
            raise RecordingError(f"topic '{topic}' message {k}: cannot be decoded ({_one_line(exc, 120)})", where=src) from None
        t.append(_stamp(msg, stamp, header_stamps))
        if array_layout is None:
            rows.append(_wrench_row(msg, normal, tangential))
        else:
            d = np.asarray(msg.data, dtype=float)
            if d.size != len(array_layout):
                raise RecordingError(
                    f"topic '{topic}' message {k}: {d.size} values for the layout {', '.join(array_layout)}", where=src
                )
            rows.append(d)
        if progress is not None and k % 50000 == 0:
            progress(k, total)
    if not rows:
        raise RecordingError(f"topic '{topic}' has no messages", where=src)
    return t, rows


def _rows_of(w: np.ndarray, normal: int, tangential: str) -> list[tuple[float, float, float]]:
    """(f_t, tau, f_n) rows from an (n, 6) array [force xyz, torque xyz] (as _wrench_row)."""
    tang = [i for i in range(3) if i != normal]
    if tangential == "norm":
        ft = np.hypot(w[:, tang[0]], w[:, tang[1]])
    else:
        ft = w[:, _AXES[tangential]]
    return list(zip(ft.tolist(), w[:, 3 + normal].tolist(), np.abs(w[:, normal]).tolist()))


def _read_omega(reader, topic, mtype, src, normal, header_stamps):
    conns = [c for c in reader.connections if c.topic == topic]
    tw, w = [], []
    for conn, stamp, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        if mtype == "std_msgs/msg/Float64":
            val = float(msg.data)
        elif mtype in ("geometry_msgs/msg/TwistStamped", "geometry_msgs/msg/Twist"):
            ang = getattr(msg, "twist", msg).angular
            val = float((ang.x, ang.y, ang.z)[normal])
        else:
            raise RecordingError(f"topic '{topic}' is {mtype}, expected std_msgs/Float64 or geometry_msgs/TwistStamped", where=src)
        tw.append(_stamp(msg, stamp, header_stamps))
        w.append(val)
    tw_a, w_a = np.asarray(tw, dtype=float), np.asarray(w, dtype=float)
    order = np.argsort(tw_a, kind="stable")
    return tw_a[order], w_a[order]


def plausible_wrench(rec: Recording, *, radius_max: float = 0.02) -> None:
    """Refuse a wrench stream whose magnitudes say the units are wrong.

    A fingertip contact of radius at most ``radius_max`` (m) cannot carry a
    torque above ``f_n·radius_max`` times a friction coefficient of a few: a
    torque hundreds of times larger is N·mm read as N·m; a normal force above
    1000 N is not a fingertip's.
    """
    if "f_n" in rec:
        fn = np.abs(rec["f_n"])
        if fn.max() > 1000.0:
            i = int(np.argmax(fn))
            raise RecordingError(f"f_n = {fn[i]:.4g} N is not a fingertip force: wrong unit (mN?)", where=rec.where(i))
    if "tau" in rec and "f_n" in rec:
        tau, fn = np.abs(rec["tau"]), np.abs(rec["f_n"])
        bound = 3.0 * radius_max * np.maximum(fn, 0.5)
        i = int(np.argmax(tau - bound))
        if tau[i] > 10.0 * bound[i]:
            raise RecordingError(
                f"|tau| = {tau[i]:.4g} N*m at f_n = {fn[i]:.3g} N exceeds what a "
                f"{1000 * radius_max:g} mm contact can carry ({bound[i]:.3g} N*m): is the torque in N*mm? "
                "(give its unit, e.g. tau=N*mm)", where=rec.where(i)
            )


def as_recording(value: Any, *, name: str = "u", source: str = "<array>") -> Recording:
    """A recording from what ``simulate(inputs=...)`` accepts for one signal.

    ``value`` is a :class:`Recording` with one column, a pair ``(t, y)`` of equal
    length, or a 2-column array ``[[t, y], ...]``.
    """
    if isinstance(value, Recording):
        if len(value.names) != 1:
            raise RecordingError(f"a recording for one input must have one signal, has {list(value.names)}", where=source)
        return value.checked()
    if isinstance(value, tuple) and len(value) == 2:
        t, y = value
        return Recording.from_arrays(t, {name: y}, source=source).checked()
    a = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else None
    if a is not None and a.ndim == 2 and a.shape[1] == 2:
        return Recording.from_arrays(a[:, 0], {name: a[:, 1]}, source=source).checked()
    raise RecordingError(f"expected (t, values), a 2-column array or a Recording, got {type(value).__name__}", where=source)


def write_table(path: str | os.PathLike, columns: Mapping[str, np.ndarray], units: Mapping[str, str] | None = None) -> Path:
    """Write named columns as CSV with a ``name [unit]`` header (numbers round-trip exactly).

    ``read_table`` reads the file back to the same float64 values.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    units = dict(units or {})
    names = [f"{n} [{units[n]}]" if units.get(n) and units[n] != "1" else n for n in columns]
    tbl = pa.table({h: np.asarray(v, dtype=float) for h, v in zip(names, columns.values())})
    p = Path(path)
    pacsv.write_csv(tbl, p, write_options=pacsv.WriteOptions(quoting_style="needed"))
    return p


def write_wrench_bag(path: str | os.PathLike, rec: Recording, *, topic: str = "/tactile/wrench", ros: int = 2,
                     omega_topic: str | None = None, normal_axis: str = "z", frame_id: str = "fingertip") -> Path:
    """Write ``f_t``, ``tau``, ``f_n`` (and ``omega``) of ``rec`` as a ROS bag.

    ``geometry_msgs/WrenchStamped`` on ``topic`` (f_t along the first tangential
    axis, f_n and tau along/about ``normal_axis``), ``std_msgs/Float64`` on
    ``omega_topic``; header stamps and receive times are ``rec.t``. ``ros`` 1 writes
    a ``.bag`` file, 2 a bag folder (SQLite3 storage). For tests and for feeding
    simulated runs to a ROS pipeline.
    """
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    store = get_typestore(Stores.ROS1_NOETIC if ros == 1 else Stores.ROS2_HUMBLE)
    T = store.types
    n_ax = _AXES[normal_axis]
    t_ax = [i for i in range(3) if i != n_ax][0]
    Time = T["builtin_interfaces/msg/Time"]
    Header, Vec = T["std_msgs/msg/Header"], T["geometry_msgs/msg/Vector3"]
    Wrench, WrenchStamped, Float64 = T["geometry_msgs/msg/Wrench"], T["geometry_msgs/msg/WrenchStamped"], T["std_msgs/msg/Float64"]

    def header(t: float, seq: int):
        sec = int(math.floor(t))
        stamp = Time(sec=sec, nanosec=int(round((t - sec) * 1e9)))
        return Header(seq=seq, stamp=stamp, frame_id=frame_id) if ros == 1 else Header(stamp=stamp, frame_id=frame_id)

    def vec(i: int, v: float):
        xyz = [0.0, 0.0, 0.0]
        xyz[i] = float(v)
        return Vec(x=xyz[0], y=xyz[1], z=xyz[2])

    if ros == 1:
        from rosbags.rosbag1 import Writer

        writer, ser = Writer(p), store.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        writer, ser = Writer(p, version=8), store.serialize_cdr
    ft, tau, fn = rec["f_t"], rec["tau"], rec["f_n"]
    with writer:
        cw = writer.add_connection(topic, WrenchStamped.__msgtype__, typestore=store)
        co = writer.add_connection(omega_topic, Float64.__msgtype__, typestore=store) if omega_topic else None
        for k, t in enumerate(rec.t):
            force = vec(t_ax, ft[k])
            force = Vec(x=force.x + (fn[k] if n_ax == 0 else 0.0), y=force.y + (fn[k] if n_ax == 1 else 0.0),
                        z=force.z + (fn[k] if n_ax == 2 else 0.0))
            msg = WrenchStamped(header=header(float(t), k), wrench=Wrench(force=force, torque=vec(n_ax, tau[k])))
            stamp_ns = int(round(float(t) * 1e9))
            writer.write(cw, stamp_ns, ser(msg, WrenchStamped.__msgtype__))
            if co is not None:
                writer.write(co, stamp_ns, ser(Float64(data=float(rec["omega"][k])), Float64.__msgtype__))
    return p
