"""The actuator bridge's side of the ACS link: the 10 Hz Modbus exchange, with pymodbus.

Each cycle (in a thread of its own) the link writes the heartbeat counter and the latest
set-points (:mod:`.acs_map`), then reads the feedback and hands it to ``on_feedback``. A cycle
runs as soon as the chain gives new set-points (:meth:`AcsLinkThread.set`: the frame → write
latency is the chain's, not a timer's phase), and at the latest :data:`FALLBACK_PERIODS` periods
of ``rate_hz`` after the last one, so that the heartbeat and the feedback go on when the chain
is quiet. The set-points it writes are the last given to :meth:`AcsLinkThread.set`,
unless they are older than ``setpoint_timeout_s`` -- the chain above stopped (a node died) -- or
not finite: then zero rpm (azimuths held), and ``on_event(text, cleared)`` says why, once per
episode (cleared True when it ends). A cycle
whose request is not answered within ``timeout_s``, or is refused, reports every drive with
``FAULT_COMM`` (said once per episode, and again when the ACS answers) and the link is re-opened
on the next cycle; the heartbeat then moves on, so the
ACS's own watchdog trips only when the bridge itself stops. :meth:`stop` writes zero rpm once
before it closes the line (up to :data:`STOP_ATTEMPTS` tries).
"""

from __future__ import annotations

import logging
import math
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from pymodbus.client import ModbusSerialClient, ModbusTcpClient
from pymodbus.exceptions import ModbusException

from ..config.stand import AcsLink
from .acs_map import FAULT_COMM, HEARTBEAT_MODULUS, NonFinite, decode_feedback, encode_setpoints

# pymodbus logs every unanswered request with a packet dump; the link reports each failed cycle
# itself (on_event), once, in one line
logging.getLogger("pymodbus").setLevel(logging.CRITICAL)

#: A cycle runs at the latest this many periods after the last (set-points wake it sooner).
FALLBACK_PERIODS = 1.5

#: Attempts at the zero-rpm write when the link stops (each within ``timeout_s``).
STOP_ATTEMPTS = 3

#: (rpm, azimuth [rad], status word) per thruster in the map's order, and whether the ACS answered.
FeedbackSink = Callable[[list[float], list[float], list[int], bool], None]


def make_client(link: AcsLink) -> Any:
    """The pymodbus client of the link's transport (no retries: a late answer is a lost cycle)."""
    if link.transport == "tcp":
        return ModbusTcpClient(link.host, port=link.port, timeout=link.timeout_s, retries=0)
    s = link.serial
    return ModbusSerialClient(s.device, baudrate=s.baudrate, parity=s.parity, stopbits=s.stopbits, bytesize=s.bytesize,
                              timeout=link.timeout_s, retries=0)


