"""Distributed contact mechanics: a grid of LuGre cells on the pressure disc.

A reference model of the soft-finger contact written independently of the reduced
LuGre-limit-surface model of :mod:`blocks.paper.contact` (it uses none of its
tables, its CoR estimate or its g, σ1 formulas; only the parameter presets
:class:`~blocks.paper.contact.ContactParams`). The contact disc of radius
ρ = δ f_n^γ (paper §2) is cut into cells; each cell carries its share of the
normal load, a two-dimensional LuGre bristle and a viscous term, and moves with
the rigid object. The friction wrench is the sum over the cells, so the limit
surface, the CoR and the coupling of translation and rotation come out of the
cells rather than being assumed (paper (5)-(6) are their continuum limit).

Grid (built once in numpy, normalised to the unit disc, ``contact_grid``):
``square`` (n × n cells on the square around the disc, edge cells clipped to the
disc) or ``polar`` (⌈n/2⌉ rings, about equal-area sectors, a multiple of 4 per ring,
so both grids are symmetric under x → −x and y → −y). Every cell is sampled by
an m × m sub-grid: area Ã_i (the part inside the disc), centroid (x̃_i, ỹ_i) and
mean Xydas–Kao pressure p̃_i ∝ (1 − r^k)^(1/k) of the object's k (ζ = 0.6354:
k ≈ 4). q_i = Ã_i p̃_i / Σ Ã p̃ is the cell's fraction of f_n, exact on every grid.

Cell mechanics (SI; ρ, f_n held over a block step). Cell i at r_i = ρ (x̃_i, ỹ_i)
moves with the object's velocity field (contact-centre velocity (v_x, v_y),
rotation ω about the contact normal)::

    v_i  = (v_x − ω y_i, v_y + ω x_i)                                   (m/s)
    ż_i  = v_i − |v_i| z_i / z_max,i − r (z_i − clip(z_i, z_max,i))     (LuGre, 2-D)
    F_i  = −(K_i z_i + D_i ż_L,i + B_i v_i)                             (N, on the object)

with the Coulomb level of the cell F_c,i = μ f_n q_i (3), z_max,i = F_c,i / K_i,
ż_L the LuGre part of ż (the damping does not act on the relaxation). Stiffness,
damping and viscosity per cell are per-area coefficients scaled so that, on the
grid itself, a pure rotation's aggregate is Table 1's (σ0 and σ_z in (1)-(2),
σ1(c~ = 0) = π ρ⁴ β_A / 2 of (17))::

    K_i = σ0 Ã_i / (ρ² J̃),   D_i = σ_z Ã_i / (ρ² J̃),   B_i = β_A ρ² (π/2) Ã_i / J̃,
    J̃ = Σ Ã_i (x̃_i² + ỹ_i²)  (→ π/2)

so Σ K_i |r_i|² = σ0 exactly. Off-centre rotations and translations then have the
continuum's σ1 = π ρ⁴ β_A (c~² + 1/2) of (17) and translational stiffness
K_t = Σ K_i → 2σ0/ρ² up to the grid error. The bristle deflection is stored
normalised, w_i = z_i / ρ (so a stuck twist keeps its torque as ρ changes with
f_n, as σ0 z of the reduced (2) does).

Steady sliding: every bristle sits at z_max v̂_i, F_i = −F_c,i v̂_i − B_i v_i, and
the Coulomb part of the wrench of a rotation about (c~ρ, 0) is the grid's
quadrature of the limit surface (5), (6): :func:`steady_wrench`.

Time integration (the block's, :func:`nb_substep`). One substep of length h with
the load and f_n held is implicit Euler for the body velocity V = (v_x, v_y, ω)
and exact per cell:

1. with the cell velocity v_i held over the substep at its end value, (1) is
   linear with the rate a_i = |v_i| / z_max,i and its exact solution is
   ``z⁺ = e z + φ v``, e = exp(−a h), φ = (1 − e)/a (→ h when a h → 0); z⁺ is a
   convex combination of z and z_max v̂, so |z| never leaves its bound;
2. the body's step ``M (V⁺ − V)/h = W_load + Σ B_iᵀ F_i(z⁺, (z⁺ − z)/h, v⁺)`` is a
   3 × 3 nonlinear system in V⁺ (a enters through |v⁺|), solved by Newton's
   method with the analytic Jacobian (2 iterations typically; M = diag(m, m, J),
   a massless translation m = 0 is regular: the friction terms are);
3. the relaxation beyond a shrunken bound is applied exactly,
   z_b + (z − z_b) e^{−r h}.

Implicit Euler is L-stable and the cells' e^{−a h} exact at any a h, so the
stiff modes (cell rates a up to 1e9 1/s at the rim where the pressure vanishes,
the σ_z-damped stick mode (σ_z/m)(2/ρ²) ≈ 5e6 1/s of a translation) need no step
control. Taking a at the step's *start* velocity instead (a linear solve) was
tried first: it acts as a spurious damping F_c/|v| on every change of speed and
was 57 % off at h = 1 ms at the onset of sliding; with a at the end velocity the
error is first order and small (scipy LSODA on :func:`nb_rhs`, rtol 1e-7, a
5-cell-diameter grid, combined load 1.1 × the LS at c~ = 0.5, 0.3 s: max error of
ω 2.6 % at h = 1 ms, 1.3 % at 0.5 ms (the default 2 substeps per 1 ms), 0.67 % at
0.25 ms, 0.04 % at 16 µs).

Normal forces below ``FN_MIN`` (1e-3 N) are raised to it (ρ and F_c stay > 0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "FN_MIN",
    "GRID_SHAPES",
    "contact_grid",
    "pressure_shape",
    "cell_coefficients",
    "steady_wrench",
    "ls_grid",
    "nb_cell_coefficients",
    "N_COEFFS",
    "nb_substep",
    "nb_wrench",
    "nb_rhs",
    "nb_dissipation",
]

#: Normal-force floor (N): below it ρ, F_c and the cell stiffness would vanish.
FN_MIN = 1e-3
#: Grid shapes of :func:`contact_grid`.
GRID_SHAPES = ("square", "polar")
#: Sub-samples per cell side used for the cell's area, centroid and mean pressure.
SUBSAMPLES = 12

# column layout of the packed grid (n_cells × 4): x~, y~, A~, q
GX, GY, GA, GQ = 0, 1, 2, 3


def pressure_shape(r: np.ndarray, k: float) -> np.ndarray:
    """Xydas–Kao pressure profile (1 − r^k)^(1/k) on the unit disc (0 outside).

    Parameters
    ----------
    r : ndarray
        Normalised radius r/ρ (-).
    k : float
        Pressure exponent >= 2 (``math.inf``: uniform).
    """
    r = np.asarray(r, dtype=float)
    inside = r < 1.0
    out = np.zeros_like(r)
    if math.isinf(k):
        out[inside] = 1.0
    else:
        out[inside] = (1.0 - r[inside] ** k) ** (1.0 / k)
    return out


def _square_cells(n: int) -> np.ndarray:
    """Cell rectangles (x0, x1, y0, y1) of an n × n grid over [−1, 1]², shape (n², 4)."""
    e = np.linspace(-1.0, 1.0, n + 1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    i, j = i.ravel(), j.ravel()
    return np.column_stack([e[i], e[i + 1], e[j], e[j + 1]])


def _sample_square(cells: np.ndarray, m: int):
    """Sub-sample points (n_cells, m²) of each rectangle and the area of one sub-cell."""
    s = (np.arange(m) + 0.5) / m
    su, sv = (a.ravel() for a in np.meshgrid(s, s))
    x0, x1, y0, y1 = (cells[:, k:k + 1] for k in range(4))
    return x0 + (x1 - x0) * su, y0 + (y1 - y0) * sv, ((x1 - x0) * (y1 - y0))[:, 0] / (m * m)


def _polar_cells(n: int) -> np.ndarray:
    """Ring/sector cells (r0, r1, th0, th1): ⌈n/2⌉ rings, sectors a multiple of 4."""
    nr = (n + 1) // 2
    cells = []
    for j in range(nr):
        r0, r1 = j / nr, (j + 1) / nr
        rm = 0.5 * (r0 + r1)
        # about square cells: arc length ~ ring width; a multiple of 4 for the symmetries
        ns = max(4, 4 * int(round(2.0 * math.pi * rm * nr / 4.0)))
        for i in range(ns):
            cells.append((r0, r1, 2.0 * math.pi * i / ns, 2.0 * math.pi * (i + 1) / ns))
    return np.array(cells)


def _sample_polar(cells: np.ndarray, m: int):
    """Equal-area sub-samples (uniform in r² and θ) of each ring sector."""
    s = (np.arange(m) + 0.5) / m
    su, sv = (a.ravel() for a in np.meshgrid(s, s))
    r0, r1, t0, t1 = (cells[:, k:k + 1] for k in range(4))
    R = np.sqrt(r0 * r0 + (r1 * r1 - r0 * r0) * su)
    T = t0 + (t1 - t0) * sv
    area = (0.5 * (r1 * r1 - r0 * r0) * (t1 - t0))[:, 0] / (m * m)
    return R * np.cos(T), R * np.sin(T), area


def contact_grid(n: int, shape: str = "square", k: float = 4.0, subsamples: int = SUBSAMPLES) -> np.ndarray:
    """Cells of the unit contact disc with their area and share of the normal load.

    Parameters
    ----------
    n : int
        Cells across the diameter (>= 3): an n × n square grid, or ⌈n/2⌉ rings.
    shape : {"square", "polar"}
        Grid shape.
    k : float
        Xydas–Kao pressure exponent (>= 2, ``math.inf`` uniform) of the object.
    subsamples : int
        Sub-samples per cell side for area, centroid and mean pressure.

    Returns
    -------
    ndarray, shape (n_cells, 4)
        Columns x~, y~ (centroid, units of ρ), A~ (area, units of ρ²; sums to π
        up to the sub-sampling of the rim), q (fraction of f_n; sums to 1).
        Cells with no part inside the disc are dropped.

    Raises
    ------
    ValueError
        ``n`` not an integer >= 3, unknown ``shape``, ``k`` < 2.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(f"contact_grid: 'n' must be an integer >= 3 (cells across the diameter), got {n!r}")
    if shape not in GRID_SHAPES:
        raise ValueError(f"contact_grid: 'shape' must be one of {', '.join(GRID_SHAPES)}, got {shape!r}")
    if not (isinstance(k, (int, float)) and k >= 2.0):
        raise ValueError(f"contact_grid: pressure exponent 'k' must be >= 2, got {k!r}")
    if shape == "square":
        X, Y, a = _sample_square(_square_cells(int(n)), subsamples)
    else:
        X, Y, a = _sample_polar(_polar_cells(int(n)), subsamples)
    R = np.hypot(X, Y)
    inside = R < 1.0
    p = np.where(inside, pressure_shape(np.minimum(R, 1.0), k), 0.0)
    cnt = inside.sum(axis=1)
    keep = cnt > 0
    cnt_k = cnt[keep]
    rows = np.column_stack([
        np.where(inside, X, 0.0).sum(axis=1)[keep] / cnt_k,
        np.where(inside, Y, 0.0).sum(axis=1)[keep] / cnt_k,
        a[keep] * cnt_k,
        a[keep] * p.sum(axis=1)[keep],
    ])
    g = np.array(rows, dtype=float)
    # exact zeros on the axes (round-off would give the centre cell of a pure
    # rotation a velocity direction, hence a full Coulomb force in steady sliding)
    xy = g[:, :2]
    xy[np.abs(xy) < 1e-12] = 0.0
    g[:, GQ] /= g[:, GQ].sum()
    return np.ascontiguousarray(g)


