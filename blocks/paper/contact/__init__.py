"""Contact mechanics shared by every block: limit surface, virtual CoR, friction limits.

The soft hemispherical pad touches the object on a disc of radius ``rho = delta *
f_n**gamma`` (paper §2). Its pressure follows the Xydas–Kao family
``p(r) ∝ (1 - (r/rho)**k)**(1/k)`` (``k = 2`` Hertzian, ``k -> inf`` uniform),
characterised by ``zeta = ∫p r dA / (rho ∫p dA)`` (3π/16 ... 2/3).

Equations (paper numbers):

- ``f_tmax = mu f_n`` (3), ``tau_max = mu zeta delta f_n**(gamma+1)`` (4);
- normalised limit surface (LS) (5), (6): for a rotation about a centre of rotation
  (CoR) at ``c = c_tilde * rho`` from the disc centre, with coordinates in units of
  ``rho`` and ``d = sqrt((x - c~)**2 + y**2)``::

      f*(c~)   = |∫ p (x - c~)/d dA| / ∫ p dA
      tau*(c~) = |∫ p (x (x - c~) + y**2)/d dA| / (zeta ∫ p dA)

  (magnitudes; both even in ``c~``). In the paper's (5), (9) and (13) the symbol
  ``f*(c~)`` is the *signed* integral, ``-sign(c~) |f*|``: with that reading (5), (7),
  (9), (13) and the sign rule ``sign(c~) = -sign(f_t) sign(tau)`` agree with each other
  and with the physics (for ``omega > 0`` and ``c > 0`` the friction force on the slider
  is ``+y`` and the torque negative);
- virtual CoR (13)–(15), with ``sigma`` of (14), which inside the LS does not depend on
  ``f_n`` (eliminate ``f_n`` from ``f_t = f* mu f_n``, ``tau = tau* mu zeta delta
  f_n**(gamma+1)``: ``sigma = f***(gamma+1) / tau*``);
- torque about the CoR (16)/(20) ``tau - c f_t``; viscous coefficient
  ``sigma1 = pi rho**4 beta_A (c~**2 + 1/2)`` (17) (so ``beta_A`` is really a viscous
  pressure coefficient in N·s/m³, although Table 1 prints N·s/m); maximum friction
  torque about the CoR ``g = tau* tau_max + |c| f* f_tmax`` (18).

How the LS is computed. For each pressure shape the two disc integrals are reduced
analytically to one radial integral: on the ring of radius ``r`` the angular
integrals are complete elliptic integrals (``m = 4 r c / (r + c)**2``)::

    ∫ (r cos θ - c)/d dθ       = (2/c) [(r - c) K(m) - (r + c) E(m)]
    ∫ (r**2 - c r cos θ)/d dθ  = 2 [(r - c) K(m) + (r + c) E(m)]

and the radial integral is done by tanh–sinh quadrature split at ``r = c``. This is
done once per shape (cached) on ``NGRID`` nodes uniform in ``u = c~/(1 + c~)`` for
``0 <= c~ <= C_TAB``; values and spline slopes are stored and evaluated by cubic
Hermite interpolation (O(1) indexing). Above ``C_TAB`` the exact asymptotes are
used (derived by expanding ``1/d`` in ``1/c~``, moments ``M_j = ∫_0^1 p r**j dr``)::

    f*   -> 1 - a / c~**2 - a4 / c~**4,  a = <r**2>/4 = M3/(4 M1),  a4 = 3 M5/(64 M1)
    tau* -> b / c~ + b3 / c~**3,         b = <r**2>/(2 zeta) = M3/(2 M2),  b3 = M5/(16 M2)

and for small ``c~``: ``f* ≈ s0 c~`` with ``s0 = M0 / (2 M1)``, ``tau*(0) = 1``.
Against the direct disc integrals the table agrees to ~1e-12 (tests).

Virtual CoR. Inside the LS, ``w = sigma**(1/(gamma+1))`` is increasing in ``c~``;
it is inverted without iteration: binary search in the node table of ``ln w``, then
a cubic Hermite of ``ln c~`` against ``ln w`` (round trip ~1e-9 relative). Outside,
(13) second line has a unique root, found by a bracketed Newton/bisection.

Two layers, one formula each:

- a numba layer (``nb_*``): module-level ``@njit(cache=True, error_model="numpy")`` kernels on scalars and
  a packed float64 parameter vector ``pc = pack(contact)`` (fixed length
  ``PACK_SIZE``; index constants ``PC_*``), for block kernels;
- a numpy layer (``ls_functions``, ``estimate_cor``, ``max_friction_torque``, ...),
  vectorised, validating its inputs (``ValueError`` naming the parameter), built on
  the very same kernels.

Normal forces below ``FN_FLOOR`` (1e-3 N) are raised to it inside the kernels so
that nothing divides by zero; ``g`` itself is never floored.

Modules by job: :mod:`.layout` (``pc`` indices, floors), :mod:`.pressure` (ζ(k)),
:mod:`.params` (Table 1, Table 2), :mod:`.tables` (LS quadrature, ``pack``),
:mod:`.kernels` (``nb_*``), :mod:`.api` (numpy layer). Every public name is
re-exported here.
"""

