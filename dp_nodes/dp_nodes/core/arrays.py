"""Read-only arrays for the cores' frozen parameter and state dataclasses."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def frozen(a: ArrayLike) -> Array:
    """A read-only float copy: parameter and state arrays are never changed in place."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out
