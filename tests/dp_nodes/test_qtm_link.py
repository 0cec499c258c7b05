"""The motion-capture client (qtm-rt, dp_nodes.stand.qtm_client) against the QTM real-time
protocol emulator on 127.0.0.1: frames with the right pose and counters, and each fault QTM can
give -- dropped frames, lost markers, a poor fit, a stall, a disconnect, a refused reconnect, a
rigid body missing from the project -- gives what it should. No ROS; every assertion is about
what arrived and in which order, none about how fast."""

from __future__ import annotations

import math
import struct
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import replace

import pytest

from dp_nodes.config.stand import QtmLink, load_stand
from dp_nodes.emulators.qtm_server import BodyPose, QtmEmulator, data_packet, parameters_xml
from dp_nodes.stand.qtm_client import QtmStream, body_index
from dp_nodes.stand.qtm_frames import StandFrame

WAIT_S = 20.0  # a bound on waiting for what must come, not a figure


def moving(t: float) -> list[BodyPose]:
    """0.1 m/s along QTM x, 2 deg/s of yaw, from (0.5 m, 0.25 m)."""
    return [BodyPose((500.0 + 100.0 * t, 250.0, 0.0), (0.0, 0.0, 2.0 * t), 0.4)]


class Received:
    def __init__(self) -> None:
        self.frames: list[StandFrame] = []
        self.events: list[str] = []
        self.cleared: dict[str, bool] = {}  # each event's text: did it clear an alarm?
        self.lock = threading.Lock()

    def event(self, text: str, cleared: bool) -> None:
        self.events.append(text)
        self.cleared[text] = cleared

    def frame(self, f: StandFrame) -> None:
        with self.lock:
            self.frames.append(f)

    def wait(self, until: Callable[[list[StandFrame]], bool]) -> list[StandFrame]:
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            with self.lock:
                got = list(self.frames)
            if until(got):
                return got
            time.sleep(0.02)
        raise AssertionError(f"not within {WAIT_S} s; got {len(got)} frames, events {self.events}")


@pytest.fixture
def stand() -> Iterator[tuple[QtmEmulator, QtmStream, Received, QtmLink]]:
    em = QtmEmulator(moving).start()
    link = replace(load_stand().qualisys, port=em.port, reconnect_s=0.2, timeout_s=2.0)
    got = Received()
    stream = QtmStream(link, got.frame, got.event).start()
    try:
        yield em, stream, got, link
    finally:
        stream.stop()
        em.stop()


def test_frames_arrive_at_the_asked_rate_with_pose_counter_and_camera_time(stand):
    em, stream, got, _ = stand
    frames = got.wait(lambda fs: len(fs) >= 10)
    assert any(c.lower() == "version 1.25" for c in em.commands)
    assert "streamframes frequency:10 6deulerres" in [c.lower() for c in em.commands]
    numbers = [f.frame_number for f in frames[:10]]
    assert all(b - a == 10 for a, b in zip(numbers, numbers[1:]))  # 100 Hz camera, every tenth frame
    for f in frames[:10]:
        t = f.camera_time_s
        assert t == pytest.approx((f.frame_number - 1) / 100.0, abs=1e-6) and f.valid
        assert (f.x_m, f.y_m) == pytest.approx((0.5 + 0.1 * t, 0.25), abs=1e-6)  # float32 mm on the wire
        assert f.yaw_rad == pytest.approx(math.radians(2.0 * t), abs=1e-6)
        assert f.residual_m == pytest.approx(0.0004, abs=1e-9)


def test_dropped_frames_are_gaps_in_the_counter(stand):
    em, _, got, _ = stand
    got.wait(lambda fs: len(fs) >= 3)
    em.drop(3)
    n0 = len(got.frames)
    frames = got.wait(lambda fs: len(fs) >= n0 + 4)
    steps = [b.frame_number - a.frame_number for a, b in zip(frames, frames[1:])]
    assert 40 in steps and set(steps) <= {10, 40}  # three frames not sent: one step of four periods


