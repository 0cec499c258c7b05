"""static_tool.kinematics, the one R(ψ) and angle-wrap module: each wrap lands in its interval,
keeps the angle (an integer number of turns away), and its scalar twin is the array one bit for
bit (the PID, observer, indicators and drives use the scalars on floats where the batch code uses
arrays); R(ψ) is the rotation of Fossen's Eq. 2.x, body → tank."""

from __future__ import annotations

import math

import numpy as np
import pytest

from static_tool.kinematics import (
    R_tank_from_body,
    angle_offset,
    wrap_2pi,
    wrap_2pi_scalar,
    wrap_neg_pi,
    wrap_neg_pi_scalar,
    wrap_pi,
    wrap_pi_scalar,
)

RNG = np.random.default_rng(3)
VALUES = np.concatenate([RNG.uniform(-50.0, 50.0, 2000), RNG.normal(0.0, 1e-9, 200),
                         [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, 3 * math.pi, 1e-300, 1e6]])


def test_wrap_pi_scalar_equals_wrap_pi_bit_for_bit() -> None:
    for v in VALUES.tolist():
        got, want = wrap_pi_scalar(v), float(wrap_pi(v))
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), v
        assert -math.pi < got <= math.pi


def test_wrap_neg_pi_scalar_equals_wrap_neg_pi_bit_for_bit() -> None:
    for v in VALUES.tolist():
        got, want = wrap_neg_pi_scalar(v), float(wrap_neg_pi(v))
        assert got == want, v
        assert -math.pi <= got < math.pi


def test_wrap_2pi_scalar_equals_wrap_2pi_bit_for_bit() -> None:
    for v in VALUES.tolist():
        got, want = wrap_2pi_scalar(v), float(wrap_2pi(v))
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), v
        assert 0.0 <= got < 2 * math.pi


@pytest.mark.parametrize(("wrap", "lo", "hi", "closed_top"), [(wrap_pi, -math.pi, math.pi, True),
                                                             (wrap_neg_pi, -math.pi, math.pi, False),
                                                             (wrap_2pi, 0.0, 2 * math.pi, False)])
def test_each_wrap_lands_in_its_interval_a_whole_number_of_turns_away(wrap, lo, hi, closed_top) -> None:
    w = wrap(VALUES)
    assert w.shape == VALUES.shape
    assert np.all(w >= lo) and (np.all(w <= hi) if closed_top else np.all(w < hi))
    turns = (VALUES - w) / (2 * math.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-9 * np.maximum(1.0, np.abs(VALUES)))
    # the interval's ends: exactly one of ±π is kept
    assert float(wrap(math.pi)) == (math.pi if closed_top or lo == 0.0 else -math.pi)
    assert float(wrap(-math.pi)) == (math.pi if closed_top or lo == 0.0 else -math.pi)


def test_angle_offset_is_the_signed_short_way() -> None:
    assert float(angle_offset(math.radians(350.0), math.radians(10.0))) == pytest.approx(math.radians(-20.0))
    assert float(angle_offset(math.radians(10.0), math.radians(350.0))) == pytest.approx(math.radians(20.0))
    assert float(angle_offset(math.pi, 0.0)) == -math.pi  # [−π, π)


def test_rotation_maps_body_axes_into_the_tank_frame() -> None:
    # heading 90°: the bow (body +x) points along tank +y, port (body +y) along tank −x
    R = R_tank_from_body(math.pi / 2)
    assert np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    assert np.allclose(R @ [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], atol=1e-15)
    assert np.allclose(R @ [0.0, 0.0, 0.7], [0.0, 0.0, 0.7])  # yaw rate unchanged
    for psi in RNG.uniform(-10.0, 10.0, 50):
        Rp = R_tank_from_body(psi)
        assert np.allclose(Rp.T @ Rp, np.eye(3), atol=1e-14) and np.linalg.det(Rp) == pytest.approx(1.0)
        assert np.allclose(R_tank_from_body(psi) @ R_tank_from_body(-psi), np.eye(3), atol=1e-14)
