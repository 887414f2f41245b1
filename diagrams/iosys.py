"""A diagram as a python-control interconnection of its blocks' continuous forms.

:func:`to_iosys` rebuilds every block with ``dt = 0`` from the same factory and
parameters (the continuous idealisation, rates -> infinity) and wires them with
``control.interconnect`` by the diagram's connections, so
``control.input_output_response``, ``control.linearize`` and the frequency-domain
tools of python-control apply. This is the same system that
``simulate(diagram, continuous=True)`` integrates, so the two can be compared.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from slipsim.diagrams.model import Diagram, DiagramError, _SIG

__all__ = ["to_iosys"]


def to_iosys(
    diagram: Diagram,
    *,
    inputs: Iterable[str] = (),
    outputs: Iterable[str] | None = None,
    name: str = "diagram",
) -> control.InterconnectedSystem:
    """The diagram's continuous idealisation as a ``control.InterconnectedSystem``.

    Parameters
    ----------
    diagram : Diagram
        A validated diagram.
    inputs : iterable of str
        Block inputs ``"block.signal"`` to expose as external inputs, named
        ``"block_signal"`` (python-control forbids '.' in signal names). Each one is *cut* from the output that drives it in
        the diagram (a loop opening): the external input replaces that driver.
    outputs : iterable of str, optional
        Block outputs ``"block.signal"`` to expose, named ``"block_signal"``;
        default every logged signal (``diagram.log``).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        States in the order of the blocks in the diagram (python-control names
        them ``block_state``); the attribute ``x0`` holds the initial state
        vector in that order, and ``signal_names`` maps each diagram name
        ``"block.signal"`` to the system's input/output name.

    Raises
    ------
    DiagramError
        An unknown signal in ``inputs`` or ``outputs``.
    """
    blocks = diagram.build_blocks(continuous=True)
    cut = [_signal(diagram, blocks, s, "inputs") for s in inputs]
    outs = list(diagram.log) if outputs is None else list(outputs)
    for s in outs:
        _signal(diagram, blocks, s, "outputs")
    connections = [
        [f"{dst}.{dsig}", f"{c.src}.{c.src_signal}"]
        for (dst, dsig), c in diagram.drivers.items()
        if (dst, dsig) not in cut
    ]
    in_names = [f"{b}_{s}" for b, s in cut]
    out_names = [s.replace(".", "_", 1) for s in outs]
    for kind, names in (("inputs", in_names), ("outputs", out_names)):
        if len(set(names)) != len(names):
            raise DiagramError(diagram.source, None, kind, f"two signals map to the same python-control name in {names}")
    import control  # here, not at import: simulating never needs python-control

    syslist = [b.iosys() for b in blocks.values()]
    sys = control.interconnect(
        syslist,
        connections=connections,
        inplist=[f"{b}.{s}" for b, s in cut],
        inputs=in_names,
        outlist=outs,
        outputs=out_names,
        name=name,
        check_unused=False,
    )
    sys.signal_names = {**{f"{b}.{s}": n for (b, s), n in zip(cut, in_names)},
                        **{s: n for s, n in zip(outs, out_names)}}
    sys.x0 = np.concatenate([b.x0 for b in syslist]) if syslist else np.zeros(0)
    if sys.x0.size != sys.nstates:  # pragma: no cover - python-control changed its state layout
        raise RuntimeError("to_iosys: initial state does not match the interconnection's states")
    return sys


def _signal(diagram: Diagram, blocks: dict, s: object, kind: str) -> tuple[str, str]:
    """(block, signal) of ``s``, an input (``kind="inputs"``) or output of the diagram's blocks."""
    m = _SIG.match(s) if isinstance(s, str) else None
    labels = "input_labels" if kind == "inputs" else "output_labels"
    if not m or m.group(1) not in blocks or m.group(2) not in getattr(blocks[m.group(1)], labels):
        raise DiagramError(diagram.source, None, kind,
                           f"{s!r} is not an {kind[:-1]} 'block.signal' of the diagram")
    return m.group(1), m.group(2)
