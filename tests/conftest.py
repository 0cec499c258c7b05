"""Put the repository root on sys.path so that ``import static_tool`` works without installing."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
