"""Every element of the paper's Figure 6 as a block, and the contact mechanics
(limit surface, centre of rotation, friction limits) they all share.

``blocks.registry()`` lists every block type by name.
"""

from slipsim.blocks._numba_cache import configure as _configure_numba_cache

_configure_numba_cache()  # before any kernel compiles

from slipsim.blocks.core import BlockType, Kernel, Param, Signal, SlipBlock, registry  # noqa: E402

__all__ = ["BlockType", "Kernel", "Param", "Signal", "SlipBlock", "registry"]
