"""Every element of the paper's Figure 6 as a block, and the contact mechanics
(limit surface, centre of rotation, friction limits) they all share.

``blocks.registry()`` lists every block type by name.
"""

from .core import BlockType, Kernel, Param, Signal, SlipBlock, registry

__all__ = ["BlockType", "Kernel", "Param", "Signal", "SlipBlock", "registry"]
