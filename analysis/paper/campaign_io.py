"""Sliding-campaign data: the CSV format, its loader and writer (no simulation here).

A *campaign* is what the paper's Section 4 collects on its bench (Figure 4): many
sliding manoeuvres, each a time series of the normal force f_n, the friction force
f_t and torque tau measured at the fingertip, and the ground-truth sliding velocity
omega about the centre of rotation (CoR). :mod:`slipsim.analysis.paper.identification`
fits the observer's parameters to such data (eqs. (32)-(33));
:mod:`slipsim.analysis.paper.campaign` simulates one.

File format (CSV, one row per sample)::

    # optional comment lines; "# key = number" lines are kept as metadata
    t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]
    0.000,0,2.5,0.0012,0.0000031,0.0
    0.002,0,2.5,0.0013,0.0000029,0.0
    ...

* Delimiter: comma, semicolon or tab (taken from the header row); the decimal
  mark is a point.
* Every column name carries its unit in brackets (``manoeuvre`` is a count and
  takes none, or ``[-]``). Columns may come in any order; extra columns are ignored.
  Accepted spellings of the names (case-insensitive) are in :data:`ALIASES`
  (``time``, ``trial``, ``fn``, ``torque``, ``w`` ...). A few scaled units are
  converted to SI on load (``ms``, ``mN``, ``N*mm``, ``mN*m``, ``deg/s``);
  anything else is an error.
* ``manoeuvre`` is an integer id; the rows of a manoeuvre are contiguous and its
  time strictly increases (it may restart between manoeuvres). The identification
  runs the observer block at a fixed rate, so it needs a uniform sample period
  (within 5 %); the loader itself accepts any increasing clock.
* ``omega`` is the ground truth (rad/s, about the CoR, as the slider state of
  (1)-(2)); ``f_t``/``tau`` are the measured friction wrench in the contact frame
  (the inputs of (13)-(16), (20)): ``tau`` about the contact centre, ``f_t`` the
  signed tangential force. A 2-D force (``f_x``, ``f_y``) is not reduced
  silently: the error says how (README, "Real sliding data").

Every problem with a file raises a one-line ``ValueError`` that names the file,
and where it applies the line and the column.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slipsim.blocks.units import spelling_to_si, spellings_of

__all__ = [
    "PARAM_NAMES",
    "ALIASES",
    "COLUMNS",
    "Campaign",
    "load_campaign",
    "save_campaign",
    "parse_header",
    "sniff_delimiter",
]

#: Parameters the paper identifies (Table 1 order; its "σ1" in P is σ0); a synthetic
#: campaign stores its truth as ``# truth.<name> = value`` metadata.
PARAM_NAMES = ("mu", "beta_a", "sigma0", "sigma_z", "delta", "gamma")

#: The required columns: name -> SI unit (None: dimensionless count).
COLUMNS: dict[str, str | None] = {
    "t": "s",
    "manoeuvre": None,
    "f_n": "N",
    "f_t": "N",
    "tau": "N*m",
    "omega": "rad/s",
}

# Accepted spellings of each SI unit, and scaled units converted to SI on load.
#: Accepted spellings of the column names (lower case), besides the names themselves.
ALIASES: dict[str, tuple[str, ...]] = {
    "t": ("time", "timestamp"),
    "manoeuvre": ("maneuver", "manoeuver", "maneuvre", "trial", "run", "manoeuvre_id", "maneuver_id"),
    "f_n": ("fn", "normal_force", "force_n"),
    "f_t": ("ft", "tangential_force", "force_t"),
    "tau": ("torque", "tau_z", "m_z", "mz"),
    "omega": ("w", "omega_z", "sliding_velocity", "angular_velocity"),
}
_CANONICAL = {a: k for k, v in ALIASES.items() for a in (k, *v)}
_DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab"}

_HEADER_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")
_META_RE = re.compile(r"^#\s*([A-Za-z_][A-Za-z0-9_.]*)\s*=\s*(\S+)\s*$")


@dataclass
class Campaign:
    """A loaded (or generated) sliding campaign, in SI units.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s); strictly increasing within each manoeuvre.
    manoeuvre : ndarray of int, shape (N,)
        Manoeuvre id of each sample (contiguous blocks).
    f_n, f_t, tau : ndarray, shape (N,)
        Measured normal force (N), friction force (N) and torque (N·m).
    omega : ndarray, shape (N,)
        Ground-truth sliding velocity about the CoR (rad/s).
    starts : ndarray of int64, shape (M + 1,)
        Row offsets: manoeuvre ``j`` is rows ``starts[j]:starts[j+1]``.
    meta : dict
        Numeric metadata from ``# key = value`` comment lines (e.g. the true
        parameters ``truth.mu`` of a synthetic campaign, ``seed``).
    source : str
        Where it came from (file name), for messages.
    """

    t: np.ndarray
    manoeuvre: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    tau: np.ndarray
    omega: np.ndarray
    starts: np.ndarray
    meta: dict[str, float] = field(default_factory=dict)
    source: str = "<campaign>"

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_manoeuvres(self) -> int:
        return int(self.starts.size - 1)

    def truth(self) -> dict[str, float] | None:
        """The true parameters stored as ``truth.<name>`` metadata, or None."""
        tr = {k[len("truth."):]: v for k, v in self.meta.items() if k.startswith("truth.")}
        return tr or None

    def subset(self, manoeuvres) -> "Campaign":
        """A campaign with only the manoeuvres of the given indices (0..M-1)."""
        idx = np.asarray(list(manoeuvres), dtype=np.int64)
        if idx.size == 0:
            raise ValueError("subset: no manoeuvres selected")
        if idx.min() < 0 or idx.max() >= self.n_manoeuvres:
            raise ValueError(f"subset: manoeuvre index out of range 0..{self.n_manoeuvres - 1}")
        rows = np.concatenate([np.arange(self.starts[j], self.starts[j + 1]) for j in idx])
        lengths = self.starts[idx + 1] - self.starts[idx]
        starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        return Campaign(
            t=self.t[rows], manoeuvre=self.manoeuvre[rows], f_n=self.f_n[rows], f_t=self.f_t[rows],
            tau=self.tau[rows], omega=self.omega[rows], starts=starts, meta=dict(self.meta),
            source=self.source,
        )


def _norm_unit(u: str) -> str:
    return " ".join(u.strip().lower().replace("⋅", "·").split())


def sniff_delimiter(line: str) -> str:
    """The delimiter of a header row: tab, semicolon or comma (the first that splits it)."""
    for d in ("\t", ";", ","):
        if d in line:
            return d
    return ","


def parse_header(line: str, where: str = "<campaign>", delimiter: str = ",") -> tuple[dict[str, int], dict[str, float]]:
    """Parse the header row: column indices and SI scale factors of the required columns.

    Parameters
    ----------
    line : str
        The header row, e.g. ``t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]``.
    where : str
        File name (and line) for the error messages.
    delimiter : str
        Cell separator (``,``, ``;`` or a tab).

    Returns
    -------
    index : dict
        Column name -> position in the row.
    scale : dict
        Column name -> factor that converts the file's unit to SI.

    Raises
    ------
    ValueError
        A required column missing or given twice, a unit missing, unknown or of
        the wrong dimension.
    """
    index: dict[str, int] = {}
    scale: dict[str, float] = {}
    cells = [c.strip().strip('"') for c in line.rstrip("\r\n").split(delimiter)]
    seen_as: dict[str, str] = {}
    for pos, cell in enumerate(cells):
        m = _HEADER_RE.match(cell)
        if not m:
            continue  # an extra column with a free-form name: ignored
        spelled, unit = m.group(1), m.group(2)
        name = _CANONICAL.get(spelled.lower())
        if name is None:
            continue
        if name in index:
            raise ValueError(f"{where}: column '{name}' appears twice in the header "
                             f"(as '{seen_as[name]}' and '{spelled}')")
        seen_as[name] = spelled
        factor = _unit_factor(name, unit, where)
        index[name] = pos
        scale[name] = factor
    missing = [n for n in COLUMNS if n not in index]
    if missing:
        raise ValueError(_missing_columns(missing, cells, line, where))
    return index, scale


def _unit_factor(name: str, unit: str | None, where: str) -> float:
    """The factor from the header's unit of column ``name`` to SI (one-line ValueError if wrong)."""
    si = COLUMNS[name]
    if si is None:
        if unit is not None and _norm_unit(unit) not in ("", "-", "1"):
            raise ValueError(f"{where}: column '{name}' is a count and takes no unit, got [{unit}]")
        return 1.0
    if unit is None or not unit.strip():
        raise ValueError(f"{where}: column '{name}' has no unit; write '{name} [{si}]'")
    hit = spelling_to_si(unit, ignore_case=True)  # the one table of spellings (blocks.units)
    if hit is None or hit[1] != si:
        raise ValueError(f"{where}: column '{name}' has unit [{unit}], expected [{si}] "
                         f"(accepted: {', '.join(spellings_of(si))})")
    return hit[0]


