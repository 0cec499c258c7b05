"""A Level 3 / 3-site capability sweep over directions × DP numbers (or the site), per failure case,
run cell by cell (:mod:`dp_nodes.level3.cells`) on local cores or a Dask cluster, cached by each
cell's input hash (``OUT/cells/KEY.json``), so that a killed sweep resumes without redoing a
finished cell.

The Level 3 capability in a direction is the highest DP number kept; every search assumes that a
kept DP number keeps every lower one, so a direction is settled once a kept number and the next
one lost (or the ends of the range) are known. Searches:

* ``guided`` (the default): every other direction starts at its first guess (the static Level 1
  number) and steps away from it by 1, 1, 2, 4, … until the outcome turns, then bisects; a right
  guess costs 2 runs, one off 2 or 3. Each remaining direction starts once its neighbours (in
  the order given, round the circle if the directions go round it) are settled: at its own
  static number shifted by the mean of the neighbours' Level 3 − static differences (without
  static numbers, at the mean of their capabilities), which in a polar of 10° steps is usually
  right.
* ``bisect``: every direction at once, the first guess then bisection of what is left (4 runs of
  0..11, one more when the guess misses).
* ``grid``: every cell given.

Whatever the order in which the cells finish, the same cells are run: a direction's next DP
number depends only on its own outcomes and on its neighbours' capabilities. A cell is started
as soon as the one before it in its direction has finished (no rounds), so both cores stay busy.
"""

from __future__ import annotations

import json
import os
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from .cells import CellResult, CellSpec, run_cell

Progress = Callable[[str], None]
SEARCHES = ("guided", "bisect", "grid")


class CellCache:
    """``DIR/cells/KEY.json`` per finished cell (written whole, then renamed: never half a file)."""

    def __init__(self, out: Path) -> None:
        self.dir = out / "cells"
        self.dir.mkdir(parents=True, exist_ok=True)

    def get(self, spec: CellSpec) -> CellResult | None:
        p = self.dir / f"{spec.key()}.json"
        if not p.is_file():
            return None
        d = json.loads(p.read_text(encoding="utf-8"))
        return CellResult(**d["result"])

    def put(self, spec: CellSpec, result: CellResult) -> None:
        p = self.dir / f"{spec.key()}.json"
        tmp = p.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps({"spec": asdict(spec), "result": asdict(result)}, indent=1), encoding="utf-8")
        tmp.replace(p)


class Executor:
    """Runs cells: in this process (jobs 1), on local processes, or on a Dask cluster
    (``tcp://HOST:PORT``). ``start`` queues a cell; ``next_finished`` waits for one."""

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        self.jobs, self.address = jobs, address
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None
        self._pending: dict[Any, CellSpec] = {}
        self._queued: deque[CellSpec] = deque()

    def __enter__(self) -> Executor:
        if self.address is not None:
            from distributed import Client

            self._client = Client(self.address, timeout="30s")
        elif self.jobs > 1:
            self._pool = ProcessPoolExecutor(max_workers=self.jobs)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        if self._client is not None:
            self._client.close()

    @property
    def busy(self) -> bool:
        return bool(self._pending or self._queued)

    def start(self, spec: CellSpec) -> None:
        if self._client is not None:
            self._pending[self._client.submit(run_cell, spec, pure=False)] = spec
        elif self._pool is not None:
            self._pending[self._pool.submit(run_cell, spec)] = spec
        else:
            self._queued.append(spec)

    def next_finished(self) -> tuple[CellSpec, CellResult]:
        """One finished cell (the oldest of those done at once); only while ``busy``."""
        if self._queued:
            spec = self._queued.popleft()
            return spec, run_cell(spec)
        if self._client is not None:
            from distributed import wait as dask_wait

            done = dask_wait(list(self._pending), return_when="FIRST_COMPLETED").done
        else:
            done, _ = wait(list(self._pending), return_when=FIRST_COMPLETED)
        f = next(f for f in self._pending if f in done)
        spec = self._pending.pop(f)
        result: CellResult = f.result()
        return spec, result


