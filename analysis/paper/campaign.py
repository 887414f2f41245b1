"""Sliding-manoeuvre campaigns: the CSV data format, its loader and a synthetic bench.

A *campaign* is what the paper's Section 4 collects on its bench (Figure 4): many
sliding manoeuvres, each a time series of the normal force f_n, the friction force
f_t and torque tau measured at the fingertip, and the ground-truth sliding velocity
omega about the centre of rotation (CoR). The identification of
:mod:`analysis.identification` fits the observer's parameters to such data
(eqs. (32)-(33)).

File format (CSV, one row per sample, comma separated)::

    # optional comment lines; "# key = number" lines are kept as metadata
    t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]
    0.000,0,2.5,0.0012,0.0000031,0.0
    0.002,0,2.5,0.0013,0.0000029,0.0
    ...

* Every column name carries its unit in brackets (``manoeuvre`` is a count and
  takes none, or ``[-]``). Columns may come in any order; extra columns are ignored.
  A few scaled units are converted to SI on load (``ms``, ``mN``, ``N*mm``,
  ``mN*m``, ``deg/s``); anything else is an error.
* ``manoeuvre`` is an integer id; the rows of a manoeuvre are contiguous and its
  time strictly increases (it may restart between manoeuvres). The identification
  runs the observer block at a fixed rate, so it needs a uniform sample period
  (within 5 %); the loader itself accepts any increasing clock.
* ``omega`` is the ground truth (rad/s, about the CoR, as the slider state of
  (1)-(2)); ``f_t``/``tau`` are the measured friction wrench in the contact frame
  (the inputs of (13)-(16), (20)).

Every problem with a file raises a one-line ``ValueError`` that names the file,
and where it applies the line and the column.

Synthetic campaigns (:func:`synthetic_campaign`) stand in for the paper's bench:
per manoeuvre a constant normal force and a load ramp along a fixed force/torque
mix (from a near-translation, α = 2°, to pure rotation) rising past the
limit surface, so the slider slides at increasing velocity, then released. The
slider plant block (1)-(2) is integrated by RK4 in compiled code with the step
following its fastest local rate (``slider_stiffness``), the friction wrench is
sampled at 500 Hz through the sensor block's kernel (seeded noise), and the
plant's ω is the noiseless ground truth. The true parameters go into the file's
metadata (``# truth.mu = 0.47`` ...).
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "COLUMNS",
    "Campaign",
    "load_campaign",
    "save_campaign",
    "parse_header",
]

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
_UNIT_ALIASES: dict[str, dict[str, float]] = {
    "s": {"s": 1.0, "ms": 1e-3},
    "N": {"n": 1.0, "mn": 1e-3},
    "N*m": {"n*m": 1.0, "nm": 1.0, "n.m": 1.0, "n m": 1.0, "n·m": 1.0, "n*mm": 1e-3, "nmm": 1e-3, "n·mm": 1e-3, "mn*m": 1e-3},
    "rad/s": {"rad/s": 1.0, "rad s^-1": 1.0, "deg/s": math.pi / 180.0},
}

_UNIT_DISPLAY = {"s": "s, ms", "N": "N, mN", "N*m": "N*m, N*mm, mN*m", "rad/s": "rad/s, deg/s"}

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


def parse_header(line: str, where: str = "<campaign>") -> tuple[dict[str, int], dict[str, float]]:
    """Parse the header row: column indices and SI scale factors of the required columns.

    Parameters
    ----------
    line : str
        The header row, e.g. ``t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]``.
    where : str
        File name (and line) for the error messages.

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
    cells = [c.strip() for c in line.rstrip("\r\n").split(",")]
    for pos, cell in enumerate(cells):
        m = _HEADER_RE.match(cell)
        if not m:
            continue  # an extra column with a free-form name: ignored
        name, unit = m.group(1), m.group(2)
        if name not in COLUMNS:
            continue
        if name in index:
            raise ValueError(f"{where}: column '{name}' appears twice in the header")
        si = COLUMNS[name]
        if si is None:
            if unit is not None and _norm_unit(unit) not in ("", "-", "1"):
                raise ValueError(f"{where}: column '{name}' is a count and takes no unit, got [{unit}]")
            factor = 1.0
        else:
            if unit is None or not unit.strip():
                raise ValueError(f"{where}: column '{name}' has no unit; write '{name} [{si}]'")
            factor = _UNIT_ALIASES[si].get(_norm_unit(unit))
            if factor is None:
                raise ValueError(
                    f"{where}: column '{name}' has unit [{unit}], expected [{si}] "
                    f"(accepted: {_UNIT_DISPLAY[si]})"
                )
        index[name] = pos
        scale[name] = factor
    missing = [n for n in COLUMNS if n not in index]
    if missing:
        expected = ",".join(f"{n} [{u}]" if u else n for n, u in COLUMNS.items())
        raise ValueError(f"{where}: missing column(s) {', '.join(missing)}; the header must name {expected}")
    return index, scale