def cell_coefficients(grid: np.ndarray, f_n: float, mu: float, sigma0: float, sigma_z: float, beta_a: float,
                      delta: float, gamma: float) -> dict[str, np.ndarray | float]:
    """Per-cell SI coefficients at a normal force (numpy view of :func:`nb_cell_coefficients`).

    Returns ``{"rho", "x", "y", "K", "D", "B", "F_c"}``: radius ρ (m), cell
    positions (m), bristle stiffness K (N/m), damping D (N·s/m), viscosity B
    (N·s/m) and Coulomb level F_c = μ f_n q (N).
    """
    out = np.empty((grid.shape[0], N_COEFFS))
    rho = nb_cell_coefficients(grid, f_n, mu, sigma0, sigma_z, beta_a, delta, gamma, out)
    return {"rho": rho, "x": out[:, 0], "y": out[:, 1], "K": out[:, 2], "D": out[:, 3], "B": out[:, 4],
            "F_c": out[:, 5]}


#: Columns of the per-cell coefficient array: x, y, K, D, B, F_c, then z_max = F_c/K and
#: 1/z_max, kept so the substep's sweep of the cells needs no division by them.
N_COEFFS = 8


@njit(cache=True, error_model="numpy")
def nb_cell_coefficients(grid, f_n, mu, sigma0, sigma_z, beta_a, delta, gamma, out):
    """Fill ``out[i] = (x_i, y_i, K_i, D_i, B_i, F_c,i, z_max,i, 1/z_max,i)`` (SI; ``out``
    has :data:`N_COEFFS` columns) and return ρ (m).

    ρ = δ f_n^γ; K, D, B scaled so that a pure rotation's aggregate on this grid
    is σ0, σ_z and π ρ⁴ β_A / 2 (module docstring); F_c = μ f_n q.
    """
    fn = f_n if f_n > FN_MIN else FN_MIN
    rho = delta * fn**gamma
    n = grid.shape[0]
    jt = 0.0
    for i in range(n):
        jt += grid[i, GA] * (grid[i, GX] ** 2 + grid[i, GY] ** 2)
    r2 = rho * rho
    for i in range(n):
        a = grid[i, GA] / jt
        out[i, 0] = rho * grid[i, GX]
        out[i, 1] = rho * grid[i, GY]
        out[i, 2] = sigma0 * a / r2
        out[i, 3] = sigma_z * a / r2
        out[i, 4] = beta_a * r2 * 0.5 * math.pi * a
        out[i, 5] = mu * fn * grid[i, GQ]
        out[i, 6] = out[i, 5] / out[i, 2]
        out[i, 7] = out[i, 2] / out[i, 5]
    return rho


