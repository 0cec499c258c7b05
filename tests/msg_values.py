"""Test helpers for the dp_msgs types: distinct non-default values for every field, and exact,
field-by-field comparison (used by the CDR round trip and the recorder round trip)."""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np


def msg_class(type_name: str, kind: str = "msg") -> Any:
    pkg, _, name = type_name.rpartition("/")
    return getattr(importlib.import_module(f"{pkg or 'dp_msgs'}.{kind}"), name)


class Filler:
    """Distinct, non-default, exactly representable values for every field type used in dp_msgs."""

    def __init__(self) -> None:
        self.k = 0

    def value(self, idl: str) -> Any:
        self.k += 1
        k = self.k
        if idl.startswith("sequence<"):
            return [self.value(idl[len("sequence<"):-1]) for _ in range(2)]
        if idl.endswith("]"):
            base, _, n = idl[:-1].partition("[")
            return np.array([self.value(base) for _ in range(int(n))], dtype=float) if base == "double" else \
                [self.value(base) for _ in range(int(n))]
        scalars = {
            "double": (-1) ** k * (k + 1 / 3),   # not a short binary fraction; sign alternates
            "boolean": True,
            "uint8": 200 + k % 56,
            "int32": -(2**31) + k,
            "uint32": 2**32 - k,
            "uint64": 2**64 - k,                # high bit set: no signed/unsigned mix-up
            "string": f"thr{k}-Ωß",             # non-ASCII: UTF-8 must survive
        }
        if idl in scalars:
            return scalars[idl]
        return self.message(msg_class(idl))

    def message(self, cls: Any) -> Any:
        msg = cls()
        for name, idl in cls.get_fields_and_field_types().items():
            setattr(msg, name, self.value(idl))
        return msg


def assert_same(a: Any, b: Any, where: str) -> None:
    """Exact, field-by-field equality (floats bit-for-bit, arrays with their dtype)."""
    if hasattr(a, "get_fields_and_field_types"):
        assert type(a) is type(b), where
        for name in a.get_fields_and_field_types():
            assert_same(getattr(a, name), getattr(b, name), f"{where}.{name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b), where
        assert a.tobytes() == b.tobytes(), where
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} != {b!r}"
        if isinstance(a, float):
            assert math.copysign(1.0, a) == math.copysign(1.0, b), where


def differs_from_default(value: Any, default: Any) -> bool:
    if hasattr(value, "get_fields_and_field_types"):
        return all(differs_from_default(getattr(value, n), getattr(default, n)) for n in value.get_fields_and_field_types())
    if isinstance(value, np.ndarray):
        return bool(np.all(value != default))
    return bool(value != default)
