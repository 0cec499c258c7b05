"""Vector and matrix fields of the scenario's YAML sections, on top of :class:`static_tool.fields.FieldReader`.

Every error names the file, the dotted field (with the element index) and the value, like the vessel
file's reader does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from static_tool.fields import FieldReader

Array = NDArray[np.float64]


def _where(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _element(r: FieldReader, value: object, where: str, *, positive: bool, minimum: float | None) -> float:
    return r.check_number(value, where, positive=positive, minimum=minimum, allow_inf=True)


def vector(r: FieldReader, obj: dict[str, Any], key: str, path: str, n: int, *,
           default: float | Sequence[float] | Array | None = None, positive: bool = False, minimum: float | None = None,
           allow_inf: bool = False) -> Array:
    """A field given as one number (the same for all ``n`` elements) or a list of ``n`` numbers.

    ``allow_inf`` admits ``.inf`` (YAML) for "no limit"; otherwise every element must be finite.
    A missing field returns ``default`` (broadcast); without a default it is an error.
    """
    where = _where(path, key)
    if key not in obj:
        if default is None:
            raise r.fail(where, "<missing>", "required field is missing")
        return np.broadcast_to(np.asarray(default, dtype=float), (n,)).copy()
    raw = obj[key]
    items = raw if isinstance(raw, list) else [raw] * n
    if isinstance(raw, list) and len(raw) != n:
        raise r.fail(where, raw, f"expected one number or a list of {n}")
    out = np.empty(n)
    for i, v in enumerate(items):
        at = f"{where}[{i}]" if isinstance(raw, list) else where
        out[i] = _element(r, v, at, positive=positive, minimum=minimum)
        if not allow_inf and not math.isfinite(out[i]):
            raise r.fail(at, v, "must be finite")
    return out


def scalar(r: FieldReader, obj: dict[str, Any], key: str, path: str, *, default: float | None = None,
           positive: bool = False, minimum: float | None = None, allow_inf: bool = False) -> float:
    """One number; like :meth:`FieldReader.number` but ``allow_inf`` admits ``.inf`` for "no limit"."""
    return float(vector(r, obj, key, path, 1, default=default, positive=positive, minimum=minimum,
                        allow_inf=allow_inf)[0])


def matrix3(r: FieldReader, obj: dict[str, Any], key: str, path: str, *, default: Array | None = None) -> Array:
    """A 3×3 matrix given as three rows of three numbers, or as its diagonal (a list of three)."""
    where = _where(path, key)
    if key not in obj:
        if default is None:
            raise r.fail(where, "<missing>", "required field is missing")
        return np.array(default, dtype=float)
    raw = obj[key]
    if isinstance(raw, list) and len(raw) == 3 and not any(isinstance(v, list) for v in raw):
        return np.diag(vector(r, obj, key, path, 3))
    if not (isinstance(raw, list) and len(raw) == 3 and all(isinstance(row, list) and len(row) == 3 for row in raw)):
        raise r.fail(where, raw, "expected a 3x3 matrix (three rows of three numbers) or its diagonal")
    out = np.empty((3, 3))
    for i, row in enumerate(raw):
        for j, v in enumerate(row):
            out[i, j] = _element(r, v, f"{where}[{i}][{j}]", positive=False, minimum=None)
            if not math.isfinite(out[i, j]):
                raise r.fail(f"{where}[{i}][{j}]", v, "must be finite")
    return out


def per_thruster(r: FieldReader, obj: dict[str, Any], key: str, path: str, names: Sequence[str], *,
                 default: float | None = None, positive: bool = False, minimum: float | None = None,
                 allow_inf: bool = False) -> Array:
    """A field given as one number for every thruster, or as a mapping ``{thruster name: number}``.

    In the mapping form thrusters that are not named take ``default`` (an error without one).
    """
    where = _where(path, key)
    if key not in obj or not isinstance(obj[key], dict):
        return vector(r, obj, key, path, len(names), default=default, positive=positive, minimum=minimum,
                      allow_inf=allow_inf)
    raw = obj[key]
    for name in raw:
        if name not in names:
            raise r.fail(f"{where}.{name}", raw[name], f"no thruster of that name (have: {', '.join(names)})")
    out = np.empty(len(names))
    for i, name in enumerate(names):
        if name not in raw:
            if default is None:
                raise r.fail(f"{where}.{name}", "<missing>", "required for every thruster")
            out[i] = default
            continue
        out[i] = _element(r, raw[name], f"{where}.{name}", positive=positive, minimum=minimum)
        if not allow_inf and not math.isfinite(out[i]):
            raise r.fail(f"{where}.{name}", raw[name], "must be finite")
    return out
