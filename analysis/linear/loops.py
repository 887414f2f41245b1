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
break point of a single loop. The fundamental-harmonic response L_00
(``kind="harmonic"``) is what a sinusoid test measures at a fast opening, but the
margins read from it are not the loop's (slip_avoidance at its 7.4 N hold, opening
S: 27.9 dB from L_00, 29.3 dB for the loop, equal to the lifted loop's at f_ref).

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

from slipsim.analysis.linear.linearize import KINK_RULES, NEUTRAL_TOL, LinearDiagram, spectral_radius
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
            raise ValueError(f"opening '{opening}': {key[0]}.{key[1]} is not connected")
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


def _is_frd(L) -> bool:
    return isinstance(L, control.FrequencyResponseData)


def _at_z(L: control.StateSpace, z: complex) -> complex:
    """L at one point ``z`` of the complex plane (``s`` for a continuous L)."""
    A, B, C, D = L.A, L.B, L.C, L.D
    if A.shape[0] == 0:
        return complex(D[0, 0])
    return complex((C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B))[0, 0] + D[0, 0])


def margins(L: control.StateSpace, omega: np.ndarray | None = None, *,
            stable: bool | None = None, max_cl_pole: float | None = None) -> dict[str, Any]:
    """Classical and disk margins of a SISO loop transfer ``L`` (negative feedback).

    ``stable`` / ``max_cl_pole``: the closed loop's stability when known better
    than from ``feedback(L)`` (the multi-rate monodromy, for an approximate L).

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
    # neutral closed-loop modes (z = 1 / s = 0 within NEUTRAL_TOL: a family of
    # equilibria, e.g. the object's angle) are not instabilities: counted apart
    neutral = np.abs(acl - (1.0 if L.dt else 0.0)) < NEUTRAL_TOL
    live = acl[~neutral]
    if stable is not None:
        mx = math.nan if max_cl_pole is None else float(max_cl_pole)
    elif L.dt:
        mx = float(np.max(np.abs(live))) if live.size else 0.0
        stable = mx < 1.0 - 1e-9
    else:
        mx = float(np.max(live.real)) if live.size else -np.inf
        stable = mx < -1e-9
    Lny = _at_z(L, -1.0) if L.dt else None
    out = response_margins(w, Ljw, dt=float(L.dt or 0.0), nyquist=Lny, stable=stable, max_cl_pole=mx,
                           evaluate=lambda ww: _freqresp(L, ww))
    out["neutral_modes"] = int(neutral.sum())
    if not out["zero_loop"] and stable:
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


def _refine(evaluate, a: float, b: float, g) -> float:
    """Root in ``[a, b]`` (rad/s) of ``g(L(w))`` (a sign change), by Brent's method
    on log-frequency with the exact response ``evaluate`` (array -> L)."""
    import scipy.optimize

    def f(lw):
        return float(g(complex(evaluate(np.array([math.exp(lw)]))[0])))

    la, lb = math.log(a), math.log(b)
    if f(la) * f(lb) > 0:  # the grid's bracket does not hold on the exact curve
        return math.nan
    return math.exp(scipy.optimize.brentq(f, la, lb, xtol=1e-13, rtol=1e-13))


def _gain_crossovers(w, mag, ph, evaluate) -> tuple[list[float], list[float]]:
    """Phase margins (deg) and gain crossovers (rad/s) where |L| = 1: bracketed on
    the grid, interpolated, and solved on ``evaluate`` (the exact L) when given."""
    pms, wcs = [], []
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)) != 0)[0]:
        f = math.log(mag[i]) / (math.log(mag[i]) - math.log(mag[i + 1]))
        wc = math.exp(math.log(w[i]) + f * (math.log(w[i + 1]) - math.log(w[i])))
        phc = ph[i] + f * (ph[i + 1] - ph[i])
        if evaluate is not None:
            we = _refine(evaluate, w[i], w[i + 1], lambda L: math.log(abs(L)))
            if math.isfinite(we):
                wc, phc = we, float(np.angle(evaluate(np.array([we]))[0]))
        pm = math.degrees((phc + math.pi) % (2 * math.pi))  # 180 deg + phase, wrapped
        pms.append(pm - 360.0 if pm > 180.0 else pm)
        wcs.append(wc)
    return pms, wcs


def _phase_crossovers(w, mag, ph, evaluate) -> tuple[list[float], list[float]]:
    """Gain margins (factors) and phase crossovers (rad/s) where the phase crosses
    an odd multiple of -180 deg; solved on ``evaluate`` when given."""
    gms, wpcs = [], []
    for i in range(w.size - 1):
        a, b = ph[i], ph[i + 1]
        ka, kb = math.floor((a - math.pi) / (2 * math.pi)), math.floor((b - math.pi) / (2 * math.pi))
        if ka == kb:
            continue
        target = (max(ka, kb)) * 2 * math.pi + math.pi
        f = (target - a) / (b - a)
        wpc = math.exp(math.log(w[i]) + f * (math.log(w[i + 1]) - math.log(w[i])))
        m = math.exp(math.log(mag[i]) + f * (math.log(mag[i + 1]) - math.log(mag[i])))
        if evaluate is not None:
            # angle(-L) is 0 at a crossing of the negative real axis and
            # continuous there (its branch cut lies on the positive axis)
            we = _refine(evaluate, w[i], w[i + 1], lambda L: np.angle(-L))
            if math.isfinite(we):
                wpc, m = we, float(abs(evaluate(np.array([we]))[0]))
        gms.append(1.0 / m)
        wpcs.append(wpc)
    return gms, wpcs


def response_margins(w: np.ndarray, Ljw: np.ndarray, *, dt: float = 0.0, nyquist: complex | None = None,
                     stable: bool | None = None, max_cl_pole: float = math.nan,
                     evaluate=None) -> dict[str, Any]:
    """Margins from a frequency response ``L(jω)`` on the grid ``w`` (rad/s).

    ``nyquist``: L at the Nyquist frequency of a discrete loop (a real negative
    value there is a phase crossover); ``stable``: the closed loop's stability
    when known from elsewhere (poles, monodromy). The disk margin is the symmetric
    one, ``alpha = 1 / max|S - 1/2|`` (skew 0, SISO), with its disk gain and
    phase margins. ``evaluate`` (frequencies -> exact L): the crossovers the grid
    brackets are then solved exactly (Brent) instead of interpolated.

    Disk margin, ``Ms`` and ``Mt`` describe a stable closed loop; for a loop known
    to be unstable (``stable=False``) they are NaN (a robustness margin of an
    unstable loop means nothing), and the classical margins say how far the gain
    or phase is from the boundary on the wrong side.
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
    out.update(_phase_margin(*_gain_crossovers(w, mag, ph, evaluate), mag))
    out.update(_gain_margin(*_phase_crossovers(w, mag, ph, evaluate), nyquist, dt))
    if stable is False:
        out.update(Ms=math.nan, w_Ms=math.nan, Mt=math.nan, stability_margin=math.nan, disk_alpha=math.nan,
                   disk_gm_db=math.nan, disk_pm=math.nan)
        return out
    out.update(_sensitivity_margins(w, Ljw))
    return out


