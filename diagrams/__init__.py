"""YAML closed-loop diagrams of slipsim blocks, their validation and the
multi-rate simulator. ``diagrams`` uses ``blocks`` and never ``analysis``.

Public API
----------
load(path_or_text) -> Diagram
    Read and fully validate a diagram (file path, shipped name such as
    ``"slip_avoidance"``, or YAML text); errors are :class:`DiagramError`
    (a ``ValueError``) with one line ``FILE:LINE: field: what is wrong``.
validate(path) -> Diagram
    The same checks (for ``slipsim validate``).
Diagram
    ``.blocks`` (name -> SlipBlock), ``.connections``, ``.duration``,
    ``.base_step``, ``.seed``, ``.log``, ``.plots``, ``.source``;
    ``with_params({"pi.k_p": 2.0})``, ``replace(duration=..., seed=...)``,
    ``add_block(name, block, connections)``, ``insert(name, block, between=...)``
    each return a new validated Diagram.
simulate(diagram, *, duration=None, continuous=False, progress=False) -> Result
    The compiled multi-rate simulator (:mod:`diagrams.engine`); raises
    :class:`SimulationError` (time, block, signal) on NaN/Inf; its subclass
    :class:`LogTooLarge` before the run when the log would exceed the memory
    limit (``SLIPSIM_MAX_LOG_GIB``, default 4 GiB). The integrator
    of the continuous part is set by the diagram's ``solver`` (:class:`SolverOptions`).
Result
    ``.t``, ``result["block.signal"]``, ``.signals``, ``.units``, ``.meta``,
    ``.save(dir)``.
diagrams.batch.Batch(diagram, log=None)
    One plan, many runs: ``.run([Case(i, params, seed), ...], reduce=f,
    executor=make_executor(scheduler=None, workers=None))`` -> RunRecords; each
    run bit-identical to ``simulate(diagram.with_params(params).replace(seed=seed))``.
to_iosys(diagram, *, inputs=(), outputs=None) -> control.InterconnectedSystem
    The continuous idealisation as a python-control interconnection (``.x0``
    holds the initial state in the system's state order).
shipped(name) -> Path
    Path of a diagram shipped with slipsim (``list_shipped()`` names them).
diagrams.figure.plot_result(diagram, result, path), diagrams.figure.summary(diagram, result)
    The multi-panel PNG and the final/peak values that ``slipsim run`` writes.
"""

import slipsim.blocks  # noqa: F401  first: it installs slipsim's compiled-code cache before any kernel here is decorated
from slipsim.diagrams.engine import LogTooLarge, Result, SimulationError, simulate
from slipsim.diagrams.iosys import to_iosys
from slipsim.diagrams.model import BlockSpec, Connection, Diagram, DiagramError, Panel, SolverOptions, list_shipped, load, shipped, validate

__all__ = [
    "load",
    "validate",
    "simulate",
    "to_iosys",
    "shipped",
    "list_shipped",
    "Diagram",
    "DiagramError",
    "Result",
    "SimulationError",
    "LogTooLarge",
    "BlockSpec",
    "Connection",
    "Panel",
    "SolverOptions",
]
