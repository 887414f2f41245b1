"""Imports every block module so each registers its type (see ``core.registry``)."""

import importlib

# Every module of ``blocks`` that defines block types, in the order of Figure 6's
# signal flow.
BLOCK_MODULES = (
    "lift",
    "load",
    "slider",
    "sensor",
    "cor_estimator",
    "observer",
    "indicator",
    "pi",
    "lti",
    "static",
    "pivot",
    "gripper",
    "sources",
)

for _name in BLOCK_MODULES:
    importlib.import_module(f"{__package__}.{_name}")