class _Cells:
    """The cells of a sweep: from the cache, or started on the executor; progress per cell."""

    def __init__(self, cache: CellCache, executor: Executor, progress: Progress) -> None:
        self.cache, self.executor, self.progress = cache, executor, progress
        self.ready: deque[tuple[CellSpec, CellResult]] = deque()
        self.count = 0

    def start(self, spec: CellSpec) -> None:
        hit = self.cache.get(spec)
        if hit is not None:
            self.ready.append((spec, hit))
        else:
            self.executor.start(spec)

    def finished(self) -> Iterator[tuple[CellSpec, CellResult]]:
        """Every started cell as it finishes, including those started while iterating."""
        while self.ready or self.executor.busy:
            if self.ready:
                spec, result = self.ready.popleft()
                how = "cached, "
            else:
                spec, result = self.executor.next_finished()
                self.cache.put(spec, result)
                how = ""
            self.count += 1
            self.progress(f"[{self.count}] {_label(spec)}: {how}{_outcome(result)}")
            yield spec, result


@dataclass
class SweepCase:
    """One intact or failure case: per direction its cells, and the highest DP number kept (None
    when not even the lowest tried is kept; for a site: whether it is kept)."""

    name: str
    failed: str | None
    cells: dict[float, dict[int | None, CellResult]]

    def capability(self, direction_deg: float) -> int | None:
        kept = [k for k, r in self.cells.get(direction_deg, {}).items() if r.kept and k is not None]
        return max(kept) if kept else None

    def site_kept(self, direction_deg: float) -> bool | None:
        r = self.cells.get(direction_deg, {}).get(None)
        return None if r is None else r.kept


def _label(s: CellSpec) -> str:
    env = f"DP {s.dp_number}" if s.site is None else "site"
    return f"{s.direction_deg:5.0f} deg {env}" + ("" if s.failed is None else f" ({s.failed} lost)")


def _outcome(r: CellResult) -> str:
    lost = "" if r.lost_at_s is None else f" (lost at {r.lost_at_s - r.buildup_s:.0f} s of the exposure)"
    return f"{'kept' if r.kept else 'NOT kept'}, r_max {r.r_max_m:.3f} m, dpsi_max {r.dpsi_max_deg:.1f} deg{lost}"


@dataclass
class _Direction:
    """One direction's search over the DP numbers given, by index into them (ascending): the
    highest index known kept (``lo``, −1 below the range), the lowest known lost (``hi``, the
    count above it), the first guess and the outcomes so far."""

    lo: int
    hi: int
    guess: int | None = None
    outcomes: list[bool] = field(default_factory=list)
    static: int | None = None  # the first guess given (the static number's index)

    @property
    def settled(self) -> bool:
        return self.hi - self.lo <= 1

    def next_index(self, gallop: bool) -> int | None:
        """The index to run next (None: settled). Before the first outcome the guess; while
        every outcome so far was on one side, with ``gallop``, steps of 1, 1, 2, 4, … away from
        it; else bisection of (lo, hi)."""
        if self.settled:
            return None
        if not self.outcomes:
            k = (self.lo + self.hi) // 2 if self.guess is None else self.guess
        elif gallop and self.guess is not None and len(set(self.outcomes)) == 1:
            n = len(self.outcomes)
            step = 1 if n <= 2 else 2 ** (n - 2)
            k = self.lo + step if self.outcomes[0] else self.hi - step
        else:
            k = (self.lo + self.hi) // 2
        return min(max(k, self.lo + 1), self.hi - 1)

    def record(self, index: int, kept: bool) -> None:
        self.outcomes.append(kept)
        if kept:
            self.lo = max(self.lo, index)
        else:
            self.hi = min(self.hi, index)


def _neighbours(directions: list[float]) -> dict[float, list[float]]:
    """Each direction's neighbours in the order given [deg]: round the circle when the gap from
    the last back to the first is no wider than the widest step between them, else an arc (its
    ends have one neighbour)."""
    n = len(directions)
    steps = [(b - a) % 360.0 for a, b in zip(directions[:-1], directions[1:])]
    circle = n > 2 and (directions[0] - directions[-1]) % 360.0 <= max(steps) + 1e-9
    out: dict[float, list[float]] = {}
    for i, d in enumerate(directions):
        idx = [i - 1, i + 1] if circle else [j for j in (i - 1, i + 1) if 0 <= j < n]
        out[d] = [directions[j % n] for j in idx]
    return out


def _neighbours_guess(own: _Direction, settled: list[_Direction]) -> int:
    """``own``'s static index shifted by the settled neighbours' mean Level 3 − static difference,
    or without static numbers the mean of their capabilities (indices)."""
    if own.static is not None and all(a.static is not None for a in settled):
        return own.static + sum(a.lo - (a.static or 0) for a in settled) // len(settled)
    return sum(a.lo for a in settled) // len(settled)


