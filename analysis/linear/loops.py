"""Loop openings by signal name: loop transfer L, S = 1/(1+L), T = L/(1+L), margins.

Sign convention (see :mod:`analysis.linearize`): opening the connection
``src.out -> dst.in`` injects ``w`` at ``dst.in`` and reads ``v = src.out``; the
diagram closes the loop with ``w = v``. We report **L = -dv/dw**, so the loop is
negative feedback ``w = -L w``: the closed loop is stable iff the Nyquist plot of L
encircles -1 as many times (counter-clockwise) as L has unstable poles, and
python-control's ``stability_margins`` / ``disk_margins`` apply unchanged.

Openings by name (:data:`OPENINGS`), declared by the blocks themselves (role
``blocks.roles.OPENING``) so that they work on any diagram wired like Figure 6;
the shipped blocks offer:

``f_ref``      the grasp-force reference into the gripper's force loop
               (``gripper_controller.f_ref``; upstream there may be the 50 Hz
               reference low-pass of the authors' driver);
``S``          the slippage indicator into the PI (``pi_s.S``);
``omega_hat``  the estimated sliding velocity into C_d (``cd_filter.omega_hat``).

Any ``"src.out -> dst.in"`` or ``"dst.in"`` of the diagram works too.

Exactness. At an input of the slowest block on the loop (``f_ref``: the 50 Hz
gripper) the lifted sampled-data L is exact. At a faster signal (``S``, ``omega_hat``
at 500 Hz inside the 50 Hz loop) the loop is periodically time varying; L is then
computed with the injection held over the slow period (ZOH toward the slowest rate,
as Simulink's rate conversion does), which is conservative; the exact gain margin at
any opening comes from the multi-rate closed loop itself
(:meth:`analysis.linearize.LinearDiagram.gain_margin_exact`) and is the same at every
break point of a single loop.

Margins reported (:func:`margins`): gain margin (absolute and dB) and its phase
crossover, phase margin (deg) and the gain crossover ``w_c``, the delay margin
``pm / w_c`` (s; smallest over every gain crossover), the symmetric disk margin
``alpha = 1 / max|S - T|/2 ...`` from ``control.disk_margins`` (skew 0; disk gain
margin in dB and disk phase margin in deg), the peak sensitivity ``Ms = max|S|``
and ``Mt = max|T|``, and the closed-loop stability (poles of ``feedback(L)``).
A loop that is identically zero (e.g. the ``C_d`` path at a hold with the
regularised |·|) is reported as such, with infinite margins.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping

import control
import numpy as np

from slipsim.analysis.linear.linearize import KINK_RULES, LinearDiagram
from slipsim.blocks import roles
from slipsim.blocks.core import registry
from slipsim.blocks.roles import role_of

__all__ = ["OPENINGS", "resolve_opening", "LoopResult", "margins", "response_margins", "analyze_loop",
           "frequency_grid", "loop_table"]

class _Openings:
    """Named openings: the role ``blocks.roles.OPENING`` of the registered block
    types (``{name: input}``), e.g. ``S`` at the S regulator's input. Supports
    ``name in OPENINGS`` and iteration over the names."""

    def _all(self) -> dict[str, list[tuple[str, str]]]:
        out: dict[str, list[tuple[str, str]]] = {}
        for t, bt in registry().items():
            for name, sig in (bt.role(roles.OPENING) or {}).items():
                out.setdefault(name, []).append((t, sig))
        return out

    def __contains__(self, name: object) -> bool:
        return name in self._all()

    def __iter__(self):
        return iter(self._all())

    def destinations(self, types: Mapping[str, str], name: str) -> list[tuple[str, str]]:
        """(block name, input) of every block in ``types`` that offers opening ``name``."""
        return [(n, (role_of(t, roles.OPENING) or {})[name]) for n, t in types.items()
                if name in (role_of(t, roles.OPENING) or {})]


OPENINGS = _Openings()


def resolve_opening(ld: LinearDiagram, types: Mapping[str, str], opening: str) -> str:
    """``"src.out -> dst.in"`` for a named opening (:data:`OPENINGS`) or a signal."""
    if opening in OPENINGS:
        dsts = OPENINGS.destinations(types, opening)
        if not dsts:
            raise ValueError(f"opening '{opening}': no block of the diagram offers it (role 'opening')")
        key = dsts[0]
        if key not in ld.driver:
            raise ValueError(f"opening '{opening}': {dsts[0]}.{sig} is not connected")
        s = ld.driver[key]
        return f"{s[0]}.{s[1]} -> {key[0]}.{key[1]}"
    src, dst = ld._parse_opening(opening)
    return f"{src[0]}.{src[1]} -> {dst[0]}.{dst[1]}"


def frequency_grid(L: control.StateSpace, n: int = 800, w_min: float = 1e-2, w_max: float = 1e4) -> np.ndarray:
    """Log-spaced frequencies (rad/s); up to 0.999 x Nyquist for a discrete L."""
    if L.dt:
        w_max = min(w_max, 0.999 * math.pi / L.dt)
    return np.logspace(math.log10(w_min), math.log10(w_max), n)


def _freqresp(L: control.StateSpace, w: np.ndarray) -> np.ndarray:
    s = np.exp(1j * w * L.dt) if L.dt else 1j * w
    A, B, C, D = L.A, L.B, L.C, L.D
    n = A.shape[0]
    if n == 0:
        return np.full(w.shape, complex(D[0, 0]))
    # (s I - A)^{-1} B for all s at once
    M = s[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape))
    return (C @ X)[:, 0, 0] + D[0, 0]


def margins(L: control.StateSpace, omega: np.ndarray | None = None) -> dict[str, Any]:
    """Classical and disk margins of a SISO loop transfer ``L`` (negative feedback).

    Returns a dict (JSON-ready floats; ``inf`` where a margin does not exist):
    ``gm`` (abs), ``gm_db``, ``w_pc`` (rad/s), ``pm`` (deg), ``w_c`` (gain
    crossover, rad/s), ``delay_margin`` (s), ``disk_alpha``, ``disk_gm_db``,
    ``disk_pm`` (deg), ``Ms``, ``Mt``, ``w_Ms`` (rad/s), ``stable`` (closed loop),
    ``max_cl_pole`` (largest |z| or Re s of the closed loop), ``zero_loop``.
    """
    w = frequency_grid(L) if omega is None else np.asarray(omega, dtype=float)
    Ljw = _freqresp(L, w)
    A, B, C, D = L.A, L.B, L.C, L.D
    d = 1.0 + D[0, 0]
    if abs(d) < 1e-14:
        acl = np.array([np.inf])
    else:
        acl = np.linalg.eigvals(A - B @ C / d) if A.size else np.zeros(0)
    if L.dt:
        mx = float(np.max(np.abs(acl))) if acl.size else 0.0
        stable = mx < 1.0 - 1e-9
    else:
        mx = float(np.max(acl.real)) if acl.size else -np.inf
        stable = mx < -1e-9
    Lny = complex(_freqresp(L, np.array([math.pi / L.dt]))[0]) if L.dt else None
    out = response_margins(w, Ljw, dt=float(L.dt or 0.0), nyquist=Lny, stable=stable, max_cl_pole=mx)
    if not out["zero_loop"]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dm, dgm, dpm = control.disk_margins(L, w, skew=0.0)
        out["disk_alpha"], out["disk_gm_db"], out["disk_pm"] = float(dm), float(dgm), float(dpm)
    return out


def _disk(alpha: float) -> tuple[float, float]:
    """Disk gain margin (dB) and phase margin (deg) of a symmetric (skew 0) disk
    margin ``alpha`` (the formulas of ``control.disk_margins``)."""
    g_min = (1 - 0.5 * alpha) / (1 + 0.5 * alpha)
    g_max = (1 + 0.5 * alpha) / (1 - 0.5 * alpha) if alpha < 2 else math.inf
    dgm = 20 * math.log10(min(1 / g_min, g_max)) if g_min > 0 else math.inf
    if math.isinf(g_max):
        return dgm, 90.0
    c = (1 + g_min * g_max) / (g_min + g_max)
    return dgm, (math.degrees(math.acos(c)) if abs(c) < 1 else math.inf)


def response_margins(w: np.ndarray, Ljw: np.ndarray, *, dt: float = 0.0, nyquist: complex | None = None,
                     stable: bool | None = None, max_cl_pole: float = math.nan) -> dict[str, Any]:
    """Margins from a frequency response ``L(jω)`` on the grid ``w`` (rad/s).

    ``nyquist``: L at the Nyquist frequency of a discrete loop (a real negative
    value there is a phase crossover); ``stable``: the closed loop's stability
    when known from elsewhere (poles, monodromy). The disk margin is the symmetric
    one, ``alpha = 1 / max|S - 1/2|`` (skew 0, SISO), with its disk gain and
    phase margins.
    """
    w = np.asarray(w, dtype=float)
    Ljw = np.asarray(Ljw, dtype=complex)
    out: dict[str, Any] = {"dt": float(dt)}
    peak = float(np.max(np.abs(Ljw)))
    out["max_abs_L"] = peak
    out["max_cl_pole"] = max_cl_pole
    out["stable"] = bool(stable) if stable is not None else None
    if peak < 1e-9:
        out.update(zero_loop=True, gm=math.inf, gm_db=math.inf, w_pc=math.nan, pm=math.inf, w_c=math.nan,
                   delay_margin=math.inf, disk_alpha=math.inf, disk_gm_db=math.inf, disk_pm=math.inf,
                   Ms=1.0, Mt=0.0, w_Ms=math.nan)
        return out
    out["zero_loop"] = False
    mag, ph = np.abs(Ljw), np.unwrap(np.angle(Ljw))
    # gain crossovers |L| = 1 (interpolated on the grid), phase margin and delay margin
    pms, wcs = [], []
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)) != 0)[0]:
        f = math.log(mag[i]) / (math.log(mag[i]) - math.log(mag[i + 1]))
        wc = math.exp(math.log(w[i]) + f * (math.log(w[i + 1]) - math.log(w[i])))
        phc = ph[i] + f * (ph[i + 1] - ph[i])
        pm = math.degrees((phc + math.pi) % (2 * math.pi))  # 180 deg + phase, wrapped
        pm = pm - 360.0 if pm > 180.0 else pm
        pms.append(pm)
        wcs.append(wc)
    # phase crossovers (phase = -180 mod 360), gain margin
    gms, wpcs = [], []
    for i in range(w.size - 1):
        a, b = ph[i], ph[i + 1]
        # crossing of any odd multiple of pi
        ka, kb = math.floor((a - math.pi) / (2 * math.pi)), math.floor((b - math.pi) / (2 * math.pi))
        if ka != kb:
            target = (max(ka, kb)) * 2 * math.pi + math.pi
            f = (target - a) / (b - a)
            wpc = math.exp(math.log(w[i]) + f * (math.log(w[i + 1]) - math.log(w[i])))
            m = math.exp(math.log(mag[i]) + f * (math.log(mag[i + 1]) - math.log(mag[i])))
            gms.append(1.0 / m)
            wpcs.append(wpc)
    if pms:
        k = int(np.argmin(np.abs(pms)))
        out["pm"], out["w_c"] = float(pms[k]), float(wcs[k])
        dms = [math.radians(p) / wc for p, wc in zip(pms, wcs)]
        pos = [x for x in dms if x >= 0]
        out["delay_margin"] = float(min(pos)) if pos else 0.0
        out["crossovers"] = [float(x) for x in wcs]
    elif mag[-1] > 1.0:
        # |L| > 1 up to the top of the grid (the Nyquist frequency of a discrete L):
        # no gain crossover, no phase margin to speak of
        out.update(pm=math.nan, w_c=math.nan, delay_margin=math.nan, crossovers=[],
                   note="|L| > 1 up to the highest frequency analysed: no gain crossover")
    else:
        out.update(pm=math.inf, w_c=math.nan, delay_margin=math.inf, crossovers=[])
    if nyquist is not None and dt:
        # at the Nyquist frequency a discrete L is real: a negative value is a
        # phase crossover the open grid cannot bracket
        Lny = complex(nyquist)
        if Lny.real < 0 and abs(Lny.imag) <= 1e-9 * abs(Lny) + 1e-15:
            gms.append(1.0 / abs(Lny.real))
            wpcs.append(math.pi / dt)
    if gms:
        # the gain margin is the factor closest to 1 from above (increase) or below
        # (decrease) that destabilises: report the smallest |log gm|
        k = int(np.argmin(np.abs(np.log(gms))))
        out["gm"], out["w_pc"] = float(gms[k]), float(wpcs[k])
        out["gm_db"] = 20.0 * math.log10(gms[k])
    else:
        out.update(gm=math.inf, gm_db=math.inf, w_pc=math.nan)
    Sjw = 1.0 / (1.0 + Ljw)
    Tjw = Ljw * Sjw
    i = int(np.argmax(np.abs(Sjw)))
    out["Ms"], out["w_Ms"], out["Mt"] = float(np.abs(Sjw[i])), float(w[i]), float(np.max(np.abs(Tjw)))
    out["stability_margin"] = float(1.0 / out["Ms"])
    alpha = float(1.0 / np.max(np.abs(Sjw - 0.5)))
    out["disk_alpha"] = alpha
    out["disk_gm_db"], out["disk_pm"] = _disk(alpha)
    return out




@dataclass
class LoopResult:
    """One loop opening analysed: L, S, T and the margins (see :func:`margins`)."""

    name: str
    opening: str
    kind: str  # "sampled" (lifted), "harmonic" (L_00, FRD), "d2d", "continuous"
    kinks: str
    L: Any  # control.StateSpace, or control.FrequencyResponseData for "harmonic"
    margins: dict[str, Any]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def S(self) -> control.StateSpace:
        """Sensitivity 1/(1+L)."""
        return control.feedback(control.ss([], [], [], [[1.0]], dt=self.L.dt), self.L)

    @property
    def T(self) -> control.StateSpace:
        """Complementary sensitivity L/(1+L)."""
        return control.feedback(self.L, 1)

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "opening": self.opening, "kind": self.kind, "kinks": self.kinks,
                "nstates": int(getattr(self.L, "nstates", 0) or 0), **self.margins, **self.info}


def analyze_loop(
    ld: LinearDiagram,
    opening: str,
    *,
    kind: str = "sampled",
    types: Mapping[str, str] | None = None,
    omega: np.ndarray | None = None,
    kinks: str = "regularized",
) -> LoopResult:
    """Open ``ld`` at ``opening`` and compute L and its margins.

    ``kind``: ``"sampled"`` (exact multi-rate lifting; ZOH-held injection at a
    fast opening), ``"harmonic"`` (fundamental-harmonic response of the multi-rate
    loop, exact at any opening, an FRD), ``"d2d"`` (Simulink-style per-block rate
    conversion), ``"continuous"`` (``ld`` must hold continuous forms).
    """
    name = opening
    if types is not None and opening in OPENINGS:
        opening = resolve_opening(ld, types, opening)
    if kind == "continuous":
        L = ld.continuous_loop(opening)
    elif kind in ("sampled", "lifted"):
        L = ld.sampled_loop(opening, method="lifted")
        kind = "sampled"
    elif kind == "d2d":
        L = ld.sampled_loop(opening, method="d2d")
    elif kind == "harmonic":
        src, dst = ld._parse_opening(opening)
        reader_dt = ld.blocks[dst[0]].dt or ld.sampled_loop(opening).dt
        w = np.logspace(-2, math.log10(0.999 * math.pi / reader_dt), 800) if omega is None else np.asarray(omega)
        H, Tr = ld.harmonic_response(opening, w)
        Phi, _ = ld.monodromy()
        rad = float(np.max(np.abs(np.linalg.eigvals(Phi)))) if Phi.size else 0.0
        L = control.frd(H, w, dt=Tr)
        m = response_margins(w, H, dt=Tr, stable=rad < 1.0, max_cl_pole=rad)
        return LoopResult(name, opening, kind, kinks, L, m,
                          {"note": "fundamental-harmonic response L_00 of the multi-rate loop (exact at any "
                                   "opening; a FrequencyResponseData)"})
    else:
        raise ValueError(f"kind must be 'sampled', 'harmonic', 'd2d' or 'continuous', got {kind!r}")
    res = LoopResult(name, opening, kind, kinks, L, margins(L, omega))
    if kind == "sampled":
        dst = opening.split("->")[1].strip().split(".")[0]
        dt_dst = ld.blocks[dst].dt
        if L.dt and 0 < dt_dst < L.dt - 1e-12:
            # the reader runs faster than the loop's period: L is not time invariant
            # there; the injection is held over the slow period (Simulink-style)
            res.info["note"] = (f"opening read at {1 / dt_dst:g} Hz inside a {1 / L.dt:g} Hz loop: injection "
                                f"held over {L.dt:g} s (ZOH toward the slowest rate), an approximation; "
                                f"use gain_margin_exact for the exact gain margin")
    return res


def loop_table(results: list[LoopResult]) -> str:
    """Plain-text margins table of several loop results."""
    head = f"{'loop':10s} {'kind':10s} {'kinks':11s} {'GM dB':>7s} {'PM deg':>7s} {'w_c rad/s':>9s} {'DM ms':>7s} {'disk a':>7s} {'Ms':>6s} {'stable':>6s}"
    rows = [head]
    for r in results:
        m = r.margins
        rows.append(
            f"{r.name:10s} {r.kind:10s} {r.kinks:11s} {m['gm_db']:7.2f} {m['pm']:7.1f} {m['w_c']:9.3g} "
            f"{1e3 * m['delay_margin']:7.1f} {m['disk_alpha']:7.3f} {m['Ms']:6.2f} {str(m['stable']):>6s}"
        )
    return "\n".join(rows)
