"""Where two ``capability.json`` files differ (issue 17: "results unchanged bit for bit, except
where the refinement now converges: those differences listed with their size").

    ./dp python bench/capability_diff.py BEFORE/capability.json AFTER/capability.json [--all]

Compares every value; prints, per field (list indices and case names folded), how many values
differ and, for numbers, how many went down or up and the relative change's range. The
capability itself (DP numbers, fractions, holds, limiting case and wind) comes first; per-thruster
values only with ``--all`` (where the least power is flat they move a lot for no power). Run
times, file paths and solve counts are left out: they differ on every run.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

VOLATILE = re.compile(r"solve_time_s|elapsed_s|/file$|/load_models/|subproblems_solved")
CAPABILITY = re.compile(r"/(dp_number|dp_numbers|fraction|holds|limiting_case|limiting_wind_m_s)(\[\])?$")
PER_THRUSTER = re.compile(r"/thrusters\[\]/")


def differences(a: Any, b: Any, path: str = "") -> list[tuple[str, Any, Any]]:
    """(path, before, after) of every leaf that differs (NaN equals NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append((f"{path}/{k}", a.get(k, "<missing>"), b.get(k, "<missing>")))
            else:
                out += differences(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [(path, f"{len(a)} items", f"{len(b)} items")]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if a == b else [(path, a, b)]


def field(path: str) -> str:
    """The path with list indices and the case name folded: one row per kind of value."""
    return re.sub(r"^/cases/[^/]+", "/cases/*", re.sub(r"\[\d+\]", "[]", path))


def numeric(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--all", action="store_true", help="also per-thruster values")
    args = p.parse_args()
    docs = []
    for f in (args.before, args.after):
        try:
            docs.append(json.loads(f.read_text(encoding="utf-8")))
        except (OSError, ValueError) as exc:
            sys.exit(f"{f}: not a readable capability.json ({exc})")
    rows: dict[str, list[tuple[str, Any, Any]]] = defaultdict(list)
    for path, x, y in differences(*docs):
        key = field(path)
        if VOLATILE.search(key) or (PER_THRUSTER.search(key) and not args.all):
            continue
        rows[key].append((path, x, y))
    cap = sorted(k for k in rows if CAPABILITY.search(k))
    print(f"{args.before} -> {args.after}")
    print("capability (DP numbers, fractions, holds, limiting case and wind): "
          + ("identical" if not cap else f"{sum(len(rows[k]) for k in cap)} values differ"))
    for key in cap + sorted(k for k in rows if k not in cap):
        items = rows[key]
        nums = [(x, y) for _, x, y in items if numeric(x) and numeric(y)]
        line = f"  {key}: {len(items)} differ"
        if nums:
            rel = [(y - x) / abs(x) for x, y in nums if x != 0]
            line += f" (lower {sum(y < x for x, y in nums)}, higher {sum(y > x for x, y in nums)}"
            line += f"; relative change {min(rel):+.3g} .. {max(rel):+.3g})" if rel else ")"
        other = [(path, x, y) for path, x, y in items if not (numeric(x) and numeric(y))]
        if other:
            line += f"; e.g. {other[0][0]}: {other[0][1]!r} -> {other[0][2]!r}"
        print(line)


if __name__ == "__main__":
    main()
