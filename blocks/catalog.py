"""Imports every block module so each registers its type (see ``core.registry``)."""

import importlib

# Every module of ``blocks`` that defines block types, in the order of Figure 6's
# signal flow.
BLOCK_MODULES = (
    # the paper's model (Figure 6)
    "paper.lift",
    "paper.load",
    "paper.slider",
    "paper.distributed_slider",
    "paper.sensor",
    "paper.bench",
    "paper.cor_estimator",
    "paper.observer",
    "paper.indicator",
    "paper.pi",
    "paper.cd_filter",
    "paper.static",
    "paper.pivot",
    "paper.gripper",
    # the generic library
    "library.lti",
    "library.sources",
    "library.recorded",
)

for _name in BLOCK_MODULES:
    importlib.import_module(f"{__package__}.{_name}")
