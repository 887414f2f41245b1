"""Every element of the paper's Figure 6 as a block, and the contact mechanics
(limit surface, centre of rotation, friction limits) they all share.

``blocks.registry()`` lists every block type by name.
"""

from slipsim.blocks._numba_cache import install as _install_numba_cache

_install_numba_cache()  # before any kernel is decorated: slipsim's private compiled-code cache

from slipsim.blocks.core import Block, BlockType, Kernel, Param, Signal, registry  # noqa: E402

__all__ = ["Block", "BlockType", "Kernel", "Param", "Signal", "SlipBlock", "registry"]


def __getattr__(name):
    # SlipBlock is a python-control system: imported on first use (see blocks.iosystem)
    if name == "SlipBlock":
        from slipsim.blocks.iosystem import SlipBlock

        return SlipBlock
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
