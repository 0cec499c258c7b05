"""Print a seeded random sample of the mutants of a target's last generation (one name a line),
for ``bench/mutation.sh TARGET sample N [SEED]``: a score from N mutants instead of all of them,
when a full run does not fit (its 95 % interval is printed on stderr to say how much less it
knows). Run inside ``out/mutation/TARGET`` (where mutmut's files are)."""

from __future__ import annotations

import math
import random
import sys

from mutmut.mutation.data import SourceFileMutationData
from mutmut.utils.file_utils import walk_mutatable_files


def main() -> int:
    n, seed = int(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else 0
    names = []
    for path in walk_mutatable_files():
        m = SourceFileMutationData(path=path)
        m.load()
        names += list(m.exit_code_by_key)
    if not names:
        print("mutation sample: no mutants (no .meta files here: was mutmut run?)", file=sys.stderr)
        return 1
    pick = sorted(random.Random(seed).sample(sorted(names), min(n, len(names))))
    half = 1.96 * math.sqrt(0.85 * 0.15 / max(len(pick), 1))
    print(f"mutation sample: {len(pick)} of {len(names)} mutants (seed {seed}); a score near 85 % is then "
          f"known to about ±{100 * half:.1f} points (95 %)", file=sys.stderr)
    print("\n".join(pick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
