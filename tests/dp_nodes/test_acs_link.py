"""The ACS link (pymodbus, dp_nodes.stand.acs_client) against the emulated ACS
(dp_nodes.emulators.acs_server), over Modbus TCP on 127.0.0.1 and Modbus RTU through a
pseudo-terminal pair: set-points reach the registers with the map's scaling, the feedback is the
drives' first-order response, and each fault -- a drive fault, an ACS that does not answer, a
chain that stops sending, a bridge that stops -- gives its reaction. Assertions are about what
happened and in which order, never how fast."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import replace

import pytest
from pymodbus.client import ModbusTcpClient

from dp_nodes.config.stand import AcsLink, load_stand
from dp_nodes.emulators.acs_server import AcsEmulator, DriveModel, PtyPair
from dp_nodes.stand.acs_client import AcsLinkThread
from dp_nodes.stand.acs_map import FAULT_COMM, FAULT_DRIVE, STATUS_READY, STATUS_RUNNING, encode_setpoints

WAIT_S = 20.0
DRIVE = DriveModel(rpm_time_constant_s=0.2, rpm_rate_rpm_s=2000.0, slew_deg_s=90.0)
RPM = [600.0, -300.0, 100.0, 0.0]
AZ = [math.radians(45.0), math.radians(-90.0), 0.0, 0.0]


class Fed:
    def __init__(self) -> None:
        self.rows: list[tuple[list[float], list[float], list[int], bool]] = []
        self.events: list[str] = []
        self.cleared: dict[str, bool] = {}  # each event's text: did it clear an alarm?
        self.lock = threading.Lock()

    def event(self, text: str, cleared: bool) -> None:
        self.events.append(text)
        self.cleared[text] = cleared

    def __call__(self, rpm, az, status, answered) -> None:
        with self.lock:
            self.rows.append((rpm, az, status, answered))

    def wait(self, until: Callable[[list], bool]) -> list:
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            with self.lock:
                rows = list(self.rows)
            if until(rows):
                return rows
            time.sleep(0.02)
        raise AssertionError(f"not within {WAIT_S} s: {rows[-3:]}, events {self.events}")


@pytest.fixture(params=["tcp", "rtu"])
def acs(request) -> Iterator[tuple[AcsEmulator, AcsLink]]:
    base = load_stand().acs
    assert base is not None
    if request.param == "tcp":
        with AcsEmulator(base.map, DRIVE, watchdog_s=1.0) as em:
            yield em, replace(base, transport="tcp", port=em.port, timeout_s=0.05)
        return
    with PtyPair() as pty, AcsEmulator(base.map, DRIVE, watchdog_s=1.0, serial_device=pty.a, baudrate=115200) as em:
        yield em, replace(base, transport="rtu", serial=replace(base.serial, device=pty.b, baudrate=115200), timeout_s=0.05)


def _feeding(link: AcsLink, fed: Fed, rpm=RPM, az=AZ) -> tuple[AcsLinkThread, threading.Event]:
    """A link, and a thread that gives it the same set-points at 10 Hz until the event is set."""
    t = AcsLinkThread(link, fed, fed.event).start()
    stop = threading.Event()

    def chain() -> None:
        while not stop.is_set():
            t.set(rpm, az)
            stop.wait(0.1)

    threading.Thread(target=chain, daemon=True).start()
    return t, stop


def test_set_points_reach_the_registers_scaled_and_the_feedback_follows_the_drives(acs):
    em, link = acs
    fed = Fed()
    t, stop = _feeding(link, fed)
    try:
        rows = fed.wait(lambda rs: len(rs) >= 15 and rs[-1][3] and abs(rs[-1][0][0] - 600.0) < 5.0)
        state = em.state()
    finally:
        stop.set()
        t.stop()
    assert [state[n]["set_rpm"] for n in link.map.thrusters] == RPM
    assert [state[n]["set_azimuth_deg"] for n in link.map.thrusters] == pytest.approx([45.0, 270.0, 0.0, 0.0])
    rpm1 = [r[0][0] for r in rows if r[3]]
    assert all(b >= a for a, b in zip(rpm1, rpm1[1:])) and max(rpm1) <= 600.0  # a first-order rise, no overshoot
    last = rows[-1]
    assert last[1][0] == pytest.approx(math.radians(45.0), abs=1e-3) and last[1][1] == pytest.approx(-math.pi / 2, abs=1e-3)
    assert last[2][:3] == [STATUS_READY | STATUS_RUNNING] * 3 and last[2][3] == STATUS_READY
    assert em.writes >= 15 and t.failed_cycles == 0


def test_a_drive_fault_shows_in_its_status_and_its_rpm_falls(acs):
    em, link = acs
    fed = Fed()
    t, stop = _feeding(link, fed)
    try:
        fed.wait(lambda rs: rs and rs[-1][3] and rs[-1][0][0] > 300.0)
        em.fault("Thr1")
        rows = fed.wait(lambda rs: rs[-1][3] and rs[-1][2][0] & FAULT_DRIVE and rs[-1][0][0] < 50.0)
    finally:
        stop.set()
        t.stop()
    assert not rows[-1][2][0] & STATUS_READY and rows[-1][2][1] & STATUS_READY  # only Thr1


def test_an_acs_that_does_not_answer_gives_comm_faults_then_the_link_recovers(acs):
    em, link = acs
    fed = Fed()
    t, stop = _feeding(link, fed)
    try:
        fed.wait(lambda rs: len(rs) >= 3 and rs[-1][3])
        n = len(fed.rows)
        em.silence(0.5)
        rows = fed.wait(lambda rs: any(not r[3] for r in rs[n:]) and rs[-1][3] and len(rs) > n + 8)
    finally:
        stop.set()
        t.stop()
    lost = [r for r in rows[n:] if not r[3]]
    assert all(r[2] == [FAULT_COMM] * 4 and all(math.isnan(v) for v in r[0]) for r in lost)
    said = [e for e in fed.events if e.startswith("ACS")]
    episodes = sum(e.startswith("ACS:") for e in said)  # each said once, and its end once: not per cycle
    assert episodes >= 1 and sum("answering again" in e for e in said) == episodes
    assert all(fed.cleared[e] == ("answering again" in e) for e in said)  # raised, then cleared
    assert not em.watchdog_tripped()


def test_when_the_chain_stops_sending_the_link_writes_zero_rpm(acs):
    em, link = acs
    fed = Fed()
    t, stop = _feeding(link, fed)
    try:
        fed.wait(lambda rs: rs and rs[-1][3] and rs[-1][0][0] > 300.0)
        stop.set()  # the chain died
        fed.wait(lambda rs: em.state()["Thr1"]["set_rpm"] == 0.0)
        assert em.state()["Thr1"]["set_azimuth_deg"] == pytest.approx(45.0)  # azimuths held
        assert any("no set-points from the chain" in e for e in fed.events)
        assert not em.watchdog_tripped()  # the heartbeat goes on: the bridge is alive
    finally:
        t.stop()


def test_a_stopped_link_writes_zero_rpm_and_then_the_acs_watchdog_trips(acs):
    em, link = acs
    fed = Fed()
    t, stop = _feeding(link, fed)
    fed.wait(lambda rs: rs and rs[-1][3] and rs[-1][0][0] > 300.0)
    stop.set()
    t.stop()
    assert [s["set_rpm"] for s in em.state().values()] == [0.0] * 4
    deadline = time.monotonic() + WAIT_S
    while not em.watchdog_tripped():
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_the_acs_watchdog_zeroes_the_drives_when_the_heartbeat_stops():
    base = load_stand().acs
    assert base is not None
    with AcsEmulator(base.map, DRIVE, watchdog_s=0.5) as em:
        c = ModbusTcpClient("127.0.0.1", port=em.port, timeout=1.0, retries=0)
        assert c.connect()
        assert not c.write_registers(0, [1, *encode_setpoints(base.map, RPM, AZ)], device_id=1).isError()
        deadline = time.monotonic() + WAIT_S
        while not em.watchdog_tripped():  # a bridge killed after one cycle: nothing more is written
            assert time.monotonic() < deadline
            time.sleep(0.05)
        status = c.read_input_registers(0, count=12, device_id=1).registers[2::3]
        c.close()
        state = em.state()
    assert all(s & FAULT_COMM for s in status)
    assert state["Thr1"]["set_rpm"] == 600.0 and abs(state["Thr1"]["rpm"]) < 600.0  # driven to zero, not to 600
