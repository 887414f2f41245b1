"""Suite-wide settings, before anything imports slipsim.

The tests measure what compiles and what a cache holds, from caches of their
own: the compiled code an install ships (``slipsim/_precompiled``, see
``blocks/_shipped_cache.py``) would answer their misses, so it is off for the
suite (and for the processes it starts) unless a test turns it on.
"""

import os

os.environ["SLIPSIM_PRECOMPILED"] = "0"
