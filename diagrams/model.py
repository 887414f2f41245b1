"""Diagram files: reading, full validation, and the :class:`Diagram` object.

The file format is described in :mod:`slipsim.diagrams.schema` (the example file
with every key). Everything is validated before anything runs; each problem raises
:class:`DiagramError` whose message is one line ``FILE:LINE: field: what is wrong``.

The language lives in four modules, one job each; this module re-exports their
names (every ``slipsim.diagrams.model`` import keeps working):

- :mod:`slipsim.diagrams.schema`: keys, limits, :class:`DiagramError`, the spec
  dataclasses, parsing the YAML structure into specs (``common:`` included);
- :mod:`slipsim.diagrams.validation`: the checks against the registry
  (parameters, rates, connections, units, time spans, shared-model consistency);
- :mod:`slipsim.diagrams.graph`: the feedthrough graph (output-call order, algebraic loops);
- :mod:`slipsim.diagrams.diagram`: :class:`Diagram` (validated, edited into new
  diagrams), :func:`load`, :func:`validate`, :func:`read_text`.
"""

from __future__ import annotations

from slipsim.diagrams.schema import (  # noqa: F401
    BLOCK_KEYS, BlockSpec, Connection, DEFAULT_CONTINUOUS_STEP, DiagramError, import_block_modules,
    list_shipped, MAX_BLOCKS, MAX_CONNECTIONS, MAX_PANELS, MAX_SEED, MAX_TIME, Panel, PANEL_KEYS,
    parse_connection, shipped, SOLVER_INT_MAX, SOLVER_KEYS, SOLVER_METHODS, SolverOptions, TOP_KEYS, _cap,
    _Ctx, _import_modules, _inherit_common, _is_number, _kind, _MODULE, _NAME, _number, _one_line, _parse_raw,
    _parse_signal, _seed, _SIG, _TICK, _ticks, _time,
)
from slipsim.diagrams.graph import (  # noqa: F401
    _compress, _order_calls, _order_groups, _raise_loop,
)
from slipsim.diagrams.validation import (  # noqa: F401
    check_consistent, _gcd_ticks, _relative_to_diagram,
)
from slipsim.diagrams.diagram import (  # noqa: F401
    Diagram, load, read_text, validate, _as_block_spec, _Fields, _fields_from_text, _plain, _source_path,
)

__all__ = [
    "DiagramError",
    "Diagram",
    "BlockSpec",
    "Connection",
    "Panel",
    "SolverOptions",
    "load",
    "validate",
    "shipped",
]