def _missing_columns(missing: list[str], cells: list[str], line: str, where: str) -> str:
    """The one-line message for a header without the required ``missing`` columns."""
    names = {m.group(1).lower() for m in map(_HEADER_RE.match, cells) if m}
    if "f_t" in missing and {"f_x", "f_y"} <= names | {n.replace("_", "") for n in names}:
        return (f"{where}: no column f_t but f_x, f_y: give the signed tangential force f_t perpendicular to "
                f"the line through the contact centre and the CoR (README, 'Real sliding data'); it is not "
                f"|f| (its sign carries the side of the CoR, sign(c~) = -sign(f_t) sign(tau))")
    if len(cells) == 1 and any(d in line for d in (" ", "|")):
        return f"{where}: the header has a single column; the delimiter must be a comma, semicolon or tab"
    expected = ",".join(f"{n} [{u}]" if u else n for n, u in COLUMNS.items())
    accepted = "; ".join(f"{k}: {', '.join(v)}" for k, v in ALIASES.items() if k in missing)
    return (f"{where}: missing column(s) {', '.join(missing)}; the header must name {expected} "
            f"(also accepted: {accepted})")


def _find_bad_cell(lines: list[str], first_line: int, ncols: int, index: dict[str, int], where: str,
                   delimiter: str = ",") -> None:
    """Raise the one-line error for the first malformed data row (slow path)."""
    for i, raw in enumerate(lines):
        lineno = first_line + i
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        cells = raw.rstrip("\r\n").split(delimiter)
        if len(cells) != ncols:
            raise ValueError(f"{where}:{lineno}: expected {ncols} cells, got {len(cells)}")
        for name, pos in index.items():
            try:
                float(cells[pos])
            except ValueError:
                hint = " (the decimal mark must be a point)" if re.fullmatch(r"\s*-?\d+,\d+\s*", cells[pos]) else ""
                raise ValueError(
                    f"{where}:{lineno}: column '{name}' is not a number: {cells[pos].strip()!r}{hint}"
                ) from None
    raise ValueError(f"{where}: could not parse the data rows")


