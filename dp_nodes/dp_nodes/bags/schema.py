"""ros2msg schema text for a message type, assembled the way rosbag2 Jazzy does it
(``local_message_definition_source.cpp``): the type's own .msg text first, then each dependency
once, depth-first in sorted order, each after a line of 80 '=' and ``MSG: pkg/Type``.

Pure Python: reads ``share/<pkg>/msg/<Type>.msg`` from the ament prefixes (AMENT_PREFIX_PATH and
the venv prefix, where the ROS wheels install their interfaces)."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
_FIELD = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:<=\d+)?(?:\[[^\]]*\])?\s+")
SEPARATOR = "=" * 80


def prefixes() -> list[Path]:
    out = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    out.append(Path(sys.prefix))
    return out


def msg_file(pkg: str, name: str) -> Path:
    for prefix in prefixes():
        p = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if p.is_file():
            return p
    raise FileNotFoundError(f"no definition of {pkg}/msg/{name} under {', '.join(map(str, prefixes()))}")


def _strip_comments(text: str) -> str:
    return "\n".join(line.split("#", 1)[0] for line in text.splitlines())


def dependencies(pkg: str, text: str) -> list[str]:
    """Field types of a .msg text as written (``std_msgs/Header``, or ``Pose`` in the same package)."""
    found = []
    for line in _strip_comments(text).splitlines():
        line = line.strip()
        m = _FIELD.match("\n" + line + " ") if line else None
        if not m:
            continue
        typ = m.group(1)
        parts = line.split()
        if len(parts) >= 3 and parts[2].startswith("="):
            continue  # a constant
        if len(parts) >= 2 and "=" in parts[1]:
            continue
        if typ in PRIMITIVES:
            continue
        found.append(typ)
    return found


def _qualify(pkg: str, typ: str) -> tuple[str, str]:
    if "/" in typ:
        p, _, n = typ.partition("/")
        return p, n.split("/")[-1]
    return pkg, typ


def schema_text(type_name: str) -> str:
    """Full ros2msg text for ``pkg/msg/Type``."""
    pkg, _, name = type_name.split("/")
    root = msg_file(pkg, name).read_text(encoding="utf-8")
    blocks: list[str] = []
    seen: set[str] = set()

    def visit(owner_pkg: str, text: str) -> None:
        for dep in sorted(set(dependencies(owner_pkg, text))):
            dpkg, dname = _qualify(owner_pkg, dep)
            key = f"{dpkg}/{dname}"
            if key in seen:
                continue
            seen.add(key)
            dep_text = msg_file(dpkg, dname).read_text(encoding="utf-8")
            blocks.append(f"{SEPARATOR}\nMSG: {key}\n{dep_text}")
            visit(dpkg, dep_text)

    visit(pkg, root)
    return root + "".join("\n" + b for b in blocks)
