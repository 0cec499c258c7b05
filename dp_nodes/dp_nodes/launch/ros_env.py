"""The environment a node process started by a runner needs.

``./dp setup`` builds ``ros_ws`` with colcon and writes ``ros_ws/install/dp_ros_env.txt``: one
``NAME=path:path`` line per variable that colcon's ``install/setup.sh`` sets (AMENT_PREFIX_PATH,
CMAKE_PREFIX_PATH, COLCON_PREFIX_PATH, PYTHONPATH, LD_LIBRARY_PATH), plus the venv as the ament and
CMake prefix of the ROS wheels. ``./dp``'s ``ros_env`` prepends the same lists in bash;
:func:`child_env` does it for a ``subprocess`` environment, so that a plain ``.venv/bin/python`` child
imports ``rclpy``, ``dp_msgs`` and ``dp_nodes`` whatever its parent's environment was.

What a child needs, and why:

* the workspace's ``PYTHONPATH`` (dp_msgs, and dp_nodes' build dir, which links to the sources:
  ``--symlink-install``) and ``LD_LIBRARY_PATH`` (dp_msgs' typesupport libraries, which
  ``rosidl_typesupport_c`` looks up through LD_LIBRARY_PATH at run time);
* ``AMENT_PREFIX_PATH`` for ``ament_index_python`` look-ups;
* the wheels' own libraries (``<venv>/lib``, ``site-packages/ros_*.libs``): the venv's
  ``ros_wheels_bootstrapper.pth`` adds them and re-executes the interpreter, unless
  ``_ROS_WHEELS_BOOTSTRAP_COMPLETE`` is set. If that guard is inherited but ``LD_LIBRARY_PATH`` lost the
  venv's ``lib``, ``import rclpy`` fails, so :func:`child_env` drops the guard then;
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (nothing may leave loopback) and a ``ROS_DOMAIN_ID``
  of the run's own, so that concurrent runs cannot cross-talk.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path

#: Written by ``./dp setup`` into the colcon install directory (same name there).
ENV_FILE_NAME = "dp_ros_env.txt"

_BOOTSTRAP_GUARD = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def find_env_file(start: Path | None = None) -> Path:
    """Locate ``ros_ws/install/dp_ros_env.txt`` from this module's location.

    This file is imported either through ``ros_ws/build/dp_nodes`` (symlink install; the resolved path
    is the source tree) or from ``ros_ws/install/dp_nodes/...``: both have the file above them.

    Parameters
    ----------
    start
        Where to start looking upwards; this module's file by default.

    Raises
    ------
    FileNotFoundError
        When no built workspace is found (``./dp setup`` has not run).
    """
    here = Path(__file__) if start is None else start
    for origin in dict.fromkeys([here.absolute(), here.resolve()]):
        for parent in origin.parents:
            for candidate in (parent / ENV_FILE_NAME, parent / "ros_ws" / "install" / ENV_FILE_NAME):
                if candidate.is_file():
                    return candidate
    raise FileNotFoundError(f"{ENV_FILE_NAME} not found above {here}: run ./dp setup to build ros_ws")


def read_env_file(path: Path) -> dict[str, list[str]]:
    """Path lists per variable from an env file (``NAME=a:b`` lines, ``#`` comments)."""
    lists: dict[str, list[str]] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        name, sep, value = line.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"{path}: line {line!r} is not NAME=path:path")
        lists[name.strip()] = [p for p in value.split(os.pathsep) if p]
    return lists


def _prepend(front: list[str], current: str | None) -> str:
    """``front`` then ``current``'s parts, each once, empty parts dropped (an empty part means the cwd)."""
    parts = front + (current.split(os.pathsep) if current else [])
    return os.pathsep.join(dict.fromkeys(p for p in parts if p))


def child_env(
    base: Mapping[str, str] | None = None,
    *,
    domain_id: int | None = None,
    env_file: Path | None = None,
) -> dict[str, str]:
    """Environment for a child node process run with this interpreter (``sys.executable``).

    Parameters
    ----------
    base
        Environment to start from; ``os.environ`` by default. Not changed.
    domain_id
        ROS_DOMAIN_ID for the child; by default ``base``'s. One of the two must give it.
    env_file
        The workspace env file; found with :func:`find_env_file` by default.

    Returns
    -------
    dict
        ``base`` with the workspace path lists prepended (no duplicates, so applying it twice gives the
        same result), ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and ``ROS_DOMAIN_ID`` set.

    Raises
    ------
    ValueError
        When neither ``domain_id`` nor ``base`` gives a ROS_DOMAIN_ID, or it is not in 0..232.
    FileNotFoundError
        When the workspace has not been built.
    """
    env = dict(os.environ if base is None else base)
    lists = read_env_file(find_env_file() if env_file is None else env_file)
    for name, front in lists.items():
        env[name] = _prepend(front, env.get(name))

    venv_lib = str(Path(sys.prefix) / "lib")
    if venv_lib not in env.get("LD_LIBRARY_PATH", "").split(os.pathsep):
        # the wheels' bootstrapper only adds the venv's libraries when its guard is unset
        env.pop(_BOOTSTRAP_GUARD, None)

    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    raw = env.get("ROS_DOMAIN_ID", "")
    if not raw.strip().isdigit() or not 0 <= int(raw) <= 232:
        raise ValueError(f"ROS_DOMAIN_ID={raw!r}: give child_env(domain_id=...) an integer in 0..232 (0..101 is safest)")
    return env
