"""The closed loop in one process (dp_nodes.loop.inprocess): invariants of the whole scenario."""

from __future__ import annotations

import math

import numpy as np

from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.inprocess import run_inprocess

QUIET = ["qualisys.position_noise_m=0.0", "qualisys.heading_noise_deg=0.0", "qualisys.dropout_probability=0.0"]


def _rotated(angle_deg: float) -> list[str]:
    """Test 25 (beam JONSWAP) with the vessel, its reference and the waves all turned by angle.

    The observer's bias gains act on tank axes; the prototype's K3 differs between x and y, which
    makes the observer (rightly) not invariant to turning the tank: equal gains here."""
    return [*QUIET, "observer.K3=[1100.0, 1100.0, 1100.0]", f"initial.heading_deg={90 + angle_deg}",
            f"reference.heading_deg={90 + angle_deg}", f"environment.waves.direction_deg={angle_deg}"]


def test_rotating_the_whole_scenario_rotates_the_closed_loop_result():
    """Heading, reference and wave direction turned by 40 deg: the footprint turns by 40 deg and the
    body-frame forces stay the same (the tank has no preferred direction)."""
    base = run_inprocess(load_scenario("test25", overrides=_rotated(0.0), duration_s=12.0)).arrays()
    turned = run_inprocess(load_scenario("test25", overrides=_rotated(40.0), duration_s=12.0)).arrays()
    a = math.radians(40.0)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    xy = base["eta_truth"][:, :2] @ R.T
    assert np.max(np.abs(turned["eta_truth"][:, :2] - xy)) < 1e-9
    dpsi = np.angle(np.exp(1j * (turned["eta_truth"][:, 2] - base["eta_truth"][:, 2] - a)))
    assert np.max(np.abs(dpsi)) < 1e-9
    assert np.max(np.abs(turned["tau_control"] - base["tau_control"])) < 1e-7
    # and the loop did work against the waves (the check is not trivially about a vessel at rest)
    assert np.max(np.abs(base["tau_control"][:, 1])) > 0.05


def test_zero_environment_and_reference_at_the_start_keeps_the_vessel_at_rest():
    rec = run_inprocess(load_scenario("test21", overrides=[*QUIET, "environment={}"], duration_s=5.0)).arrays()
    # exactly zero up to the round-off of R(90 deg) (cos(pi/2) = 6e-17)
    assert np.max(np.abs(rec["eta_truth"][:, :2])) < 1e-12
    assert np.max(np.abs(rec["tau_control"])) < 1e-12
