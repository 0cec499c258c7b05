"""Fixed-step integrators, apart from the models (python-control style ``f(t, x, u, params) -> ẋ``).

The state is a tuple of floats (the simulator's 6 hull states): plain float arithmetic is the
fastest way to advance a handful of states in Python; ``u`` is held over the step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

P = TypeVar("P")
State = tuple[float, ...]
Derivative = Callable[[float, Sequence[float], Any, Any], State]


def rk4_step(f: Derivative, t: float, x: Sequence[float], u: Any, params: Any, dt: float,
             k1: Sequence[float] | None = None) -> State:
    """One step of the classical fourth-order Runge–Kutta method.

    Parameters
    ----------
    f
        ẋ = f(t, x, u, params).
    t, x
        Time [s] and state at the start of the step.
    u, params
        Input (held over the step) and parameters, passed through to ``f``.
    dt
        Step [s].
    k1
        f(t, x, u, params) if the caller has it already (first same as last: the derivative at
        the end of a step is the next step's first stage when ``u`` does not change).
    """
    if k1 is None:
        k1 = f(t, x, u, params)
    h2 = 0.5 * dt
    k2 = f(t + h2, [a + h2 * b for a, b in zip(x, k1)], u, params)
    k3 = f(t + h2, [a + h2 * b for a, b in zip(x, k2)], u, params)
    k4 = f(t + dt, [a + dt * b for a, b in zip(x, k3)], u, params)
    h6 = dt / 6.0
    return tuple([a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)])