@njit(cache=True, error_model="numpy")
def _steady_wrench(grid, c_tilde, out):
    """Coulomb wrench (per μ f_n; torque per μ f_n ρ) of steady sliding about (c~, 0),
    ω > 0: every cell at its Coulomb level against its velocity."""
    fx = 0.0
    fy = 0.0
    tq = 0.0
    for i in range(grid.shape[0]):
        x, y, q = grid[i, GX], grid[i, GY], grid[i, GQ]
        vx = -y
        vy = x - c_tilde
        s = math.sqrt(vx * vx + vy * vy)
        if s <= 1e-12:  # a cell at the CoR: no velocity, no steady Coulomb force
            continue
        gx = -q * vx / s
        gy = -q * vy / s
        fx += gx
        fy += gy
        tq += x * gy - y * gx
    out[0] = fx
    out[1] = fy
    out[2] = tq


def steady_wrench(grid: np.ndarray, c_tilde) -> np.ndarray:
    """Friction wrench of steady sliding about the CoR (c~ρ, 0) with ω > 0 (Coulomb part).

    Parameters
    ----------
    grid : ndarray
        From :func:`contact_grid`.
    c_tilde : float or array_like
        CoR position in units of ρ (−inf..inf; a large value is a translation along −y).

    Returns
    -------
    ndarray, shape (..., 3)
        (F_x, F_y) / (μ f_n) and τ / (μ f_n ρ) on the object, with the grid's
        quadrature of (5), (6): for c~ > 0 F_y > 0, τ < 0.
    """
    c = np.asarray(c_tilde, dtype=float)
    out = np.empty(c.shape + (3,))
    flat = out.reshape(-1, 3)
    for j, cj in enumerate(c.ravel()):
        _steady_wrench(grid, float(cj), flat[j])
    return out


