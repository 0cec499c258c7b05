"""The simulated motion capture's truth history: linear interpolation between the plant's
samples, the heading the short way round through ±π, clamping at the ends, and the latency bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dp_nodes.loop.mocap_model import HISTORY_S, TruthHistory


def test_interpolates_linearly_and_the_heading_the_short_way_round() -> None:
    h = TruthHistory(0.05, 0.0)
    h.add(0.00, [1.0, 2.0, math.pi - 0.1])
    h.add(0.05, [2.0, 0.0, -math.pi + 0.1])  # 0.2 rad on, across +π
    h.add(0.10, [4.0, 0.0, -math.pi + 0.3])
    got = h.at(0.0125)  # a quarter of the first interval
    assert got[:2] == pytest.approx([1.25, 1.5], abs=1e-15)
    assert got[2] == pytest.approx(math.pi - 0.05, abs=1e-12)
    mid = h.at(0.075)
    assert mid == pytest.approx([3.0, 0.0, -math.pi + 0.2], abs=1e-12)
    # at a sample time exactly, that sample
    assert h.at(0.05) == pytest.approx([2.0, 0.0, -math.pi + 0.1], abs=1e-15)


def test_clamps_outside_the_history_and_keeps_only_its_length() -> None:
    h = TruthHistory(0.05, 0.2)
    for k in range(200):
        h.add(0.05 * k, [float(k), 0.0, 0.0])
    assert len(h.times) == int(HISTORY_S / 0.05) + 2
    assert h.at(0.0)[0] == h.etas[0][0] == pytest.approx(200 - len(h.times))  # older than kept: the oldest kept
    assert h.at(1e6)[0] == 199.0
    assert h.at(0.05 * 190 + 0.01)[0] == pytest.approx(190.2, abs=1e-9)
    assert isinstance(h.at(5.0), np.ndarray) and h.at(5.0).shape == (3,)


def test_a_latency_beyond_the_history_is_refused() -> None:
    with pytest.raises(ValueError, match="latency_s = 2.5 exceeds"):
        TruthHistory(0.05, 2.5)
