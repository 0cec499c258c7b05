"""What a run was: scenario, vessel file, model effects, seed, git revision, versions (strings,
as the MCAP metadata record stores them)."""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from ..config.scenario import Scenario

REPO = Path(__file__).resolve().parents[2]


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain"], capture_output=True, text=True,
                               timeout=5)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if rev.returncode != 0:
        return "unknown"
    return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def run_metadata(scenario: Scenario, args: argparse.Namespace) -> dict[str, str]:
    effects = scenario.vessel.extra_sections.get("dynamics", {})
    return {
        "scenario": scenario.name,
        "scenario_file": scenario.source,
        "scenario_yaml": json.dumps(scenario.raw, sort_keys=True, default=str),
        "vessel_file": str(scenario.vessel_path),
        "model_effects": json.dumps(effects.get("effects", effects), sort_keys=True, default=str),
        "seed": str(scenario.seed),
        "mode": str(args.mode),
        "git_revision": git_revision(),
        "python": platform.python_version(),
        "rclpy": _version("ros-jazzy-rclpy"),
        "mcap": _version("mcap"),
    }
