"""``python -m wiping`` is the ``wiping`` command."""

import sys

from wiping.cli import main

sys.exit(main())
