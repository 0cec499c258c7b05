"""The ACS register map (dp_nodes.stand.acs_map): set-points and feedback in 16-bit registers with
the stand file's scaling, worked by hand; limits, wrap-around and refusals."""

from __future__ import annotations

import math

import pytest

from dp_msgs.msg import ThrusterFeedback
from dp_nodes.stand import acs_map as am

M = am.AcsMap(("Thr1", "Thr2"), heartbeat=0, setpoints=1, feedback=0, rpm_per_count=2.0, azimuth_deg_per_count=0.1,
              rpm_limit=1500.0)


def test_setpoints_registers_are_rpm_then_azimuth_per_thruster():
    # 600 rpm / 2 = 300; 45° / 0.1 = 450; −300 rpm / 2 = −150 → 65386; −90° = 270° → 2700
    regs = am.encode_setpoints(M, [600.0, -300.0], [math.radians(45.0), math.radians(-90.0)])
    assert regs == [300, 450, 65386, 2700]
    rpm, az = am.decode_setpoints(M, regs)
    assert rpm == [600.0, -300.0] and az == pytest.approx([math.radians(45.0), math.radians(270.0)])


def test_rpm_beyond_the_limit_is_clamped_and_a_full_turn_wraps_to_zero():
    regs = am.encode_setpoints(M, [2000.0, -1e6], [2.0 * math.pi, math.radians(359.96)])
    assert regs == [750, 0, (-750) & 0xFFFF, 0]  # ±1500 rpm; 360° and 359.96° → count 0


def test_a_set_point_that_is_not_finite_is_never_encoded():
    with pytest.raises(am.NonFinite, match="Thr2"):
        am.encode_setpoints(M, [0.0, math.nan], [0.0, 0.0])
    with pytest.raises(am.NonFinite, match="Thr1"):
        am.encode_setpoints(M, [0.0, 0.0], [math.inf, 0.0])


def test_feedback_decodes_signed_rpm_azimuth_in_minus_pi_pi_and_the_status_word():
    regs = am.encode_feedback(M, [-400.0, 1200.0], [math.radians(-45.0), math.radians(180.0)],
                              [am.STATUS_READY | am.STATUS_RUNNING, am.FAULT_DRIVE])
    assert regs == [(-200) & 0xFFFF, 3150, 3, 600, 1800, 256]
    rpm, az, status = am.decode_feedback(M, regs)
    assert rpm == [-400.0, 1200.0] and az == pytest.approx([math.radians(-45.0), math.pi]) and status == [3, 256]


def test_the_status_bits_are_the_messages():
    assert (am.STATUS_READY, am.STATUS_RUNNING, am.FAULT_DRIVE, am.FAULT_COMM, am.FAULT_OVERLOAD, am.FAULT_DEAD) == (
        ThrusterFeedback.STATUS_READY, ThrusterFeedback.STATUS_RUNNING, ThrusterFeedback.FAULT_DRIVE,
        ThrusterFeedback.FAULT_COMM, ThrusterFeedback.FAULT_OVERLOAD, ThrusterFeedback.FAULT_DEAD)
