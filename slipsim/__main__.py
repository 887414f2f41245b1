"""``python -m slipsim``: the same command line as the ``slipsim`` script."""

import sys

from slipsim.cli import main

sys.exit(main())
