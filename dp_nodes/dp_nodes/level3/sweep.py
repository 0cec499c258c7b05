"""A Level 3 / 3-site capability sweep over directions × DP numbers (or the site), per failure case,
run cell by cell (:mod:`dp_nodes.level3.cells`) on local cores or a Dask cluster, cached by each
cell's input hash (``OUT/cells/KEY.json``), so that a killed sweep resumes without redoing a
finished cell.

Search (``bisect``, the default): the Level 3 capability in a direction is the highest DP number
kept; assuming that a kept DP number keeps every lower one, each direction bisects 0..11 (4 runs
instead of 12; the static Level 1 capability is the first guess). ``grid`` runs every cell given.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from .cells import CellResult, CellSpec, run_cell

Progress = Callable[[str], None]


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
    (``tcp://HOST:PORT``), and yields the results as they finish."""

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        self.jobs, self.address = jobs, address
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None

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

    def map(self, specs: list[CellSpec]) -> Iterable[tuple[CellSpec, CellResult]]:
        if self._client is not None:
            from distributed import as_completed as dask_completed

            futs = {self._client.submit(run_cell, s, pure=False): s for s in specs}
            for f in dask_completed(list(futs)):
                yield futs[f], f.result()
        elif self._pool is not None:
            pending: dict[Future[CellResult], CellSpec] = {self._pool.submit(run_cell, s): s for s in specs}
            for f in as_completed(pending):
                yield pending[f], f.result()
        else:
            for s in specs:
                yield s, run_cell(s)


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


def _run(specs: list[CellSpec], cache: CellCache, executor: Executor, progress: Progress,
         counter: list[int]) -> list[tuple[CellSpec, CellResult]]:
    done, todo = [], []
    for s in specs:
        hit = cache.get(s)
        if hit is not None:
            done.append((s, hit))
            counter[0] += 1
            progress(f"[{counter[0]}] {_label(s)}: cached, {_outcome(hit)}")
        else:
            todo.append(s)
    for s, r in executor.map(todo):
        cache.put(s, r)
        counter[0] += 1
        progress(f"[{counter[0]}] {_label(s)}: {_outcome(r)}")
        done.append((s, r))
    return done


def _label(s: CellSpec) -> str:
    env = f"DP {s.dp_number}" if s.site is None else "site"
    return f"{s.direction_deg:5.0f} deg {env}" + ("" if s.failed is None else f" ({s.failed} lost)")


def _outcome(r: CellResult) -> str:
    return f"{'kept' if r.kept else 'NOT kept'}, r_max {r.r_max_m:.3f} m, dpsi_max {r.dpsi_max_deg:.1f} deg"


def sweep(template: CellSpec, directions: list[float], dp_numbers: list[int] | None, failures: list[str | None],
          out: Path, executor: Executor, *, search: str = "bisect", first_guess: dict[float, int] | None = None,
          progress: Progress = print) -> list[SweepCase]:
    """Every failure case over ``directions`` (see the module doc); ``dp_numbers`` None with a site."""
    cache = CellCache(out)
    counter = [0]
    cases = []
    for failed in failures:
        cells: dict[float, dict[int | None, CellResult]] = {d: {} for d in directions}
        base = replace(template, failed=failed)
        if dp_numbers is None:  # Level 3-site: one cell per direction
            specs = [replace(base, direction_deg=d, dp_number=None) for d in directions]
            for s, r in _run(specs, cache, executor, progress, counter):
                cells[s.direction_deg][None] = r
        elif search == "grid":
            specs = [replace(base, direction_deg=d, dp_number=k) for d in directions for k in dp_numbers]
            for s, r in _run(specs, cache, executor, progress, counter):
                cells[s.direction_deg][s.dp_number] = r
        else:  # bisect every direction at once: one round of cells per step
            lo = {d: min(dp_numbers) - 1 for d in directions}   # highest known kept (or below the range)
            hi = {d: max(dp_numbers) + 1 for d in directions}   # lowest known not kept (or above)
            guess = first_guess or {}
            first = True
            while True:
                specs = []
                for d in directions:
                    if hi[d] - lo[d] <= 1:
                        continue
                    g = guess.get(d) if first else None
                    k = (lo[d] + hi[d]) // 2 if g is None else min(max(int(g), lo[d] + 1), hi[d] - 1)
                    specs.append(replace(base, direction_deg=d, dp_number=k))
                first = False
                if not specs:
                    break
                for s, r in _run(specs, cache, executor, progress, counter):
                    assert s.dp_number is not None
                    cells[s.direction_deg][s.dp_number] = r
                    if r.kept:
                        lo[s.direction_deg] = max(lo[s.direction_deg], s.dp_number)
                    else:
                        hi[s.direction_deg] = min(hi[s.direction_deg], s.dp_number)
        cases.append(SweepCase("intact" if failed is None else f"{failed} lost", failed, cells))
    return cases


def default_jobs() -> int:
    return max(1, os.cpu_count() or 1)
