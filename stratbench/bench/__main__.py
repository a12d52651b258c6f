"""``python -m stratbench.bench``."""

import sys

from . import main

sys.exit(main())