class _Search:
    """One case's search (module doc): the cells to start first, then, per finished cell, the
    cells it lets start; ``found`` holds the outcomes per direction and DP number."""

    def __init__(self, base: CellSpec, directions: list[float], dp_numbers: list[int] | None, search: str,
                 first_guess: dict[float, int]) -> None:
        self.base, self.directions = base, directions
        self.found: dict[float, dict[int | None, CellResult]] = {d: {} for d in directions}
        self.numbers = [] if dp_numbers is None else sorted(set(dp_numbers))
        self.grid = dp_numbers is None or search == "grid"
        self.guided = search == "guided"
        self.index = {k: i for i, k in enumerate(self.numbers)}
        static = {d: self._at_or_below(int(first_guess[d])) for d in directions if d in first_guess}
        self.state = {d: _Direction(-1, len(self.numbers), static.get(d), static=static.get(d)) for d in directions}
        self.later = set(directions[1::2]) if self.guided and len(directions) > 2 else set()
        self.neighbours = _neighbours(directions)

    def _at_or_below(self, k: int) -> int:
        """The index of the highest DP number given that is <= k (-1: none)."""
        return max((i for i, v in enumerate(self.numbers) if v <= k), default=-1)

    def _next(self, d: float) -> list[CellSpec]:
        i = self.state[d].next_index(gallop=self.guided)
        return [] if i is None else [replace(self.base, direction_deg=d, dp_number=self.numbers[i])]

    def begin(self) -> list[CellSpec]:
        if self.grid:  # every cell (Level 3-site: one per direction)
            ks: list[int | None] = [None] if not self.numbers else list(self.numbers)
            return [replace(self.base, direction_deg=d, dp_number=k) for d in self.directions for k in ks]
        return [s for d in self.directions if d not in self.later for s in self._next(d)]

    def take(self, spec: CellSpec, result: CellResult) -> list[CellSpec]:
        d = spec.direction_deg
        self.found[d][spec.dp_number] = result
        if self.grid:
            return []
        assert spec.dp_number is not None
        self.state[d].record(self.index[spec.dp_number], result.kept)
        out = self._next(d)
        if self.state[d].settled:
            for b in self.neighbours[d]:
                if b in self.later and not self.state[b].outcomes and \
                        all(self.state[a].settled for a in self.neighbours[b]):
                    self.state[b].guess = _neighbours_guess(self.state[b], [self.state[a] for a in self.neighbours[b]])
                    out += self._next(b)
        return out

    def case(self, failed: str | None) -> SweepCase:
        # the cells of a direction in DP-number order, whatever order they finished in
        by_dir = {d: dict(sorted(c.items(), key=lambda kv: -1 if kv[0] is None else kv[0]))
                  for d, c in self.found.items()}
        return SweepCase("intact" if failed is None else f"{failed} lost", failed, by_dir)


def sweep(template: CellSpec, directions: list[float], dp_numbers: list[int] | None, failures: list[str | None],
          out: Path, executor: Executor, *, search: str = "guided", first_guess: dict[float, int] | None = None,
          case_guesses: dict[str | None, dict[float, int]] | None = None,
          progress: Progress = print) -> list[SweepCase]:
    """Every failure case over ``directions`` (see the module doc); ``dp_numbers`` None with a site.
    ``first_guess`` (direction → DP number) is every case's, unless ``case_guesses`` has one for
    the case (keyed by the lost thruster, None intact). The cases' cells share the executor, so
    one case's tail does not leave a core idle."""
    if search not in SEARCHES:
        raise ValueError(f"search = {search!r}: expected one of {', '.join(SEARCHES)}")
    directions = list(dict.fromkeys(directions))  # a direction or DP number given twice is run once
    dp_numbers = None if dp_numbers is None else list(dict.fromkeys(dp_numbers))
    failures = list(dict.fromkeys(failures))
    cells = _Cells(CellCache(out), executor, progress)
    guesses = case_guesses or {}
    searches = {f: _Search(replace(template, failed=f), directions, dp_numbers, search,
                           guesses.get(f, first_guess or {})) for f in failures}
    for s in searches.values():
        for spec in s.begin():
            cells.start(spec)
    for spec, result in cells.finished():
        for nxt in searches[spec.failed].take(spec, result):
            cells.start(nxt)
    return [s.case(f) for f, s in searches.items()]


def default_jobs() -> int:
    return max(1, os.cpu_count() or 1)
