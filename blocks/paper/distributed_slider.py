"""Distributed-contact slider plant (block type ``distributed_slider``).

A higher-fidelity stand-in for the reduced ``slider`` (:mod:`blocks.paper.slider`):
the object is a planar rigid body with three velocities (v_x, v_y, ω) pressed on a
contact disc of LuGre cells (:mod:`blocks.paper.distributed_contact`). Translation
and rotation are both real states; there is no CoR variable: the CoR is where the
object's velocity field vanishes, ``(−v_y/ω, v_x/ω)``. It is written independently
of the reduced model (none of the limit-surface tables, CoR estimate, g (18) or
σ1 (17) of :mod:`blocks.paper.contact`); the limit surface (5)-(6), the Coulomb
limits (3)-(4) and the viscous law (17) come out of the cells.

Frame and signs (the reduced slider's, so the block is a drop-in): the load
``f_ext`` acts along +y (the weight's direction, :mod:`blocks.paper.load`),
``tau_ext`` about the contact normal z; the CoR of a rotation lies on the x axis at
c = c~ ρ, and the contact centre then moves with v_y = −ω c. The outputs are the
wrench the sensor sees, the load minus the object's inertial wrench (equal to the
load at rest): ``f_t = −F_y``, ``tau = −τ`` of the friction on the object, so
sign(c~) = −sign(f_t) sign(tau) as in (13). ``slip = −∫v_y = ∫ω c`` (the reduced
slider's definition) and ``theta = ∫ω``.

Object: mass ``mass`` (kg, translation; 0 = quasi-static translation, as the
reduced slider's default) and inertia ``J`` about the contact centre (kg·m²), the
centre of mass at the contact centre. The reduced slider's inertia about a CoR,
J + m c², is what this body has for a rotation about c (parallel axes), here
without approximation.

Integration. The block is discrete (``dt``, default 1 ms, the paper diagrams'
base step) and integrates its continuous equations over each step by
``substeps`` implicit substeps (:func:`~blocks.paper.distributed_contact.nb_substep`):
an implicit Euler step of the body's three velocities (the σ_z-damped stick mode
reaches 5e6 1/s in translation) solved by Newton's method, with every cell's
bristle advanced by the exact solution of its LuGre equation at the step's end
velocity (stable at any rate: the rim cells, where the pressure vanishes, have
LuGre rates up to 1e9 1/s),
with the load and f_n held over the block step (zero-order hold, as every discrete
block sees its inputs). An adaptive Rosenbrock over the ~700 cell states with a
dense Jacobian would cost ~700³ flops per step. The outputs at t_k are the
friction wrench averaged over the step that ended at t_k (the impulse over dt: what
moved the body), so the block has no direct feedthrough and the sensor sees the
load one step (1 ms) late. Calm stepping: each step is first taken with
``calm_substeps`` (default 1) and kept when the contact moved less than
``calm_fraction`` (1e-3) of its load-weighted bristle bound Σ F_c z_max / Σ F_c over
the step (every cell deep in its linear elastic range, where one implicit step is
as good as eight) and Newton converged; otherwise the step is redone from its start
at ``substeps``. The output ``substeps`` says which it took. Accuracy (first order in h = dt/substeps) against
scipy's Radau on the continuous equations: see ``tests/test_block_distributed_slider.py``
and the README section.

Deviation shared with the reduced slider (its R3): a cell's deflection beyond its
current Coulomb bound (when f_n falls with the object at rest) relaxes to the bound
at ``relax_rate`` (1/s); inside the bound the cells follow LuGre exactly.

State: v_x, v_y, ω, x, y (contact-centre displacement, m), θ, the step averages of
the friction wrench (F_x, F_y, τ) and of the power into the contact, the stored
bristle energy, the held CoR (c~, c~_y), the sliding fraction, ρ and the
equivalent deflection z, then the normalised bristles w_i = z_i/ρ (x, y per cell).

Signals. Inputs ``f_ext`` (N), ``tau_ext`` (N·m), ``f_n`` (N). Outputs as
``slider``: ``f_t`` (N), ``tau`` (N·m), ``omega`` (rad/s), ``z`` (rad: the bristle
torque about the contact centre / σ0, the reduced slider's z in a stuck twist),
``c_tilde`` (-, true CoR, clipped to ±``c_tilde_max``, held while the object is at
rest), ``y`` (N·m, tau − c f_t), ``theta`` (rad), ``slip`` (m); and ``f_x`` (N,
lateral friction force), ``v_x``, ``v_y`` (m/s, contact-centre velocity),
``c_tilde_y`` (-, lateral CoR coordinate), ``slide`` (-, fraction of f_n on cells at
their Coulomb bound: 1 = gross slip), ``power`` (W, mean power of the friction over
the step, >= 0 minus the bristle energy rate), ``energy`` (J, bristle energy),
``rho`` (m), ``substeps`` (-, substeps the last step took).
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from slipsim.blocks import roles
from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, contact_from
from slipsim.blocks.paper.distributed_contact import (
    GRID_SHAPES,
    N_COEFFS,
    contact_grid,
    NEWTON_MAX,
    nb_cell_coefficients,
    nb_substep,
    nb_wrench,
)

__all__ = ["DISTRIBUTED_SLIDER", "distributed_slider", "grid_of", "N_FIXED_STATES", "cells_of"]

# p = [J, mass, relax, c_tilde_max, substeps, dt, mu, beta_a, sigma0, sigma_z, delta, gamma, n_cells,
#      calm_substeps, calm_fraction] + grid (n_cells x 4, row-major)
_P_J, _P_M, _P_R, _P_CMAX, _P_NSUB, _P_DT = 0, 1, 2, 3, 4, 5
_P_MU, _P_BETA, _P_S0, _P_SZ, _P_DELTA, _P_GAMMA, _P_N = 6, 7, 8, 9, 10, 11, 12
_P_NCALM, _P_CALM = 13, 14
_P_GRID = 15

# state layout
_X_VX, _X_VY, _X_W, _X_X, _X_Y, _X_TH = 0, 1, 2, 3, 4, 5
_X_FX, _X_FY, _X_TQ, _X_PW, _X_EN, _X_C, _X_CY, _X_SL, _X_RHO, _X_Z = 6, 7, 8, 9, 10, 11, 12, 13, 14, 15
_X_NS = 16
#: Number of states before the cells' bristles.
N_FIXED_STATES = 17
#: Speed (m/s, |v| + |ω| ρ) below which the object counts as at rest (CoR held).
V_REST = 1e-9

_FIXED_STATES = (
    ("v_x", "m/s", "contact-centre velocity, x"), ("v_y", "m/s", "contact-centre velocity, y"),
    ("omega", "rad/s", "rotational velocity"), ("x", "m", "contact-centre displacement, x"),
    ("y", "m", "contact-centre displacement, y"), ("theta", "rad", "rotation"),
    ("F_x_avg", "N", "friction force x on the object, mean over the last step"),
    ("F_y_avg", "N", "friction force y on the object, mean over the last step"),
    ("tau_avg", "N*m", "friction torque on the object, mean over the last step"),
    ("power_avg", "W", "power into the contact, mean over the last step"),
    ("energy", "J", "bristle energy"), ("c_tilde_held", "1", "CoR x / rho (held at rest)"),
    ("c_tilde_y_held", "1", "CoR y / rho (held at rest)"), ("slide", "1", "sliding fraction of f_n"),
    ("rho", "m", "contact radius of the last step"), ("z_eq", "rad", "bristle torque about the centre / sigma0"),
    ("substeps_used", "1", "substeps the last step took (calm_substeps or substeps)"),
)
_FIXED_STATE_NAMES = tuple(n for n, _, _ in _FIXED_STATES)


@functools.lru_cache(maxsize=32)
def _grid_cached(n: int, shape: str, k: float) -> np.ndarray:
    g = contact_grid(n, shape, k)
    g.setflags(write=False)
    return g


def grid_of(block) -> np.ndarray:
    """The (n_cells, 4) grid of a built ``distributed_slider`` (x~, y~, A~, q)."""
    p = block.kernel.p
    n = int(p[_P_N])
    return p[_P_GRID:_P_GRID + 4 * n].reshape(n, 4)


def cells_of(block, x: np.ndarray) -> np.ndarray:
    """The normalised bristles w (n_cells, 2) in a state vector of the block."""
    return np.asarray(x)[N_FIXED_STATES:].reshape(-1, 2)


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, out):
    cmax = p[_P_CMAX]
    ct = x[_X_C]
    if ct > cmax:
        ct = cmax
    elif ct < -cmax:
        ct = -cmax
    f_t = -x[_X_FY]
    tau = -x[_X_TQ]
    out[0] = f_t
    out[1] = tau
    out[2] = x[_X_W]
    out[3] = x[_X_Z]
    out[4] = ct
    out[5] = tau - ct * x[_X_RHO] * f_t
    out[6] = x[_X_TH]
    out[7] = -x[_X_Y]
    out[8] = -x[_X_FX]
    out[9] = x[_X_VX]
    out[10] = x[_X_VY]
    cy = x[_X_CY]
    out[11] = cmax if cy > cmax else (-cmax if cy < -cmax else cy)
    out[12] = x[_X_SL]
    out[13] = x[_X_PW]
    out[14] = x[_X_EN]
    out[15] = x[_X_RHO]
    out[16] = x[_X_NS]


@njit(cache=True, error_model="numpy")
def _integrate(x, out, load, p, cc, rho, nsub, V, sums, wbuf):
    """Advance the body and cells over one block step by ``nsub`` implicit substeps.

    Starts from the state ``x``; writes the cells into ``out`` and leaves the end
    velocity in ``V``; ``sums`` gets the step means of the friction wrench and
    power and the end pose (F_x, F_y, τ, P, x, y, θ). Returns the largest Newton
    iteration count of a substep and the largest cell-velocity bound
    |v_x| + |v_y| + |ω| ρ over the substeps (m/s).
    """
    n2 = x.size - N_FIXED_STATES
    w = out[N_FIXED_STATES:]
    for i in range(n2):
        w[i] = x[N_FIXED_STATES + i]
    V[0] = x[_X_VX]
    V[1] = x[_X_VY]
    V[2] = x[_X_W]
    h = p[_P_DT] / nsub
    wr = np.empty(3)
    mat = np.empty((3, 3))
    rhs = np.empty(3)
    vnew = np.empty(3)
    # Newton's predictor: the previous substep's velocity increment (none at the first)
    guess = np.zeros(3)
    vprev = np.empty(3)
    fx = fy = tq = pw = 0.0
    px = x[_X_X]
    py = x[_X_Y]
    th = x[_X_TH]
    itmax = 0
    vmax = abs(V[0]) + abs(V[1]) + abs(V[2]) * rho
    for _ in range(nsub):
        vprev[0] = V[0]
        vprev[1] = V[1]
        vprev[2] = V[2]
        it = nb_substep(V, w, rho, cc, p[_P_M], p[_P_J], load, h, p[_P_R], wr, mat, rhs, vnew, wbuf, guess)
        itmax = max(itmax, it)
        vmax = max(vmax, abs(V[0]) + abs(V[1]) + abs(V[2]) * rho)
        guess[0] = V[0] - vprev[0]
        guess[1] = V[1] - vprev[1]
        guess[2] = V[2] - vprev[2]
        fx += wr[0]
        fy += wr[1]
        tq += wr[2]
        pw -= wr[0] * V[0] + wr[1] * V[1] + wr[2] * V[2]
        px += h * V[0]
        py += h * V[1]
        th += h * V[2]
    sums[0] = fx / nsub
    sums[1] = fy / nsub
    sums[2] = tq / nsub
    sums[3] = pw / nsub
    sums[4] = px
    sums[5] = py
    sums[6] = th
    return itmax, vmax


@njit(cache=True, error_model="numpy")
def _step(t, x, u, p, out):
    n = int(p[_P_N])
    grid = p[_P_GRID:_P_GRID + 4 * n].reshape(n, 4)
    cc = np.empty((n, N_COEFFS))
    rho = nb_cell_coefficients(grid, u[2], p[_P_MU], p[_P_S0], p[_P_SZ], p[_P_BETA], p[_P_DELTA], p[_P_GAMMA], cc)
    relax = p[_P_R]
    for i in range(N_FIXED_STATES):
        out[i] = x[i]
    w = out[N_FIXED_STATES:]
    load = np.zeros(3)
    load[1] = u[0]
    load[2] = u[1]
    V = np.empty(3)
    sums = np.empty(7)
    wbuf = np.empty(2 * n)
    nsub = int(p[_P_NSUB])
    ncalm = int(p[_P_NCALM])
    done = False
    if ncalm < nsub:
        # calm contact: the step's cell displacement (at most vmax dt) a small part of the
        # load-weighted bristle bound z_ref, every cell in its linear elastic range; then
        # the coarse step is kept, otherwise the step is redone at the full substeps
        zref = 0.0
        fsum = 0.0
        for i in range(n):
            zref += cc[i, 5] * cc[i, 6]
            fsum += cc[i, 5]
        zref /= fsum
        itmax, vmax = _integrate(x, out, load, p, cc, rho, ncalm, V, sums, wbuf)
        done = itmax < NEWTON_MAX and vmax * p[_P_DT] <= p[_P_CALM] * zref
    out[_X_NS] = ncalm
    if not done:
        _integrate(x, out, load, p, cc, rho, nsub, V, sums, wbuf)
        out[_X_NS] = nsub
    out[_X_FX] = sums[0]
    out[_X_FY] = sums[1]
    out[_X_TQ] = sums[2]
    out[_X_PW] = sums[3]
    out[_X_X] = sums[4]
    out[_X_Y] = sums[5]
    out[_X_TH] = sums[6]
    out[_X_VX] = V[0]
    out[_X_VY] = V[1]
    out[_X_W] = V[2]
    st = np.empty(6)
    nb_wrench(V, w, rho, cc, relax, st)
    out[_X_EN] = st[4]
    out[_X_SL] = st[5]
    out[_X_RHO] = rho
    # the CoR where the velocity field vanishes; held while the object is at rest
    speed = abs(V[0]) + abs(V[1]) + abs(V[2]) * rho
    if speed > V_REST:
        big = 1e6
        if abs(V[2]) * big * rho > abs(V[1]):
            out[_X_C] = -V[1] / (V[2] * rho)
        else:
            out[_X_C] = big if (-V[1] * (1.0 if V[2] >= 0.0 else -1.0)) > 0.0 else -big
        if abs(V[2]) * big * rho > abs(V[0]):
            out[_X_CY] = V[0] / (V[2] * rho)
        else:
            out[_X_CY] = 0.0
    # equivalent deflection: bristle torque about the contact centre / σ0
    tz = 0.0
    for i in range(n):
        tz += cc[i, 2] * rho * (cc[i, 0] * w[2 * i + 1] - cc[i, 1] * w[2 * i])
    out[_X_Z] = tz / p[_P_S0]


def distributed_slider(*, name=None, dt=None, **given):
    """Distributed-contact slider plant (block type ``distributed_slider``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Block step (s) > 0, default 0.001 (a multiple of the diagram's base step).
    cells : int
        Cells across the contact diameter (odd, >= 3); default 21 (a 21 × 21
        square grid: 349 cells, 698 bristle states).
    grid : {"square", "polar"}
        Grid shape; default square.
    substeps : int
        Implicit substeps per block step (>= 1); default 8 (h = 0.125 ms). At 2 the
        closed loops of exp. 1 and the full can hunt in stick-slip and the full and
        empty cans stop with a NaN: the loop with the light can's mass is not stable
        at that step. At 4 exp. 1 holds but the full can still stops; at 8 every
        paper experiment holds at the reduced model's force (issue #11 note).
    calm_substeps : int
        Substeps tried first (>= 1, default 1); kept while the contact is calm (it
        moves less than ``calm_fraction`` of the bristle bound in the step), else
        the step is redone at ``substeps``. ``calm_substeps >= substeps``: off.
    calm_fraction : float
        Calm threshold: cell displacement bound (|v_x| + |v_y| + |ω| ρ) dt over the
        load-weighted bristle bound (-, >= 0; default 1e-3).
    J, mass : float
        Inertia about the contact centre (kg·m², > 0; default 7.4e-4, the
        slider's) and translating mass (kg, >= 0; default 0).
    relax_rate : float
        Relaxation rate (1/s) of a deflection beyond the Coulomb bound, >= 0;
        default 1000 (as the slider).
    c_tilde_max : float
        Clip of the reported CoR |c~| (> 0; default 100, the authors' code limit;
        a pure translation has c~ = ±inf).
    z0, omega0 : float
        Initial twist of the bristles (rad: w_i = z0 ẑ × r~_i, i.e. a stuck
        rotation with bristle torque σ0 z0) and initial ω (rad/s).
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters (:mod:`blocks.paper._contact_params`), default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``f_ext``, ``tau_ext``, ``f_n``; outputs ``f_t``, ``tau``, ``omega``,
        ``z``, ``c_tilde``, ``y``, ``theta``, ``slip``, ``f_x``, ``v_x``, ``v_y``,
        ``c_tilde_y``, ``slide``, ``power``, ``energy``, ``rho``, ``substeps``.
    """
    v = params(DISTRIBUTED_SLIDER, given)
    dt = check_dt(DISTRIBUTED_SLIDER.default_dt if dt is None else dt, DISTRIBUTED_SLIDER)
    if dt <= 0.0:
        raise param_error(DISTRIBUTED_SLIDER, "dt", f"must be > 0 (a discrete block integrating its cells), got {dt!r}")
    if v["cells"] % 2 == 0:
        raise param_error(DISTRIBUTED_SLIDER, "cells", f"must be odd (a cell at the centre), got {v['cells']}")
    cp = contact_from(v, given)
    grid = _grid_cached(int(v["cells"]), v["grid"], float(cp.k))
    n = grid.shape[0]
    p = np.concatenate([
        [v["J"], v["mass"], v["relax_rate"], v["c_tilde_max"], float(v["substeps"]), dt,
         cp.mu, cp.beta_a, cp.sigma0, cp.sigma_z, cp.delta, cp.gamma, float(n),
         float(min(v["calm_substeps"], v["substeps"])), v["calm_fraction"]],
        grid.ravel(),
    ])
    x0 = np.zeros(N_FIXED_STATES + 2 * n)
    x0[_X_W] = v["omega0"]
    x0[_X_RHO] = cp.delta  # rho at 1 N until the first step
    # a stuck twist z0 of every bristle about the centre: w_i = z0 (−y~_i, x~_i)
    x0[N_FIXED_STATES::2] = -v["z0"] * grid[:, 1]
    x0[N_FIXED_STATES + 1::2] = v["z0"] * grid[:, 0]
    x0[_X_Z] = v["z0"]
    states = list(_FIXED_STATE_NAMES) + [f"w{ax}_{i}" for i in range(n) for ax in ("x", "y")]
    return build_block(
        DISTRIBUTED_SLIDER, name=name, dt=dt, p=p, x0=x0, output=_output, step=_step,
        feedthrough={}, param_values=v, states=states,
    )


DISTRIBUTED_SLIDER = declare(
    "distributed_slider",
    factory=distributed_slider,
    summary="distributed-contact slider: rigid body (v_x, v_y, omega) on a grid of 2-D LuGre cells "
            "(drop-in for slider; CoR, LS and Coulomb limits emerge from the cells)",
    inputs=(
        Signal("f_ext", "N", "tangential load on the finger along +y (from load.f_ext)"),
        Signal("tau_ext", "N*m", "load torque about the contact normal (from load.tau_ext)"),
        Signal("f_n", "N", "grasp (normal) force"),
    ),
    outputs=(
        Signal("f_t", "N", "tangential friction force the sensor sees (load minus inertia), mean over the step"),
        Signal("tau", "N*m", "torsional friction moment the sensor sees, mean over the step"),
        Signal("omega", "rad/s", "rotational velocity of the object"),
        Signal("z", "rad", "equivalent deflection: bristle torque about the contact centre / sigma0"),
        Signal("c_tilde", "1", "true CoR -v_y/(omega rho), clipped to c_tilde_max, held at rest"),
        Signal("y", "N*m", "friction torque about the true CoR, tau - c f_t"),
        Signal("theta", "rad", "object rotation relative to the finger"),
        Signal("slip", "m", "translational slip of the contact centre, -integral of v_y (= integral of omega c)"),
        Signal("f_x", "N", "lateral friction force the sensor sees (x axis)"),
        Signal("v_x", "m/s", "lateral velocity of the contact centre"),
        Signal("v_y", "m/s", "velocity of the contact centre along the load"),
        Signal("c_tilde_y", "1", "lateral CoR coordinate v_x/(omega rho), clipped"),
        Signal("slide", "1", "fraction of f_n on cells at their Coulomb bound (1 = gross slip)"),
        Signal("power", "W", "mean power the object delivers into the contact over the step"),
        Signal("energy", "J", "elastic energy stored in the bristles"),
        Signal("rho", "m", "contact radius delta f_n^gamma"),
        Signal("substeps", "1", "implicit substeps the last step took (calm_substeps while the contact is calm)"),
    ),
    states=tuple(Signal(n, u, d) for n, u, d in _FIXED_STATES) + (
        Signal("wx_i, wy_i", "1", "normalised bristle deflection z_i / rho of cell i (2 per cell)"),
    ),
    params=(
        Param("cells", 21, "1", "cells across the contact diameter (odd)", low=3, kind="int"),
        Param("grid", "square", "-", "grid shape", kind="choice", choices=GRID_SHAPES),
        Param("substeps", 8, "1", "implicit substeps per block step (8: every paper experiment stable)", low=1,
              kind="int"),
        Param("calm_substeps", 1, "1", "substeps tried first; kept while the contact is calm (moves less than "
              "calm_fraction of the bristle bound in a step), else the step is redone at substeps", low=1,
              kind="int"),
        Param("calm_fraction", 1e-3, "1", "calm step: cell displacement per step / load-weighted bristle bound",
              low=0.0),
        Param("J", 7.4e-4, "kg*m^2", "inertia about the contact centre (authors' ROS code I_o)", low=0.0,
              low_open=True),
        Param("mass", 0.0, "kg", "translating mass (object mass x share); 0 = quasi-static translation",
              low=0.0),
        Param("relax_rate", 1000.0, "1/s", "relaxation rate of a deflection beyond the Coulomb bound", low=0.0),
        Param("c_tilde_max", 100.0, "1", "clip of the reported |c~| (the true CoR of a translation is inf)",
              low=0.0, low_open=True),
        Param("z0", 0.0, "rad", "initial stuck twist of the bristles"),
        Param("omega0", 0.0, "rad/s", "initial rotational velocity"),
    ) + CONTACT_PARAMS,
    default_dt=0.001,
    feedthrough=(),
    # not roles.PLANT: the linear analysis (holds, margins) stays on the reduced slider
    roles={roles.CONTACT: True, roles.SLIP: {"rotation": "theta", "translation": "slip"}},
)