def test_lost_markers_and_a_poor_fit_give_invalid_frames_then_valid_again(stand):
    em, _, got, _ = stand
    got.wait(lambda fs: len(fs) >= 3)
    em.untrack(2)
    em.bad_residual(2)
    frames = got.wait(lambda fs: sum(not f.valid for f in fs) >= 4 and fs[-1].valid)
    whys = [f.why for f in frames if not f.valid]
    assert whys == ["untracked", "untracked", "residual", "residual"]
    for f in frames:
        assert f.valid == math.isfinite(f.x_m) == math.isfinite(f.yaw_rad)


def test_after_a_disconnect_the_client_connects_again_and_frames_resume(stand):
    em, stream, got, _ = stand
    got.wait(lambda fs: len(fs) >= 3)
    em.disconnect()
    n0 = len(got.frames)
    frames = got.wait(lambda fs: len(fs) >= n0 + 3 and stream.sessions >= 2)
    assert em.connections >= 2 and any("connection lost" in e for e in got.events)
    assert all(got.cleared[e] == ("streaming" in e) for e in got.events)  # raised on loss, cleared on streaming
    numbers = [f.frame_number for f in frames]
    assert numbers == sorted(numbers) and len(set(numbers)) == len(numbers)  # in order, once each


def test_a_refused_reconnect_is_retried_until_qtm_takes_it(stand):
    em, stream, got, _ = stand
    got.wait(lambda fs: len(fs) >= 2)
    em.refuse(1.0)
    em.disconnect()
    n0 = len(got.frames)
    got.wait(lambda fs: len(fs) >= n0 + 2)
    assert stream.sessions >= 2 and sum("reconnecting" in e for e in got.events) >= 2


def test_after_a_stall_frames_come_again_with_the_counter_moved_on(stand):
    em, _, got, _ = stand
    got.wait(lambda fs: len(fs) >= 2)
    em.stall(0.8)
    n0 = len(got.frames)
    frames = got.wait(lambda fs: len(fs) >= n0 + 3)
    steps = [b.frame_number - a.frame_number for a, b in zip(frames, frames[1:])]
    assert max(steps) >= 50  # at least half a second of camera frames were not sent


def test_a_rigid_body_missing_from_the_qtm_project_is_named_and_nothing_streams():
    with QtmEmulator(moving, bodies=("Carriage",)) as em:
        link = replace(load_stand().qualisys, port=em.port, reconnect_s=0.2)
        got = Received()
        stream = QtmStream(link, got.frame, got.event).start()
        try:
            deadline = time.monotonic() + WAIT_S
            while not any("no rigid body named 'MSV'" in e for e in got.events):
                assert time.monotonic() < deadline, got.events
                time.sleep(0.02)
        finally:
            stream.stop()
        assert got.frames == [] and em.streaming_clients() == 0


def test_stop_ends_the_stream_and_closes_the_connection(stand):
    em, stream, got, _ = stand
    got.wait(lambda fs: len(fs) >= 2)
    stream.stop()
    n = len(got.frames)
    deadline = time.monotonic() + WAIT_S  # the emulator's thread takes the command when it takes it
    while "streamframes stop" not in [c.lower() for c in em.commands] or em.streaming_clients():
        assert time.monotonic() < deadline, em.commands
        time.sleep(0.02)
    assert len(got.frames) == n  # nothing after stop() returned


def test_body_index_reads_both_parameter_layouts():
    assert body_index(parameters_xml(("Carriage", "MSV"), 100.0), "MSV") == 1
    old = "<QTM_Parameters_Ver_1.20><The_6D><Bodies>2</Bodies><Name>A</Name><Name>MSV</Name></The_6D></QTM_Parameters_Ver_1.20>"
    assert body_index(old, "MSV") == 1 and body_index(old, "B") is None
    assert body_index("<QTM_Parameters_Ver_1.25><General/></QTM_Parameters_Ver_1.25>", "MSV") is None


def test_the_emulators_data_packet_is_the_documented_layout():
    p = data_packet(1_500_000, 42, ["6deulerres"], [BodyPose((1.0, 2.0, 3.0), (4.0, 5.0, 6.0), 7.0)])
    size, kind, ts, frame, count, c_size, c_kind, bodies, _drop, _sync = struct.unpack_from("<IIqIIIIiHH", p)
    assert (size, kind, ts, frame, count, c_kind, bodies) == (len(p), 3, 1_500_000, 42, 1, 12, 1)
    assert c_size == len(p) - 24 and struct.unpack_from("<7f", p, 40) == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)
