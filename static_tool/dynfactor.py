"""The dynamic-factor database (dissertation §1.1 and §8: f_dyn = T_dyn / T_stat, Eqs. 1.1 and 8.8),
and the correction of a static prognosis with it (F_dyn = f_dyn · F_stat, Eq. 1.2).

One SQLite file (stdlib ``sqlite3``), one table ``dynamic_factor``: a row per Level 3 run (or stand
experiment) compared with its static result. Each row holds the vessel's particulars (name, scale,
Lpp, B, T at the vessel file's scale), the condition (a label with the environment: wind, Hs, Tp,
current at the vessel's scale), the environment direction relative to the bow [deg, 0–360, from,
clockwise as the static tool's directions], the DP number (None for a site condition), the method
(``pid``, ``mpc``, ``experiment``), T_stat and T_dyn [N], f_dyn, whether the position was kept, and a
run reference. Refused with one line naming the field and the value:

- a non-finite or out-of-range number, an unknown method;
- f_dyn that is not T_dyn / T_stat (relative 1e-6) when both are given;
- a vessel name already in the file with other particulars;
- a row whose key (vessel, condition, direction, DP number, method, run) is there already.

Writers take the file's write lock for the whole batch (``BEGIN IMMEDIATE``, WAL journal, a busy
timeout), so two sweeps writing at once both land every row; a batch is all or nothing.

:func:`correct` applies the file's f_dyn to a static capability: per direction it interpolates f_dyn
over the direction (periodic, linear between the nearest rows either side) at the DP number the
static tool finds (linear between DP numbers; the nearest outside their range), re-runs the static
sweep with that factor on the loads and repeats while the DP number moves (at most 3 times). It
says which rows it used for each direction.
"""

from __future__ import annotations

import math
import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields, replace
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .errors import InputError
from .sweep import CapabilityOptions, CapabilityResult, CaseResult, capability, notation_of
from .vessel import Vessel

METHODS = ("pid", "mpc", "experiment")
F_DYN_TOL = 1e-6
BUSY_TIMEOUT_S = 60.0

SCHEMA = """
CREATE TABLE IF NOT EXISTS dynamic_factor (
    id INTEGER PRIMARY KEY,
    vessel TEXT NOT NULL, scale REAL NOT NULL, lpp_m REAL NOT NULL, breadth_m REAL NOT NULL, draft_m REAL NOT NULL,
    condition TEXT NOT NULL, wind_m_s REAL, hs_m REAL, tp_s REAL, current_m_s REAL,
    heading_deg REAL NOT NULL, dp_number INTEGER, method TEXT NOT NULL,
    t_stat_n REAL NOT NULL, t_dyn_n REAL NOT NULL, f_dyn REAL NOT NULL, kept INTEGER NOT NULL,
    run_ref TEXT NOT NULL, added_utc TEXT NOT NULL
);
CREATE UNIQUE INDEX IF NOT EXISTS dynamic_factor_key ON dynamic_factor
    (vessel, condition, heading_deg, IFNULL(dp_number, -1), method, run_ref);
"""


@dataclass(frozen=True)
class FactorRow:
    """One dynamic factor (see the module doc for units and conventions)."""

    vessel: str
    scale: float
    lpp_m: float
    breadth_m: float
    draft_m: float
    condition: str
    heading_deg: float
    dp_number: int | None
    method: str
    t_stat_n: float
    t_dyn_n: float
    f_dyn: float
    kept: bool
    run_ref: str
    wind_m_s: float | None = None
    hs_m: float | None = None
    tp_s: float | None = None
    current_m_s: float | None = None
    id: int | None = None

    @classmethod
    def of(cls, vessel: Vessel, *, condition: str, heading_deg: float, dp_number: int | None, method: str,
           t_stat_n: float, t_dyn_n: float, kept: bool, run_ref: str, wind_m_s: float | None = None,
           hs_m: float | None = None, tp_s: float | None = None, current_m_s: float | None = None) -> FactorRow:
        """A row for ``vessel`` with f_dyn = T_dyn / T_stat."""
        h = vessel.hull
        return cls(vessel.name, vessel.scale, h.lpp_m, h.breadth_m, h.draft_m, condition, heading_deg, dp_number,
                   method, t_stat_n, t_dyn_n, t_dyn_n / t_stat_n if t_stat_n > 0 else math.nan, kept, run_ref,
                   wind_m_s, hs_m, tp_s, current_m_s)