def ls_grid(grid: np.ndarray, c_tilde, zeta: float):
    """The grid's normalised limit surface in the reduced model's units, (5)-(6).

    Returns ``(f_star, tau_star)`` = (|F_y| / (μ f_n), |τ| / (ζ μ f_n ρ)) of steady
    sliding about c~ (compare with :func:`blocks.paper.contact.ls_functions`).
    """
    w = steady_wrench(grid, c_tilde)
    return np.abs(w[..., 1]), np.abs(w[..., 2]) / zeta


# ---------------------------------------------------------------------------
# compiled cell mechanics: one implicit substep, the wrench, the continuous RHS
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _solve3(a, b, x):
    """x = a⁻¹ b for a 3 × 3 matrix (Cramer; the matrix is symmetric positive definite)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    c10 = a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]
    c11 = a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]
    c12 = a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]
    c20 = a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]
    c21 = a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]
    c22 = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    x[0] = (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det
    x[1] = (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det
    x[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det


# The three helpers below are inlined into _cells_implicit at Numba's IR level
# (inline="always"): the loop compiles as it did in one function (checked when it
# was split: the same wrench, Jacobian and cells bit for bit on generated cells,
# and the same time per call).
@njit(inline="always", fastmath=True, error_model="numpy")
def _bristle_decay(s, h, zmax, izmax):
    """Exact solution of ż = v − a z over h, a = |v|/z_max = s/z_max: z⁺ = e z + φ v.

    Returns e, φ, their derivatives e' = ∂e/∂a, φ' = ∂φ/∂a, and 1/s (0 at s = 0).
    """
    ah = s * izmax * h
    if ah < 1e-8:
        e = 1.0 - ah
        phi = h * (1.0 - 0.5 * ah)
        de = -h
        dphi = -0.5 * h * h
        inv_s = 1.0 / s if s > 0.0 else 0.0
    else:
        inv_s = 1.0 / s
        inv_a = zmax * inv_s
        if ah > 745.0:
            e = 0.0
            phi = inv_a
        else:
            e = math.exp(-ah)
            phi = (1.0 - e) * inv_a
        de = -h * e
        dphi = (h * e - phi) * inv_a
    return e, phi, de, dphi, inv_s


@njit(inline="always", fastmath=True, error_model="numpy")
def _store_relaxed(wnew, i, zx, zy, zmax, er, inv_rho):
    """Cell i's advanced deflection z⁺/ρ into ``wnew``; beyond a bound that shrank with
    f_n it is relaxed toward the bound by the factor ``er``."""
    zn2 = zx * zx + zy * zy
    if zn2 > zmax * zmax:
        f = zmax / math.sqrt(zn2)
        wnew[2 * i] = (zx * f + (zx - zx * f) * er) * inv_rho
        wnew[2 * i + 1] = (zy * f + (zy - zy * f) * er) * inv_rho
    else:
        wnew[2 * i] = zx * inv_rho
        wnew[2 * i + 1] = zy * inv_rho


@njit(inline="always", fastmath=True, error_model="numpy")
def _cell_force_jacobian(phi, de, dphi, zx0, zy0, ux, uy, q, kd, B):
    """∂F/∂v (2 × 2, row-major) of one cell's force F = −(kd z⁺ − (D/h) z + B v),
    with ∂z⁺/∂v = φ I + (e' z + φ' v) ⊗ v̂ / z_max (``q`` = 1/(z_max |v|))."""
    px = (de * zx0 + dphi * ux) * q
    py = (de * zy0 + dphi * uy) * q
    g00 = phi + px * ux
    g01 = px * uy
    g10 = py * ux
    g11 = phi + py * uy
    return -(kd * g00 + B), -kd * g01, -kd * g10, -(kd * g11 + B)


@njit(cache=True, fastmath=True, error_model="numpy")
def _cells_implicit(V, w, rho, cc, h, er, W, G, wnew):
    """Friction wrench W (3,) on the object after one substep ending at velocity V,
    and its Jacobian G = ∂W/∂V (3 × 3), with every cell advanced by the exact
    solution of ż = v − a z at the *end* velocity (a = |v|/z_max, implicit).

    The damping uses the step's mean rate (z⁺ − z)/h. The advanced cells z⁺/ρ
    are written to ``wnew`` (the step accepts the last Newton evaluation's, so
    the cells are not swept a second time), with a deflection beyond its bound
    relaxed toward it by the factor ``er`` = e^{−r h} (after the wrench: the
    relaxation is the step's last part, as a separate sweep would apply it).
    """
    # sums in scalars (registers), written to W and G once at the end
    w0 = w1 = w2 = 0.0
    g00s = g01s = g02s = g10s = g11s = g12s = g20s = g21s = g22s = 0.0
    vx, vy, om = V[0], V[1], V[2]
    inv_h = 1.0 / h
    inv_rho = 1.0 / rho
    # divisions hoisted: z_max and 1/z_max come with the coefficients, one 1/|v| per cell
    for i in range(cc.shape[0]):
        x, y, K, D, B = cc[i, 0], cc[i, 1], cc[i, 2], cc[i, 3], cc[i, 4]
        zmax, izmax = cc[i, 6], cc[i, 7]
        ux = vx - om * y
        uy = vy + om * x
        s = math.sqrt(ux * ux + uy * uy)
        zx0 = rho * w[2 * i]
        zy0 = rho * w[2 * i + 1]
        e, phi, de, dphi, inv_s = _bristle_decay(s, h, zmax, izmax)
        zx = e * zx0 + phi * ux
        zy = e * zy0 + phi * uy
        dh = D * inv_h
        kd = K + dh
        fx = -(kd * zx - dh * zx0 + B * ux)
        fy = -(kd * zy - dh * zy0 + B * uy)
        w0 += fx
        w1 += fy
        w2 += x * fy - y * fx
        _store_relaxed(wnew, i, zx, zy, zmax, er, inv_rho)
        a00, a01, a10, a11 = _cell_force_jacobian(phi, de, dphi, zx0, zy0, ux, uy, izmax * inv_s, kd, B)
        # W's Jacobian is Bᵀ (∂F/∂v) B, B = [[1, 0, −y], [0, 1, x]]
        c0 = -y * a00 + x * a01
        c1 = -y * a10 + x * a11
        g00s += a00
        g01s += a01
        g02s += c0
        g10s += a10
        g11s += a11
        g12s += c1
        g20s += -y * a00 + x * a10
        g21s += -y * a01 + x * a11
        g22s += -y * c0 + x * c1
    W[0] = w0
    W[1] = w1
    W[2] = w2
    G[0, 0] = g00s
    G[0, 1] = g01s
    G[0, 2] = g02s
    G[1, 0] = g10s
    G[1, 1] = g11s
    G[1, 2] = g12s
    G[2, 0] = g20s
    G[2, 1] = g21s
    G[2, 2] = g22s


#: Newton iterations per substep at most, and the velocity tolerance (m/s) that ends them.
NEWTON_MAX = 6
NEWTON_TOL = 1e-12
#: Relative part of the Newton tolerance (of |v_x| + |v_y| + |ω| ρ).
NEWTON_RTOL = 1e-9


@njit(cache=True, error_model="numpy")
def nb_substep(V, w, rho, cc, m, J, load, h, relax, wrench, mat, rhs, vnew, wbuf, guess):
    """One implicit substep (module docstring) of the object and its cells, in place.

    Solves the implicit Euler step of the body, ``M (V⁺ − V)/h = load + W(V⁺)``,
    by Newton's method on the three velocities, the cells advanced exactly at the
    end velocity (:func:`_cells_implicit`), then relaxed beyond their bound.
    Newton starts from ``V + guess`` (the caller's predictor, e.g. the previous
    substep's increment) and stops when its correction is below
    ``NEWTON_TOL + NEWTON_RTOL |V|``; the step keeps the cells of that last
    evaluation (one sweep of the cells per iteration, none after it).

    Parameters
    ----------
    V : (3,) array
        (v_x, v_y, ω) of the object (m/s, m/s, rad/s); replaced by V⁺.
    w : (2 n,) array
        Normalised bristle deflections w_i = z_i / ρ (x, y interleaved); updated.
    rho : float
        Contact radius (m) of the coefficients ``cc`` (:func:`nb_cell_coefficients`).
    m, J : float
        Mass (kg) and inertia about the contact centre (kg·m²), >= 0.
    load : (3,) array
        Load wrench on the object (F_x, F_y, τ) (N, N, N·m), held.
    h : float
        Substep (s).
    relax : float
        Relaxation rate r (1/s) of a deflection beyond its bound.
    wrench : (3,) array
        Output: the friction wrench on the object (F_x, F_y, τ) over the substep,
        consistent with the momentum change.
    mat, rhs, vnew, wbuf : scratch arrays (3 × 3), (3,), (3,), (2 n,).
    guess : (3,) array
        Initial Newton offset V⁺ − V (m/s, m/s, rad/s); zeros for none.

    Returns
    -------
    int
        Newton iterations used (cell sweeps).
    """
    vnew[0] = V[0] + guess[0]
    vnew[1] = V[1] + guess[1]
    vnew[2] = V[2] + guess[2]
    scale = rho
    er = math.exp(-relax * h)
    it = 0
    dv = np.empty(3)
    for it in range(1, NEWTON_MAX + 1):
        _cells_implicit(vnew, w, rho, cc, h, er, wrench, mat, wbuf)
        # residual R = M (V⁺ − V)/h − load − W, Jacobian M/h − G
        rhs[0] = -(m * (vnew[0] - V[0]) / h - load[0] - wrench[0])
        rhs[1] = -(m * (vnew[1] - V[1]) / h - load[1] - wrench[1])
        rhs[2] = -(J * (vnew[2] - V[2]) / h - load[2] - wrench[2])
        for i in range(3):
            for j in range(3):
                mat[i, j] = -mat[i, j]
        mat[0, 0] += m / h
        mat[1, 1] += m / h
        mat[2, 2] += J / h
        _solve3(mat, rhs, dv)
        small = abs(dv[0]) + abs(dv[1]) + abs(dv[2]) * scale <= NEWTON_TOL + NEWTON_RTOL * (
            abs(vnew[0]) + abs(vnew[1]) + abs(vnew[2]) * scale)
        if small:
            # converged: keep the cells of this evaluation (the correction is below
            # the tolerance) and the velocity they were advanced with
            break
        vnew[0] += dv[0]
        vnew[1] += dv[1]
        vnew[2] += dv[2]
    else:  # not converged in NEWTON_MAX: the cells at the last corrected velocity
        _cells_implicit(vnew, w, rho, cc, h, er, wrench, mat, wbuf)
    # accept: the wrench from the momentum balance
    for i in range(w.size):
        w[i] = wbuf[i]
    wrench[0] = m * (vnew[0] - V[0]) / h - load[0]
    wrench[1] = m * (vnew[1] - V[1]) / h - load[1]
    wrench[2] = J * (vnew[2] - V[2]) / h - load[2]
    V[0] = vnew[0]
    V[1] = vnew[1]
    V[2] = vnew[2]
    return it


@njit(cache=True, error_model="numpy")
def nb_wrench(V, w, rho, cc, relax, out):
    """Instantaneous friction wrench on the object and the state's derivatives.

    The continuous model at (V, w): ``out[0:3]`` = (F_x, F_y, τ) (N, N, N·m),
    ``out[3]`` = dissipated power (W, >= 0, :func:`nb_dissipation`'s formula),
    ``out[4]`` = stored bristle energy (J), ``out[5]`` = fraction of the normal
    load on cells at their Coulomb bound (sliding zone, 0..1).
    """
    n = cc.shape[0]
    fx = 0.0
    fy = 0.0
    tq = 0.0
    diss = 0.0
    en = 0.0
    slide = 0.0
    fsum = 0.0
    for i in range(n):
        x, y, K, D, B, Fc = cc[i, 0], cc[i, 1], cc[i, 2], cc[i, 3], cc[i, 4], cc[i, 5]
        ux = V[0] - V[2] * y
        uy = V[1] + V[2] * x
        s = math.sqrt(ux * ux + uy * uy)
        zx = rho * w[2 * i]
        zy = rho * w[2 * i + 1]
        zmax = Fc / K
        a = s / zmax
        dzx = ux - a * zx  # LuGre part of ż (the damping acts on it)
        dzy = uy - a * zy
        gx = -(K * zx + D * dzx + B * ux)
        gy = -(K * zy + D * dzy + B * uy)
        fx += gx
        fy += gy
        tq += x * gy - y * gx
        zn = math.sqrt(zx * zx + zy * zy)
        # ż·(−F) − d(½K|z|²)/dt with ż = ż_L − r (z − z_b)
        over = 0.0
        if zn > zmax:
            over = relax * (1.0 - zmax / zn)
        diss += K * (a + over) * (zx * zx + zy * zy) + D * (dzx * ux + dzy * uy) + B * s * s
        en += 0.5 * K * zn * zn
        fsum += Fc
        if zn >= 0.99 * zmax:
            slide += Fc
    out[0] = fx
    out[1] = fy
    out[2] = tq
    out[3] = diss
    out[4] = en
    out[5] = slide / fsum if fsum > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def nb_dissipation(V, w, rho, cc, relax):
    """Dissipated power (W) of the continuous model at (V, w): load power minus the
    rate of stored bristle energy, Σ K (a + r_over)|z|² + D ż_L·v + B |v|²."""
    out = np.empty(6)
    nb_wrench(V, w, rho, cc, relax, out)
    return out[3]


@njit(cache=True, error_model="numpy")
def nb_rhs(V, w, rho, cc, m, J, load, relax, dV, dw):
    """Continuous right-hand side at constant ρ: dV/dt (needs m, J > 0) and dw/dt.

    ``dV = M⁻¹ (load + friction wrench)``, ``dw = ż / ρ`` with ż of the module
    docstring (LuGre + relaxation). The definition the block's :func:`nb_substep`
    discretises; used to check it against an independent stiff integrator.
    """
    out = np.empty(6)
    nb_wrench(V, w, rho, cc, relax, out)
    dV[0] = (load[0] + out[0]) / m
    dV[1] = (load[1] + out[1]) / m
    dV[2] = (load[2] + out[2]) / J
    for i in range(cc.shape[0]):
        x, y, K, Fc = cc[i, 0], cc[i, 1], cc[i, 2], cc[i, 5]
        ux = V[0] - V[2] * y
        uy = V[1] + V[2] * x
        zmax = Fc / K
        a = math.sqrt(ux * ux + uy * uy) / zmax
        zx = rho * w[2 * i]
        zy = rho * w[2 * i + 1]
        dzx = ux - a * zx
        dzy = uy - a * zy
        zn = math.sqrt(zx * zx + zy * zy)
        if zn > zmax:
            f = relax * (1.0 - zmax / zn)
            dzx -= f * zx
            dzy -= f * zy
        dw[2 * i] = dzx / rho
        dw[2 * i + 1] = dzy / rho