def _find_bad_cell(lines: list[str], first_line: int, ncols: int, index: dict[str, int], where: str) -> None:
    """Raise the one-line error for the first malformed data row (slow path)."""
    for i, raw in enumerate(lines):
        lineno = first_line + i
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        cells = raw.rstrip("\r\n").split(",")
        if len(cells) != ncols:
            raise ValueError(f"{where}:{lineno}: expected {ncols} cells, got {len(cells)}")
        for name, pos in index.items():
            try:
                float(cells[pos])
            except ValueError:
                raise ValueError(
                    f"{where}:{lineno}: column '{name}' is not a number: {cells[pos].strip()!r}"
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
    meta: dict[str, float] = {}
    header_at = None
    for i, raw in enumerate(lines):
        s = raw.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _META_RE.match(s)
            if m:
                try:
                    meta[m.group(1)] = float(m.group(2))
                except ValueError:
                    pass  # a free-text comment
            continue
        header_at = i
        break
    if header_at is None:
        raise ValueError(f"{where}: empty file (no header row, no data)")
    index, scale = parse_header(lines[header_at], f"{where}:{header_at + 1}")
    ncols = len(lines[header_at].split(","))
    body = lines[header_at + 1:]
    if not any(r.strip() and not r.lstrip().startswith("#") for r in body):
        raise ValueError(f"{where}: no data rows after the header")
    try:
        data = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", comments="#", ndmin=2, dtype=np.float64)
    except ValueError:
        _find_bad_cell(body, header_at + 2, ncols, index, where)
        raise  # pragma: no cover  (_find_bad_cell always raises)
    if data.shape[1] != ncols:
        _find_bad_cell(body, header_at + 2, ncols, index, where)
    # line numbers of the data rows, for messages
    rows_lineno = np.array(
        [header_at + 2 + i for i, r in enumerate(body) if r.strip() and not r.lstrip().startswith("#")],
        dtype=np.int64,
    )
    cols = {name: data[:, pos] * scale[name] for name, pos in index.items()}
    for name, v in cols.items():
        bad = ~np.isfinite(v)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"{where}:{rows_lineno[k]}: column '{name}' is not finite ({float(data[k, index[name]])})")
    man = cols["manoeuvre"]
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
    t = cols["t"]
    dt = np.diff(t)
    same = np.ones(t.size - 1, dtype=bool)
    same[change - 1] = False  # steps across manoeuvre boundaries are not checked
    bad = same & ~(dt > 0.0)
    if bad.any():
        k = int(np.argmax(bad)) + 1
        raise ValueError(
            f"{where}:{rows_lineno[k]}: time is not strictly increasing within manoeuvre {int(man[k])} "
            f"(t = {t[k]:g} s after {t[k - 1]:g} s)"
        )
    if np.any(cols["f_n"] < 0.0):
        k = int(np.argmax(cols["f_n"] < 0.0))
        raise ValueError(f"{where}:{rows_lineno[k]}: column 'f_n' must be >= 0 N, got {cols['f_n'][k]:g}")
    return Campaign(
        t=t, manoeuvre=man, f_n=cols["f_n"], f_t=cols["f_t"], tau=cols["tau"], omega=cols["omega"],
        starts=starts, meta=meta, source=where,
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


# ---------------------------------------------------------------------------
# Synthetic campaign: the paper's bench (Figure 4) simulated with the slider plant
# ---------------------------------------------------------------------------

import time as _time  # noqa: E402

from numba import njit, prange  # noqa: E402


# numba cache: blocks/_numba_cache.py stamps each function with its module and
# every slipsim module it imports, so these loops, which inline the block
# kernels, never run stale kernels.


from slipsim.blocks.paper.contact import PACK_SIZE as _PACK_SIZE, nb_ftmax, nb_taumax  # noqa: E402
from slipsim.blocks.paper.lift import min_jerk  # noqa: E402
from slipsim.blocks.paper.sensor import SENSOR as _SENSOR_TYPE, sensor as _sensor_factory  # noqa: E402
from slipsim.blocks.paper.slider import slider as _slider_factory, slider_stiffness, slider_terms  # noqa: E402

# The block kernels (module-level numba functions; the parameters live in ``p``).
_PLANT = _slider_factory().kernel
_SENSOR = _sensor_factory().kernel
_PLANT_STEP = _PLANT.step
_PLANT_OUT = _PLANT.output
_SENSOR_STEP = _SENSOR.step
_SENSOR_OUT = _SENSOR.output

#: Parameters the paper identifies (Table 1 order; its "σ1" in P is σ0).
PARAM_NAMES = ("mu", "beta_a", "sigma0", "sigma_z", "delta", "gamma")

# Manoeuvre timing (s): rest, load ramp past the LS, release, rest.
T_REST0 = 0.1
T_RELEASE = 0.15
T_REST1 = 0.25
# The release stops at this residual load (LS units of the path, well inside the LS),
# not at zero: a load that vanishes makes the plant's CoR jump to 0 (nb_cor's c_prev),
# g drops below sigma0|z| of the still-deflected bristles, and with sigma_z >> sigma1
# the plant (2) then has a spurious fast instability (ω grows at
# sigma_z (sigma0 |z|/g - 1)/J). The bench never returns to exactly zero load.
A_RESIDUAL = 0.05
# Pre-twist: a small torque (A_PRETWIST tau_max, at least 4 sensor-noise std, the
# manoeuvre's torque sign; at small f_n it exceeds the LS and twists the slider) applied
# over T_PRE before the ramp and faded out early in it (from 20 % to 30 % of the ramp).
# The CoR of a near-translation is saturated (|c~| = 1.5) and the CoR estimator keeps
# the side of a saturated CoR; without the twist that side would be set by the first
# loaded sample, whose torque is the slider's inertial couple and noise. With it the
# CoR starts at the centre (c~ = 0, f_t = 0) and moves out on the side of the load's
# torque, through unsaturated values, as the robot of the bench would twist first.
A_PRETWIST = 0.3
T_PRE = 0.05


@dataclass(frozen=True)
class CampaignDesign:
    """How the synthetic bench loads the slider, manoeuvre by manoeuvre.

    Each manoeuvre presses the slider with a constant normal force ``f_n`` and
    applies a load wrench along a fixed direction of the normalised LS plane,
    ``(f_ext / f_tmax, tau_ext / tau_max) ∝ (cos α, sin α)`` (α = 0: pure
    translation, α = π/2: pure rotation; signs random), whose magnitude rises
    linearly from 0 over ``t_ramp`` past the LS up to the load at which the
    steady sliding velocity would be ``omega_peak``, and is then released (minimum-
    jerk) and the slider left to stop.
    """

    f_n: np.ndarray  # (M,) N
    alpha: np.ndarray  # (M,) rad
    sign_f: np.ndarray  # (M,) ±1
    sign_tau: np.ndarray  # (M,) ±1
    omega_peak: np.ndarray  # (M,) rad/s
    t_ramp: np.ndarray  # (M,) s


def design_campaign(
    n_manoeuvres: int = 1342,
    seed: int = 0,
    f_n_range: tuple[float, float] = (0.5, 5.0),
    omega_range: tuple[float, float] = (0.05, 0.8),
    t_ramp_range: tuple[float, float] = (0.5, 0.9),
    alpha_range_deg: tuple[float, float] = (2.0, 90.0),
) -> CampaignDesign:
    """Random manoeuvre design of the synthetic bench (seeded).

    ``f_n`` is log-uniform in ``f_n_range`` (N; inside the paper's 0.2–10 N), α
    uniform in ``alpha_range_deg``. At the default lower end, 2°, the CoR is
    already saturated at c~ = 1.5 while sliding (the estimator's and plant's
    stand-in for a translation, paper §6) and the small torque still exceeds the
    sensor noise and the slider's inertial torque J ω̇ once sliding; these
    near-translations are what tell δ from β_A (through the LS normalisation of
    c~, (13)-(15)): with α >= 10° only the group β_A δ⁴ of σ1 (17) is found. An
    exactly pure translation (α = 0) is left out: the sign of ω about the CoR is
    then set by the sign of a vanishing torque (sign(c~) = −sign(f_t) sign(τ)),
    which noise and J ω̇ flip against the plant's, so "ω" is ill-defined. The peak sliding velocity increases over the campaign
    from ``omega_range[0]`` to ``omega_range[1]`` (rad/s, ±20 % jitter), as the
    paper's robot pushes "with increasing forces and torques, resulting in
    increasing sliding velocity" (§4).
    """
    n = _check_int(n_manoeuvres, "manoeuvres", 1)
    seed = _check_int(seed, "seed", 0)
    for name, (lo, hi) in (("f_n_range", f_n_range), ("omega_range", omega_range), ("t_ramp_range", t_ramp_range)):
        if not (0.0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"design_campaign: parameter '{name}' must satisfy 0 < low <= high, got {(lo, hi)}")
    rng = np.random.default_rng(seed)
    f_n = np.exp(rng.uniform(math.log(f_n_range[0]), math.log(f_n_range[1]), n))
    a_lo, a_hi = alpha_range_deg
    if not (0.0 <= a_lo <= a_hi <= 90.0):
        raise ValueError(f"design_campaign: parameter 'alpha_range_deg' must satisfy 0 <= low <= high <= 90, got {alpha_range_deg}")
    alpha = np.radians(rng.uniform(a_lo, a_hi, n))
    ramp = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(1)
    omega_peak = (omega_range[0] + (omega_range[1] - omega_range[0]) * ramp) * rng.uniform(0.8, 1.2, n)
    return CampaignDesign(
        f_n=f_n,
        alpha=alpha,
        sign_f=rng.choice([-1.0, 1.0], n),
        sign_tau=rng.choice([-1.0, 1.0], n),
        omega_peak=omega_peak,
        t_ramp=rng.uniform(t_ramp_range[0], t_ramp_range[1], n),
    )


def _check_int(v: Any, name: str, low: int) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or int(v) < low:
        raise ValueError(f"parameter '{name}' must be an integer >= {low}, got {v!r}")
    return int(v)


@njit(cache=True)
def _omega_ss(a, fdir, tdir, g1, f_n, p):
    """Steady sliding velocity (rad/s, >= 0) of the plant under the load (a fdir, a^g1 tdir).

    From the plant's own terms (1)-(2) at ż = ω̇ = 0: |τ_e| = g + σ1 |ω|.
    """
    x = np.zeros(4)
    u = np.empty(3)
    u[0] = a * fdir
    u[1] = a ** g1 * tdir
    u[2] = f_n
    ct, c, g, s1, te, zd, wd, y = slider_terms(x, u, p)
    w = (abs(te) - g) / s1
    return w if w > 0.0 else 0.0


@njit(cache=True)
def _peak_load(fdir, tdir, g1, f_n, omega_peak, p):
    """Load scale a with steady sliding velocity ``omega_peak`` (bisection, in LS units)."""
    lo = 0.0
    hi = 2.0
    while _omega_ss(hi, fdir, tdir, g1, f_n, p) < omega_peak and hi < 1e9:
        lo = hi
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _omega_ss(mid, fdir, tdir, g1, f_n, p) < omega_peak:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True)
def _load_scale(t, a_peak, t_ramp):
    """Load scale at manoeuvre time t: rest (0), linear ramp to ``a_peak``, min-jerk release
    to ``A_RESIDUAL``, rest."""
    if t <= T_REST0:
        return 0.0
    if t <= T_REST0 + t_ramp:
        return a_peak * (t - T_REST0) / t_ramp
    s = min_jerk((t - T_REST0 - t_ramp) / T_RELEASE)[0]
    return a_peak + (A_RESIDUAL - a_peak) * s


