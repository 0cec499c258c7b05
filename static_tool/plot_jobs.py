"""The capability figures drawn on other cores: :class:`PlotJobs` starts a process when a command
starts, which imports matplotlib (half a second) while the parent sweeps and then forks the other
workers from itself, warm; when the result is there they draw the report and the three polars
between them.

Why processes: matplotlib draws in Python under one GIL; the report and each polar are separate
figures, so they split over cores without any shared state. Plain processes and pipes, not a
``multiprocessing.Pool``: a pool's handler threads would be in the parent when the sweep forks
its case workers (:func:`static_tool.sweep.capability`). The figures are those of
:func:`static_tool.plots.save_polars` and :func:`static_tool.plots.save_report`, one call each.
"""

from __future__ import annotations

import multiprocessing
import os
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


def _serve(conn: Connection) -> None:
    """Draw what the parent sends over ``conn`` until it sends None or goes."""
    try:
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


def _workers(conns: list[Connection], parents: list[Connection]) -> None:
    """The first plotting process: imports matplotlib (the import is the point: it overlaps the
    sweep, on one core, not on every core the sweep needs), then forks a warm worker for each
    further connection and serves the first itself. ``parents``: the parent's ends, which the fork
    copied; closed, so that a parent that dies, however it dies, ends every worker's ``recv``."""
    for end in parents:
        end.close()
    from . import plots  # noqa: F401

    forked = []
    for k, conn in enumerate(conns[1:], start=1):
        pid = os.fork()
        if pid == 0:
            code = 0
            try:
                for other in conns[:k] + conns[k + 1:]:
                    other.close()
                _serve(conn)
            except BaseException:
                code = 1
            finally:
                os._exit(code)
        forked.append(pid)
        conn.close()
    _serve(conns[0])
    for pid in forked:
        os.waitpid(pid, 0)


class PlotJobs:
    """Up to ``jobs`` plotting processes, started now (none for ``jobs`` ≤ 1 or without fork:
    then :meth:`draw_all` draws in this process)."""

    def __init__(self, jobs: int) -> None:
        self.conns: list[Connection] = []
        self.proc: Any = None
        if jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods():
            return
        ctx = multiprocessing.get_context("fork")
        pipes = [ctx.Pipe() for _ in range(min(jobs, len(FIGURES)))]
        self.proc = ctx.Process(target=_workers, args=([c for _, c in pipes], [p for p, _ in pipes]), daemon=True)
        self.proc.start()
        for parent, child in pipes:
            child.close()
            self.conns.append(parent)

    def draw_all(self, result: CapabilityResult, out_dir: Path) -> list[Path]:
        """Every figure of :data:`FIGURES` of ``result`` into ``out_dir``; the files in that order."""
        if not self.conns:
            return [p for figure in FIGURES for p in draw(result, out_dir, figure)]
        files: dict[str, list[Path]] = {}
        pending = list(DRAW_ORDER)
        busy: dict[int, str] = {}
        try:
            for k, conn in enumerate(self.conns):
                if pending:
                    busy[k] = pending.pop(0)
                    conn.send((result, out_dir, busy[k]))
            while busy:
                ready = wait([self.conns[k] for k in busy])
                for k in [k for k in busy if self.conns[k] in ready]:
                    figure = busy.pop(k)
                    status, value = self.conns[k].recv()
                    if status != "ok":
                        raise StaticToolError(f"drawing {figure} failed:\n{value}")
                    files[figure] = value
                    if pending:
                        busy[k] = pending.pop(0)
                        self.conns[k].send((result, out_dir, busy[k]))
        except EOFError:
            raise StaticToolError("a plotting process ended before its figure was drawn") from None
        finally:
            self.close()
        return [p for figure in FIGURES for p in files[figure]]

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(None)
            except OSError:
                pass
            conn.close()
        self.conns = []
        if self.proc is not None:
            self.proc.join(timeout=5)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
            self.proc = None
