"""``python -m adcs_harness``: the ``adcs`` command."""

import sys

from .cli import main

sys.exit(main())
