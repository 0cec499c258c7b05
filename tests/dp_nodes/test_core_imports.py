"""The cores are pure: importing them loads neither rclpy nor any *_msgs package nor sim_plant."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_core_imports_no_ros_and_no_plant() -> None:
    code = (
        "import sys\n"
        f"sys.path[:0] = [{str(ROOT / 'dp_nodes')!r}, {str(ROOT)!r}]\n"
        "import dp_nodes.core\n"
        "from dp_nodes.core import dynamic_allocation, fixed_angle, indicators, observer, pid\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'sim_plant') or m.split('.')[0].endswith('_msgs'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout
