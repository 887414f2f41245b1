"""Planar slider plant: LuGre-type rotation about the CoR (block type ``slider``).

The grasped object is a planar slider pressed by the soft fingertip (paper §2). Its
motion is a rotation with velocity ω about the (virtual) centre of rotation at
``c = c~ ρ(f_n)`` from the contact centre, (1)–(2) with two deviations (R3, R2
below)::

    ż   = ω − σ0 z |ω| / g(f_n, c) − r (z − clip(z, −g/σ0, g/σ0))    (1) + R3
    J_c ω̇ = −σ1(f_n, c) ω − σ0 z − σ_z ż + τ_e,   J_c = J + m c²     (2) + R2
    τ_e = tau_ext − c f_ext                                          (16)

with g of (18) and σ1 of (17) from :mod:`blocks.contact` (``nb_g``, ``nb_sigma1``),
and ``c~`` the CoR of the load wrench ``(f_ext, tau_ext)`` by (13)–(15)
(``nb_cor``, saturated at ``c_tilde_max``, default 10: see "Coulomb's limit"
below). ``J`` is the object's inertia about
the contact centre (default 7.4e-4 kg·m², the I_o of the authors' ROS code; the
paper gives none) and ``m`` (``mass``) the mass carried by this finger.

Deviation R3 (bristle bound when g falls). The paper states that "it always holds
that σ0|z| ≤ g(f_n, c)" (§3), and its pivoting mode relies on S = σ0|z|/g
saturating at 1 ("the grasp force will decrease down to the point for which
S = 1 reaches its maximum", §3; used in §5). For (1) this holds only at constant
g: (1) freezes z when ω = 0, so when f_n (hence g) falls with the object at rest
σ0|z| stays above g, the rest state with S > 1 is an unphysical, half-stable
equilibrium and the object creeps backwards instead of breaking away (seen in
pivoting: σ0 z/g reached 5). Here a deflection beyond the current maximum g/σ0
relaxes to it at the rate ``relax_rate`` = r (:func:`blocks.contact.nb_bristle_relax`,
the same term as the observer's (21)); default 1000 1/s (1 ms, fast against the
500 Hz loop). Inside the bound (1) is unchanged; in particular the steady slide
is the paper's. ``relax_rate = 0`` gives the paper's (1).

Deviation R2 (inertial part of the friction wrench). The paper's (2) is a torque
balance about the CoR; it gives no inertia and no wrench for the accelerating
object. Rotating about c, the object's inertia about the CoR is J_c = J + m c²
(parallel axes; with ``mass`` = 0, the default, J_c = J and ω, z follow the
previous model). The sensor sees the friction wrench, i.e. the load minus the
inertial wrench. That wrench is applied along the LS point of the current CoR
(maximum dissipation: the friction wrench of a contact rotating about c lies on
the LS point of c~, (5)–(7)), scaled to a unit torque about the CoR
(:func:`blocks.contact.nb_cor_direction`)::

    (f_t, tau) = (f_ext, tau_ext) − J_c ω̇ (d_f, d_τ),   d_τ − c d_f = 1

so always ``tau − c f_t = τ_e − J_c ω̇ = y`` (16), (20), a pure rotation's
(c~ = 0) inertia is a couple, and a translation's (|c~| large) is a force m a
(a = c ω̇, the acceleration of the contact centre). The previous output
(f_ext, tau_ext − J ω̇), a pure couple at any c~, moved the CoR the sensor sees
away from the plant's during every acceleration (so the observer missed slip)
and made a translating object as heavy as J/c² (~45 kg). Caveat: the direction
is the LS point of the *load's* c~ (the model's single rotation centre), not the
rigid-body inertial wrench (−m c ω̇, J ω̇) of an object whose CoM sits at the
contact centre; both have the same torque about the CoR. J_c varies with f_n
and c~; the term dJ_c/dt ω of the angular momentum balance is neglected.

Deviation R4 (the object turns about the load's true CoR). With the load's CoR
saturated (|c~| at ``c_tilde_max``: a near translation) (1)–(2) rotate the
object about c = c~_max ρ, so a translation at contact-centre speed v = ω c
also turned the object at ω = v/c, however far the true CoR. The CoG lever of
the ``load`` block then swung toward the vertical at that rate, τ_ext crossed 0,
the saturated c~ flipped between ±c~_max with the object sliding, and ω had to
reverse at every flip: a chattering sliding mode that stopped the simulator
("more than 100000 substeps", state ω; 4 of 240 generated exp. 2 loads, and a
model-mismatch study of exp. 1, 20 of 105 runs with the plant's μ 0.64–0.69),
and scipy's Radau fails on it as well. The friction dynamics stay about the
saturated CoR (its purpose is Coulomb's limit, below), but the kinematics use
the true one: the object's rotation rate is ``θ' = k ω`` with
k = c~_max / c~_true (:func:`rotation_share`; c~_true of (13)–(15) unsaturated;
k = 1 whenever the CoR is not saturated), so a pure force (τ_ext = 0) slides
without turning and a pendulum approaches its vertical from one side. The
inertial torque the sensor sees is scaled by the same k (the object's angular
acceleration is k ω̇), keeping d_τ − c d_f = 1 (below): at k → 0 the inertial
wrench is the pure force m c ω̇ of a translation. ``slip`` = ∫ω c is unchanged.

Coulomb's limit and the plant's CoR saturation. The saturation of c~ is an
estimator device (the paper's "to avoid numerical issues", §6); the plant is the
truth and must respect (3): a pure tangential load slides when it exceeds
μ f_n. With τ = 0 the load's CoR is saturated at c~_max and the plant's
translational limit is g/c = μ f_n (|f*(c~_max)| + ζ τ*(c~_max)/c~_max) ((16),
(18)): 1.052 μ f_n at c~_max = 1.5 (the plant used to share the estimator's
1.5 and held a pure tangential load of 1.04 μ f_n), 1.0128 at 3, 1.0046 at 5,
1.0011 at 10, 1.00001 at 100. The default is 10: the limit is within 0.12 % of
(3) (tested within 1 % both ways: 0.99 μ f_n holds, 1.01 μ f_n slides).
Why not larger: the reduced model rotates about the CoR with a *rotational*
stiffness σ0, so its translational presliding compliance is c²/σ0 and its
viscous coefficient σ1 (17) grows as c~² (the approach to rest slows as
σ0(1 − S)/σ1). Aluminium can, f_n = 1 N, a tangential load ramped to
0.98 μ f_n in 0.2 s (scipy Radau on this block's kernel): the contact centre
moves 0.0009 mm at c~_max = 1.5, 0.056 mm at 10, 0.47 mm at 30, 2.8 mm at 100
and 9.5 mm at 1000 in 3 s (the last still creeping at 1.8e-3 rad/s): large
saturations turn a hold into a creep, which a real contact does not do. At 10
the plant holds 0.98 μ f_n (ω 1e-6 rad/s at 3 s, decaying), slides at
1.01 μ f_n (ω 1.7e-3 rad/s steady, (τ_e − g)/σ1 of (2)). Close to the limit the
approach to rest is slow: at 0.99 μ f_n and f_n = 8 N, ω is still 1.4e-4 rad/s
(4 µm/s at the contact centre) after 40 s, decaying by about half in 20 s,
against 6e-4 rad/s of steady sliding at 1.01 μ f_n. A load with a small torque and a true CoR
beyond 10 is treated as at 10. Note that the paper's estimator (c~_max = 1.5)
then reads a near-translation's S about 5 % low against this plant
(S_plant = 0.84 when S = 0.8 at τ = 0); give both the same c~_max to remove it.

Outputs. The friction torque about the CoR is the full LuGre friction
``y = σ0 z + σ_z ż + σ1 ω`` (DESIGN §4 erratum 4: (19) drops σ_z ż, the plant
keeps it). At rest ``(f_t, tau) = (f_ext, tau_ext)``; the CoR estimator and
observer downstream recover exactly this ``y`` from a noiseless sensor.
``theta = ∫k ω`` is the object's rotation relative to the finger (the load's
pendulum input; k of R4) and ``slip = ∫ω c`` the translational slip of the contact centre.

Stiffness. In stick the linearisation at z = 0 is s² + (σ1+σ_z)/J_c s + σ0/J_c
(fast root ≈ (σ1+σ_z)/J ≈ 3.2e3 1/s with Table 1 at 5 N, m = 0). With the
bristles loaded the approach to rest is slower: the slow root is
≈ σ0 b/(σ1 + σ_z b), b = 1 − σ0|z|/g (≈ 4 1/s at S = 0.65, Table 1, 5 N). While
slipping ż relaxes at σ0|ω|/g, which grows as f_n (hence g) falls; beyond the
bound r adds to it. The block is meant for an adaptive (embedded RK or implicit)
integrator; :func:`slider_stiffness` returns the current fastest rate so
integrators and tests can check their step. |ω| and the clip are used
unregularised: the right-hand side stays Lipschitz (kinks in the slope only).

NaN safety: f_n → 0 uses the contact module's floor (``FN_FLOOR``), so g, ρ, the
direction (d_f, d_τ) and J_c stay finite and g > 0.

Signals. Inputs ``f_ext`` (N), ``tau_ext`` (N·m), ``f_n`` (N). Outputs ``f_t`` (N),
``tau`` (N·m), ``omega`` (rad/s), ``z`` (rad), ``c_tilde`` (-), ``y`` (N·m),
``theta`` (rad), ``slip`` (m). States ``z``, ``omega``, ``theta``, ``slip``.
Feedthrough: ``f_t``, ``tau``, ``c_tilde``, ``y`` read the inputs; ``omega``,
``z``, ``theta``, ``slip`` do not.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.paper._contact_params import CONTACT_PARAMS, QUASI_STATIC_CONTACT, PACK_SIZE, contact_pack
from slipsim.blocks.paper.contact import (
    BRISTLE_RELAX_RATE,
    PC_SIGMA0,
    PC_SIGMA_Z,
    nb_bristle_rate,
    nb_cor,
    nb_cor_direction,
    nb_g,
    nb_radius,
    nb_sigma1,
)
from slipsim.blocks.core import Param, Signal
from slipsim.blocks import roles
from slipsim.blocks.declare import declare, param_error

__all__ = ["PLANT_C_TILDE_MAX", "SLIDER", "inertial_direction", "rotation_share", "slider", "slider_stiffness", "slider_terms"]

#: Default saturation of the plant's c~: the limit of a pure tangential load is
#: 1.0011 mu f_n, (3) (module docstring, "Coulomb's limit").
PLANT_C_TILDE_MAX = 10.0

# p: SLIDER.layout = [J, c_tilde_max, mass, relax_rate] + pack(contact)
_OFF = 4


@njit(cache=True, error_model="numpy")
def slider_terms(x, u, p):
    """Everything the slider's kernels need at (x, u).

    Returns ``(c_tilde, c, g, sigma1, tau_e, zdot, omegadot, y)``: CoR (13)–(15)
    of the load, its distance c = c~ρ (m), g (18), σ1 (17), τ_e (16), the
    derivatives (1), (2) with the deviations of the module docstring (bristle
    relaxation beyond g/σ0, inertia J_c = J + m c²), and the friction torque about
    the CoR y (N·m).
    """
    f_ext, tau_ext, f_n = u[0], u[1], u[2]
    pc = p[_OFF:]
    ct = nb_cor(f_ext, tau_ext, f_n, 0.0, p[1], pc)
    c = ct * nb_radius(f_n, pc)
    g = nb_g(f_n, ct, pc)
    s1 = nb_sigma1(f_n, ct, pc)
    s0 = pc[PC_SIGMA0]
    sz = pc[PC_SIGMA_Z]
    te = tau_ext - c * f_ext
    z, w = x[0], x[1]
    zd = nb_bristle_rate(z, w, g, s0, p[3])
    y = s0 * z + sz * zd + s1 * w
    wd = (te - y) / (p[0] + p[2] * c * c)
    return ct, c, g, s1, te, zd, wd, y


@njit(cache=True, error_model="numpy")
def rotation_share(ct, u, p):
    """The object's rotation rate per unit ω, c~_sat / c~_true (R4), in [0, 1].

    1 unless the load's CoR is saturated; then the ratio of the saturated c~ to
    the load's unsaturated one (13)–(15), which tends to 0 as τ_ext → 0 (a pure
    translation does not rotate the object).
    """
    if abs(ct) < p[1]:
        return 1.0
    ct_true = nb_cor(u[0], u[1], u[2], ct, 0.0, p[_OFF:])
    if ct_true == 0.0 or abs(ct_true) <= abs(ct):
        return 1.0
    return ct / ct_true


@njit(cache=True, error_model="numpy")
def inertial_direction(ct, c, u, p):
    """(d_f, d_τ): the direction of the inertial wrench J_c ω̇ the sensor misses (R2, R4).

    The LS point of the CoR c~ = ``ct`` (c = c~ρ, m) scaled to a unit torque about
    it, d_τ − c d_f = 1; with the CoR saturated (R4) the torque part is k times the
    LS point's (k of :func:`rotation_share` at the wrench ``u``). The sensed wrench is
    ``(f_ext, tau_ext) − J_c ω̇ (d_f, d_τ)``; the identification's friction
    criterion adds it back to the sensed wrench (``friction_cost``).
    """
    df, dtau = nb_cor_direction(u[2], ct, p[_OFF:])
    k = rotation_share(ct, u, p)
    if k < 1.0:
        # R4: the object turns at k ω, so its inertial torque is k times the LS
        # point's; d_τ − c d_f = 1 still holds (a pure force m c ω̇ as k → 0)
        dtau *= k
        df = (dtau - 1.0) / c
    return df, dtau


@njit(cache=True, error_model="numpy")
def _output(t, x, u, p, out):
    ct, c, g, s1, te, zd, wd, y = slider_terms(x, u, p)
    # inertial wrench J_c ω̇ = τ_e − y along the LS point of the CoR (R2)
    df, dtau = inertial_direction(ct, c, u, p)
    jw = te - y
    out[0] = u[0] - jw * df
    out[1] = u[1] - jw * dtau
    out[2] = x[1]
    out[3] = x[0]
    out[4] = ct
    out[5] = y
    out[6] = x[2]
    out[7] = x[3]


@njit(cache=True, error_model="numpy")
def _deriv(t, x, u, p, out):
    ct, c, g, s1, te, zd, wd, y = slider_terms(x, u, p)
    out[0] = zd
    out[1] = wd
    out[2] = x[1] * rotation_share(ct, u, p)  # R4: the object turns about its true CoR
    out[3] = x[1] * c


@njit(cache=True, error_model="numpy")
def slider_stiffness(x, u, p):
    """Fastest local rate (1/s) of the slider's (z, ω) dynamics at (x, u).

    The largest eigenvalue modulus of the Jacobian of (1)–(2) in (z, ω), with
    a = σ0|ω|/g (+ r where |z| > g/σ0, the relaxation of R3),
    b = 1 − σ0 z sign(ω)/g (sign(0) = 0: the stick linearisation) and
    J_c = J + m c²::

        [[−a,                   b               ],
         [(−σ0 + σ_z a)/J_c,   −(σ1 + σ_z b)/J_c]]

    In stick ≈ (σ1 + σ_z)/J_c; in slip ≈ max(a, σ1/J_c). An explicit integrator
    needs ``h · rate`` inside its stability region (RK4: about 2.79).
    """
    ct, c, g, s1, te, zd, wd, y = slider_terms(x, u, p)
    Jc = p[0] + p[2] * c * c
    pc = p[_OFF:]
    s0 = pc[PC_SIGMA0]
    sz = pc[PC_SIGMA_Z]
    w = x[1]
    sgn = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
    a = s0 * abs(w) / g
    if abs(x[0]) > g / s0:
        a += p[3]
    b = 1.0 - s0 * x[0] * sgn / g
    a11 = -a
    a12 = b
    a21 = (-s0 + sz * a) / Jc
    a22 = -(s1 + sz * b) / Jc
    tr = a11 + a22
    det = a11 * a22 - a12 * a21
    disc = 0.25 * tr * tr - det
    if disc >= 0.0:
        r = math.sqrt(disc)
        return max(abs(0.5 * tr + r), abs(0.5 * tr - r))
    return math.sqrt(det)  # complex pair: |λ|² = det


def slider(*, name=None, dt=None, **given):
    """Planar slider plant (1)–(2) under the load wrench (block type ``slider``).

    Parameters
    ----------
    name : str, optional
        System name.
    dt : float, optional
        Must be 0 (continuous) or None.
    J : float
        Inertia about the contact centre (kg·m²), > 0; default 7.4e-4 (authors'
        ROS code I_o). The inertia about the CoR is J + mass·c².
    mass : float
        Mass carried by this finger (kg), >= 0; default 0 (J_c = J, the previous
        dynamics). Physical choice: object mass × this finger's share (1/2 for
        two fingers), which makes a translating object accelerate as a point
        mass (module docstring, R2).
    relax_rate : float
        Relaxation rate r (1/s) of a bristle deflection beyond g/σ0, >= 0;
        default 1000 (1 ms); 0 gives the paper's (1) (module docstring, R3).
    c_tilde_max : float
        Saturation of |c~| of the load's CoR, > 0; default 10: the plant's
        translational limit with τ = 0 is then 1.0011 μ f_n, Coulomb's (3) (1.5,
        the estimator's value, gives 1.052 μ f_n); much larger values make the
        reduced model creep (module docstring, "Coulomb's limit").
    z0, omega0 : float
        Initial bristle deflection (rad) and velocity (rad/s), default 0.
    object, mu, beta_a, sigma0, sigma_z, delta, gamma, zeta
        Contact parameters (:mod:`blocks._contact_params`), default Table 1.

    Returns
    -------
    SlipBlock
        Inputs ``f_ext``, ``tau_ext``, ``f_n``; outputs ``f_t``, ``tau``, ``omega``,
        ``z``, ``c_tilde``, ``y``, ``theta``, ``slip``; states ``z``, ``omega``,
        ``theta``, ``slip``.
    """
    v = params(SLIDER, given)
    dt = check_dt(SLIDER.default_dt if dt is None else dt, SLIDER)
    if dt != 0:
        raise param_error(SLIDER, "dt", f"must be 0 (continuous plant), got {dt!r}")
    pc = contact_pack(v, given)
    p = SLIDER.pack(J=v["J"], c_tilde_max=v["c_tilde_max"], mass=v["mass"], relax_rate=v["relax_rate"], contact=pc)
    ft = {n: ("f_ext", "tau_ext", "f_n") for n in ("f_t", "tau", "c_tilde", "y")}
    return build_block(
        SLIDER, name=name, dt=0.0, p=p, x0=[v["z0"], v["omega0"], 0.0, 0.0],
        output=_output, step=_deriv, feedthrough=ft, param_values=v, given=given,
    )


SLIDER = declare(
    "slider",
    factory=slider,
    summary="planar slider plant: LuGre rotation about the CoR, eqs (1)-(2), (16)-(18); bristle bound, inertia J + m c^2",
    inputs=(
        Signal("f_ext", "N", "tangential load on the finger (from load.f_ext)"),
        Signal("tau_ext", "N*m", "load torque about the contact normal (from load.tau_ext)"),
        Signal("f_n", "N", "grasp (normal) force"),
    ),
    outputs=(
        Signal("f_t", "N", "tangential friction force at the contact (f_ext at rest)"),
        Signal("tau", "N*m", "torsional friction moment at the contact, tau - c f_t = y"),
        Signal("omega", "rad/s", "rotational sliding velocity about the CoR"),
        Signal("z", "rad", "LuGre bristle deflection"),
        Signal("c_tilde", "1", "true normalised CoR of the load (13)-(15)"),
        Signal("y", "N*m", "friction torque about the CoR, sigma0 z + sigma_z zdot + sigma1 omega"),
        Signal("theta", "rad", "object rotation relative to the finger"),
        Signal("slip", "m", "translational slip of the contact centre"),
    ),
    states=(
        Signal("z", "rad", "LuGre bristle deflection", init="z0"),
        Signal("omega", "rad/s", "rotational sliding velocity about the CoR", init="omega0"),
        Signal("theta", "rad", "integral of k omega (object rotation, R4)"),
        Signal("slip", "m", "integral of omega c"),
    ),
    params=(
        Param("J", 7.4e-4, "kg*m^2", "inertia about the contact centre (authors' ROS code I_o)", low=0.0,
              low_open=True),
        Param("mass", 0.0, "kg", "mass carried by this finger (object mass x share); J_c = J + mass c^2",
              low=0.0),
        Param("relax_rate", BRISTLE_RELAX_RATE, "1/s",
              "relaxation rate of a bristle deflection beyond g/sigma0 (0: the paper's (1))", low=0.0),
        Param("c_tilde_max", PLANT_C_TILDE_MAX, "1",
              "saturation of |c~| of the load's CoR (10: Coulomb's limit (3) within 0.12 %)", low=0.0,
              low_open=True),
        Param("z0", 0.0, "rad", "initial bristle deflection"),
        Param("omega0", 0.0, "rad/s", "initial sliding velocity"),
    ) + CONTACT_PARAMS,
    layout=("J", "c_tilde_max", "mass", "relax_rate", ("contact", PACK_SIZE)),
    default_dt=0.0,
    feedthrough=("f_t", "tau", "c_tilde", "y"),
    roles={roles.CONTACT: True, roles.PLANT: True, roles.HOLD_COORDINATES: ("theta", "slip"),
           roles.QUASI_STATIC: QUASI_STATIC_CONTACT,
           roles.SLIP: {"rotation": "theta", "translation": "slip"}},
    state_outputs={"z": "z", "omega": "omega", "theta": "theta", "slip": "slip"},
)