@njit(cache=True)
def _pretwist(t, t_ramp):
    """Weight (0..1) of the pre-twist torque: in over T_PRE before the ramp, out early in it."""
    if t < T_REST0 - T_PRE:
        return 0.0
    if t < T_REST0:
        return min_jerk((t - T_REST0 + T_PRE) / T_PRE)[0]
    t1 = T_REST0 + 0.2 * t_ramp
    return 1.0 - min_jerk((t - t1) / (0.1 * t_ramp))[0]


@njit(cache=True)
def _set_load(t, a_peak, t_ramp, fdir, tdir, g1, tpre, u):
    """Load wrench at manoeuvre time t into u[0] (f_ext, N), u[1] (tau_ext, N·m)."""
    a = _load_scale(t, a_peak, t_ramp)
    u[0] = a * fdir
    u[1] = a ** g1 * tdir + tpre * _pretwist(t, t_ramp)


@njit(cache=True)
def _rk4_plant(t, x, h, a_peak, t_ramp, fdir, tdir, g1, tpre, f_n, p, u, k1, k2, k3, k4, xs):
    """One RK4 step of the slider plant kernel with the load evaluated at the stages."""
    for stage in range(4):
        if stage == 0:
            ts = t
            for i in range(4):
                xs[i] = x[i]
        elif stage == 1:
            ts = t + 0.5 * h
            for i in range(4):
                xs[i] = x[i] + 0.5 * h * k1[i]
        elif stage == 2:
            ts = t + 0.5 * h
            for i in range(4):
                xs[i] = x[i] + 0.5 * h * k2[i]
        else:
            ts = t + h
            for i in range(4):
                xs[i] = x[i] + h * k3[i]
        _set_load(ts, a_peak, t_ramp, fdir, tdir, g1, tpre, u)
        u[2] = f_n
        if stage == 0:
            _PLANT_STEP(ts, xs, u, p, k1)
        elif stage == 1:
            _PLANT_STEP(ts, xs, u, p, k2)
        elif stage == 2:
            _PLANT_STEP(ts, xs, u, p, k3)
        else:
            _PLANT_STEP(ts, xs, u, p, k4)
    for i in range(4):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(parallel=True, cache=True)
