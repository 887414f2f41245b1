"""Boilerplate shared by the block factories: BlockType + parameters -> SlipBlock.

Every block module does the same four things in its factory: check the user's
parameters against its :class:`~blocks.core.BlockType`, pack them into the flat
parameter vector ``p`` its kernels read, wrap the kernels in a
:class:`~blocks.core.Kernel`, and hand that to :class:`~blocks.core.SlipBlock`.
This module does the first and the last two, so a factory is short::

    from slipsim.blocks._build import build_block, check_dt, params

    def my_block(*, name=None, dt=MY_TYPE.default_dt, **given):
        v = params(MY_TYPE, given)                  # checked, defaults filled in
        p = [v["k"], v["tau"]]                      # the kernels' parameter vector
        return build_block(
            MY_TYPE, name=name, dt=dt, p=p, x0=[v["x_init"]],
            output=_output, step=_step,
            feedthrough={"y": ("u",)},              # output name -> input names
            param_values=v,
        )

Only code, no block equations, live here (the equations stay in each block's
kernels).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from slipsim.blocks.core import Block, BlockType, Kernel, ParamError, building_plain, resolve_params

__all__ = ["build_block", "check_dt", "params"]


def params(block_type: BlockType, given: Mapping[str, Any]) -> dict[str, Any]:
    """Checked parameter values: the type's defaults overlaid with ``given``.

    Thin alias of :func:`blocks.core.resolve_params`; raises ``ValueError`` naming
    the block type and the parameter for an unknown name, a wrong kind or a value
    outside its range.
    """
    return resolve_params(block_type, dict(given))


def check_dt(dt: Any, block_type: str | BlockType = "") -> float:
    """Return ``dt`` (s) as a float, or raise ``ValueError`` naming ``dt``.

    ``dt`` must be a finite number >= 0 (0 = continuous block).
    """
    tname = block_type.name if isinstance(block_type, BlockType) else str(block_type)
    where = f"{tname}: parameter 'dt'" if tname else "parameter 'dt'"
    problem = None
    if isinstance(dt, (bool, np.bool_)) or not isinstance(dt, (int, float, np.integer, np.floating)):
        problem = f"must be a number (s), got {dt!r}"
    elif not math.isfinite(float(dt)) or float(dt) < 0.0:
        problem = f"must be finite and >= 0 (0 = continuous), got {dt!r}"
    if problem is not None:
        raise ParamError(f"{where} {problem}", param="dt", block_type=tname, problem=problem)
    return float(dt)


def _feedthrough_indices(
    feedthrough: Mapping[str, Iterable[str | int]] | None,
    inputs: list[str],
    outputs: list[str],
) -> tuple[tuple[int, ...], ...]:
    feedthrough = dict(feedthrough or {})
    for out_name in feedthrough:
        if out_name not in outputs:
            raise ValueError(f"feedthrough names unknown output '{out_name}' (outputs: {outputs})")
    result = []
    for out_name in outputs:
        idx = []
        for s in feedthrough.get(out_name, ()):
            if isinstance(s, str):
                if s not in inputs:
                    raise ValueError(f"feedthrough of '{out_name}' names unknown input '{s}' (inputs: {inputs})")
                idx.append(inputs.index(s))
            else:
                i = int(s)
                if not 0 <= i < len(inputs):
                    raise ValueError(f"feedthrough of '{out_name}': input index {i} out of range")
                idx.append(i)
        result.append(tuple(sorted(set(idx))))
    return tuple(result)


def build_block(
    block_type: BlockType,
    *,
    name: str | None,
    dt: float,
    p: Any,
    x0: Any,
    output: Any,
    step: Any,
    feedthrough: Mapping[str, Iterable[str | int]] | None,
    param_values: Mapping[str, Any],
    inputs: list[str] | None = None,
    outputs: list[str] | None = None,
    states: list[str] | None = None,
    given: Mapping[str, Any] | None = None,
    units: Mapping[str, str] | None = None,
) -> Block:
    """Make a block from a block type and its kernels: a python-control
    :class:`~blocks.core.SlipBlock`, or a plain :class:`~blocks.core.Block`
    inside :func:`~blocks.core.plain_blocks` (a diagram being built).

    Parameters
    ----------
    block_type : BlockType
        The registered type; its ``inputs``/``outputs``/``states`` give the signal
        names (in kernel array order) unless overridden below.
    name : str or None
        Instance name (python-control system name). ``None`` lets python-control
        generate a unique one (``sys[k]``).
    dt : float
        Sample time (s); 0 = continuous (``step`` returns dx/dt), > 0 = discrete
        (``step`` returns x[k+1]). Checked by :func:`check_dt`.
    p : array_like
        The kernels' flat parameter vector; converted to contiguous float64.
    x0 : array_like
        Initial state, length = number of states (empty for a static block).
    output, step : numba dispatcher
        Module-level ``@njit`` kernels ``output(t, x, u, p, y)`` and
        ``step(t, x, u, p, out)`` (``step`` may be ``None`` when there are no
        states).
    feedthrough : mapping or None
        Output name -> input names (or indices) that output reads at the same
        instant. Outputs not listed have no direct feedthrough. Inputs read only by
        ``step`` (e.g. a tracking input) must not be listed. Checked against
        ``block_type.feedthrough`` (the names of outputs that *may* have
        feedthrough): an instance may read fewer inputs than its type declares,
        never more.
    param_values : mapping
        The checked user parameters (as returned by :func:`params`), kept on the
        block as ``param_values``.
    inputs, outputs, states : list of str, optional
        Override the signal names of ``block_type`` (e.g. a generic LTI block whose
        state count depends on its parameters).
    given : mapping, optional
        The parameters exactly as the caller gave them (default
        ``param_values``): ``params=`` of python-control rebuilds the block from
        them (a block with presets, such as the contact ``object``, needs them).
    units : mapping, optional
        Signal name -> unit, overriding the type's (signals the type does not
        name get ``"="``, the block's shared unit).

    Returns
    -------
    SlipBlock or Block
        ``.kernel`` is the :class:`~blocks.core.Kernel` the simulator runs.

    Raises
    ------
    ValueError
        Bad ``dt``, wrong length of ``x0``, unknown names in ``feedthrough``, or a
        feedthrough that disagrees with the block type's declaration.
    """
    dt = check_dt(dt, block_type)
    inputs = list(inputs) if inputs is not None else [s.name for s in block_type.inputs]
    outputs = list(outputs) if outputs is not None else [s.name for s in block_type.outputs]
    states = list(states) if states is not None else [s.name for s in block_type.states]
    pv = np.ascontiguousarray(np.asarray(p, dtype=np.float64).reshape(-1))
    xv = np.ascontiguousarray(np.asarray(x0, dtype=np.float64).reshape(-1))
    layout = block_type.layout
    if layout is not None and layout.slots and layout.slots[-1][1] != "*":
        size = sum(sz for _, sz in layout.slots)
        if pv.size != size:  # p not made by block_type.pack, or the layout is stale
            raise ValueError(f"{block_type.name}: p has {pv.size} values, its layout {list(layout.names)} {size}")
    if xv.size != len(states):
        raise ValueError(
            f"{block_type.name}: initial state has {xv.size} values for {len(states)} states {states}"
        )
    if states and step is None:
        raise ValueError(f"{block_type.name}: a block with states needs a step kernel")
    ft = _feedthrough_indices(feedthrough, inputs, outputs)
    declared = set(block_type.feedthrough)
    actual = {o for o, f in zip(outputs, ft) if f}
    # The type declares which outputs *may* read inputs at the same instant; an
    # instance may read fewer (e.g. an LTI block whose D happens to be zero).
    if outputs == [s.name for s in block_type.outputs] and not actual <= declared:
        raise ValueError(
            f"{block_type.name}: outputs {sorted(actual - declared)} have feedthrough "
            f"but the type declares only {sorted(declared)}"
        )
    kernel = Kernel(
        type=block_type.name,
        output=output,
        step=step,
        p=pv,
        x0=xv,
        dt=dt,
        feedthrough=ft,
        ninputs=len(inputs),
        noutputs=len(outputs),
    )
    if building_plain():
        cls = Block
    else:
        from slipsim.blocks.iosystem import SlipBlock as cls  # python-control: imported when asked for
    block = cls(
        kernel,
        name=name,
        inputs=inputs,
        outputs=outputs,
        states=states,
        param_values=dict(param_values),
    )
    declared = {s.name: s.unit for s in (*block_type.inputs, *block_type.outputs)}
    declared.update(units or {})
    block.signal_units = {s: declared.get(s, "=") for s in (*inputs, *outputs)}
    base = dict(param_values if given is None else given)
    factory = block_type.factory

    def remake(changes: Mapping[str, Any]) -> Block:
        return factory(name=block.name, dt=dt, **{**base, **dict(changes)})

    block.remake = remake
    return block
