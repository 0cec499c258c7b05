"""Exceptions of static_tool.

Every error about user input names the file, the field and the offending value, so that a
ship designer can fix the input without reading code.
"""

from __future__ import annotations


class StaticToolError(Exception):
    """Base class of every error static_tool raises on purpose."""


class InputError(StaticToolError, ValueError):
    """Bad user input: a vessel file, a site file, a coefficient table or a CLI argument.

    Parameters
    ----------
    source
        File path (or "argument") the value came from.
    field
        Dotted path of the field inside the source, e.g. ``thrusters[2].diameter_m``.
    value
        The offending value (``<missing>`` when absent).
    reason
        What is wrong with it.
    """

    def __init__(self, source: str, field: str, value: object, reason: str) -> None:
        self.source = source
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{source}: {field} = {value!r}: {reason}")


class AllocationError(StaticToolError):
    """The allocation problem itself is malformed (not: the demand is infeasible)."""
