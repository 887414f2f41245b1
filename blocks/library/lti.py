"""Linear time-invariant blocks: one generic state-space kernel for every LTI block.

One pair of kernels, :func:`lti_output` / :func:`lti_step`, runs every LTI block::

    y = C x + D u
    continuous (dt = 0):  dx/dt = A x + B u
    discrete   (dt > 0):  x[k+1] = A x[k] + B u[k]

with ``A, B, C, D`` packed in the parameter vector ``p`` by :func:`pack_ss`
(layout ``[nx, nu, ny, A (row-major), B, C, D]``). A discrete block carries the
*sampled* matrices: the factory discretises the continuous model once as
python-control's ``sample_system`` does (:mod:`slipsim.blocks.library.discretize`),
so the simulator and python-control run the same numbers. A transfer function
is realised as python-control realises it (:func:`tf_matrices`, the same bits),
so building an ``lti`` block imports no python-control.

Block types
-----------
``lti``
    Any continuous LTI model (``num``/``den`` or ``A, B, C, D``), continuous or
    sampled at ``dt`` as python-control samples it; :func:`lti_block` makes one
    from a python-control system.

The paper's C_d filter (36) is built on these kernels in
:mod:`slipsim.blocks.paper.cd_filter`.

Every LTI block also carries its python-control model: ``block.lti`` (continuous
for dt = 0, sampled for dt > 0) and ``block.lti_continuous`` (the continuous
idealisation), for ``bode_plot``/``stability_margins``; on a diagram's plain
blocks they are made by ``.iosys()``.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from slipsim.blocks._build import build_block, check_dt, params
from slipsim.blocks.core import Param, ParamError, Signal, building_plain
from slipsim.blocks.declare import declare, param_error
from slipsim.blocks.library.discretize import METHODS, controllable_canonical, discretize
from slipsim.blocks.units import SAME, dimension

if TYPE_CHECKING:  # python-control is imported only where a SlipBlock is made
    import control

    from slipsim.blocks.iosystem import SlipBlock

__all__ = ["lti_output", "lti_step", "pack_ss", "pack_matrices", "sample", "sample_matrices", "lti", "lti_block", "lti_params", "LTI", "METHODS"]

#: Discretisation methods offered (python-control ``sample_system`` names).

_HEAD = 3  # p[0:3] = nx, nu, ny


@njit(cache=True, error_model="numpy")
def lti_output(t, x, u, p, y):
    """``y = C x + D u`` from the packed parameter vector ``p`` (see :func:`pack_ss`)."""
    nx = int(p[0])
    nu = int(p[1])
    ny = int(p[2])
    ic = _HEAD + nx * nx + nx * nu
    idd = ic + ny * nx
    for i in range(ny):
        s = 0.0
        for j in range(nx):
            s += p[ic + i * nx + j] * x[j]
        for j in range(nu):
            s += p[idd + i * nu + j] * u[j]
        y[i] = s


@njit(cache=True, error_model="numpy")
def lti_step(t, x, u, p, out):
    """``out = A x + B u``: dx/dt of a continuous block, x[k+1] of a discrete one."""
    nx = int(p[0])
    nu = int(p[1])
    ia = _HEAD
    ib = ia + nx * nx
    for i in range(nx):
        s = 0.0
        for j in range(nx):
            s += p[ia + i * nx + j] * x[j]
        for j in range(nu):
            s += p[ib + i * nu + j] * u[j]
        out[i] = s


def pack_ss(sys: control.StateSpace) -> np.ndarray:
    """The kernels' parameter vector ``[nx, nu, ny, A, B, C, D]`` (row-major)."""
    return pack_matrices(sys.A, sys.B, sys.C, sys.D, sys.nstates, sys.ninputs, sys.noutputs)


