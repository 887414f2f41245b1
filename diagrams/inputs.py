"""Recorded or computed signals played into a diagram's inputs from Python.

``simulate(d, inputs={"cor.f_t": (t, f_t), ...})`` calls :func:`with_inputs`:
every key names a block input (``block.input``); its driver, if the diagram has
one, is replaced by a ``recorded`` block playing the given samples at the rate of
the block it feeds (zero-order hold, as a sampled input of Simulink's *From
Workspace*). The result is an ordinary validated diagram: the run's range must lie
inside every recording (a clear :class:`~slipsim.diagrams.model.DiagramError`
otherwise).
"""

from __future__ import annotations

from typing import Any, Mapping

from slipsim.blocks.library.recorded import recorded
from slipsim.blocks.library.recordings import RecordingError, as_recording
from slipsim.diagrams.model import Diagram, DiagramError, _SIG

__all__ = ["with_inputs"]


def _block_name(diagram: Diagram, block: str, signal: str) -> str:
    base = f"in_{block}_{signal}"
    name, k = base, 1
    while name in diagram.specs:
        k += 1
        name = f"{base}_{k}"
    return name


def with_inputs(diagram: Diagram, inputs: Mapping[str, Any], *, interpolation: str = "zoh") -> Diagram:
    """A new diagram whose named inputs are driven by the given samples.

    Parameters
    ----------
    diagram : Diagram
    inputs : mapping
        ``"block.input"`` -> ``(t, y)`` (s, SI unit of the input), a 2-column array
        ``[[t, y], ...]`` or a one-signal :class:`Recording`. Stamps are run time
        (``t[0]`` becomes 0 unless it is a Recording with ``align`` given).
    interpolation : {"zoh", "linear"}
        How the samples are held between stamps.

    Raises
    ------
    DiagramError
        Unknown block or input, bad samples (NaN, non-increasing stamps, gaps), or a
        recording that does not cover the run.
    """
    if not isinstance(inputs, Mapping):
        raise DiagramError(diagram.source, None, "inputs", f"expected a mapping 'block.input' -> samples, got {type(inputs).__name__}")
    d = diagram
    for key, value in inputs.items():
        m = _SIG.match(key) if isinstance(key, str) else None
        if not m:
            raise DiagramError(diagram.source, None, f"inputs[{key!r}]", "expected 'block.input'")
        blk, sig = m.group(1), m.group(2)
        if blk not in d.blocks:
            raise DiagramError(diagram.source, None, f"inputs[{key!r}]", f"no block named '{blk}'")
        b = d.blocks[blk]
        if sig not in b.input_labels:
            raise DiagramError(
                diagram.source, None, f"inputs[{key!r}]",
                f"block '{blk}' has no input '{sig}' (inputs: {', '.join(b.input_labels) or 'none'})",
            )
        try:
            rec = as_recording(value, name=sig, source=f"inputs[{key!r}]")
        except RecordingError as exc:
            # the recording's place (inputs[...] and the sample) is the field: no text to split
            raise DiagramError(diagram.source, None, exc.where or f"inputs[{key!r}]", exc.problem) from None
        name = _block_name(d, blk, sig)
        src = recorded(name=name, dt=b.kernel.dt, data=rec, interpolation=interpolation)
        old = [str(c) for c in d.connections if (c.dst, c.dst_signal) == (blk, sig)]
        d = d.add_block(name, src, [f"{name}.{rec.names[0]} -> {blk}.{sig}"], remove=old)
    return d
