"""The scalar heading wrap is the array one, bit for bit (the PID, observer and indicators use it
on floats where the batch code uses wrap_pi on arrays)."""

from __future__ import annotations

import math

import numpy as np

from static_tool.kinematics import wrap_pi, wrap_pi_scalar


def test_wrap_pi_scalar_equals_wrap_pi_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.uniform(-50.0, 50.0, 2000), rng.normal(0.0, 1e-9, 200),
                             [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, 3 * math.pi, 1e-300, 1e6]])
    for v in values.tolist():
        got, want = wrap_pi_scalar(v), float(wrap_pi(v))
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), v
        assert -math.pi < got <= math.pi
