"""dp_nodes.launch.ros_env.child_env: what a node process started by a runner gets.

Needs the built workspace (``./dp setup``), whose env file these tests also check.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dp_nodes.launch import ros_env
from dp_nodes.launch.ros_env import child_env, find_env_file, read_env_file

GUARD = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"
VENV_LIB = str(Path(sys.prefix) / "lib")


@pytest.fixture
def env_file(tmp_path: Path) -> Path:
    p = tmp_path / "ros_ws" / "install" / ros_env.ENV_FILE_NAME
    p.parent.mkdir(parents=True)
    p.write_text("# comment\n\nPYTHONPATH=/ws/a:/ws/b\nLD_LIBRARY_PATH=/ws/lib::\nAMENT_PREFIX_PATH=/ws/p:/venv\n")
    return p


def test_the_built_workspace_env_file_lists_existing_dirs_and_the_venv_as_ament_prefix():
    lists = read_env_file(find_env_file())
    assert {"AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "PYTHONPATH", "LD_LIBRARY_PATH"} <= set(lists)
    assert lists["AMENT_PREFIX_PATH"][-1] == sys.prefix
    for name, paths in lists.items():
        assert paths and all(Path(p).is_dir() for p in paths), name


def test_lists_are_prepended_once_and_empty_parts_dropped(env_file):
    base = {"PYTHONPATH": "/ws/b:/mine", "LD_LIBRARY_PATH": f"::{VENV_LIB}", "ROS_DOMAIN_ID": "7"}
    env = child_env(base, env_file=env_file)
    assert env["PYTHONPATH"] == "/ws/a:/ws/b:/mine"
    assert env["LD_LIBRARY_PATH"] == f"/ws/lib:{VENV_LIB}"  # an empty part would mean the cwd
    assert env["AMENT_PREFIX_PATH"] == "/ws/p:/venv"
    assert child_env(env, env_file=env_file) == env  # idempotent
    assert base["PYTHONPATH"] == "/ws/b:/mine"  # base is not changed


def test_discovery_is_forced_to_localhost_and_the_domain_is_explicit(env_file):
    env = child_env({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_DOMAIN_ID": "7"}, domain_id=0, env_file=env_file)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["ROS_DOMAIN_ID"] == "0"
    assert child_env({"ROS_DOMAIN_ID": "42"}, env_file=env_file)["ROS_DOMAIN_ID"] == "42"
    for bad in ({}, {"ROS_DOMAIN_ID": "abc"}, {"ROS_DOMAIN_ID": "233"}):
        with pytest.raises(ValueError, match="ROS_DOMAIN_ID"):
            child_env(bad, env_file=env_file)


def test_an_inherited_bootstrap_guard_is_dropped_when_the_venv_libraries_are_missing(env_file):
    scrubbed = child_env({GUARD: "1", "ROS_DOMAIN_ID": "7"}, env_file=env_file)
    assert GUARD not in scrubbed  # the child re-bootstraps and finds librcl* itself
    intact = child_env({GUARD: "1", "LD_LIBRARY_PATH": VENV_LIB, "ROS_DOMAIN_ID": "7"}, env_file=env_file)
    assert intact[GUARD] == "1"


def test_the_env_file_is_found_from_the_source_tree_and_from_an_install_tree(env_file):
    root = env_file.parents[2]
    source_module = root / "dp_nodes" / "dp_nodes" / "launch" / "ros_env.py"
    site = env_file.parent / "dp_nodes" / "lib" / "python3.11" / "site-packages"
    installed_module = site / "dp_nodes" / "launch" / "ros_env.py"
    assert find_env_file(source_module) == env_file
    assert find_env_file(installed_module) == env_file
    with pytest.raises(FileNotFoundError, match="./dp setup"):
        find_env_file(Path("/nonexistent/dp_nodes/ros_env.py"))


def test_a_malformed_env_file_line_is_reported_with_the_file(tmp_path):
    p = tmp_path / ros_env.ENV_FILE_NAME
    p.write_text("PYTHONPATH /ws/a\n")
    with pytest.raises(ValueError, match=str(p)):
        read_env_file(p)


def test_a_plain_venv_python_child_with_a_scrubbed_guard_imports_the_workspace():
    # the gotcha of the wheels: the guard inherited, LD_LIBRARY_PATH lost
    base = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), GUARD: "1", "ROS_DOMAIN_ID": "7"}
    code = "import rclpy, dp_msgs.msg, dp_nodes.launch.ros_env; print(rclpy.get_rmw_implementation_identifier())"
    out = subprocess.run([sys.executable, "-c", code], env=child_env(base), capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "rmw_fastrtps_cpp"
