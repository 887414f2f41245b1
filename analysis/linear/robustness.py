"""Robustness of the slip controller's gains: envelopes, stability maps, uncertainty,
the rates' cost, and checks of the linear predictions against nonlinear runs.

Everything here builds on one hold (:mod:`analysis.operating_point`) and its
linearisation (:mod:`analysis.linearize`):

* :func:`envelope` -- margins at holds from 0.2 N to 16 N of grasp force (the load's
  mass chosen for each force) for the Table 2 objects;
* :func:`gain_map` -- closed-loop stability and margins over a (k_p, k_i) grid. The
  loop is linearised **once**; the PI block's linear model is affine in (k_p, k_i)
  (checked at a fourth point), so the grid is a batch of PI matrices substituted
  into the lifted loop and handled by batched numpy (monodromy eigenvalues for
  stability, frequency responses for margins);
* :func:`cd_map` -- the same over the C_d parameters (k_cd, z_cd, p_cd), each point
  a rebuilt ``cd_filter`` (its discretisation depends on them), with both slopes
  of |.| at the hold (35);
* :func:`uncertainty` -- the plant (the real object) off the controller's model:
  μ ± 20 %, β_A x/÷ 2, mass ± 20 %: worst-case margins, and the true S at the hold;
* :func:`rate_comparison` -- sampled-data vs continuous margins and the delay the
  difference corresponds to, next to the delays the rates explain;
* :func:`start_at_hold`, :func:`sinusoid_check` -- nonlinear multi-rate runs that
  start at the hold, with a small sinusoid injected at the loop opening, to check
  the sampled-data L(jω) in gain and phase.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from slipsim.analysis.linear.linearize import (LinearBlock, LinearDiagram, linearize_block, linearize_diagram,
                                               spectral_radius)
from slipsim.analysis.linear.loops import OPENINGS, analyze_loop, margins, resolve_opening
from slipsim.analysis.linear import operating_point as opm
from slipsim.blocks import roles
from slipsim.blocks.roles import role_of

__all__ = [
    "Progress",
    "batched_loop_margins",
    "gain_map",
    "cd_map",
    "envelope",
    "uncertainty",
    "rate_comparison",
    "equivalent_delay",
    "start_at_hold",
    "sinusoid_check",
    "types_of",
    "TABLE2_OBJECTS",
]

TABLE2_OBJECTS = ("big_resin_block", "small_resin_block", "plastic_bottle", "aluminum_can")


def types_of(diagram: Any) -> dict[str, str]:
    """Block name -> block type."""
    return {n: s.type for n, s in diagram.specs.items()}


class Progress:
    """A one-line progress bar on stderr (``enabled=False``: silent)."""

    def __init__(self, total: int, label: str = "", enabled: bool = True) -> None:
        self.total, self.label, self.enabled = max(int(total), 1), label, enabled
        self.t0 = time.perf_counter()
        self.done = 0

    def update(self, n: int = 1) -> None:
        self.done += n
        if not self.enabled:
            return
        f = min(self.done / self.total, 1.0)
        bar = "#" * int(30 * f)
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\r{self.label} [{bar:30s}] {self.done}/{self.total} {el:5.1f} s")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and not getattr(self, "_closed", False):
            sys.stderr.write("\n")
            sys.stderr.flush()
        self._closed = True

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()  # also on an error: the message starts on a line of its own


# --------------------------------------------------------------------------- #
# batched margins
# --------------------------------------------------------------------------- #
def _batched_response(A, B, C, D, T: float, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``L_k(e^{jω_k T})`` for the batch members ``idx`` at one frequency each."""
    n = A.shape[-1]
    z = np.exp(1j * w * T)
    M = z[:, None, None] * np.eye(n) - A[idx]
    X = np.linalg.solve(M, B[idx].astype(complex))
    return (C[idx].reshape(-1, 1, n) @ X)[:, 0, 0] + D[idx].reshape(-1)