def _simulate(f_n, fdir, tdir, g1, tpre, a_peak, t_ramp, n_samples, starts, dt, hrate, p_plant, p_sensor,
              out_ft, out_tau, out_fn, out_omega, out_substeps):
    """Simulate every manoeuvre (prange) and sample it through the sensor kernel.

    Plant: RK4 on the slider kernel, substeps per sample chosen from
    ``slider_stiffness`` so that h·rate <= ``hrate`` (inside RK4's stability
    interval 2.785). Sensor: the sensor block's kernel, its sample counter set to
    the global sample index so the noise of every sample is distinct.
    """
    m = f_n.size
    for j in prange(m):
        x = np.zeros(4)
        u = np.zeros(3)
        y = np.zeros(8)
        k1 = np.zeros(4)
        k2 = np.zeros(4)
        k3 = np.zeros(4)
        k4 = np.zeros(4)
        xs = np.zeros(4)
        xsen = np.zeros(4)
        xsen_next = np.zeros(4)
        usen = np.zeros(3)
        ysen = np.zeros(3)
        nsub_total = 0
        for k in range(n_samples[j]):
            t = k * dt
            row = starts[j] + k
            _set_load(t, a_peak[j], t_ramp[j], fdir[j], tdir[j], g1, tpre[j], u)
            u[2] = f_n[j]
            _PLANT_OUT(t, x, u, p_plant, y)
            usen[0] = y[0]
            usen[1] = y[1]
            usen[2] = f_n[j]
            xsen[0] = float(row)
            _SENSOR_OUT(t, xsen, usen, p_sensor, ysen)
            _SENSOR_STEP(t, xsen, usen, p_sensor, xsen_next)
            out_ft[row] = ysen[0]
            out_tau[row] = ysen[1]
            out_fn[row] = ysen[2]
            out_omega[row] = x[1]
            # integrate to the next sample; the step follows the current fastest rate
            # (it changes within a sample: the load's CoR, hence g and sigma1, moves)
            tl = t
            t_end = t + dt
            while tl < t_end:
                _set_load(tl, a_peak[j], t_ramp[j], fdir[j], tdir[j], g1, tpre[j], u)
                rate = slider_stiffness(x, u, p_plant)
                h = hrate / rate if rate > 0.0 else dt
                if tl + h >= t_end - 1e-9 * dt:
                    h = t_end - tl
                _rk4_plant(tl, x, h, a_peak[j], t_ramp[j], fdir[j], tdir[j], g1, tpre[j], f_n[j], p_plant,
                           u, k1, k2, k3, k4, xs)
                tl += h
                nsub_total += 1
        out_substeps[j] = nsub_total


