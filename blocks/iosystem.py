"""A block as a python-control system: :class:`SlipBlock` (``control.NonlinearIOSystem``).

Kept apart from :mod:`slipsim.blocks.core` so that building and simulating a
diagram never imports python-control (with scipy.signal and matplotlib, about
1 s of every process start): :meth:`slipsim.blocks.core.Block.iosys` and the
block factories called outside :func:`slipsim.blocks.core.plain_blocks` come
here.
"""

from __future__ import annotations

from typing import Any, Callable

import control
import numpy as np

from slipsim.blocks.core import Block, Kernel

__all__ = ["SlipBlock"]


def _as_vec(a: Any, n: int) -> np.ndarray:
    v = np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(-1))
    if v.size != n:
        raise ValueError(f"expected a vector of length {n}, got shape {np.shape(a)}")
    return v


#: Key every SlipBlock puts in its python-control ``params``: an interconnection
#: hands the union of its subsystems' ``params`` to each of them, so its presence
#: tells a block that names it does not know belong to another subsystem.
_VIA_INTERCONNECT = "slipsim_block"


class SlipBlock(control.NonlinearIOSystem):
    """A python-control system backed by a slipsim :class:`Kernel`.

    Behaves as any ``NonlinearIOSystem`` (named signals, ``dt``); ``kernel`` holds
    the compiled equations the simulator uses, ``block_type`` the registry name and
    ``param_values`` the checked user parameters.

    ``params=`` of python-control (``input_output_response``, ``linearize``,
    ``dynamics``, ``output``) is honoured: the named parameters are re-checked and
    re-packed by the block's own factory (``{"k_p": 6.0}``, or ``{"pi.k_p": 6.0}``
    qualified by the block's name). Called on the block itself, a name the block
    does not know raises ``ValueError``; inside an interconnection (where
    python-control hands every subsystem the same dict) names of other blocks are
    left to them. A change that would alter the signals or states is rejected.
    Initial state: python-control starts from ``X0`` (default 0), so pass
    ``X0=block.x0`` (an interconnection takes the list ``[b.x0 for b in blocks]``).
    """

    def __init__(
        self,
        kernel: Kernel,
        *,
        name: str,
        inputs: list[str],
        outputs: list[str],
        states: list[str],
        param_values: dict[str, Any],
    ) -> None:
        self.kernel = kernel
        self.block_type = kernel.type
        self.param_values = dict(param_values)
        #: the factory call that made this block (set by ``build_block``): rebuilds it for ``params=``
        self.remake: Callable[[dict[str, Any]], "SlipBlock"] | None = None
        #: unit of every input and output (``blocks.units``; "=" = the block's shared unit)
        self.signal_units: dict[str, str] = {}
        self._p_active = kernel.p
        self._params_seen: Any = None
        nx, nu, ny = len(states), len(inputs), len(outputs)
        block = self

        def outfcn(t, x, u, params=None):
            y = np.empty(ny)
            kernel.output(float(t), _as_vec(x, nx), _as_vec(u, nu), block._p_active, y)
            return y

        if nx:
            def updfcn(t, x, u, params=None):
                out = np.empty(nx)
                kernel.step(float(t), _as_vec(x, nx), _as_vec(u, nu), block._p_active, out)
                return out
        else:
            updfcn = None

        kw = dict(inputs=list(inputs), outputs=list(outputs), dt=kernel.dt, name=name)
        if nx:
            kw["states"] = list(states)
        super().__init__(updfcn, outfcn, params={_VIA_INTERCONNECT: True}, **kw)

    def _update_params(self, params):
        super()._update_params(params)
        current = self._current_params
        via_ic = bool(params) and _VIA_INTERCONNECT in params
        key = (via_ic, tuple(sorted((k, repr(v)) for k, v in current.items())))
        if key == self._params_seen:  # python-control calls this at every evaluation
            return
        changes: dict[str, Any] = {}
        for k, v in current.items():
            if k == _VIA_INTERCONNECT:
                continue
            pname = k
            if "." in k:
                owner, pname = k.split(".", 1)
                if owner != self.name:
                    continue
            if pname in self.param_values:
                changes[pname] = v
            elif not via_ic:
                raise ValueError(
                    f"{self.block_type} block '{self.name}': params= names unknown parameter '{k}' "
                    f"(known: {', '.join(sorted(self.param_values)) or 'none'})"
                )
        if not changes:
            self._p_active = self.kernel.p
        else:
            if self.remake is None:
                raise ValueError(f"{self.block_type} block '{self.name}' cannot take params= (no factory)")
            new = self.remake(changes)
            if (new.input_labels, new.output_labels, new.state_labels) != (
                self.input_labels, self.output_labels, self.state_labels
            ):
                raise ValueError(
                    f"{self.block_type} block '{self.name}': params= {sorted(changes)} would change its "
                    "signals or states; build a new block instead"
                )
            self._p_active = new.kernel.p
        self._params_seen = key

    @property
    def x0(self) -> np.ndarray:
        """Initial state (copy)."""
        return self.kernel.x0.copy()

    @classmethod
    def of(cls, block: Block) -> "SlipBlock":
        """The python-control form of a plain :class:`~slipsim.blocks.core.Block`
        (same kernel, names, parameters, units and ``remake``)."""
        out = cls(block.kernel, name=block.name, inputs=block.input_labels, outputs=block.output_labels,
                  states=block.state_labels, param_values=block.param_values)
        out.remake, out.signal_units = block.remake, dict(block.signal_units)
        return out

    def iosys(self) -> "SlipBlock":
        """Itself (it is the python-control form already)."""
        return self


Block.register(SlipBlock)  # isinstance(b, Block) for both forms
