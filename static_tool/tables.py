"""Reading the small CSV tables of Level 2 (coefficients, drift loads, thruster losses)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import InputError


def read_table(path: str, columns: tuple[str, ...]) -> NDArray[np.float64]:
    """Read a CSV (``;`` or ``,`` separated, one header line naming ``columns``) into an array.

    Raises
    ------
    InputError
        Naming the file, the line and column, and the bad value.
    """
    p = Path(path)
    try:
        # keep the file's own line numbers (1-based) for the error messages
        lines = [(i, ln.strip()) for i, ln in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if ln.strip()]
    except OSError as exc:
        raise InputError(path, "<file>", path, f"cannot read the file ({exc.strerror})") from exc
    if not lines:
        raise InputError(path, "<file>", "", "empty table")
    first = lines[0][1]
    sep = ";" if ";" in first else ","
    header = tuple(h.strip().lower() for h in first.split(sep))
    if header != columns:
        raise InputError(path, "header", first, f"expected columns {sep.join(columns)}")
    rows = []
    for i, line in lines[1:]:
        cells = [c.strip() for c in line.split(sep)]
        if len(cells) != len(columns):
            raise InputError(path, f"line {i}", line, f"expected {len(columns)} values")
        row = []
        for name, cell in zip(columns, cells):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(path, f"line {i}, column {name}", cell, "not a number") from None
            if not np.isfinite(v):
                raise InputError(path, f"line {i}, column {name}", cell, "must be finite")
            row.append(v)
        rows.append(row)
    if len(rows) < 2:
        raise InputError(path, "<rows>", len(rows), "need at least two rows")
    return np.array(rows)


def read_angle_table(path: str, columns: tuple[str, ...]) -> NDArray[np.float64]:
    """:func:`read_table` for tables whose first column is an angle in degrees, 0..360.

    The angles must rise strictly; a closing row at 360° that repeats 0° is dropped, since
    the tables are interpolated periodically.
    """
    data = read_table(path, columns)
    angle = data[:, 0]
    if np.any(np.diff(angle) <= 0) or angle[0] < 0 or angle[-1] > 360:
        raise InputError(path, f"column {columns[0]}", angle.tolist(), "angles must rise strictly within 0..360 deg")
    if angle[-1] - angle[0] >= 360.0:
        data = data[:-1]
    return data
