"""Summary of the last mutmut run of a target: counts per module and the survivors sorted into
kinds, each with its diff (docs/mutation.md). Run by ``bench/mutation.sh TARGET report`` (inside
``out/mutation/TARGET``, where mutmut's files are).

The kinds are patterns of the diff, a first sort for reading, not a verdict: ``dtype``
(``dtype=float`` → ``None`` or dropped, on values that are floats already), ``reshape``
(``reshape(n)`` → ``reshape(None)`` on arrays of that shape), ``message`` (the text of an error),
``other`` (read these).
"""

from __future__ import annotations

import collections
import re
import sys
from pathlib import Path

from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files


def kind(diff: str) -> str:
    minus = [line[1:] for line in diff.splitlines() if line.startswith("-") and not line.startswith("---")]
    plus = [line[1:] for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    old, new = " ".join(minus), " ".join(plus)
    if "dtype=float" in old and ("dtype=None" in new or old.count("dtype=float") > new.count("dtype=float")):
        return "dtype"
    if re.search(r"\.reshape\(\d+\)", old) and ".reshape(None)" in new:
        return "reshape"
    if re.search(r"raise \w+\(|Error\(", old) and ("XX" in new or "(None)" in new or new.lower() == old.lower()
                                                    or new.upper() == new):
        return "message"
    return "other"


def main() -> int:
    counts: dict[str, collections.Counter[str]] = {}
    survivors: list[tuple[str, str, str]] = []
    for path in walk_mutatable_files():
        m = SourceFileMutationData(path=path)
        m.load()
        c = counts.setdefault(str(path), collections.Counter())
        for name, code in m.exit_code_by_key.items():
            status = status_by_exit_code[code]
            c[status] += 1
            if status == "survived":
                diff = get_diff_for_mutant(name, path=path)
                survivors.append((kind(diff), name, diff))
    total: collections.Counter[str] = collections.Counter()
    print(f"{'module':<40} {'killed':>7} {'survived':>8} {'timeout':>7} {'no tests':>8} {'not run':>7}  score")
    for path, c in counts.items():
        total.update(c)
        _row(path, c)
    _row("total", total)
    kinds = collections.Counter(k for k, _, _ in survivors)
    print("\nsurvivors by kind: " + ", ".join(f"{k} {n}" for k, n in kinds.most_common()))
    out = Path("survivors.txt")
    with out.open("w", encoding="utf-8") as f:
        for k, name, diff in sorted(survivors):
            f.write(f"### [{k}] {name}\n{diff}\n\n")
    print(f"diffs: {out.resolve()}")
    return 0


def _row(path: str, c: collections.Counter[str]) -> None:
    killed, survived = c["killed"], c["survived"]
    rest = sum(c.values()) - killed - survived - c["timeout"] - c["no tests"]
    score = f"{100.0 * killed / (killed + survived):.1f} %" if killed + survived else "-"
    print(f"{path:<40} {killed:>7} {survived:>8} {c['timeout']:>7} {c['no tests']:>8} {rest:>7}  {score}")


if __name__ == "__main__":
    sys.exit(main())
