"""Put the dp_nodes colcon package's folder first on sys.path, so that ``import dp_nodes.core``
finds the inner Python package ``dp_nodes/dp_nodes/`` without building the workspace."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "dp_nodes"))
