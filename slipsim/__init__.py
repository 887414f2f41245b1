"""slipsim: model-based robotic slip control after Costanzo, De Maria and Natale,
*Detecting and Controlling Slip through Estimation and Control of the Sliding
Velocity*, Appl. Sci. 2023, 13, 921.

Subpackages (imported on first use):

``slipsim.blocks``
    the block contract and registry, the generic block library
    (``slipsim.blocks.library``) and the paper's model (``slipsim.blocks.paper``);
``slipsim.diagrams``
    YAML diagrams, their validation and the multi-rate simulator;
``slipsim.analysis``
    linear analysis (``slipsim.analysis.linear``) and the paper's studies
    (``slipsim.analysis.paper``);
``slipsim.cli``
    the ``slipsim`` command line (also ``python -m slipsim``).
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"
__all__ = ["blocks", "diagrams", "analysis", "cli", "__version__"]


def __getattr__(name: str):
    # lazy: ``import slipsim`` must stay cheap (no numba, no matplotlib)
    if name in ("blocks", "diagrams", "analysis", "cli"):
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'slipsim' has no attribute {name!r}")