def _batched_bisect(A, B, C, D, T, idx, lo, hi, g, iters: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Per batch member ``idx[k]``, the root of ``g(L)`` in ``[lo_k, hi_k]`` (rad/s),
    bisected on log-frequency with the exact response; returns (w, L there)."""
    la, lb = np.log(lo), np.log(hi)
    ga = g(_batched_response(A, B, C, D, T, idx, lo))
    for _ in range(iters):
        lm = 0.5 * (la + lb)
        gm = g(_batched_response(A, B, C, D, T, idx, np.exp(lm)))
        left = np.sign(gm) == np.sign(ga)
        la, ga = np.where(left, lm, la), np.where(left, gm, ga)
        lb = np.where(left, lb, lm)
    w = np.exp(0.5 * (la + lb))
    return w, _batched_response(A, B, C, D, T, idx, w)


def batched_loop_margins(A, B, C, D, T: float, w: np.ndarray) -> dict[str, np.ndarray]:
    """Margins of a batch of discrete SISO loops ``L_k`` (matrices with a leading
    batch axis; ``L = C (zI - A)^-1 B + D``, ``z = e^{jωT}``).

    The grid ``w`` (rad/s) only brackets the crossovers; each is then solved on
    the exact response (bisection on log-frequency, batched over the loops), as
    :func:`analysis.linear.loops.margins` does for one loop.

    Returns arrays ``pm`` (deg, at the first gain crossover), ``w_c`` (rad/s),
    ``gm`` (factor; from every phase crossover of -180 deg including the Nyquist
    frequency, the smallest increase), ``w_pc`` (rad/s), ``Ms``, and the
    frequency response ``L`` on the grid.
    """
    A = np.asarray(A); B = np.asarray(B); C = np.asarray(C); D = np.asarray(D)
    w = np.asarray(w, dtype=float)
    Lf = _batched_grid_response(A, B, C, D, T, w)
    L = Lf[:, :-1]
    out: dict[str, np.ndarray] = {}
    out["pm"], out["w_c"] = _batched_phase_margin(A, B, C, D, T, w, L)
    out["gm"], out["w_pc"] = _batched_gain_margin(A, B, C, D, T, w, L, Lf[:, -1])
    out["Ms"] = np.max(1.0 / np.abs(1.0 + L), axis=1)
    out["L"] = L
    return out


def _batched_grid_response(A, B, C, D, T: float, w: np.ndarray) -> np.ndarray:
    """``L_k(e^{jωT})`` on ``w`` and, last, at the Nyquist frequency (z = -1 exactly: L is real there)."""
    m, n = A.shape[0], A.shape[-1]
    wn = np.concatenate([w, [math.pi / T]])
    z = np.exp(1j * wn * T)
    z[-1] = -1.0
    Lf = np.empty((m, wn.size), dtype=complex)
    eye = np.eye(n)
    for j0 in range(0, wn.size, 64):
        zz = z[j0:j0 + 64]
        M = zz[None, :, None, None] * eye - A[:, None]
        X = np.linalg.solve(M, np.broadcast_to(B[:, None], (m, zz.size) + B.shape[1:]))
        Cb = np.broadcast_to(C.reshape(-1, 1, n), (m, 1, n))
        Db = np.broadcast_to(D.reshape(-1, 1), (m, 1))
        Lf[:, j0:j0 + zz.size] = (Cb[:, None] @ X)[..., 0, 0] + Db
    return Lf


def _batched_phase_margin(A, B, C, D, T: float, w: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Phase margin (deg) at the first gain crossover (|L| falls through 1), solved exactly,
    and that crossover (rad/s); inf without crossover, NaN when |L| > 1 up to Nyquist."""
    m = L.shape[0]
    mag = np.abs(L)
    r = np.arange(m)
    cross = (mag[:, :-1] >= 1.0) & (mag[:, 1:] < 1.0)
    has = cross.any(axis=1)
    i = np.argmax(cross, axis=1)
    pm = np.full(m, np.nan)
    wc = np.full(m, np.nan)
    if has.any():
        k = r[has]
        wk, Lk = _batched_bisect(A, B, C, D, T, k, w[i[has]], w[i[has] + 1], lambda x: np.log(np.abs(x)))
        p = np.degrees(np.mod(np.angle(Lk) + math.pi, 2 * math.pi))
        pm[has] = np.where(p > 180.0, p - 360.0, p)
        wc[has] = wk
    return np.where(has, pm, np.where(mag[:, -1] > 1.0, np.nan, np.inf)), wc


def _batched_gain_margin(A, B, C, D, T: float, w: np.ndarray, L: np.ndarray,
                         Lny: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gain margin (factor; inf without phase crossover) and its phase crossover (rad/s).

    Phase crossovers of any odd multiple of -180 deg are each solved exactly:
    angle(-L) is 0 there and continuous (its branch cut is on the positive axis).
    The Nyquist frequency counts when L is real and negative there.
    """
    m = L.shape[0]
    ph = np.unwrap(np.angle(L), axis=1)
    kk = np.floor((ph - math.pi) / (2 * math.pi))
    pr, pi_ = np.nonzero(kk[:, 1:] != kk[:, :-1])
    # the reported crossover is the one whose |L| is closest to 1 in log (the
    # smallest destabilising gain change, up or down), as analyze_loop reports
    inv_gm = np.zeros(m)
    wpc = np.full(m, np.nan)
    if pr.size:
        wk, Lk = _batched_bisect(A, B, C, D, T, pr, w[pi_], w[pi_ + 1], lambda x: np.angle(-x))
        for row, val, ww in zip(pr, np.abs(Lk), wk):
            if inv_gm[row] == 0 or abs(math.log(val)) < abs(math.log(inv_gm[row])):
                inv_gm[row], wpc[row] = val, ww
    ny = (Lny.real < 0) & (np.abs(Lny.imag) <= 1e-9 * np.abs(Lny) + 1e-15)
    with np.errstate(divide="ignore"):
        ny &= (inv_gm == 0) | (np.abs(np.log(np.abs(Lny))) < np.abs(np.log(np.where(inv_gm > 0, inv_gm, 1.0))))
    wpc = np.where(ny, math.pi / T, wpc)
    inv_gm = np.where(ny, np.abs(Lny), inv_gm)
    with np.errstate(divide="ignore"):
        gm = np.where(inv_gm > 0, 1.0 / np.where(inv_gm > 0, inv_gm, 1.0), np.inf)
    return gm, wpc


# --------------------------------------------------------------------------- #
# (k_p, k_i) map
# --------------------------------------------------------------------------- #
def _first(diagram: Any, role: str) -> str:
    """The first block (file order) with ``role`` (``blocks.roles``)."""
    for n, t in types_of(diagram).items():
        if role_of(t, role) is not None:
            return n
    raise ValueError(f"the diagram has no block with the role '{role}'")


def _relinearize(diagram: Any, op: Any, name: str, values: Mapping[str, Any], kinks: str = "regularized") -> LinearBlock:
    """One block rebuilt with new parameter values and linearised at ``op``."""
    b = diagram.blocks[name]
    bt = diagram.block_types[name]
    given = dict(diagram.effective_params[name])
    given.update(values)
    nb = bt.factory(name=name, dt=b.kernel.dt, **given)
    x = op.x[name]
    if nb.nstates != len(x):
        raise ValueError(f"block '{name}' changed its number of states with {dict(values)}")
    return linearize_block(nb, x, op.u[name], op.t, name=name, kinks=kinks)


def _stack(blocks: Sequence[LinearBlock]) -> LinearBlock:
    b0 = blocks[0]
    return LinearBlock(b0.name, b0.type, b0.dt, np.stack([b.A for b in blocks]), np.stack([b.B for b in blocks]),
                       np.stack([b.C for b in blocks]), np.stack([b.D for b in blocks]), b0.inputs, b0.outputs,
                       b0.states, b0.x0, b0.u0, b0.y0)


def _affine_pi(diagram, op, name, kp0, ki0):
    """(base, d/dk_p, d/dk_i) of the PI block's linear matrices, checked affine."""
    L00 = _relinearize(diagram, op, name, {"k_p": kp0, "k_i": ki0})
    L10 = _relinearize(diagram, op, name, {"k_p": kp0 + 1.0, "k_i": ki0})
    L01 = _relinearize(diagram, op, name, {"k_p": kp0, "k_i": ki0 + 1.0})
    L22 = _relinearize(diagram, op, name, {"k_p": 2.0 * kp0 + 3.0, "k_i": 2.0 * ki0 + 5.0})
    d = {}
    for m in "ABCD":
        M0, Mp, Mi = getattr(L00, m), getattr(L10, m) - getattr(L00, m), getattr(L01, m) - getattr(L00, m)
        pred = M0 + (kp0 + 3.0) * Mp + (ki0 + 5.0) * Mi
        if not np.allclose(pred, getattr(L22, m), rtol=1e-6, atol=1e-9):
            return None
        d[m] = (M0, Mp, Mi)
    return L00, d


def gain_map(
    diagram: Any,
    op: Any,
    kp: Sequence[float],
    ki: Sequence[float],
    *,
    opening: str = "f_ref",
    ld: LinearDiagram | None = None,
    progress: bool = True,
    chunk: int = 100,
    n_freq: int = 240,
) -> dict[str, Any]:
    """Closed-loop stability and margins over a (k_p, k_i) grid.

    Parameters
    ----------
    diagram, op : Diagram, OperatingPoint
        The hold (the operating point does not depend on k_p, k_i: e = 0 and the
        integrator holds the force).
    kp, ki : sequences
        Grid values of the PI gains (N per unit S, N/s per unit S).
    opening : str
        Loop opening for the margins (default the grasp-force reference into the
        50 Hz gripper, where the lifted loop transfer is exact).

    Returns
    -------
    dict
        ``kp``, ``ki`` (1-D), and 2-D arrays ``[i_kp, j_ki]``: ``radius`` (spectral
        radius of the closed-loop monodromy; < 1 stable), ``stable``, ``pm`` (deg),
        ``gm`` (factor), ``w_c``, ``w_pc`` (gain and phase crossovers, rad/s),
        ``Ms`` (NaN where unstable); ``seconds`` (wall time),
        ``points``, ``paper`` (the diagram's own gains).
    """
    t0 = time.perf_counter()
    kp = np.asarray(kp, dtype=float)
    ki = np.asarray(ki, dtype=float)
    if kp.ndim != 1 or ki.ndim != 1 or kp.size == 0 or ki.size == 0:
        raise ValueError("kp and ki must be non-empty 1-D sequences")
    if np.any(kp < 0) or np.any(ki < 0):
        raise ValueError("kp and ki must be >= 0")
    name = _first(diagram, roles.SLIP_REGULATOR)
    pv = diagram.blocks[name].param_values
    kp0, ki0 = float(pv["k_p"]), float(pv["k_i"])
    if ld is None:
        ld = linearize_diagram(diagram, op)
    types = types_of(diagram)
    opening_s = resolve_opening(ld, types, opening) if opening in OPENINGS else opening
    KP, KI = np.meshgrid(kp, ki, indexing="ij")
    pts = np.column_stack([KP.ravel(), KI.ravel()])
    aff = _affine_pi(diagram, op, name, kp0, ki0)
    res = {k: np.empty(len(pts)) for k in ("radius", "pm", "gm", "w_c", "w_pc", "Ms")}
    with Progress(len(pts), "sweep (k_p, k_i)", progress) as bar:  # closed on errors too
        w = None
        for s in range(0, len(pts), chunk):
            P = pts[s:s + chunk]
            over = {name: _pi_batch(diagram, op, name, ld.blocks[name], aff, P, (kp0, ki0))}
            Phi, _ = ld.monodromy(override=over, batch=(len(P),))
            res["radius"][s:s + len(P)] = spectral_radius(Phi)
            A, B, C, D, T = ld.sampled_loop(opening_s, override=over, batch=(len(P),), raw=True)
            if w is None:
                w = np.logspace(-2, math.log10(0.999 * math.pi / T), n_freq)
            bm = batched_loop_margins(A, B, C, D, T, w)
            for k in ("pm", "gm", "w_c", "w_pc", "Ms"):
                res[k][s:s + len(P)] = bm[k]
            bar.update(len(P))
    shape = (kp.size, ki.size)
    out = {k: v.reshape(shape) for k, v in res.items()}
    out["stable"] = out["radius"] < 1.0
    out["Ms"] = np.where(out["stable"], out["Ms"], np.nan)  # no sensitivity peak for an unstable loop
    out.update(kp=kp, ki=ki, opening=opening_s, paper=(kp0, ki0), points=len(pts),
               seconds=time.perf_counter() - t0, affine=aff is not None, period=T)
    return out


def _pi_batch(diagram: Any, op: Any, name: str, base: LinearBlock, aff, P: np.ndarray,
              k0: tuple[float, float]) -> LinearBlock:
    """The PI's linear block at each gain pair of ``P`` (rows k_p, k_i), stacked on a
    batch axis: from its affine form around the diagram's gains ``k0`` when it has
    one, else relinearised point by point (e.g. a saturated PI)."""
    if aff is None:
        return _stack([_relinearize(diagram, op, name, {"k_p": a, "k_i": b}) for a, b in P])
    L00, d = aff
    mats = {m: d[m][0][None] + (P[:, 0] - k0[0])[:, None, None] * d[m][1][None]
            + (P[:, 1] - k0[1])[:, None, None] * d[m][2][None] for m in "ABCD"}
    return LinearBlock(name, base.type, base.dt, mats["A"], mats["B"], mats["C"], mats["D"],
                       base.inputs, base.outputs, L00.states)


# --------------------------------------------------------------------------- #
# C_d map
# --------------------------------------------------------------------------- #
def cd_map(
    diagram: Any,
    op: Any,
    k_cd: Sequence[float],
    z_cd: Sequence[float],
    p_cd: Sequence[float],
    *,
    opening: str = "omega_hat",
    progress: bool = True,
) -> dict[str, Any]:
    """Stability and margins over the C_d parameters (36), both slopes of |.| (35).

    Margins are those of the loop C_d closes (opened at ω̂ into C_d by default);
    at a hold that loop has no gain crossover, so its gain margin (how far k_cd
    could grow) is the informative number.

    At a hold ω̂ = 0 sits on the kink of |C_d ω̂|: the map is computed with slope
    +1 and with slope -1 and a point counts as stable only if both are
    (``stable``); margins are the worse of the two. Grid axes ``[i_k, j_z, l_p]``;
    points with ``z_cd <= p_cd`` (not the paper's lag network) are NaN.
    """
    t0 = time.perf_counter()
    k_cd, z_cd, p_cd = (np.asarray(v, dtype=float) for v in (k_cd, z_cd, p_cd))
    for nm, v in (("k_cd", k_cd), ("z_cd", z_cd), ("p_cd", p_cd)):
        if v.ndim != 1 or v.size == 0 or np.any(v <= 0):
            raise ValueError(f"{nm} must be a non-empty 1-D sequence of positive values")
    name = _first(diagram, roles.DYNAMIC_FILTER)
    types = types_of(diagram)
    lds = {k: linearize_diagram(diagram, op, kinks=k) for k in ("plus", "minus")}
    opening_s = resolve_opening(lds["plus"], types, opening) if opening in OPENINGS else opening
    shape = (k_cd.size, z_cd.size, p_cd.size)
    radius = np.full(shape, np.nan)
    pm = np.full(shape, np.nan)
    gm = np.full(shape, np.nan)
    idx = [(i, j, l) for i in range(shape[0]) for j in range(shape[1]) for l in range(shape[2])
           if z_cd[j] > p_cd[l]]
    with Progress(len(idx), "sweep C_d", progress) as bar:  # closed on errors too
        blocks = []
        for i, j, l in idx:
            blocks.append(_relinearize(diagram, op, name, {"k_cd": k_cd[i], "z_cd": z_cd[j], "p_cd": p_cd[l]}))
            bar.update()
    if idx:
        blk = _stack(blocks)
        r_all, pm_all, gm_all = [], [], []
        for k, ld in lds.items():
            Phi, _ = ld.monodromy(override={name: blk}, batch=(len(idx),))
            r_all.append(spectral_radius(Phi))
            A, B, C, D, T = ld.sampled_loop(opening_s, override={name: blk}, batch=(len(idx),), raw=True)
            bm = batched_loop_margins(A, B, C, D, T, np.logspace(-2, math.log10(0.999 * math.pi / T), 240))
            pm_all.append(bm["pm"]); gm_all.append(bm["gm"])
        r = np.max(r_all, axis=0); p = np.min(pm_all, axis=0); g = np.min(gm_all, axis=0)
        for n, (i, j, l) in enumerate(idx):
            radius[i, j, l], pm[i, j, l], gm[i, j, l] = r[n], p[n], g[n]
    pv = diagram.blocks[name].param_values
    return {"k_cd": k_cd, "z_cd": z_cd, "p_cd": p_cd, "radius": radius, "stable": radius < 1.0, "pm": pm,
            "gm": gm, "paper": (pv["k_cd"], pv["z_cd"], pv["p_cd"]), "points": len(idx),
            "seconds": time.perf_counter() - t0, "opening": opening_s}


# --------------------------------------------------------------------------- #
# envelope, uncertainty, rates
# --------------------------------------------------------------------------- #
def _loops_at(d, op, openings, kinds=("sampled", "continuous"), kinks: str = "regularized"):
    types = types_of(d)
    out = {}
    ld = linearize_diagram(d, op, kinks=kinks)
    ldc = linearize_diagram(d, op, continuous=True, kinks=kinks) if "continuous" in kinds else None
    for o in openings:
        for k in kinds:
            r = analyze_loop(ldc if k == "continuous" else ld, o, types=types, kind=k, kinks=kinks)
            out[(o, k)] = r
    return out, ld, ldc


def envelope(
    diagram: Any,
    forces: Sequence[float] = (0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 16.0),
    objects: Sequence[str | None] = TABLE2_OBJECTS,
    *,
    l_cog: float | None = None,
    t: float | None = None,
    openings: Sequence[str] = ("f_ref",),
    progress: bool = True,
    kinks: str = "regularized",
) -> list[dict[str, Any]]:
    """Margins at holds across the force envelope and the objects.

    For each object and target grasp force the load's mass is solved so that the
    hold needs that force; rows carry the margins of the sampled-data and the
    continuous loops at each opening, plus the exact sampled-data gain margin and
    the static loop sensitivity ``dS/df_n`` at the hold.
    """
    rows = []
    with Progress(len(forces) * len(objects), "envelope", progress) as bar:
        for obj in objects:
            for fn in forces:
                rows.append(_envelope_row(diagram, obj, fn, l_cog, t, openings, kinks))
                bar.update()
    return rows


def _envelope_row(diagram, obj, fn, l_cog, t, openings, kinks) -> dict[str, Any]:
    """One envelope point; a force with no hold is a row with ``hold`` False."""
    try:
        d, op = opm.hold_point(diagram, obj=obj, f_n=fn, l_cog=l_cog, t=t)
    except opm.NoHoldError as e:
        return {"object": obj or "diagram", "f_n": float(fn), "hold": False, "reason": str(e)}
    loops, ld, ldc = _loops_at(d, op, openings, kinks=kinks)
    row = {"kinks": kinks, "object": obj or "diagram", "f_n": float(op.info["f_n"]), "hold": True, "mass": op.info["mass"],
           "c_tilde": _get(op, d, roles.COR, "c_tilde"), "dS_dfn": _dS_dfn(d, op, ldc)}
    for (o, k), r in loops.items():
        m = r.margins
        for key in ("gm", "gm_db", "pm", "w_c", "delay_margin", "disk_alpha", "Ms", "stable"):
            row[f"{o}.{k}.{key}"] = m[key]
    o = resolve_opening(ld, types_of(d), openings[0]) if openings[0] in OPENINGS else openings[0]
    row["gm_exact"] = ld.gain_margin_exact(o)[1]
    return row


def _get(op, d, role, sig):
    try:
        return op[f"{_first(d, role)}.{sig}"]
    except (KeyError, ValueError):
        return float("nan")


def _dS_dfn(d, op, ldc: LinearDiagram | None = None) -> float:
    """Total static gain dS/df_n (1/N) of the loop at the hold: S's steady change
    per newton of grasp force, through every path (sensor, CoR estimate (13),
    observer (21)-(22), indicator (37)), the finger's output cut from all it drives
    (continuous idealisation, at a frequency 1e-6 rad/s: a neutral state such as
    the object's angle makes the exact DC singular)."""
    try:
        ind, fin = _first(d, roles.CONTROLLER_MODEL), _first(d, roles.GRASP_FORCE)
    except ValueError:
        return float("nan")
    if ldc is None:
        ldc = linearize_diagram(d, op, continuous=True)
    return float(ldc.static_gain((fin, role_of(d.blocks[fin], roles.GRASP_FORCE)), (ind, "S")))


def uncertainty(
    diagram: Any,
    *,
    obj: str | None = None,
    f_n: float = 5.0,
    l_cog: float | None = None,
    t: float | None = None,
    mu: Sequence[float] = (0.8, 1.0, 1.2),
    beta_a: Sequence[float] = (0.5, 1.0, 2.0),
    mass: Sequence[float] = (0.8, 1.0, 1.2),
    opening: str = "f_ref",
    progress: bool = True,
    kinks: str = "regularized",
) -> dict[str, Any]:
    """Margins when the real object differs from the controller's model.

    The controller (CoR estimator, observer, indicator) keeps the nominal contact
    of ``obj``; the plant (``slider``) gets μ and β_A scaled by the factors given,
    and the load's mass is scaled (nominal mass: the one whose hold needs
    ``f_n``). Each corner gets its own hold. Returns the rows, the worst case of
    each margin over the corners that hold, and the true slippage indicator at
    the force the controller settles at.

    A corner without a hold is a finding, not an error: where the real object's
    indicator ``S_true >= 1`` (e.g. μ 20 % below the model with S̄_a = 0.8: the
    object is at breakaway) it slips although the controller sees S = S̄_a; such
    rows have ``hold`` False, a ``reason``, NaN margins, and are listed in
    ``worst["no_hold"]``.
    """
    d0, op0 = opm.hold_point(diagram, obj=obj, f_n=f_n, l_cog=l_cog, t=t)
    c0 = opm.contact_of(d0)
    m0 = op0.info["mass"]
    slider = _first(d0, roles.PLANT)
    load = _first(d0, roles.LOAD)
    combos = [(a, b, c) for a in mu for b in beta_a for c in mass]
    rows = []
    with Progress(len(combos), "uncertainty", progress) as bar:
        for a, b, c in combos:
            ch = {f"{slider}.mu": c0.mu * a, f"{slider}.beta_a": c0.beta_a * b, f"{load}.mass": m0 * c}
            row = {"mu_factor": a, "beta_a_factor": b, "mass_factor": c}
            rows.append(_corner(d0, op0.t, ch, row, opening, kinks))
            bar.update()
    return {"rows": rows, "worst": _worst_corners(rows), "nominal_mass": m0, "object": obj or "diagram", "f_n": f_n,
            "opening": opening, "kinks": kinks}


_CORNER_KEYS = ("gm_db", "pm", "w_c", "delay_margin", "disk_alpha", "Ms", "stable")


def _corner(d0: Any, t: float, ch: Mapping[str, float], row: dict, opening: str, kinks: str) -> dict[str, Any]:
    """One corner of :func:`uncertainty`: the plant changed by ``ch``, its hold and margins
    (or ``hold`` False with the reason, NaN margins)."""
    dc = d0.with_params(ch)
    # the real object at the force the controller settles at (its own model)
    f_star = opm.quasi_static_force(dc, t)
    row = {**row, "f_n": f_star, "S_true": opm.plant_indicator(dc, f_star, t)}
    try:
        d, op = opm.hold_point(d0, params=ch, t=t)  # NoHoldError where S_true >= 1
    except opm.NoHoldError as e:
        return {**row, "hold": False, "reason": f"no hold ({e})",
                **{k: (False if k == "stable" else math.nan) for k in _CORNER_KEYS}}
    loops, _, _ = _loops_at(d, op, [opening], kinds=("sampled",), kinks=kinks)
    r = loops[(opening, "sampled")]
    return {**row, "f_n": op.info["f_n"], "hold": True, **{k: r.margins[k] for k in _CORNER_KEYS}}


def _worst_corners(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The worst of each margin over the stable corners that hold, and the corners without a hold."""
    held = [r for r in rows if r["hold"]]

    def worst(key, fun):
        vals = [r[key] for r in held if r["stable"] and not math.isnan(r[key])]
        return fun(vals) if vals else math.nan

    return {
        "pm": worst("pm", min),
        "gm_db": worst("gm_db", min),
        "delay_margin": worst("delay_margin", min),
        "disk_alpha": worst("disk_alpha", min),
        "Ms": worst("Ms", max),
        "all_stable": all(r["stable"] for r in held),
        "all_hold": len(held) == len(rows),
        "no_hold": [{k: r[k] for k in ("mu_factor", "beta_a_factor", "mass_factor", "S_true", "reason")}
                    for r in rows if not r["hold"]],
        "S_true_max": max(r["S_true"] for r in rows),
    }


def _has(d, role) -> bool:
    return any(role_of(t, role) is not None for t in types_of(d).values())


def equivalent_delay(ld: LinearDiagram, ldc: LinearDiagram, opening: str, *, kind: str = "sampled",
                     omega: np.ndarray | None = None, n: int = 60) -> dict[str, list[float]]:
    """The delay the sampled-data loop adds to the continuous idealisation, as a
    function of frequency: ``τ(ω) = (∠L_cont(jω) - ∠L_sampled(e^{jωT})) / ω``
    (s), with ``phase_lost_deg`` the phase difference (deg) at the same ω. A
    sample-and-hold is a delay of T/2 only at low frequency; the sampled inner
    loops change their poles too, so τ varies with ω. ``kind``: ``"sampled"``
    (lifted) or ``"harmonic"`` (L_00, at a fast opening). Default grid: ``n``
    log-spaced points from 0.1 rad/s to 0.9 x the Nyquist frequency.
    """
    Ls = ld.sampled_loop(opening)
    Lc = ldc.continuous_loop(opening)
    if omega is None:
        omega = np.logspace(-1, math.log10(0.9 * math.pi / Ls.dt), n)
    w = np.asarray(omega, dtype=float)
    hs = ld.harmonic_response(opening, w)[0] if kind == "harmonic" else Ls(np.exp(1j * w * Ls.dt))
    hc = Lc(1j * w)
    dphi = np.angle(np.asarray(hc) / np.asarray(hs))  # wrapped to (-pi, pi]
    return {"w": w.tolist(), "phase_lost_deg": np.degrees(dphi).tolist(), "delay_s": (dphi / w).tolist()}


def rate_comparison(diagram: Any, op: Any, openings: Sequence[str] = ("f_ref", "S")) -> dict[str, Any]:
    """Sampled-data vs continuous margins, and the delay the rates explain.

    The phase the rates cost, ``Δφ(ω) = ∠L_cont - ∠L_sampled`` at one frequency,
    corresponds to a delay ``τ(ω) = Δφ(ω) / ω`` that depends on the frequency
    (:func:`equivalent_delay`; reported on a grid and at the sampled loop's
    gain crossover). The rates explain, per sample-and-hold stage on the loop,
    half a sample (ZOH): the 50 Hz gripper command (10 ms) and each 500 Hz stage
    (1 ms), plus the one-sample computational delays of chained discrete blocks.
    Both are reported (the sampled gripper's inner force loop also changes its
    pole, which offsets part of the ZOH lag; see ``inner_loop``).
    """
    types = types_of(diagram)
    ld = linearize_diagram(diagram, op)
    ldc = linearize_diagram(diagram, op, continuous=True)
    out: dict[str, Any] = {"openings": {}}
    dts = sorted({float(s.dt if s.dt is not None else diagram.block_types[n].default_dt)
                  for n, s in diagram.specs.items()} - {0.0})
    for o in openings:
        rs = analyze_loop(ld, o, types=types)
        if "note" in rs.info:  # a fast opening: the exact loop there is the harmonic one
            rs = analyze_loop(ld, o, types=types, kind="harmonic")
        rc = analyze_loop(ldc, o, types=types, kind="continuous")
        rd = analyze_loop(ld, o, types=types, kind="d2d")
        wc = rs.margins["w_c"]
        delay = equivalent_delay(ld, ldc, rs.opening, kind=rs.kind)
        at_wc = equivalent_delay(ld, ldc, rs.opening, kind=rs.kind, omega=np.array([wc])) if np.isfinite(wc) else None
        keys = ("pm", "gm_db", "w_c", "delay_margin", "disk_alpha", "Ms")
        out["openings"][o] = {
            "sampled_kind": rs.kind,
            "sampled": {k: rs.margins[k] for k in keys},
            "d2d": {k: rd.margins[k] for k in keys},
            "continuous": {k: rc.margins[k] for k in keys},
            # both phases at the sampled loop's crossover (one frequency), not the
            # difference of two margins read at two crossovers
            "phase_lost_deg": float(at_wc["phase_lost_deg"][0]) if at_wc else math.nan,
            "equivalent_delay_s": float(at_wc["delay_s"][0]) if at_wc else math.nan,
            "equivalent_delay_vs_frequency": delay,
            "gm_exact": ld.gain_margin_exact(rs.opening)[1],
        }
    # the delays the rates explain at the f_ref loop
    try:
        g = _first(diagram, roles.GRIPPER_RATE)
        Tg = diagram.blocks[g].kernel.dt
        kf = diagram.blocks[g].param_values[role_of(diagram.blocks[g], roles.GRIPPER_RATE)["gain"]]
    except (ValueError, KeyError):
        Tg, kf = 0.0, float("nan")
    try:  # the tactile rate: the sensor's sample time
        fast = float(diagram.blocks[_first(diagram, roles.TACTILE_RATE)].kernel.dt)
    except ValueError:
        fast = min([d for d in dts if d > 0], default=0.0)
    out["zoh_delays_s"] = {"gripper_50Hz_half_sample": Tg / 2, "tactile_500Hz_half_sample": fast / 2}
    # the gripper's inner loop dx/dt = k_f (x_ref - x) sampled at Tg: pole 1 - k_f Tg
    # (forward Euler through the ZOH integrator) instead of exp(-k_f Tg)
    if Tg and np.isfinite(kf):
        out["inner_loop"] = {"k_f": kf, "T": Tg, "discrete_pole": 1 - kf * Tg,
                             "continuous_pole_sampled": math.exp(-kf * Tg)}
    return out


# --------------------------------------------------------------------------- #
# nonlinear checks
# --------------------------------------------------------------------------- #
# How a block's initial state is set from an operating point: each state's
# ``init`` parameter in the block's declaration (state -> param).
def _init_params(block_type: str) -> dict[str, str]:
    from slipsim.blocks.core import registry

    bt = registry().get(block_type)
    return {s.name: s.init for s in bt.states if s.init} if bt is not None else {}


def start_at_hold(d: Any, op: Any, *, no_lift: bool = True) -> Any:
    """The diagram with every block starting at the hold ``op`` (as far as block
    parameters allow: slider/observer states, PI integrator, lags, finger force),
    the object hanging from t = 0 and (``no_lift``) the lift moved past the end."""
    ch: dict[str, Any] = {}
    types = types_of(d)
    for n, t in types.items():
        b = d.blocks[n]
        for s, p in _init_params(t).items():
            if s in b.state_labels:
                ch[f"{n}.{p}"] = float(op.x[n][b.state_labels.index(s)])
        for y, p in (role_of(t, roles.INIT_FROM_OUTPUT) or {}).items():
            ch[f"{n}.{p}"] = float(op.y[n][b.output_labels.index(y)])
        for p, value in (role_of(t, roles.AT_HOLD) or {}).items():
            ch[f"{n}.{p}"] = value
        if role_of(t, roles.DEFERRABLE) and no_lift:
            ch[f"{n}.{role_of(t, roles.DEFERRABLE)}"] = 1e6
    return d.with_params(ch)


def _fourier(t: np.ndarray, x: np.ndarray, w: float) -> complex:
    return complex(np.sum(x * np.exp(-1j * w * t)) * 2.0 / t.size)


def _measured_loop(base: Any, opening: str, src: str, v0: float, w: float, amplitude: float, settle: float,
                   periods: int, T: float) -> tuple[complex, float]:
    """-V/W at ``w`` (rad/s) from a run of ``base`` with a sine added on ``opening``, and the run's
    duration: the signals at the destination's hits (period ``T``) over whole periods after ``settle``."""
    import slipsim.diagrams as dg

    per = 2 * math.pi / w
    n_per = max(periods, int(math.ceil(1.0 / per)))  # at least ~1 s of data
    dur = settle + n_per * per
    dd = base.add_block("probe", {"type": "sine", "params": {"amplitude": amplitude, "frequency": w / (2 * math.pi),
                                                             "start": 0.5}})
    dd = dd.insert("inj", {"type": "add"}, between=opening, connections=["probe.y -> inj.u2"])
    dd = dd.replace(duration=dur, log=[src, "inj.y"])
    r = dg.simulate(dd)
    t = r.t
    hits = np.round(t / T, 9) == np.round(np.round(t / T), 9)
    sel = hits & (t >= dur - n_per * per - 1e-9) & (t < dur - 1e-9)
    ts = t[sel]
    V = _fourier(ts, r[src][sel] - v0, w)
    W = _fourier(ts, r["inj.y"][sel] - v0, w)
    return -V / W, dur


def sinusoid_check(
    d: Any,
    op: Any,
    freqs_rad_s: Iterable[float],
    *,
    opening: str = "f_ref",
    amplitude: float | None = None,
    settle: float = 4.0,
    periods: int = 2,
    L: Any = None,
) -> list[dict[str, Any]]:
    """Measure L(jω) in the nonlinear multi-rate simulation and compare.

    A ``sine`` is added (``add`` block ``inj``) on the opened connection
    ``src.out -> dst.in``; the run starts at the hold. After ``settle`` seconds,
    over ``periods`` whole periods, the signals at the destination's sample hits
    (``w`` = what ``dst`` reads = ``inj.y``, ``v`` = ``src.out``) are correlated
    with ``e^{-jωt}``; the measured loop transfer is ``-V/W`` (the sign convention
    of :mod:`analysis.loops`). Compared with the sampled-data loop: its
    fundamental-harmonic response (:meth:`~analysis.linearize.LinearDiagram.harmonic_response`,
    equal to the lifted ``L(e^{jωT})`` at the 50 Hz gripper's input), or ``L`` if given.

    Returns rows: ``w`` (rad/s), measured and predicted gain and phase (deg), the
    gain error (relative) and the phase error (deg).
    """
    types = types_of(d)
    ld = linearize_diagram(d, op)
    o = resolve_opening(ld, types, opening) if opening in OPENINGS else opening
    src, dst = (s.strip() for s in o.split("->"))
    # the destination reads the loop at its own rate: sample there; predict with
    # the fundamental-harmonic response (= the lifted L at a slow-rate opening)
    T = float(ld.blocks[dst.split(".")[0]].dt) or float(ld.sampled_loop(o).dt)
    if amplitude is None:
        amplitude = 0.02 * max(abs(op[src]), 0.05)
    base = start_at_hold(d, op)
    rows = []
    for w in freqs_rad_s:
        w = float(w)
        meas, dur = _measured_loop(base, o, src, op[src], w, amplitude, settle, periods, T)
        pred = complex(L(np.exp(1j * w * L.dt))) if L is not None else complex(ld.harmonic_response(o, np.array([w]))[0][0])
        rows.append({"w": w, "gain_meas": abs(meas), "gain_pred": abs(pred),
                     "phase_meas": math.degrees(np.angle(meas)), "phase_pred": math.degrees(np.angle(pred)),
                     "gain_err": abs(meas) / abs(pred) - 1.0,
                     "phase_err": (math.degrees(np.angle(meas / pred)) + 180.0) % 360.0 - 180.0,
                     "amplitude": amplitude, "duration": dur})
    return rows
