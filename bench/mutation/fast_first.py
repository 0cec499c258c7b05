"""pytest plugin for the mutation runs (bench/mutation.sh; docs/mutation.md): cheap tests first.

mutmut runs a mutant's tests with ``-x`` in the order it passes them, which is a set's: a mutant
that a 0.1 s test kills may first wait for a module whose fixture runs capability sweeps for
20 s. This orders the collected tests by the call time mutmut recorded (``mutmut-stats.json`` in
the run directory), the modules named by ``--run-last`` after all others. Only the order changes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def pytest_addoption(parser: Any) -> None:
    parser.addoption("--run-last", action="append", default=[], metavar="PATH",
                     help="test module to run after all others (repeatable)")


def pytest_collection_modifyitems(session: Any, config: Any, items: list[Any]) -> None:
    stats = Path("mutmut-stats.json")
    durations: dict[str, float] = {}
    if stats.is_file():
        try:
            durations = json.loads(stats.read_text(encoding="utf-8")).get("duration_by_test", {})
        except (OSError, ValueError):
            durations = {}
    last = tuple(config.getoption("--run-last"))

    def key(item: Any) -> tuple[bool, float]:
        return item.nodeid.split("::")[0] in last, durations.get(item.nodeid, 0.0)

    items.sort(key=key)  # stable: ties keep pytest's order
