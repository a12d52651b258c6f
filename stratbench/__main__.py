"""``python -m stratbench``: the same command as the ``stratbench`` console script."""

import sys

from .cli import main

sys.exit(main())