def _phase_margin(pms: list[float], wcs: list[float], mag: np.ndarray) -> dict[str, Any]:
    """Phase margin (the crossover of smallest |PM|), delay margin and the gain crossovers."""
    out: dict[str, Any] = {}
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
    return out


def _gain_margin(gms: list[float], wpcs: list[float], nyquist: complex | None, dt: float) -> dict[str, Any]:
    """Gain margin over the phase crossovers (and the Nyquist frequency of a discrete loop)."""
    out: dict[str, Any] = {}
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
    return out


def _sensitivity_margins(w: np.ndarray, Ljw: np.ndarray) -> dict[str, Any]:
    """Ms (and where), Mt, the stability margin 1/Ms and the symmetric disk margin of a stable loop."""
    out: dict[str, Any] = {}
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

    def frd(self, n: int = 4000, w_min: float = 1e-3) -> control.FrequencyResponseData:
        """L as a python-control FRD on which ``control.stability_margins``,
        ``bode_plot`` and ``nyquist_plot`` give this result's margins.

        Why not the ``StateSpace``: python-control's margins of a discrete system
        solve polynomial equations in z, which are ill-conditioned for a lifted
        loop (poles clustered near z = 1: a spurious |z| = 1.004 root gives PM
        124° at 2.7 rad/s instead of 112.4° at 1.5 rad/s), and both of its
        methods skip the Nyquist frequency (``_z_filter`` keeps arg z < π, the FRD
        grid stops below π/dt), where a sampled loop's gain margin often lies.
        This FRD has ``n`` log-spaced points from ``w_min`` rad/s, the crossovers
        of :attr:`margins` and the Nyquist frequency itself (L exactly real
        there), with ``smooth=True`` for python-control's root finding.
        """
        if _is_frd(self.L):
            return self.L
        L = self.L
        top = math.pi / L.dt if L.dt else 1e4
        w = np.logspace(math.log10(w_min), math.log10(top), n)
        extra = [self.margins.get(k, math.nan) for k in ("w_c", "w_pc")] + list(self.margins.get("crossovers", []))
        w = np.unique(np.concatenate([w, [x for x in extra if np.isfinite(x) and w_min < x <= top]]))
        H = _freqresp(L, w)
        if L.dt:
            H[-1] = _at_z(L, -1.0).real  # exactly real at z = -1
        return control.frd(H, w, dt=L.dt, smooth=True)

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
    fast opening), ``"harmonic"`` (fundamental-harmonic response L_00 of the
    multi-rate loop, an FRD: what a sinusoid test measures at any opening; at a
    fast opening its margins are not the loop's, whose gain margin is
    ``info["gm_exact"]``), ``"d2d"`` (Simulink-style per-block rate conversion),
    ``"continuous"`` (``ld`` must hold continuous forms).

    The result's ``L`` is a ``StateSpace`` (or an FRD for ``"harmonic"``);
    ``result.frd()`` is the same loop as a python-control FRD on which
    ``control.stability_margins``, ``bode_plot`` and ``nyquist_plot`` give
    these margins (see :meth:`LoopResult.frd`).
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
        return _harmonic_loop(ld, name, opening, kinks, omega)
    else:
        raise ValueError(f"kind must be 'sampled', 'harmonic', 'd2d' or 'continuous', got {kind!r}")
    dst = opening.split("->")[1].strip().split(".")[0]
    dt_dst = ld.blocks[dst].dt
    if kind == "sampled" and L.dt and 0 < dt_dst < L.dt - 1e-12:
        # the reader runs faster than the loop's period: L is not time invariant
        # there; the injection is held over the slow period (Simulink-style). The
        # closed loop's stability is not feedback(L)'s but the monodromy's
        rad = float(spectral_radius(ld.monodromy()[0]))
        res = LoopResult(name, opening, kind, kinks, L, margins(L, omega, stable=rad < 1.0, max_cl_pole=rad))
        res.info["note"] = (f"opening read at {1 / dt_dst:g} Hz inside a {1 / L.dt:g} Hz loop: injection "
                            f"held over {L.dt:g} s (ZOH toward the slowest rate), an approximation; "
                            f"stability from the multi-rate closed loop; use gain_margin_exact for the "
                            f"exact gain margin")
        return res
    return LoopResult(name, opening, kind, kinks, L, margins(L, omega))


