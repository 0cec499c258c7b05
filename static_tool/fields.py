"""Field-by-field reading of the project's YAML files with errors that name file, field and value.

Every YAML the project reads (vessel, scenario, site and graph files, ``--set`` values) is parsed
by :class:`Loader` (:func:`read_yaml`, :func:`parse_yaml`), and what it writes to be read again
by :class:`Dumper` (:func:`dump_yaml`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError

_FLOAT_TAG = "tag:yaml.org,2002:float"
#: PyYAML's YAML 1.1 float pattern, but with the exponent's sign optional and the fraction too
#: when there is an exponent (YAML 1.2's ``1e6``, ``1.0e6``, ``1e+6``); underscores, sexagesimal
#: numbers, ``.inf`` and ``.nan`` as before. Ints, bools and strings resolve as PyYAML does.
_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
                    |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X)


def _yaml12_floats(resolvers: dict[Any, list[tuple[str, Any]]]) -> dict[Any, list[tuple[str, Any]]]:
    """``resolvers`` (PyYAML's implicit resolvers by first character) with the float pattern
    replaced in place, so that the order of the checks (float before int) stays PyYAML's."""
    return {first: [(tag, _FLOAT if tag == _FLOAT_TAG else rx) for tag, rx in lst] for first, lst in resolvers.items()}


class Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading scientific notation without a sign in the exponent
    (``1.0e6``, ``1e6``) as a float, as YAML 1.2 does (YAML 1.1 made it a string)."""

    yaml_implicit_resolvers = _yaml12_floats(yaml.SafeLoader.yaml_implicit_resolvers)


class Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper with :class:`Loader`'s floats: a string that Loader would read as a
    number (``"1e6"``) is quoted."""

    yaml_implicit_resolvers = _yaml12_floats(yaml.SafeDumper.yaml_implicit_resolvers)


def parse_yaml(text: str) -> Any:
    """``text`` parsed by :class:`Loader` (raises :class:`yaml.YAMLError` when malformed)."""
    return yaml.load(text, Loader=Loader)  # a SafeLoader: no arbitrary objects


def dump_yaml(data: object, *, sort_keys: bool = False) -> str:
    """``data`` as YAML that :func:`parse_yaml` reads back to the same values."""
    return yaml.dump(data, Dumper=Dumper, sort_keys=sort_keys)


class FieldReader:
    """Reads fields of a parsed YAML mapping; every error names the file, the field and the value."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, value: object, reason: str) -> InputError:
        return InputError(self.source, path, value, reason)

    def mapping(self, obj: object, path: str) -> dict[str, Any]:
        if not isinstance(obj, dict):
            raise self.fail(path, obj, "expected a mapping")
        return obj

    def section(self, raw: object, path: str, allowed: set[str]) -> dict[str, Any]:
        """An optional section: a mapping (absent or null: empty) with only ``allowed`` keys."""
        obj = self.mapping({} if raw is None else raw, path)
        self.check_keys(obj, path, allowed)
        return obj

    def check_keys(self, obj: dict[str, Any], path: str, allowed: set[str]) -> None:
        for key in obj:
            if key not in allowed:
                where = f"{path}.{key}" if path else str(key)
                raise self.fail(where, obj[key], f"unknown field (allowed: {', '.join(sorted(allowed))})")

    def _get(self, obj: dict[str, Any], key: str, path: str, default: Any) -> tuple[str, Any, bool]:
        """(dotted name, value, present?); a missing field without default is an error."""
        where = f"{path}.{key}" if path else key
        if key in obj:
            return where, obj[key], True
        if default is None:
            raise self.fail(where, "<missing>", "required field is missing")
        return where, default, False

    def number(self, obj: dict[str, Any], key: str, path: str, *, default: float | None = None,
               minimum: float | None = None, positive: bool = False) -> float:
        where, value, present = self._get(obj, key, path, default)
        if not present:
            return float(value)
        return self.check_number(value, where, positive=positive, minimum=minimum)

    def check_number(self, value: object, where: str, *, positive: bool = False, minimum: float | None = None,
                     allow_inf: bool = False) -> float:
        """``value`` as a float, or an error naming ``where``; ``allow_inf`` admits +inf ("no limit")."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, value, "expected a number")
        x = float(value)
        shown = value if allow_inf else x  # as the two readers this replaced reported it
        if allow_inf:
            if math.isnan(x) or x == -math.inf:
                raise self.fail(where, value, "must be a number (use .inf for 'no limit')")
        elif not math.isfinite(x):
            raise self.fail(where, x, "must be finite")
        if positive and x <= 0.0:
            raise self.fail(where, shown, "must be > 0")
        if minimum is not None and x < minimum:
            raise self.fail(where, shown, f"must be >= {minimum}")
        return x

    def choice(self, obj: dict[str, Any], key: str, path: str, options: tuple[str, ...],
               default: str | None = None) -> str:
        where, value, _ = self._get(obj, key, path, default)
        if value not in options:
            raise self.fail(where, value, f"must be one of {', '.join(options)}")
        return str(value)

    def text(self, obj: dict[str, Any], key: str, path: str, default: str | None = None) -> str:
        where, value, _ = self._get(obj, key, path, default)
        if not isinstance(value, str) or not value.strip():
            raise self.fail(where, value, "expected a non-empty string")
        return value

    def flag(self, obj: dict[str, Any], key: str, path: str, default: bool) -> bool:
        where, value, _ = self._get(obj, key, path, default)
        if not isinstance(value, bool):
            raise self.fail(where, value, "expected true or false")
        return value

    def items(self, obj: dict[str, Any], key: str, path: str, *, required: bool) -> list[Any]:
        where, value, _ = self._get(obj, key, path, None if required else [])
        if not isinstance(value, list):
            raise self.fail(where, value, "expected a list")
        return value


def read_yaml(path: str | Path) -> tuple[object, str]:
    """Parse a YAML file: (content, source name). Unreadable or malformed files raise
    :class:`InputError` with the file and, for YAML errors, the line and column."""
    p = Path(path)
    source = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(source, "<file>", str(p), f"cannot read the file ({exc.strerror})") from exc
    try:
        return parse_yaml(text), source
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "<yaml>"
        raise InputError(source, where, getattr(exc, "problem", str(exc)), "malformed YAML") from exc