from __future__ import annotations

from slipsim.blocks.paper.contact.api import (
    contact_radius, cor_direction, estimate_cor, in_limit_volume, ls_functions, max_friction_torque,
    max_tangential_force, max_torque, quasi_static_grasp_force, slippage_indicator_static, viscous_coefficient,
)
from slipsim.blocks.paper.contact.kernels import (
    nb_bristle_rate, nb_bristle_relax, nb_cor, nb_cor_direction, nb_cor_inside, nb_ftmax, nb_g, nb_grasp_force, nb_in_lv,
    nb_ls, nb_ls_d, nb_radius, nb_sigma1, nb_taumax,
)
from slipsim.blocks.paper.contact.layout import (
    BRISTLE_RELAX_RATE, CTILDE_INF, EPS_FT, EPS_TAU, FN_FLOOR, PACK_SIZE, PC_A, PC_A4, PC_B, PC_B3, PC_BETA_A,
    PC_DELTA, PC_GAMMA, PC_K, PC_MU, PC_S0, PC_SIGMA0, PC_SIGMA_Z, PC_ZETA,
)
from slipsim.blocks.paper.contact.params import ContactParams, OBJECTS, contact_params
from slipsim.blocks.paper.contact.pressure import k_from_zeta, zeta_from_k
from slipsim.blocks.paper.contact.tables import pack


__all__ = [
    "ContactParams",
    "OBJECTS",
    "contact_params",
    "zeta_from_k",
    "k_from_zeta",
    "ls_functions",
    "contact_radius",
    "max_tangential_force",
    "max_torque",
    "max_friction_torque",
    "viscous_coefficient",
    "estimate_cor",
    "quasi_static_grasp_force",
    "slippage_indicator_static",
    "in_limit_volume",
    "pack",
    "PACK_SIZE",
    "PC_MU",
    "PC_BETA_A",
    "PC_SIGMA0",
    "PC_SIGMA_Z",
    "PC_DELTA",
    "PC_GAMMA",
    "PC_ZETA",
    "PC_K",
    "PC_A",
    "PC_A4",
    "PC_B",
    "PC_B3",
    "PC_S0",
    "FN_FLOOR",
    "CTILDE_INF",
    "EPS_FT",
    "EPS_TAU",
    "nb_ls",
    "nb_ls_d",
    "nb_radius",
    "nb_ftmax",
    "nb_taumax",
    "nb_g",
    "nb_sigma1",
    "nb_bristle_rate",
    "nb_bristle_relax",
    "nb_cor_direction",
    "cor_direction",
    "BRISTLE_RELAX_RATE",
    "nb_cor",
    "nb_cor_inside",
    "nb_in_lv",
    "nb_grasp_force",
]