def _harmonic_loop(ld: LinearDiagram, name: str, opening: str, kinks: str, omega: np.ndarray | None) -> LoopResult:
    """:func:`analyze_loop` of kind ``"harmonic"``: the FRD of L_00 and its margins,
    with the loop's exact gain margin from the closed-loop monodromy."""
    src, dst = ld._parse_opening(opening)
    reader_dt = ld.blocks[dst[0]].dt or ld.sampled_loop(opening).dt
    w = np.logspace(-2, math.log10(0.999 * math.pi / reader_dt), 800) if omega is None else np.asarray(omega)
    H, Tr = ld.harmonic_response(opening, w)
    Phi, _ = ld.monodromy()
    rad = float(spectral_radius(Phi))
    Hny = complex(ld.harmonic_response(opening, np.array([math.pi / Tr]))[0][0])
    m = response_margins(w, H, dt=Tr, nyquist=Hny, stable=rad < 1.0, max_cl_pole=rad,
                         evaluate=lambda ww: ld.harmonic_response(opening, ww)[0])
    if abs(Hny.imag) <= 1e-9 * abs(Hny) + 1e-15 and w[-1] < math.pi / Tr:
        # the reader's Nyquist frequency, where L_00 is real, closes the FRD
        w, H = np.append(w, math.pi / Tr), np.append(H, Hny.real)
    L = control.frd(H, w, dt=Tr, smooth=True)
    k_high = ld.gain_margin_exact(opening)[1]
    return LoopResult(name, opening, "harmonic", kinks, L, m,
                      {"note": "fundamental-harmonic response L_00 of the multi-rate loop (a "
                               "FrequencyResponseData): exactly what a sinusoid test measures, but the loop "
                               "is periodically time varying here, so margins read from L_00 are not the "
                               "loop's; the loop's gain margin is gm_exact (closed-loop monodromy)",
                       "gm_exact": k_high,
                       "gm_exact_db": 20 * math.log10(k_high) if 0 < k_high < math.inf else k_high})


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
