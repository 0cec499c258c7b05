"""The pure parts of dp_nodes are pure: ``core``, ``config``, ``loop``, ``bags``, ``validation``,
``stand``, ``emulators``, ``panel``, ``thesis`` and ``level3`` import, from the venv alone (no ROS workspace on the path), without
rclpy or any generated message module; the cores also without sim_plant. Each subpackage is
imported with all its modules in a fresh interpreter, so that nothing another import loaded can
hide what it pulls in."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

PURE = {"core": ("sim_plant",), "config": (), "loop": (), "bags": (), "validation": (), "stand": (), "emulators": (),
        "panel": (), "thesis": (), "level3": ()}
ROS_VARS = ("PYTHONPATH", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH")


def _imports(package: str, banned_extra: tuple[str, ...], *, ros_env: bool = False) -> subprocess.CompletedProcess[str]:
    code = (
        "import importlib, pkgutil, sys\n"
        f"pkg = importlib.import_module('dp_nodes.{package}')\n"
        "names = [m.name for m in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + '.')]\n"
        "for n in names:\n"
        "    importlib.import_module(n)\n"
        f"banned = ('rclpy', 'rosidl_runtime_py', 'rpyutils') + {banned_extra!r}\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in banned or m.split('.')[0].endswith('_msgs'))\n"
        "print(len(names), ','.join(bad))\n"
    )
    env = dict(os.environ) if ros_env else {k: v for k, v in os.environ.items() if k not in ROS_VARS}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False)


@pytest.mark.parametrize("package", sorted(PURE))
def test_pure_subpackage_loads_no_ros(package: str) -> None:
    out = _imports(package, PURE[package])
    assert out.returncode == 0, out.stderr[-2000:]
    count, bad = out.stdout.split(" ", 1)
    assert int(count) >= 2, f"dp_nodes.{package} has {count} modules: the test imported nothing"
    assert bad.strip() == "", f"dp_nodes.{package} loads {bad.strip()}"


def test_the_check_sees_a_ros_import() -> None:
    """The same check on the nodes (with the workspace's environment, as ./dp runs them) reports
    rclpy and the message packages: it detects them when they are there."""
    out = _imports("nodes", (), ros_env=True)
    assert out.returncode == 0, out.stderr[-2000:]
    bad = out.stdout.split(" ", 1)[1].split(",")
    assert "rclpy" in bad and "dp_msgs" in bad
