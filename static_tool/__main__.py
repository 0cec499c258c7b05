"""``python -m static_tool``: see :mod:`static_tool.cli`."""

import sys

from .cli import main

sys.exit(main())
