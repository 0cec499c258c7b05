"""The controller's reaction to a lost position (issue 14, fail-safe reactions; pure).

While motion-capture frames are usable the DP force passes through. When none has been usable
for more than ``position_timeout_s`` -- markers lost, QTM stalled, the link down -- the observer's
dead reckoning is no longer trusted to steer by: the force is *held* at its last DP value for
``hold_s`` (the vessel keeps what kept it, the PID does not wind up on a drifting estimate), then
*ramped* linearly to zero over ``ramp_s``, and stays zero until a usable frame comes; DP then
resumes from the PID state it had when the position was lost. Shorter losses (a few frames)
are bridged by the observer alone and change nothing here.

    k(τ_lost) = 1                              τ_lost ≤ hold_s
              = max(0, 1 − (τ_lost − hold_s)/ramp_s)  otherwise,   τ = k · τ_held

with τ_lost = time since the last usable frame − ``position_timeout_s`` [s]. Before the first
usable frame the run's first tick counts as the last one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
ALARM = "position lost"
#: Times are differences of tick stamps: 4.4 − 3.9 is 0.5000000000000004 in floats, and a loss of
#: exactly the timeout must not count as longer [s]
TIME_EPS_S = 1e-6


@dataclass(frozen=True)
class FailSafeParams:
    position_timeout_s: float = 0.5   # no usable frame for longer: the position is lost [s]
    hold_s: float = 1.0               # then the last force is held this long [s]
    ramp_s: float = 2.0               # then it ramps to zero over this [s]


@dataclass(frozen=True)
class FailSafeState:
    last_usable_s: float | None = None   # time of the last usable frame [s]
    last_tau: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the last DP force passed through [N, N, N·m]

    @staticmethod
    def initial() -> FailSafeState:
        return FailSafeState()


@dataclass(frozen=True)
class FailSafeOut:
    lost: bool            # the position is lost: DP does not steer (the PID is not stepped)
    scale: float          # k: the share of the held force applied [-]
    alarm: str | None     # for the DP status, while lost


def assess(state: FailSafeState, t_s: float, usable: bool, p: FailSafeParams) -> tuple[FailSafeOut, FailSafeState]:
    """Whether DP may steer at ``t_s`` and, if not, how much of the held force to apply."""
    if usable:
        return FailSafeOut(False, 1.0, None), FailSafeState(t_s, state.last_tau)
    if state.last_usable_s is None:  # no frame yet: the run's first tick counts as the last usable one
        state = FailSafeState(t_s, state.last_tau)
    assert state.last_usable_s is not None
    since = t_s - state.last_usable_s
    if since <= p.position_timeout_s + TIME_EPS_S:
        return FailSafeOut(False, 1.0, None), state
    lost_for = since - p.position_timeout_s
    scale = 1.0 if lost_for <= p.hold_s + TIME_EPS_S else max(0.0, 1.0 - (lost_for - p.hold_s) / p.ramp_s)
    phase = "holding the last force" if lost_for <= p.hold_s + TIME_EPS_S else (
        "thrust ramping to zero" if scale > 0.0 else "thrust zero")
    return FailSafeOut(True, scale, f"{ALARM}: no usable frame for {since:.1f} s, {phase}"), state


def passed(state: FailSafeState, tau: Array) -> FailSafeState:
    """Remember the DP force of a tick in which DP steered (the force to hold if the position goes)."""
    x, y, n = (float(v) for v in tau)
    return FailSafeState(state.last_usable_s, (x, y, n))


def held(state: FailSafeState, out: FailSafeOut) -> Array:
    """The force applied while the position is lost: k · τ_held."""
    return out.scale * np.array(state.last_tau)
