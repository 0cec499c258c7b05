"""The machine line every benchmark prints first: CPU model, cores, load, Python and the numeric
libraries' versions (a figure without its machine means nothing)."""

from __future__ import annotations

import os
import platform
from importlib import metadata
from pathlib import Path


def cpu_name() -> str:
    """The model name Linux reports, else platform.processor()."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "-"


def machine(note: str = "") -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    libs = ", ".join(f"{d} {_version(d)}" for d in ("numpy", "scipy", "osqp"))
    return (f"{cpu_name()}; {os.cpu_count()} cores{' (' + note + ')' if note else ''}; load average {load:.2f}; "
            f"Python {platform.python_version()}, {libs}; {platform.platform()}")