def load_campaign(path: str | Path) -> Campaign:
    """Read a campaign CSV file (format in the module docstring), in SI units.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    Campaign

    Raises
    ------
    ValueError
        One line naming the file (and line/column): empty file, no header,
        missing column, missing/wrong unit, non-numeric cell, NaN/Inf, a
        non-integer or non-contiguous manoeuvre id, time not strictly increasing
        within a manoeuvre, a negative normal force.
    OSError
        The file cannot be read.
    """
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    return _parse(text, where)


def _parse(text: str, where: str) -> Campaign:
    lines = text.splitlines()
    header_at, meta = _header_and_meta(lines, where)
    delim = sniff_delimiter(lines[header_at])
    index, scale = parse_header(lines[header_at], f"{where}:{header_at + 1}", delim)
    data, rows_lineno = _data_rows(lines, header_at, delim, index, where)
    cols = {name: data[:, pos] * scale[name] for name, pos in index.items()}
    for name, v in cols.items():
        bad = ~np.isfinite(v)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"{where}:{rows_lineno[k]}: column '{name}' is not finite ({float(data[k, index[name]])})")
    man, starts = _manoeuvres(cols["manoeuvre"], rows_lineno, where)
    _check_time(cols["t"], man, starts, rows_lineno, where)
    if np.any(cols["f_n"] < 0.0):
        k = int(np.argmax(cols["f_n"] < 0.0))
        raise ValueError(f"{where}:{rows_lineno[k]}: column 'f_n' must be >= 0 N, got {cols['f_n'][k]:g}")
    return Campaign(
        t=cols["t"], manoeuvre=man, f_n=cols["f_n"], f_t=cols["f_t"], tau=cols["tau"], omega=cols["omega"],
        starts=starts, meta=meta, source=where,
    )