def check_row(row: FactorRow, source: str) -> FactorRow:
    """``row`` if it is consistent, else :class:`InputError` naming ``source``, the field and value."""
    def fail(name: str, value: object, why: str) -> InputError:
        return InputError(source, name, value, why)

    def number(v: object) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    for name in ("scale", "lpp_m", "breadth_m", "draft_m", "t_stat_n", "t_dyn_n", "f_dyn", "heading_deg"):
        if not number(getattr(row, name)):
            raise fail(name, getattr(row, name), "must be a number")
    if not isinstance(row.kept, bool):
        raise fail("kept", row.kept, "must be true or false")
    for name in ("scale", "lpp_m", "breadth_m", "draft_m", "t_stat_n"):
        v = getattr(row, name)
        if not (math.isfinite(v) and v > 0):  # a number: checked above
            raise fail(name, v, "must be a finite number > 0")
    for name in ("t_dyn_n", "f_dyn"):
        v = getattr(row, name)
        if not (math.isfinite(v) and v >= 0):
            raise fail(name, v, "must be a finite number >= 0")
    for name in ("wind_m_s", "hs_m", "tp_s", "current_m_s"):
        v = getattr(row, name)
        if v is not None and not (number(v) and math.isfinite(v) and v >= 0):
            raise fail(name, v, "must be a finite number >= 0 (or absent)")
    if not (math.isfinite(row.heading_deg) and 0.0 <= row.heading_deg < 360.0):
        raise fail("heading_deg", row.heading_deg, "must be in [0, 360)")
    if row.dp_number is not None and (isinstance(row.dp_number, bool) or not isinstance(row.dp_number, int)
                                      or not 0 <= row.dp_number <= 11):
        raise fail("dp_number", row.dp_number, "must be a whole DP number 0..11 (or absent for a site)")
    if row.method not in METHODS:
        raise fail("method", row.method, f"must be one of {', '.join(METHODS)}")
    for name in ("vessel", "condition", "run_ref"):
        if not isinstance(getattr(row, name), str) or not getattr(row, name).strip():
            raise fail(name, getattr(row, name), "must be a non-empty text")
    expected = row.t_dyn_n / row.t_stat_n
    if abs(row.f_dyn - expected) > F_DYN_TOL * max(1.0, expected):
        raise fail("f_dyn", row.f_dyn, f"is not T_dyn / T_stat = {row.t_dyn_n:g} / {row.t_stat_n:g} = {expected:.6g}")
    return row


_COLUMNS = [f.name for f in fields(FactorRow) if f.name != "id"]


