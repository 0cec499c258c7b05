"""The actuator control system's Modbus register map, and the set-points and feedback in it (pure).

The ACS (dissertation App. C: Modbus over RS232, 10 Hz both ways, RS422 on to the drives) is
reached through two blocks of 16-bit registers, laid out in the stand file's ``acs:`` section:

- holding registers from ``setpoints`` (written by the bridge each cycle): the heartbeat
  counter (the ACS zeroes its drives when it stops changing), then per thruster, in the map's
  order, the rpm set-point (signed, ``rpm_per_count``) and the azimuth set-point (unsigned,
  ``azimuth_deg_per_count``, 0 to 360° from the body's +x towards port);
- input registers from ``feedback`` (read each cycle): per thruster the measured rpm, the
  measured azimuth (same scaling) and a status word whose bits are those of
  ``dp_msgs/ThrusterFeedback`` (:data:`STATUS_READY` … :data:`FAULT_DEAD`).

A set-point beyond the map's ``rpm_limit`` is clamped to it (the drives' own limit, kept even if
the chain above asks for more); a NaN or infinite set-point is never encoded
(:class:`NonFinite`): the caller sends zero rpm instead and raises the alarm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

#: The status word's bits: dp_msgs/ThrusterFeedback's (tests/dp_msgs checks they agree).
STATUS_READY, STATUS_RUNNING = 1, 2
FAULT_DRIVE, FAULT_COMM, FAULT_OVERLOAD, FAULT_DEAD = 256, 512, 1024, 2048
HEARTBEAT_MODULUS = 1 << 16


class NonFinite(ValueError):
    """A set-point that is not a finite number."""


@dataclass(frozen=True)
class AcsMap:
    thrusters: tuple[str, ...]        # the order of the per-thruster registers
    heartbeat: int                    # holding register of the heartbeat counter
    setpoints: int                    # first holding register of the set-points (rpm, azimuth per thruster)
    feedback: int                     # first input register of the feedback (rpm, azimuth, status per thruster)
    rpm_per_count: float = 1.0        # [rpm] per count, signed 16 bit
    azimuth_deg_per_count: float = 0.1  # [deg] per count, unsigned 16 bit
    rpm_limit: float = 3000.0         # |rpm| written at most [rpm]

    @property
    def feedback_count(self) -> int:
        return 3 * len(self.thrusters)

    def contiguous(self) -> bool:
        """Heartbeat right before the set-points: one write per cycle instead of two."""
        return self.heartbeat == self.setpoints - 1


def _signed(counts: int) -> int:
    return counts - 0x10000 if counts & 0x8000 else counts


def _rpm_counts(m: AcsMap, rpm: float) -> int:
    """A signed 16-bit rpm register (saturated at the register's range)."""
    return max(-0x8000, min(0x7FFF, round(rpm / m.rpm_per_count))) & 0xFFFF


def _azimuth_counts(m: AcsMap, azimuth_rad: float) -> int:
    """An unsigned azimuth register, 0 to one count short of 360°."""
    return round(math.degrees(azimuth_rad) % 360.0 / m.azimuth_deg_per_count) % round(360.0 / m.azimuth_deg_per_count)


def encode_setpoints(m: AcsMap, rpm: Sequence[float], azimuth_rad: Sequence[float]) -> list[int]:
    """Register values (rpm, azimuth per thruster, in the map's order) of the set-points."""
    values: list[int] = []
    for name, n, a in zip(m.thrusters, rpm, azimuth_rad, strict=True):
        if not (math.isfinite(n) and math.isfinite(a)):
            raise NonFinite(f"{name}: set-point rpm {n}, azimuth {a} rad")
        values += [_rpm_counts(m, min(max(n, -m.rpm_limit), m.rpm_limit)), _azimuth_counts(m, a)]
    return values


def decode_setpoints(m: AcsMap, registers: Sequence[int]) -> tuple[list[float], list[float]]:
    """(rpm, azimuth [rad]) of the set-point registers (the emulator's side of the link)."""
    rpm = [_signed(registers[2 * i]) * m.rpm_per_count for i in range(len(m.thrusters))]
    az = [math.radians(registers[2 * i + 1] * m.azimuth_deg_per_count) for i in range(len(m.thrusters))]
    return rpm, az


def encode_feedback(m: AcsMap, rpm: Sequence[float], azimuth_rad: Sequence[float], status: Sequence[int]) -> list[int]:
    """Feedback registers (the emulator's side): rpm, azimuth, status per thruster."""
    values: list[int] = []
    for n, a, s in zip(rpm, azimuth_rad, status, strict=True):
        values += [_rpm_counts(m, n), _azimuth_counts(m, a), int(s) & 0xFFFF]
    return values


def decode_feedback(m: AcsMap, registers: Sequence[int]) -> tuple[list[float], list[float], list[int]]:
    """(rpm, azimuth [rad] in (−π, π], status word) per thruster of the feedback registers."""
    n = len(m.thrusters)
    rpm = [_signed(registers[3 * i]) * m.rpm_per_count for i in range(n)]
    az = [math.remainder(math.radians(registers[3 * i + 1] * m.azimuth_deg_per_count), 2.0 * math.pi) for i in range(n)]
    return rpm, az, [int(registers[3 * i + 2]) for i in range(n)]
