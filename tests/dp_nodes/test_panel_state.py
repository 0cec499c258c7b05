"""The panel's pure parts: the spectrum against a sine of known amplitude and frequency, the
motion-capture statistics against a hand-made frame sequence, the fault list, and the HTTP server's
routes (on 127.0.0.1, NaN as null, refusals as answers, bad requests as 400)."""

from __future__ import annotations

import json
import math
import urllib.error
import urllib.request

import numpy as np
import pytest

from dp_nodes.panel.server import PanelServer
from dp_nodes.panel.state import MocapStats, PanelState, amplitude_spectrum, status_names


def test_the_spectrum_of_a_jittered_sine_peaks_at_its_frequency_with_its_amplitude():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 120.0, 0.1) + rng.uniform(-0.01, 0.01, 1200)  # wall-clock stamps jitter
    x = 0.3 * np.sin(2 * math.pi * 0.25 * t) + 2.0  # an offset: removed
    x[100:103] = np.nan  # invalid frames: dropped
    f, a = amplitude_spectrum(t, x)
    k = int(np.argmax(a[1:]) + 1)
    assert abs(f[k] - 0.25) <= f[1]  # within one bin
    assert a[k] == pytest.approx(0.3, rel=0.05)
    assert f[-1] == pytest.approx(5.0, rel=0.01)  # Nyquist of the median 0.1-s step


def test_too_few_samples_give_an_empty_spectrum():
    f, a = amplitude_spectrum([0.0, 0.1, 0.2], [1.0, 2.0, 3.0])
    assert f.size == 0 and a.size == 0


def test_mocap_statistics_count_gaps_in_the_counters_own_step_and_invalid_frames():
    s = MocapStats(window_s=100.0)
    numbers = [10, 20, 30, 60, 70, 70, 80]  # 40, 50 never sent; 70 repeated by a stale (invalid) frame
    for i, n in enumerate(numbers):
        s.add(0.1 * i, n, valid=(i != 5), residual_m=0.001 * (i + 1))
    out = s.summary()
    assert out["dropped"] == 2
    assert out["invalid"] == 1
    assert out["rate_hz"] == pytest.approx(6 / 0.6)
    valid_res = [0.001 * (i + 1) for i in range(7) if i != 5]
    assert out["residual_mean_m"] == pytest.approx(np.mean(valid_res))
    assert out["residual_max_m"] == pytest.approx(0.007)


def test_the_window_forgets_old_frames():
    s = MocapStats(window_s=2.0)
    for i in range(30):
        s.add(0.5 * i, 10 * (i + 1), True, 0.0)
    assert s.summary()["frames"] == 5  # arrivals within [12.5, 14.5]


def test_faults_list_alarms_drive_bits_invalid_frames_and_a_rejected_allocation():
    p = PanelState(("Thr1", "Thr2"))
    p.status(1.0, 1, ["position lost: no usable frame for 1.0 s"], [0.0, 0.0, 0.0], 0.0, 0.1, 0.0, True)
    p.feedback(1.0, [0.0, 100.0], [0.0, 0.0], [1 | 256, 1 | 2])
    p.pose(1.0, 1.0, 10, 0.1, math.nan, math.nan, math.nan, math.nan, False)
    p.allocation(1.0, "rejected: demand not finite", True, [math.nan] * 3, [0.0] * 3)
    faults = p.faults()
    assert faults == ["position lost: no usable frame for 1.0 s", "Thr1: drive fault", "motion capture: frame invalid",
                      "allocation: rejected: demand not finite"]
    assert status_names(1 | 2 | 512 | 4096) == ["ready", "running", "comm fault", "0x1000"]


class _Target:
    def __init__(self) -> None:
        self.got: list = []

    def state(self) -> dict:
        return {"x": math.nan, "y": [1.0, math.inf]}

    def spectrum(self, signal: str, max_hz: float | None) -> dict:
        if signal != "pose.x":
            raise KeyError(signal)
        return {"signal": signal, "max_hz": max_hz}

    def command(self, name: str, body: dict) -> tuple[bool, str]:
        if name == "nope":
            raise KeyError(name)
        self.got.append((name, body))
        return name == "mode", f"{name} done"


def _post(url: str, data: bytes) -> tuple[int, dict]:
    req = urllib.request.Request(url, data=data, method="POST", headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_the_server_serves_the_page_state_and_commands_on_loopback_only():
    target = _Target()
    server = PanelServer(target, 0).start()
    try:
        assert server.httpd.server_address[0] == "127.0.0.1"
        with urllib.request.urlopen(server.url, timeout=10) as r:
            assert b"operator panel" in r.read()
        with urllib.request.urlopen(server.url + "api/state", timeout=10) as r:
            assert json.loads(r.read()) == {"x": None, "y": [1.0, None]}
        with urllib.request.urlopen(server.url + "api/spectrum?signal=pose.x&max_hz=2", timeout=10) as r:
            assert json.loads(r.read()) == {"signal": "pose.x", "max_hz": 2.0}
        assert _post(server.url + "api/mode", b'{"mode": "dp"}') == (200, {"accepted": True, "message": "mode done"})
        assert _post(server.url + "api/record", b'{"on": false}') == (200, {"accepted": False, "message": "record done"})
        assert _post(server.url + "api/nope", b"{}")[0] == 400
        assert _post(server.url + "api/mode", b"[1, 2]")[0] == 400
        assert _post(server.url + "api/mode", b"not json")[0] == 400
        assert target.got == [("mode", {"mode": "dp"}), ("record", {"on": False})]
    finally:
        server.stop()
