"""A QTM frame in the DP's frames (dp_nodes.stand.qtm_frames) against hand-worked transforms, the
frames QTM cannot vouch for, and the stale watch."""

from __future__ import annotations

import math

import pytest

from dp_nodes.stand.qtm_frames import FrameTransform, StaleWatch, frame_of_qtm

TF = FrameTransform(qtm_origin_m=(1.0, 2.0), qtm_yaw_rad=math.radians(90.0), body_offset_m=(0.5, 0.0),
                    body_yaw_rad=math.radians(10.0))


def test_the_ship_pose_is_the_rigid_body_moved_by_both_transforms():
    f = frame_of_qtm(7, 2_500_000, (1000.0, 0.0, 50.0), (1.0, 2.0, 30.0), 1.0, TF, 0.005)
    # rigid body: (1, 2) + R(90°)(1, 0) = (1, 3); ψ = 30 + 90 − 10 = 110°; ship = body − R(110°)(0.5, 0)
    assert (f.frame_number, f.camera_time_s, f.valid, f.why) == (7, 2.5, True, "")
    assert f.x_m == pytest.approx(1.0 - 0.5 * math.cos(math.radians(110.0)), abs=1e-12)
    assert f.y_m == pytest.approx(3.0 - 0.5 * math.sin(math.radians(110.0)), abs=1e-12)
    assert f.yaw_rad == pytest.approx(math.radians(110.0), abs=1e-12)
    assert (f.z_m, f.roll_rad, f.pitch_rad, f.residual_m) == pytest.approx((0.05, math.radians(1.0), math.radians(2.0), 0.001))


def test_identity_transform_keeps_qtm_pose_and_heading_wraps():
    f = frame_of_qtm(1, 0, (250.0, -125.0, 0.0), (0.0, 0.0, 170.0), 0.0,
                     FrameTransform(qtm_yaw_rad=math.radians(90.0)), 0.005)
    assert (f.x_m, f.y_m) == pytest.approx((0.125, 0.25))  # R(90°)(0.25, −0.125)
    assert f.yaw_rad == pytest.approx(math.radians(-100.0))  # 260° wrapped to (−180°, 180°]


@pytest.mark.parametrize("position, euler, residual, why", [
    ((math.nan, math.nan, math.nan), (math.nan, math.nan, math.nan), math.nan, "untracked"),
    ((0.0, 0.0, 0.0), (0.0, 0.0, math.inf), 0.1, "untracked"),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 6.0, "residual"),     # 6 mm > 5 mm
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), math.nan, "residual"),
])
def test_a_frame_qtm_cannot_vouch_for_is_invalid_with_nan_pose(position, euler, residual, why):
    f = frame_of_qtm(3, 100_000, position, euler, residual, TF, 0.005)
    assert not f.valid and f.why == why and f.frame_number == 3 and f.camera_time_s == pytest.approx(0.1)
    assert all(math.isnan(v) for v in (f.x_m, f.y_m, f.yaw_rad, f.z_m, f.roll_rad, f.pitch_rad))


def test_stale_after_the_configured_time_without_frames_and_fresh_again_with_one():
    w = StaleWatch(0.3, start_s=10.0)
    assert not w.stale(10.29) and w.stale(10.31)          # before the first frame: from the start
    w.frame(11.0)
    assert not w.stale(11.29) and w.stale(11.31)
    w.frame(11.5)
    assert not w.stale(11.5)