def _header_and_meta(lines: list[str], where: str) -> tuple[int, dict[str, float]]:
    """(index of the header row, the ``# key = number`` metadata above it)."""
    meta: dict[str, float] = {}
    for i, raw in enumerate(lines):
        s = raw.strip()
        if not s:
            continue
        if not s.startswith("#"):
            return i, meta
        m = _META_RE.match(s)
        if m:
            try:
                meta[m.group(1)] = float(m.group(2))
            except ValueError:
                pass  # a free-text comment
    raise ValueError(f"{where}: empty file (no header row, no data)")


def _data_rows(lines, header_at, delim, index, where) -> tuple[np.ndarray, np.ndarray]:
    """(the numeric table after the header, the file's line number of each row)."""
    ncols = len(lines[header_at].split(delim))
    body = lines[header_at + 1:]
    if not any(r.strip() and not r.lstrip().startswith("#") for r in body):
        raise ValueError(f"{where}: no data rows after the header")
    try:
        data = np.loadtxt(io.StringIO("\n".join(body)), delimiter=delim, comments="#", ndmin=2, dtype=np.float64)
    except ValueError:
        _find_bad_cell(body, header_at + 2, ncols, index, where, delim)
        raise  # pragma: no cover  (_find_bad_cell always raises)
    if data.shape[1] != ncols:
        _find_bad_cell(body, header_at + 2, ncols, index, where, delim)
    rows_lineno = np.array(
        [header_at + 2 + i for i, r in enumerate(body) if r.strip() and not r.lstrip().startswith("#")],
        dtype=np.int64,
    )
    return data, rows_lineno


def _manoeuvres(man: np.ndarray, rows_lineno: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    """(integer manoeuvre ids, first row of each manoeuvre and the end): ids integer, exact, contiguous."""
    if np.any(man != np.round(man)):
        k = int(np.argmax(man != np.round(man)))
        raise ValueError(f"{where}:{rows_lineno[k]}: column 'manoeuvre' must be an integer id, got {man[k]!r}")
    if np.any(np.abs(man) > 2.0**53):  # beyond that an id is not exact (and int64 would wrap)
        k = int(np.argmax(np.abs(man) > 2.0**53))
        raise ValueError(f"{where}:{rows_lineno[k]}: column 'manoeuvre' must be an integer id below 2^53, got {man[k]:g}")
    man = man.astype(np.int64)
    change = np.flatnonzero(np.diff(man) != 0) + 1
    starts = np.concatenate([[0], change, [man.size]]).astype(np.int64)
    ids = man[starts[:-1]]
    if np.unique(ids).size != ids.size:
        seen: dict[int, int] = {}
        for j, mid in enumerate(ids):
            if int(mid) in seen:
                raise ValueError(
                    f"{where}:{rows_lineno[starts[j]]}: manoeuvre {int(mid)} is not contiguous "
                    f"(it also appears from line {rows_lineno[starts[seen[int(mid)]]]})"
                )
            seen[int(mid)] = j
    return man, starts


def _check_time(t, man, starts, rows_lineno, where) -> None:
    """Time strictly increasing within each manoeuvre (steps across boundaries are not checked)."""
    same = np.ones(t.size - 1, dtype=bool)
    same[starts[1:-1] - 1] = False
    bad = same & ~(np.diff(t) > 0.0)
    if bad.any():
        k = int(np.argmax(bad)) + 1
        raise ValueError(
            f"{where}:{rows_lineno[k]}: time is not strictly increasing within manoeuvre {int(man[k])} "
            f"(t = {t[k]:g} s after {t[k - 1]:g} s)"
        )


def save_campaign(campaign: Campaign, path: str | Path, comments: list[str] | None = None) -> None:
    """Write a campaign in the CSV format of this module (SI units).

    ``campaign.meta`` is written as ``# key = value`` lines (read back by
    :func:`load_campaign`), after the free-text ``comments``.
    """
    path = Path(path)
    head = [f"# {c}" for c in (comments or [])]
    head += [f"# {k} = {v!r}" for k, v in campaign.meta.items()]
    header = ",".join(f"{n} [{u}]" if u else n for n, u in COLUMNS.items())
    data = np.column_stack(
        [campaign.t, campaign.manoeuvre, campaign.f_n, campaign.f_t, campaign.tau, campaign.omega]
    )
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        for h in head:
            fh.write(h + "\n")
        fh.write(header + "\n")
        np.savetxt(fh, data, delimiter=",", fmt=["%.6f", "%d", "%.9g", "%.9g", "%.9g", "%.9g"])