class FactorDb:
    """The database file ``path`` (created with its table on first use)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._connect() as con:
            con.executescript(SCHEMA)

    def _connect(self) -> sqlite3.Connection:
        con = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        con.execute("PRAGMA journal_mode=WAL")
        con.execute(f"PRAGMA busy_timeout={int(BUSY_TIMEOUT_S * 1000)}")
        return con

    def add(self, rows: Iterable[FactorRow], source: str = "row") -> list[int]:
        """Add ``rows`` in one transaction (all or none); returns their ids."""
        batch = [check_row(r, f"{source} {k}") for k, r in enumerate(rows)]
        con = self._connect()
        try:
            con.execute("BEGIN IMMEDIATE")
            ids = []
            for k, r in enumerate(batch):
                known = con.execute("SELECT scale, lpp_m, breadth_m, draft_m FROM dynamic_factor WHERE vessel = ? "
                                    "LIMIT 1", (r.vessel,)).fetchone()
                mine = (r.scale, r.lpp_m, r.breadth_m, r.draft_m)
                if known is not None and any(abs(a - b) > 1e-9 * max(1.0, abs(a)) for a, b in zip(known, mine)):
                    raise InputError(f"{source} {k}", "vessel", r.vessel,
                                     f"is in {self.path.name} with scale, Lpp, B, T {list(known)}, this row says "
                                     f"{list(mine)}")
                values = [getattr(r, c) for c in _COLUMNS]
                values[_COLUMNS.index("kept")] = int(r.kept)
                try:
                    cur = con.execute(f"INSERT INTO dynamic_factor ({', '.join(_COLUMNS)}, added_utc) VALUES "
                                      f"({', '.join('?' * (len(_COLUMNS) + 1))})",
                                      (*values, datetime.now(timezone.utc).isoformat(timespec="seconds")))
                except sqlite3.IntegrityError:
                    raise InputError(f"{source} {k}", "key", f"{r.vessel}/{r.condition}/{r.heading_deg:g}/"
                                     f"{r.dp_number}/{r.method}/{r.run_ref}", f"already in {self.path.name}") from None
                ids.append(int(cur.lastrowid or 0))
            con.execute("COMMIT")
            return ids
        except BaseException:
            if con.in_transaction:
                con.execute("ROLLBACK")
            raise
        finally:
            con.close()

    def query(self, *, vessel: str | None = None, condition: str | None = None, method: str | None = None,
              dp_number: int | None = None, kept: bool | None = None) -> list[FactorRow]:
        """Rows matching every filter given, by id."""
        where, args = [], []
        for col, val in (("vessel", vessel), ("condition", condition), ("method", method), ("dp_number", dp_number)):
            if val is not None:
                where.append(f"{col} = ?")
                args.append(val)
        if kept is not None:
            where.append("kept = ?")
            args.append(int(kept))
        sql = f"SELECT id, {', '.join(_COLUMNS)} FROM dynamic_factor" + (f" WHERE {' AND '.join(where)}" if where else "")
        con = self._connect()
        try:
            out = []
            for rec in con.execute(sql + " ORDER BY id", args):
                d = dict(zip(["id", *_COLUMNS], rec))
                d["kept"] = bool(d["kept"])
                out.append(FactorRow(**d))
            return out
        finally:
            con.close()


# --------------------------------------------------------------------------------------------
# Correction of a static prognosis


@dataclass(frozen=True)
class Interpolated:
    """f_dyn at one direction and DP number, and the ids of the rows it came from."""

    f_dyn: float
    rows: tuple[int, ...]
    how: str


def interpolate(rows: Sequence[FactorRow], heading_deg: float, dp_number: int | None) -> Interpolated:
    """f_dyn at ``heading_deg`` [deg] and ``dp_number``: linear in the DP number between the nearest
    numbers the rows have (the nearest one outside), then periodic-linear in the direction between
    the nearest rows either side (the one row there is, if only one)."""
    if not rows:
        raise InputError("database", "rows", 0, "no dynamic factor matches (vessel, method, condition)")
    numbers = sorted({r.dp_number for r in rows if r.dp_number is not None})
    if dp_number is None or not numbers:
        groups = [(1.0, [r for r in rows if (r.dp_number is None) == (dp_number is None)] or list(rows))]
    else:
        lo = max([n for n in numbers if n <= dp_number], default=numbers[0])
        hi = min([n for n in numbers if n >= dp_number], default=numbers[-1])
        w = 0.0 if hi == lo else (dp_number - lo) / (hi - lo)
        groups = [(1.0 - w, [r for r in rows if r.dp_number == lo]), (w, [r for r in rows if r.dp_number == hi])]
    f, used, how = 0.0, [], []
    for weight, group in groups:
        if weight == 0.0:
            continue
        v, ids, h = _periodic(group, heading_deg)
        f += weight * v
        used += ids
        how.append(h)
    return Interpolated(f, tuple(sorted(set(used))), "; ".join(how))


def _periodic(rows: Sequence[FactorRow], heading_deg: float) -> tuple[float, list[int], str]:
    by_dir: dict[float, list[FactorRow]] = {}
    for r in rows:
        by_dir.setdefault(r.heading_deg % 360.0, []).append(r)
    dirs = sorted(by_dir)
    mean = {d: float(np.mean([r.f_dyn for r in by_dir[d]])) for d in dirs}
    ids = {d: [int(r.id or 0) for r in by_dir[d]] for d in dirs}
    h = heading_deg % 360.0
    if len(dirs) == 1:
        return mean[dirs[0]], ids[dirs[0]], f"only {dirs[0]:g} deg"
    below = max([d for d in dirs if d <= h], default=dirs[-1])
    above = min([d for d in dirs if d >= h], default=dirs[0])
    if below == above:
        return mean[below], ids[below], f"at {below:g} deg"
    span = (above - below) % 360.0
    w = ((h - below) % 360.0) / span
    return (1.0 - w) * mean[below] + w * mean[above], ids[below] + ids[above], f"{below:g}-{above:g} deg"


@dataclass(frozen=True)
class Correction:
    """The corrected capability, and per direction the f_dyn applied and its rows."""

    static: CapabilityResult
    corrected: CapabilityResult
    factors: tuple[Interpolated, ...]


def correct(vessel: Vessel, options: CapabilityOptions, rows: Sequence[FactorRow]) -> Correction:
    """The static capability of ``vessel`` with ``options``, and the same with f_dyn from ``rows``
    applied on the loads direction by direction (see the module doc). Intact case only."""
    opts = replace(options, failure="intact")
    static = capability(vessel, opts)
    directions, factors = [], []
    for d in static.cases["intact"].directions:
        dp = d.dp_number
        for _ in range(3):
            f = interpolate(rows, d.direction_deg, dp)
            one = capability(vessel, replace(opts, directions_deg=(d.direction_deg,), f_dyn=max(f.f_dyn, 1e-6),
                                             notation=False))
            new = one.cases["intact"].directions[0]
            if new.dp_number == dp:
                break
            dp = new.dp_number
        directions.append((new, one.cases["intact"]))
        factors.append(f)
    base = static.cases["intact"]
    case = CaseResult(base.name, base.dead, tuple(n for n, _ in directions),
                      np.concatenate([c.power_utilisation for _, c in directions]),
                      tuple(a for _, c in directions for a in c.power_allocations),
                      max(c.approximation_error for _, c in directions),
                      sum(c.subproblems for _, c in directions))
    corrected = replace(static, cases={"intact": case}, notation=notation_of(case) if opts.level == "1" else None,
                        notes=(*static.notes, "f_dyn per direction from the database"))
    return Correction(static, corrected, tuple(factors))


def row_dict(row: FactorRow) -> dict[str, object]:
    return asdict(row)
