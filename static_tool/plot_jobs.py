"""The capability figures drawn on other cores while the sweep runs: :class:`PlotJobs` forks its
workers when a command starts, each imports matplotlib (half a second) while the parent sweeps,
and when the result is there they draw the report and the three polars between them.

Why processes: matplotlib draws in Python under one GIL; the report and each polar are separate
figures, so they split over cores without any shared state. Plain processes and pipes, not a
``multiprocessing.Pool``: a pool's handler threads would be in the parent when the sweep forks
its case workers (:func:`static_tool.sweep.capability`). The figures are those of
:func:`static_tool.plots.save_polars` and :func:`static_tool.plots.save_report`, one call each.
"""

from __future__ import annotations

import multiprocessing
import traceback
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from .errors import StaticToolError
from .sweep import CapabilityResult

#: The figures in the order they are listed.
FIGURES = ("capability_dp", "capability_wind", "power", "report")
#: ... and drawn: the report first, it is the longest.
DRAW_ORDER = ("report", "capability_dp", "capability_wind", "power")


def draw(result: CapabilityResult, out_dir: Path, figure: str) -> list[Path]:
    """Draw one of :data:`FIGURES` into ``out_dir``; the files written."""
    from . import plots  # matplotlib only when plotting

    if figure == "report":
        return [plots.save_report(result, out_dir / "report.pdf")]
    return plots.save_polars(result, out_dir, only=(figure,))


def _worker(conn: Connection) -> None:
    try:
        from . import plots  # noqa: F401  (the import is the point: it overlaps the sweep)

        while True:
            job = conn.recv()
            if job is None:
                return
            result, out_dir, figure = job
            try:
                conn.send(("ok", draw(result, out_dir, figure)))
            except Exception:  # the parent raises it, with the worker's traceback
                conn.send(("error", traceback.format_exc()))
    except (EOFError, KeyboardInterrupt):
        return
    finally:
        conn.close()


class PlotJobs:
    """Up to ``jobs`` plotting processes forked now (none for ``jobs`` ≤ 1 or without fork: then
    :meth:`draw_all` draws in this process)."""

    def __init__(self, jobs: int) -> None:
        self.workers: list[tuple[Any, Connection]] = []
        if jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods():
            return
        ctx = multiprocessing.get_context("fork")
        for _ in range(min(jobs, len(FIGURES))):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child,), daemon=True)
            proc.start()
            child.close()
            self.workers.append((proc, parent))

    def draw_all(self, result: CapabilityResult, out_dir: Path) -> list[Path]:
        """Every figure of :data:`FIGURES` of ``result`` into ``out_dir``; the files in that order."""
        if not self.workers:
            return [p for figure in FIGURES for p in draw(result, out_dir, figure)]
        files: dict[str, list[Path]] = {}
        pending = list(DRAW_ORDER)
        busy: dict[int, str] = {}
        try:
            for k, (_, conn) in enumerate(self.workers):
                if pending:
                    busy[k] = pending.pop(0)
                    conn.send((result, out_dir, busy[k]))
            while busy:
                ready = wait([self.workers[k][1] for k in busy])
                for k in [k for k in busy if self.workers[k][1] in ready]:
                    figure = busy.pop(k)
                    status, value = self.workers[k][1].recv()
                    if status != "ok":
                        raise StaticToolError(f"drawing {figure} failed:\n{value}")
                    files[figure] = value
                    if pending:
                        busy[k] = pending.pop(0)
                        self.workers[k][1].send((result, out_dir, busy[k]))
        except EOFError:
            raise StaticToolError("a plotting process ended before its figure was drawn") from None
        finally:
            self.close()
        return [p for figure in FIGURES for p in files[figure]]

    def close(self) -> None:
        for proc, conn in self.workers:
            try:
                conn.send(None)
            except OSError:
                pass
            conn.close()
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join()
        self.workers = []
