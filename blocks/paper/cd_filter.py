"""The paper's C_d filter (36) on the dynamic grasp-force contribution, as a block.

``cd_filter``: input ``omega_hat`` (rad/s), output ``f_cd`` (N, signed; the
absolute value (35) is applied downstream, see :mod:`slipsim.blocks.paper.static`).
It runs the generic LTI kernels of :mod:`slipsim.blocks.library.lti`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numba import njit

from slipsim.blocks import roles
from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, Signal, building_plain
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.library.lti import METHODS, lti_output, lti_step, pack_matrices, sample_matrices
from slipsim.blocks.rates import TACTILE_DT

if TYPE_CHECKING:  # python-control is imported only where a SlipBlock is made
    import control

    from slipsim.blocks.iosystem import SlipBlock

__all__ = ["cd_filter", "cd_transfer_function", "CD_FILTER"]


# ---------------------------------------------------------------------------
# C_d filter (36)
# ---------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _cd_reset_output(t, x, u, p, y):
    """C_d with a ``mode`` input: 0 while mode != 0 (the filter is out of the loop)."""
    if u[1] != 0.0:
        y[0] = 0.0
    else:
        lti_output(t, x, u, p, y)


@njit(cache=True, error_model="numpy")
def _cd_reset_step(t, x, u, p, out):
    """C_d with a ``mode`` input: the state is reset (held at 0) while mode != 0."""
    if u[1] != 0.0:
        for i in range(int(p[0])):
            out[i] = 0.0
    else:
        lti_step(t, x, u, p, out)


def cd_transfer_function(k_cd: float, z_cd: float, p_cd: float) -> control.TransferFunction:
    """C_d(s) = k_cd (s + z_cd)/(s + p_cd), eq. (36) (N·s/rad)."""
    import control

    return control.tf([k_cd, k_cd * z_cd], [1.0, p_cd])


def cd_filter(*, name: str | None = None, dt: float = TACTILE_DT, **given: Any) -> SlipBlock:
    """Filter C_d of the dynamic grasp-force contribution, eq. (36).

    ``f_cd = C_d(s) ω̂`` with ``C_d = k_cd (s + z_cd)/(s + p_cd)``; the grasp force's
    dynamic part is ``f_nd = |f_cd|`` (35), taken downstream (the ``mode_switch``
    applies it, so ``f_cd`` stays signed here and the filter stays linear for
    analysis). With ``z_cd > p_cd`` C_d is a lag network (DESIGN §4.5): DC gain
    ``k_cd z_cd/p_cd`` (357.1 N·s/rad with the paper's values), high-frequency
    gain ``k_cd`` (10 N·s/rad), which limits the noise the 500 Hz ω̂ feeds into
    the grasp force.

    Continuous realisation: ``dx/dt = −p_cd x + ω̂``, ``f_cd = k_cd (z_cd − p_cd) x
    + k_cd ω̂`` (state ``x_cd`` in rad). For dt > 0 that model is sampled with
    python-control's ``sample_system(…, method)`` would (the same formulas,
    :func:`slipsim.blocks.library.discretize.discretize`).

    Parameters
    ----------
    k_cd : float
        High-frequency gain (N·s/rad), > 0. Paper: 10.
    z_cd : float
        Zero (rad/s), > p_cd. Paper: 250.
    p_cd : float
        Pole (rad/s), > 0. Paper: 7.
    method : {'matched', 'tustin', 'zoh', 'foh'}
        Discretisation for dt > 0. Default ``'matched'`` (pole-zero matching with
        the DC gain kept): it keeps the designer's pole and zero exactly and, at
        500 Hz, matches |C_d(jω)| within 0.02 % up to 50 Hz, with a phase lead
        growing linearly to 1.46° at 50 Hz (an 81 µs advance); its complex error
        |H_d − C_d|/|C_d| is 1 % at 20 Hz, 2.6 % at 50 Hz. ``'tustin'`` errs by
        1.3 % in magnitude and 0.9° (lead) at 50 Hz, frequency warping (complex
        error 1 % at 31.6 Hz, 2.0 % at 50 Hz); ``'zoh'`` (exact at the samples for
        a piecewise-constant ω̂, but half a sample of lag on the strictly proper
        part) by 16 % and 7° (lag). None of these keeps the complex error below 1 %
        up to 50 Hz at 500 Hz; 'matched' is the one that keeps the magnitude there.
        Measured in ``tests/test_block_lti.py``.
    mode_input : bool
        Default false. True adds an input ``mode`` (1): while ``mode != 0`` (the
        Figure 6b switch has taken f_nd out of the loop, pivoting) the filter is
        reset, state held at 0 and ``f_cd = 0``; when ``mode`` returns to 0 it
        restarts from rest, so the state it would have built on the pivot's
        sliding velocity (exp. 3: f_cd 51.9 N) never reaches the grasp force
        (issue #10: f_n jumped from 3.3 N to 23 N at the end of pivoting).
        Reset rather than track: while pivoting the slip is wanted and f_nd is
        forced to 0, so no value of the state is "bumpless"; from rest the
        return is, but for the feedthrough k_cd ω̂ of a slip still present.
    name : str, optional
        Block name.
    dt : float
        Sample time (s); default 0.002 (the 500 Hz tactile rate, paper §6);
        0 gives the continuous C_d.

    Returns
    -------
    SlipBlock
        Input ``omega_hat`` (rad/s) (and ``mode`` with ``mode_input``), output
        ``f_cd`` (N, direct feedthrough), state ``x_cd``. ``.lti`` is the python-control model at ``dt``
        (on the python-control form, not on a diagram's plain blocks),
        ``.lti_continuous`` the continuous C_d as a StateSpace.

    Raises
    ------
    ValueError
        A parameter outside its range, ``z_cd <= p_cd``, an unknown ``method``.
    """
    v = params(CD_FILTER, given)
    dt = check_dt(dt, CD_FILTER)
    if not v["z_cd"] > v["p_cd"]:
        raise param_error(
            CD_FILTER, "z_cd",
            f"= {v['z_cd']:g} must exceed 'p_cd' = {v['p_cd']:g} (eq. (36) needs z_cd > p_cd > 0 to lower the "
            "high-frequency gain)",
        )
    k, z, pc = v["k_cd"], v["z_cd"], v["p_cd"]
    sys_c = ([[-pc]], [[1.0]], [[k * (z - pc)]], [[k]])
    sys_d = sample_matrices(*sys_c, dt, v["method"], CD_FILTER.name)
    p = CD_FILTER.pack(ss=pack_matrices(*sys_d, 1, 1, 1))
    if v["mode_input"]:
        block = build_block(
            CD_FILTER, name=name, dt=dt, p=p, x0=[0.0],
            output=_cd_reset_output, step=_cd_reset_step, inputs=["omega_hat", "mode"],
            feedthrough={"f_cd": ("omega_hat", "mode")}, param_values=v,
        )
    else:
        block = build_block(
            CD_FILTER, name=name, dt=dt, p=p, x0=[0.0],
            output=lti_output, step=lti_step,
            feedthrough={"f_cd": ("omega_hat",)}, param_values=v,
        )
    if not building_plain():  # the python-control form (a diagram's plain blocks need no python-control)
        import control

        names = dict(inputs=["omega_hat"], outputs=["f_cd"], states=["x_cd"])
        block.lti = control.ss(*sys_d, dt, **names)
        block.lti_continuous = control.ss(*sys_c, **names)
    return block


CD_FILTER = declare(
    "cd_filter",
    factory=cd_filter,
    summary="C_d = k_cd (s + z_cd)/(s + p_cd) on the estimated slip velocity, eq. (36)",
    inputs=(Signal("omega_hat", "rad/s", "estimated sliding velocity about the CoR"),),
    outputs=(Signal("f_cd", "N", "C_d ω̂, signed (f_nd = |f_cd|, eq. (35))"),),
    states=(Signal("x_cd", "rad", "filter state (for dt > 0, the sampled realisation's state)"),),
    params=(
        Param("k_cd", 10.0, "N*s/rad", "high-frequency gain, eq. (36)", low=0.0, low_open=True),
        Param("z_cd", 250.0, "rad/s", "zero, eq. (36); must exceed p_cd", low=0.0, low_open=True),
        Param("p_cd", 7.0, "rad/s", "pole, eq. (36)", low=0.0, low_open=True),
        Param("method", "matched", "-", "discretisation for dt > 0 (as python-control sample_system)",
              kind="choice", choices=METHODS),
        Param("mode_input", False, "bool", "add an input 'mode': reset (f_cd = 0) while mode != 0", kind="bool"),
    ),
    layout=(("ss", "*"),),
    default_dt=TACTILE_DT,
    feedthrough=("f_cd",),
    roles={roles.OPENING: {"omega_hat": "omega_hat"}, roles.DYNAMIC_FILTER: ("k_cd", "z_cd", "p_cd")},
)
