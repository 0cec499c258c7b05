"""A run's excitation schedule: what a stand operator does to a DP run to make it reveal the model
(issue 13 item 5; model_validation_design.md §3.1: station keeping barely excites the hull).

Four kinds, all on the run's clock (sim time in the simulator, run time on the stand), every one
repeatable by hand on the stand:

- **reference steps**: at ``t_s`` the DP reference becomes a new pose (tank frame, x, y [m], ψ [rad]);
- **reference PRBS**: a pseudo-random binary sequence of ±amplitude about the reference per DOF,
  one bit every ``bit_s`` between ``start_s`` and ``end_s`` (seeded: the same run every time), given
  as the reference steps it makes;
- **an azimuth schedule** (the fixed-angle allocation, Eqs. 7.1–7.3): from ``t_s`` on the
  rotating units hold other fixed angles — a sweep over the pairs a naval architect wants;
- **manual thrust**: from ``t_s`` for ``duration_s`` DP is off and each thruster gives a set thrust
  [N] in a set direction (azimuths; a tunnel's thrust is signed along its axis) — open-loop
  steps the controller does not smooth away.

Pure Python (no rclpy): the controller and allocator runners look it up each tick; the node graph
and the in-process loop therefore run the same schedule to the bit. A step at ``t_s`` applies from
the first control tick at or after it (within :data:`TICK_TOLERANCE_S`).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: A tick at t applies a step at t_s when t ≥ t_s − this (ticks are k·0.1 s in floating point) [s]
TICK_TOLERANCE_S = 1e-6


@dataclass(frozen=True)
class ReferenceStep:
    t_s: float
    eta: tuple[float, float, float]  # x [m], y [m], ψ [rad], tank frame


@dataclass(frozen=True)
class AngleStep:
    t_s: float
    angles_rad: tuple[float, ...]  # per rotating thruster, vessel order: thrust direction, body frame, CCW from +x


@dataclass(frozen=True)
class ManualSegment:
    t_s: float
    end_s: float
    thrust_n: tuple[float, ...]     # per thruster, vessel order (signed along the axis for a fixed unit)
    azimuth_rad: tuple[float, ...]  # per thruster: the thrust direction (a fixed unit's own axis)

    def vectors(self) -> tuple[Array, Array]:
        """(tx, ty) [N], body frame: the thrust vectors the bridge turns into rpm and angle."""
        t, a = np.asarray(self.thrust_n, dtype=float), np.asarray(self.azimuth_rad, dtype=float)
        return t * np.cos(a), t * np.sin(a)


@dataclass(frozen=True)
class Excitation:
    """The schedule, each kind sorted by time (manual segments do not overlap)."""

    reference_steps: tuple[ReferenceStep, ...] = ()
    angle_steps: tuple[AngleStep, ...] = ()
    manual: tuple[ManualSegment, ...] = ()
    _reference_times: tuple[float, ...] = field(init=False, repr=False, compare=False)  # for the lookups at every tick
    _angle_times: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_reference_times", tuple(s.t_s for s in self.reference_steps))
        object.__setattr__(self, "_angle_times", tuple(s.t_s for s in self.angle_steps))

    @property
    def empty(self) -> bool:
        return not (self.reference_steps or self.angle_steps or self.manual)

    def reference_index(self, t_s: float) -> int:
        """The index of the reference step in force at ``t_s`` (−1: none yet, the scenario's reference)."""
        return bisect.bisect_right(self._reference_times, t_s + TICK_TOLERANCE_S) - 1

    def angle_index(self, t_s: float) -> int:
        """The index of the angle step in force at ``t_s`` (−1: the allocation section's angles)."""
        return bisect.bisect_right(self._angle_times, t_s + TICK_TOLERANCE_S) - 1

    def manual_at(self, t_s: float) -> ManualSegment | None:
        """The manual segment ``t_s`` falls in ([t_s, end_s) on the tick grid), or None: DP."""
        for m in self.manual:
            if m.t_s - TICK_TOLERANCE_S <= t_s < m.end_s - TICK_TOLERANCE_S:
                return m
        return None


def prbs_steps(base: tuple[float, float, float], amplitude: tuple[float, float, float], start_s: float,
               end_s: float, bit_s: float, seed: int) -> list[ReferenceStep]:
    """Reference steps of a PRBS: per bit, each DOF at base ± amplitude (independent fair bits,
    seeded), one step per bit from ``start_s``, and back to ``base`` at ``end_s``."""
    rng = np.random.default_rng([seed, 13])
    n = int(np.floor((end_s - start_s) / bit_s + 1e-9))
    out = []
    for k in range(n):
        signs = rng.choice((-1.0, 1.0), size=3)
        out.append(ReferenceStep(start_s + k * bit_s, tuple(float(b + s * a) for b, s, a in zip(base, signs, amplitude))))  # type: ignore[arg-type]
    out.append(ReferenceStep(end_s, base))
    return out
