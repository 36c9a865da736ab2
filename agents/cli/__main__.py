"""``python -m agents.cli ...``: the ``vs-gym`` console script."""

import sys

from agents.cli import main

sys.exit(main())