@njit(parallel=True, cache=True)
def _peak_loads(fdir, tdir, g1, f_n, omega_peak, p):
    out = np.empty(f_n.size)
    for j in prange(f_n.size):
        out[j] = _peak_load(fdir[j], tdir[j], g1, f_n[j], omega_peak[j], p)
    return out


def synthetic_campaign(
    n_manoeuvres: int = 1342,
    seed: int = 0,
    *,
    truth: dict[str, float] | None = None,
    J: float | None = None,
    c_tilde_max: float | None = None,
    noise: bool = True,
    dt: float = 0.002,
    hrate: float = 1.0,
    design: CampaignDesign | None = None,
    **design_kw: Any,
) -> Campaign:
    """Simulate the paper's bench: sliding manoeuvres of the slider plant, sampled by the sensor.

    Parameters
    ----------
    n_manoeuvres : int
        Number of manoeuvres (default 1342, as the paper's Figure 5).
    seed : int
        Seeds both the manoeuvre design and the sensor noise.
    truth : dict, optional
        True contact parameters (any of :data:`PARAM_NAMES`, and ``zeta``);
        default Table 1.
    J, c_tilde_max : float, optional
        Slider inertia (kg·m²) and CoR saturation; default the slider block's
        (7.4e-4 kg·m², 1.5).
    noise : bool
        Sensor noise on f_t, τ, f_n (the sensor block's default standard
        deviations, 0.1/3 N and 0.002/3 N·m); False for noiseless data.
    dt : float
        Sample period (s), default 0.002 (500 Hz).
    hrate : float
        Plant RK4 substep bound: h · (fastest rate of ``slider_stiffness``) <= hrate.
    design : CampaignDesign, optional
        Manoeuvre design; default :func:`design_campaign` (``design_kw`` are
        passed to it).

    Returns
    -------
    Campaign
        With ``meta``: ``truth.<name>``, ``J``, ``c_tilde_max``, ``seed``,
        ``noise``, ``sim_seconds``, ``plant_substeps``.
    """
    if not (isinstance(dt, (int, float)) and 0 < dt < 1):
        raise ValueError(f"synthetic_campaign: parameter 'dt' must be in (0, 1) s, got {dt!r}")
    if not (0 < hrate <= 2.7):
        raise ValueError(f"synthetic_campaign: parameter 'hrate' must be in (0, 2.7], got {hrate!r}")
    truth = dict(truth or {})
    bad = [k for k in truth if k not in PARAM_NAMES + ("zeta",)]
    if bad:
        raise ValueError(f"synthetic_campaign: unknown parameter(s) {bad} in 'truth' (known: {PARAM_NAMES})")
    kw: dict[str, Any] = dict(truth)
    if J is not None:
        kw["J"] = J
    # the bench's truth saturates its CoR as the identified estimator does (1.5 unless
    # given), not at the slider's Coulomb default of 10 (blocks/paper/slider.py)
    kw["c_tilde_max"] = 1.5 if c_tilde_max is None else c_tilde_max
    plant = _slider_factory(**kw)
    pv = plant.param_values
    sen = _sensor_factory(seed=int(seed)) if noise else _sensor_factory(std_f_t=0.0, std_tau=0.0, std_f_n=0.0)
    if design is None:
        design = design_campaign(n_manoeuvres, seed, **design_kw)
    m = design.f_n.size
    p_plant = plant.kernel.p
    pc = p_plant[p_plant.size - _PACK_SIZE:]
    # load direction in SI from the LS-normalised direction
    ftm = np.array([nb_ftmax(f, pc) for f in design.f_n])
    tqm = np.array([nb_taumax(f, pc) for f in design.f_n])
    fdir = design.sign_f * np.cos(design.alpha) * ftm
    tdir = design.sign_tau * np.sin(design.alpha) * tqm
    t0 = _time.perf_counter()
    g1 = float(pv["gamma"]) + 1.0
    a_peak = _peak_loads(fdir, tdir, g1, design.f_n, design.omega_peak, p_plant)
    dur = T_REST0 + design.t_ramp + T_RELEASE + T_REST1
    n_samples = np.floor(dur / dt + 1e-9).astype(np.int64) + 1
    starts = np.concatenate([[0], np.cumsum(n_samples)]).astype(np.int64)
    n = int(starts[-1])
    f_t = np.empty(n)
    tau = np.empty(n)
    f_n = np.empty(n)
    omega = np.empty(n)
    nsub = np.zeros(m, dtype=np.int64)
    # above the sensor's torque noise (its default std, so noisy and noiseless campaigns
    # share the same manoeuvres) as well as a fraction of the LS torque
    std_tau = float(_SENSOR_TYPE.param("std_tau").default)
    tpre = design.sign_tau * np.maximum(A_PRETWIST * tqm, 4.0 * std_tau)
    _simulate(design.f_n, fdir, tdir, g1, tpre, a_peak, design.t_ramp, n_samples, starts, float(dt), float(hrate),
              p_plant, sen.kernel.p, f_t, tau, f_n, omega, nsub)
    sim_s = _time.perf_counter() - t0
    # campaign clock: manoeuvres one after another
    t = np.empty(n)
    t_start = 0.0
    man = np.empty(n, dtype=np.int64)
    for j in range(m):
        k = np.arange(n_samples[j])
        t[starts[j]:starts[j + 1]] = t_start + k * dt
        man[starts[j]:starts[j + 1]] = j
        t_start += n_samples[j] * dt
    meta = {f"truth.{k}": float(pv[k]) for k in PARAM_NAMES}
    meta["truth.zeta"] = float(pv["zeta"])
    meta.update({"J": float(pv["J"]), "c_tilde_max": float(pv["c_tilde_max"]), "seed": float(seed),
                 "noise": 1.0 if noise else 0.0, "sim_seconds": round(sim_s, 3),
                 "plant_substeps": float(nsub.sum())})
    return Campaign(t=t, manoeuvre=man, f_n=f_n, f_t=f_t, tau=tau, omega=omega, starts=starts, meta=meta,
                    source=f"<synthetic campaign seed={seed}>")
