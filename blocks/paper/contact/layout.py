"""Packed contact vector ``pc`` layout (``PC_*`` indices, table offsets) and the kernels' numeric floors.

One place for the indices the ``nb_*`` kernels read and :func:`~.tables.pack` writes.
"""

from __future__ import annotations


#: Normal-force floor (N) used by every kernel in place of smaller (or negative)
#: f_n, so that rho, f_tmax and tau_max never vanish (no division by zero).
FN_FLOOR = 1e-3
#: |c~| returned for a pure translation (tau == 0) when no saturation is asked
#: for: large and finite (g and sigma1 stay finite; S tends to the Coulomb value).
CTILDE_INF = 1e6
#: |f_t| (N) at or below which the tangential force counts as zero.
EPS_FT = 1e-12
#: |tau| (N·m) at or below which the torsional moment counts as zero.
EPS_TAU = 1e-15

#: Default relaxation rate (1/s) of a bristle deflection beyond its bound g/σ0
#: (:func:`nb_bristle_relax`): 1/(1 ms), fast against the 500 Hz loop and the
#: 50 Hz gripper, slow enough for RK4 at the observer's 0.2 ms substep (h r = 0.2).
BRISTLE_RELAX_RATE = 1000.0

#: Grid: NGRID nodes uniform in u = c~/(1+c~) on [0, C_TAB/(1+C_TAB)].
NGRID = 2001
C_TAB = 1000.0

# packed-vector layout
PC_MU = 0
PC_BETA_A = 1
PC_SIGMA0 = 2
PC_SIGMA_Z = 3
PC_DELTA = 4
PC_GAMMA = 5
PC_ZETA = 6
PC_K = 7  # pressure exponent k (0.0 stands for the uniform limit k = inf)
PC_A = 8  # asymptote f* -> 1 - a/c~^2
PC_B = 9  # asymptote tau* -> b/c~
PC_S0 = 10  # slope f* ≈ s0 c~ at c~ = 0
PC_DU = 11  # grid step in u
PC_CTAB = 12  # last tabulated c~
PC_WTAB = 13  # w = sigma^(1/(gamma+1)) at the last node (informative)
PC_A4 = 14  # next asymptotic term: f* = 1 - a/c~^2 - a4/c~^4
PC_B3 = 15  # next asymptotic term: tau* = b/c~ + b3/c~^3
PC_LNSIGK = 16  # ln(zeta delta / mu^gamma), the constant of (14)
_HEADER = 20
_T_F = _HEADER
_T_DF = _HEADER + NGRID
_T_T = _HEADER + 2 * NGRID
_T_DT = _HEADER + 3 * NGRID
_T_W = _HEADER + 4 * NGRID
_T_DW = _HEADER + 5 * NGRID
_T_LW = _HEADER + 6 * NGRID  # ln w (node 0: _LN_ZERO)
_T_LC = _HEADER + 7 * NGRID  # ln c~ (node 0: _LN_ZERO)
_T_LE = _HEADER + 8 * NGRID  # d ln c~ / d ln w (node 0: unused)
_LN_ZERO = -745.0  # finite stand-in for ln 0 (the packed vector stays finite)
#: Length of ``pack(contact)`` (the same for every contact).
PACK_SIZE = _HEADER + 9 * NGRID