class AcsLinkThread:
    """The exchange (module docstring)."""

    def __init__(self, link: AcsLink, on_feedback: FeedbackSink, on_event: Callable[[str, bool], None] = lambda _t, _c: None,
                 *, initial_azimuth_rad: Sequence[float] | None = None) -> None:
        self.link = link
        self.map = link.map
        n = len(self.map.thrusters)
        self.on_feedback = on_feedback
        self.on_event = on_event
        self._lock = threading.Lock()
        self._rpm = [0.0] * n
        self._azimuth = list(initial_azimuth_rad) if initial_azimuth_rad is not None else [0.0] * n
        self._given_at = -float("inf")
        self._heartbeat = 0
        self._client: Any = None
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread = threading.Thread(target=self._run, name="acs-link", daemon=True)
        self._why_zero = ""
        self._failing = 0  # failed cycles in a row
        self.cycles = 0
        self.failed_cycles = 0

    def start(self) -> AcsLinkThread:
        self._thread.start()
        return self

    def set(self, rpm: Sequence[float], azimuth_rad: Sequence[float]) -> None:
        """The chain's latest set-points (thread-safe)."""
        with self._lock:
            self._rpm, self._azimuth = list(rpm), list(azimuth_rad)
            self._given_at = time.monotonic()
        self._wake.set()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        self._thread.join(5.0)

    # --- the exchange -----------------------------------------------------------------------------
    def _setpoints(self, now: float) -> tuple[list[float], list[float], str]:
        with self._lock:
            rpm, az, age = list(self._rpm), list(self._azimuth), now - self._given_at
        why = ""
        if age > self.link.setpoint_timeout_s:
            why = f"no set-points from the chain for {self.link.setpoint_timeout_s:g} s: zero rpm"
        else:
            try:
                encode_setpoints(self.map, rpm, az)
            except NonFinite as exc:
                why = f"set-point rejected ({exc}): zero rpm"
        if why:
            rpm = [0.0] * len(rpm)
            az = [a if math.isfinite(a) else 0.0 for a in az]
        return rpm, az, why

    def _open(self) -> bool:
        if self._client is None:
            self._client = make_client(self.link)
        if not self._client.connected and not self._client.connect():
            return False
        return True

    def _exchange(self, rpm: list[float], az: list[float]) -> tuple[list[float], list[float], list[int]] | None:
        m, dev = self.map, self.link.device_id
        self._heartbeat = (self._heartbeat + 1) % HEARTBEAT_MODULUS
        values = encode_setpoints(m, rpm, az)
        try:
            if not self._open():
                raise ConnectionError(f"cannot open the line ({self.link.transport})")
            if m.contiguous():
                replies = [self._client.write_registers(m.heartbeat, [self._heartbeat, *values], device_id=dev)]
            else:
                replies = [self._client.write_registers(m.heartbeat, [self._heartbeat], device_id=dev),
                           self._client.write_registers(m.setpoints, values, device_id=dev)]
            read = self._client.read_input_registers(m.feedback, count=m.feedback_count, device_id=dev)
            if any(r.isError() for r in (*replies, read)) or len(read.registers) != m.feedback_count:
                raise ModbusException(f"ACS refused the request: {read if read.isError() else replies}")
        except (ModbusException, OSError) as exc:
            if not self._failing:  # once per episode, not ten lines a second
                self.on_event(f"ACS: {type(exc).__name__}: {exc}; FAULT_COMM on every drive until it answers", False)
            self._failing += 1
            self._client.close()
            return None
        if self._failing:
            self.on_event(f"ACS answering again after {self._failing} failed cycles", True)
            self._failing = 0
        return decode_feedback(m, read.registers)

    def _cycle(self) -> None:
        rpm, az, why = self._setpoints(time.monotonic())
        if why != self._why_zero and self._given_at > -math.inf:  # before the first set-points: zero, quietly
            self._why_zero = why
            self.on_event(why or "set-points from the chain again", not why)
        got = self._exchange(rpm, az)
        self.cycles += 1
        n = len(self.map.thrusters)
        if got is None:
            self.failed_cycles += 1
            self.on_feedback([float("nan")] * n, [float("nan")] * n, [FAULT_COMM] * n, False)
        else:
            self.on_feedback(*got, True)

    def _run(self) -> None:
        fallback = FALLBACK_PERIODS / self.link.rate_hz
        while not self._stop.is_set():
            self._wake.clear()
            try:
                self._cycle()
            except Exception as exc:  # a sink that fails (a node shutting down) must not end the link:
                print(f"acs link: {type(exc).__name__}: {exc}", file=sys.stderr)  # its last write is zero rpm
            self._wake.wait(fallback)
        with self._lock:
            self._given_at = -float("inf")
        azimuth = self._setpoints(time.monotonic())[1]
        for _ in range(STOP_ATTEMPTS):  # the last word to the drives: zero rpm, azimuths held
            if self._exchange([0.0] * len(self.map.thrusters), azimuth) is not None:
                break
        if self._client is not None:
            self._client.close()