def pack_matrices(A, B, C, D, nx: int, nu: int, ny: int) -> np.ndarray:
    """:func:`pack_ss` of the matrices of a model with nx states, nu inputs, ny outputs."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    parts = [np.array([nx, nu, ny], dtype=float)]
    for m, shape in ((A, (nx, nx)), (B, (nx, nu)), (C, (ny, nx)), (D, (ny, nu))):
        parts.append(np.asarray(m, dtype=float).reshape(shape).ravel() if m.size else np.zeros(0))
    return np.ascontiguousarray(np.concatenate(parts))


def sample_matrices(A, B, C, D, dt: float, method: str, block_type: str = "lti"):
    """(Ad, Bd, Cd, Dd) of the continuous model (A, B, C, D) at sample time ``dt``
    (0 = unchanged), by :func:`slipsim.blocks.library.discretize.discretize`
    (python-control's formulas, without importing it).

    ``method`` is one of :data:`METHODS`; ``'matched'`` (pole-zero matching, DC
    gain kept) works on SISO systems without a pole at s = 0 only. A bad
    method is a ParamError of ``block_type``'s parameter ``method``.
    """
    if method not in METHODS:
        raise param_error(block_type, "method", f"must be one of {', '.join(METHODS)}, got {method!r}")
    if dt == 0:
        return A, B, C, D
    try:
        return discretize(A, B, C, D, dt, method)
    except ParamError as exc:
        raise param_error(block_type, "method", exc.problem) from None
    except ValueError as exc:  # numpy's, e.g. a singular I - A dt/2 (tustin)
        raise param_error(block_type, "method", str(exc)) from None


def sample(sys_c: Any, dt: float, method: str, block_type: str = "lti") -> control.StateSpace:
    """State-space model of ``sys_c`` at sample time ``dt`` (0 = keep continuous):
    :func:`sample_matrices` as a python-control system."""
    import control

    ss = control.ss(sys_c)
    mats = sample_matrices(ss.A, ss.B, ss.C, ss.D, dt, method, block_type)
    return ss if dt == 0 else control.ss(*mats, dt)


def _feedthrough(D: np.ndarray, inputs: list[str], outputs: list[str]) -> dict[str, tuple[str, ...]]:
    D = np.atleast_2d(D)
    return {o: tuple(inputs[j] for j in range(len(inputs)) if D[i, j] != 0.0) for i, o in enumerate(outputs)}


# ---------------------------------------------------------------------------
# generic LTI block (registered type ``lti``)
# ---------------------------------------------------------------------------


def _default_names(n: int, stem: str) -> list[str]:
    return [stem] if n == 1 else [f"{stem}{i}" for i in range(n)]


Matrices = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def tf_matrices(num: Any, den: Any) -> Matrices:
    """(A, B, C, D) of the SISO transfer function num(s)/den(s), as python-control realises it.

    python-control (without slycot) converts a transfer function with scipy's
    ``tf2ss``: exact leading zeros trimmed, the polynomials divided by
    ``den[0]``, leading numerator coefficients within 1e-14 of it dropped
    (scipy's ``normalize``; a warning when a nonzero one goes), then the
    controllable canonical form (:func:`~slipsim.blocks.library.discretize.controllable_canonical`)::

        A = [[-a1, ..., -an], [I, 0]],  B = e1,  C = b[1:] - b0 a[1:],  D = b0

    with ``a = den / den[0]`` and ``b`` the numerator over ``den[0]`` padded
    in front to ``den``'s length. A constant (``den`` of degree 0) is the gain
    ``num[0] / den[0]`` without states, and so is a zero numerator (python-control
    sets its ``den`` to 1). Same arithmetic, so the same bits
    (``tests/test_lti_realisation.py``), without importing python-control or
    scipy.signal.

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers of s; ``num`` not longer than ``den``
        once leading zeros are trimmed, ``den`` not all zero.
    """
    num = np.trim_zeros(np.asarray(num, dtype=float).reshape(-1), "f")
    den = np.trim_zeros(np.asarray(den, dtype=float).reshape(-1), "f")
    if den.size == 0 or num.size > den.size:
        raise ValueError(f"tf_matrices: need a proper num/den with den not all zero, got {num.size} and {den.size} "
                         "coefficients")
    if not np.any(num):  # python-control makes a zero transfer function the constant 0 (den = 1)
        num, den = np.zeros(1), np.ones(1)
    if den.size > 1:
        b = num / den[0]
        lead = 0
        while lead < b.size - 1 and abs(b[lead]) <= 1e-14:
            lead += 1
        if np.any(num[:lead]):
            warnings.warn(f"lti: numerator coefficients {num[:lead].tolist()} within 1e-14 of den[0] dropped "
                          "(as python-control does): badly conditioned coefficients", UserWarning, stacklevel=2)
        num = num[lead:]
    return controllable_canonical(num, den)


def _model_of(v: dict[str, Any]) -> Matrices:
    """The continuous (A, B, C, D) an ``lti`` block's parameters describe (ParamError otherwise)."""
    has_tf = v["num"] is not None or v["den"] is not None
    mats = {k: v[k] for k in ("A", "B", "C", "D") if v[k] is not None}
    if has_tf and mats:
        raise param_error(LTI, "num", "give num/den or A, B, C, D, not both")
    if has_tf:
        if v["num"] is None or v["den"] is None:
            raise param_error(LTI, "den" if v["den"] is None else "num", "missing: a transfer function needs num and den")
        num, den = np.trim_zeros(v["num"], "f"), np.trim_zeros(v["den"], "f")
        if den.size == 0:
            raise param_error(LTI, "den", "must not be all zeros")
        if num.size > den.size:
            raise param_error(LTI, "num", f"degree {num.size - 1} exceeds the denominator's {den.size - 1} (not proper)")
        return tf_matrices(num, den)
    if not mats:
        raise param_error(LTI, "num", "missing: give num and den (a transfer function) or A, B, C, D")
    if "D" not in mats and ("B" not in mats or "C" not in mats):
        raise param_error(LTI, "D", "missing: a static gain needs D")
    nx = 0 if "A" not in mats else mats["A"].shape[0]
    nu = mats["B"].shape[1] if "B" in mats and mats["B"].size else (mats["D"].shape[1] if "D" in mats else 0)
    ny = mats["C"].shape[0] if "C" in mats and mats["C"].size else (mats["D"].shape[0] if "D" in mats else 0)
    want = {"A": (nx, nx), "B": (nx, nu), "C": (ny, nx), "D": (ny, nu)}
    full = {}
    for k, shape in want.items():
        m = mats.get(k, np.zeros(shape))
        if k == "A" and m.shape[0] != m.shape[1]:
            raise param_error(LTI, "A", f"must be square, got {m.shape[0]}x{m.shape[1]}")
        if m.shape != shape:
            raise param_error(LTI, k, f"must be {shape[0]}x{shape[1]} (A is {nx}x{nx}, {nu} inputs, {ny} outputs), "
                                      f"got {m.shape[0]}x{m.shape[1]}")
        full[k] = np.array(m, dtype=float)  # a copy, as python-control's StateSpace keeps
    if nu == 0 or ny == 0:
        raise param_error(LTI, "D" if nx == 0 else "B", "the system needs at least one input and one output")
    return full["A"], full["B"], full["C"], full["D"]


def lti(*, name: str | None = None, dt: float = 0.0, **given: Any) -> SlipBlock:
    """Any linear time-invariant system as a block (registered type ``lti``).

    The model is continuous, given as a transfer function (``num``, ``den``:
    coefficients in descending powers of s, SISO) or in state space (``A``,
    ``B``, ``C``, ``D``; ``D`` alone is a static gain). With ``dt > 0`` it is
    discretised once with ``method`` as python-control's ``sample_system`` does
    (num/den realised as python-control realises them, :func:`tf_matrices`), so
    the simulator runs the same matrices python-control does. In YAML::

        filt:
          type: lti
          dt: 0.002
          params: {num: [1.0], den: [0.01, 1.0], method: tustin}

    Signals: ``u`` and ``y`` (``u0, u1, ...`` and ``y0, ...`` for several), or
    the names in ``inputs``/``outputs``; states ``x0, x1, ...``. Units: inputs
    share ``input_unit``, outputs ``output_unit``; both default to ``"="``, one
    unit for the whole block taken from the connections (a filter).

    Returns
    -------
    SlipBlock
        With ``.lti`` (the model at ``dt``, python-control StateSpace with the
        block's signal names) and ``.lti_continuous``.
    """
    v = params(LTI, given)
    dt = check_dt(dt, LTI)
    sys_c = _model_of(v)
    sys_d = sample_matrices(*sys_c, dt, v["method"], LTI.name)
    nx, (ny, nu) = sys_d[0].shape[0], sys_d[3].shape
    inputs = v["inputs"] if v["inputs"] is not None else _default_names(nu, "u")
    outputs = v["outputs"] if v["outputs"] is not None else _default_names(ny, "y")
    for key, names, n in (("inputs", inputs, nu), ("outputs", outputs, ny)):
        if len(names) != n:
            raise param_error(LTI, key, f"names {len(names)} signals, the system has {n}")
    states = [f"x{i}" for i in range(nx)]
    x_init = v["x_init"] if v["x_init"] is not None else np.zeros(0)
    if x_init.size not in (0, nx):
        raise param_error(LTI, "x_init", f"has {x_init.size} values for {nx} states")
    for key in ("input_unit", "output_unit"):
        if v[key] != SAME and dimension(v[key]) is None:
            raise param_error(LTI, key, f"{v[key]!r} is not a unit (SI symbols with integer powers, e.g. N*m, rad/s, 1; '=' as connected)")
    units = {**{s: v["input_unit"] for s in inputs}, **{s: v["output_unit"] for s in outputs}}
    block = build_block(
        LTI, name=name, dt=dt, p=LTI.pack(ss=pack_matrices(*sys_d, nx, nu, ny)),
        x0=x_init if x_init.size else np.zeros(nx),
        output=lti_output, step=lti_step, feedthrough=_feedthrough(sys_d[3], inputs, outputs),
        param_values=v, inputs=inputs, outputs=outputs, states=states, given=given, units=units,
    )

    def python_control_models() -> dict[str, Any]:
        import control

        return {"lti": control.ss(*sys_d, dt, inputs=inputs, outputs=outputs, states=states),
                "lti_continuous": control.ss(*sys_c, inputs=inputs, outputs=outputs)}

    if building_plain():  # a diagram's plain block: .lti made by .iosys(), without python-control here
        block.python_control_extras = python_control_models
    else:
        for key, value in python_control_models().items():
            setattr(block, key, value)
    return block


def _names_of(labels: list[str]) -> list[str] | None:
    """python-control signal labels, when they are identifiers (not its default ``u[0]``)."""
    return list(labels) if all(str(x).isidentifier() for x in labels) else None


def lti_params(sys: Any, *, method: str = "matched") -> dict[str, Any]:
    """The ``lti`` block parameters (A, B, C, D and names) of a continuous python-control system."""
    import control

    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ValueError(f"lti: expected a python-control StateSpace or TransferFunction, got {type(sys).__name__}")
    if sys.dt is not None and sys.dt is not False and sys.dt != 0:
        raise ValueError(f"lti: parameter 'sys' must be continuous-time (dt = 0), got dt = {sys.dt}")
    out: dict[str, Any] = {"method": method}
    if isinstance(sys, control.TransferFunction) and sys.ninputs == 1 and sys.noutputs == 1:
        out["num"] = np.asarray(sys.num[0][0], dtype=float).tolist()
        out["den"] = np.asarray(sys.den[0][0], dtype=float).tolist()
    else:
        ss = control.ss(sys)
        for k in ("A", "B", "C", "D"):
            m = np.atleast_2d(np.asarray(getattr(ss, k), dtype=float))
            if m.size:
                out[k] = m.tolist()
    ins, outs = _names_of(sys.input_labels), _names_of(sys.output_labels)
    if ins is not None:
        out["inputs"] = ins
    if outs is not None:
        out["outputs"] = outs
    return out


def lti_block(
    sys: Any,
    *,
    name: str | None = None,
    dt: float = 0.0,
    method: str = "matched",
    inputs: list[str] | None = None,
    outputs: list[str] | None = None,
) -> SlipBlock:
    """Wrap a continuous python-control LTI system as an ``lti`` block.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time model (``sys.dt`` must be 0).
    name : str, optional
        Block name.
    dt : float
        Sample time (s): 0 keeps it continuous, > 0 samples it with ``method``.
    method : str
        One of :data:`METHODS` (python-control ``sample_system``).
    inputs, outputs : list of str, optional
        Signal names; default the system's own labels when they are
        identifiers, else ``u``/``y`` (``u0, u1, ...`` for several).

    Returns
    -------
    SlipBlock
        Of type ``lti`` (so it can be added to a diagram and written to YAML),
        with ``.lti`` (the model at ``dt``) and ``.lti_continuous``.
    """
    kw = lti_params(sys, method=method)
    if inputs is not None:
        kw["inputs"] = list(inputs)
    if outputs is not None:
        kw["outputs"] = list(outputs)
    return lti(name=name, dt=dt, **kw)


LTI = declare(
    "lti",
    factory=lti,
    summary="any LTI system: num/den or A, B, C, D, continuous or sampled by python-control",
    inputs=(Signal("u", "=", "input (u0, u1, ... for several)"),),
    outputs=(Signal("y", "=", "output (y0, y1, ... for several)"),),
    states=(),
    params=(
        Param("num", None, "-", "numerator coefficients, descending powers of s", kind="vector"),
        Param("den", None, "-", "denominator coefficients, descending powers of s", kind="vector"),
        Param("A", None, "-", "state matrix (continuous)", kind="matrix"),
        Param("B", None, "-", "input matrix", kind="matrix"),
        Param("C", None, "-", "output matrix", kind="matrix"),
        Param("D", None, "-", "feedthrough matrix", kind="matrix"),
        Param("method", "zoh", "-", "discretisation for dt > 0 (python-control sample_system)",
              kind="choice", choices=METHODS),
        Param("x_init", None, "-", "initial state (of the model at dt), default zeros", kind="vector"),
        Param("inputs", None, "-", "input names (default u, or u0, u1, ...)", kind="names"),
        Param("outputs", None, "-", "output names (default y, or y0, y1, ...)", kind="names"),
        Param("input_unit", "=", "-", "unit of every input ('=': taken from the connections)", kind="text"),
        Param("output_unit", "=", "-", "unit of every output ('=': the inputs' unit)", kind="text"),
    ),
    layout=(("ss", "*"),),
    default_dt=0.0,
    feedthrough=("y",),
)
