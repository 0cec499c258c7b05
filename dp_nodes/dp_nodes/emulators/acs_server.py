"""An emulated actuator control system: a pymodbus server holding the stand file's register map,
with first-order drives behind it, for tests and the emulated stand.

The drives (per thruster, integrated exactly between requests): the rpm follows its set-point
as a first-order lag (``rpm_time_constant_s``) under a rate limit (``rpm_rate_rpm_s``); the
azimuth turns towards its set-point the short way at ``slew_deg_s``. The status word has
``STATUS_READY`` while the drive is healthy and ``STATUS_RUNNING`` while it turns.

The ACS's watchdog: when the heartbeat register has not changed for ``watchdog_s``, every drive
is set to zero rpm and carries ``FAULT_COMM`` until the heartbeat moves again (the bridge died
or the line broke: the model must not keep its last thrust).

Faults on command (thread-safe): :meth:`AcsEmulator.fault` (a drive fault: ``FAULT_DRIVE``, no
rpm) and :meth:`~AcsEmulator.clear`; :meth:`~AcsEmulator.silence` (no answers for a while: the
bridge's requests time out). Served over Modbus TCP on 127.0.0.1, or Modbus RTU on a serial
device -- in the tests one end of a :class:`PtyPair`, a software null-modem cable.
"""

from __future__ import annotations

import logging
import math
import os
import select
import threading
import time
import tty
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass

from pymodbus.server import ModbusSerialServer, ModbusTcpServer
from pymodbus.simulator import SimData, SimDevice
from pymodbus.simulator.simutils import DataType

from ..stand.acs_map import (
    FAULT_COMM,
    FAULT_DRIVE,
    STATUS_READY,
    STATUS_RUNNING,
    AcsMap,
    decode_setpoints,
    encode_feedback,
)
from .server_thread import ServerThread

LOOPBACK = "127.0.0.1"
# pymodbus logs a packet dump for every request it does not answer (silence()): the tests' logs
# would fill with what is on purpose
logging.getLogger("pymodbus").setLevel(logging.CRITICAL)
READ_HOLDING, READ_INPUT, WRITE_SINGLE, WRITE_MULTIPLE = 3, 4, 6, 16


@dataclass(frozen=True)
class DriveModel:
    """One drive's response: first-order rpm lag under a rate limit, azimuth slew rate."""

    rpm_time_constant_s: float = 0.2
    rpm_rate_rpm_s: float = 360.0
    slew_deg_s: float = 90.0


class _Drive:
    def __init__(self) -> None:
        self.rpm = self.azimuth = 0.0
        self.set_rpm = self.set_azimuth = 0.0
        self.fault = False

    def advance(self, dt: float, model: DriveModel, rpm_target: float) -> None:
        lag = (rpm_target - self.rpm) * -math.expm1(-dt / model.rpm_time_constant_s)
        cap = model.rpm_rate_rpm_s * dt
        self.rpm += max(-cap, min(cap, lag))
        turn = math.remainder(self.set_azimuth - self.azimuth, 2.0 * math.pi)
        step = math.radians(model.slew_deg_s) * dt
        self.azimuth = math.remainder(self.azimuth + max(-step, min(step, turn)), 2.0 * math.pi)


class AcsEmulator(ServerThread):
    """The server in a thread of its own (:meth:`start` / :meth:`stop`); ``serial_device`` for
    RTU, else TCP on 127.0.0.1 (``port`` 0: any free one, :attr:`port` after start)."""

    thread_name = "ACS emulator"

    def __init__(self, acs_map: AcsMap, drive: DriveModel | Sequence[DriveModel] = DriveModel(), *, device_id: int = 1,
                 watchdog_s: float = 1.0, port: int = 0, serial_device: str | None = None, baudrate: int = 19200) -> None:
        self.map = acs_map
        self.drives = [drive] * len(acs_map.thrusters) if isinstance(drive, DriveModel) else list(drive)
        self.device_id = device_id
        self.watchdog_s = watchdog_s
        self.serial_device = serial_device
        self.baudrate = baudrate
        super().__init__(port)
        self._lock = threading.Lock()
        self._drives = [_Drive() for _ in acs_map.thrusters]
        self._heartbeat: int | None = None
        self._heartbeat_at = time.monotonic()
        self._t = time.monotonic()
        self._was_tripped = False
        self.trips_ns: list[int] = []  # wall-clock time [ns] each time the watchdog tripped
        self._silent_until = 0.0
        self.writes = 0
        self.write_ns: list[int] = []  # wall clock [ns] of each set-point write
        self.reads = 0

    # --- what the drives do -----------------------------------------------------------------------
    def fault(self, name: str) -> None:
        with self._lock:
            self._drives[self.map.thrusters.index(name)].fault = True

    def clear(self, name: str) -> None:
        with self._lock:
            self._drives[self.map.thrusters.index(name)].fault = False

    def silence(self, seconds: float) -> None:
        """No answers for ``seconds``."""
        with self._lock:
            self._silent_until = time.monotonic() + seconds

    def actual(self) -> tuple[list[float], list[float]]:
        """The drives' rpm and azimuth [rad] now, in the map's order."""
        with self._lock:
            self._advance(time.monotonic())
            return [d.rpm for d in self._drives], [d.azimuth for d in self._drives]

    def watchdog_tripped(self) -> bool:
        with self._lock:
            return self._tripped(time.monotonic())

    def state(self) -> dict[str, dict[str, float | bool]]:
        """Per thruster: the set-point as received (rpm, azimuth [deg]) and the drive's state now."""
        with self._lock:
            self._advance(time.monotonic())
            return {n: {"set_rpm": d.set_rpm, "set_azimuth_deg": math.degrees(d.set_azimuth), "rpm": d.rpm,
                        "azimuth_deg": math.degrees(d.azimuth), "fault": d.fault}
                    for n, d in zip(self.map.thrusters, self._drives)}

    def _tripped(self, now: float) -> bool:
        return now - self._heartbeat_at > self.watchdog_s

    def _advance(self, now: float) -> None:
        dt, self._t = now - self._t, now
        tripped = self._tripped(now)
        if tripped and not self._was_tripped:
            self.trips_ns.append(time.time_ns())
        self._was_tripped = tripped
        for d, model in zip(self._drives, self.drives):
            d.advance(dt, model, 0.0 if (d.fault or tripped) else d.set_rpm)

    def _status(self, d: _Drive, tripped: bool) -> int:
        word = (0 if d.fault else STATUS_READY) | (STATUS_RUNNING if abs(d.rpm) > 0.5 else 0)
        return word | (FAULT_DRIVE if d.fault else 0) | (FAULT_COMM if tripped else 0)

    # --- the Modbus side --------------------------------------------------------------------------
    async def _action(self, function_code: int, start: int, address: int, count: int, current: list[int],
                      set_values: list[int] | list[bool] | None) -> None:
        now = time.monotonic()
        with self._lock:
            self._advance(now)
            if function_code in (WRITE_SINGLE, WRITE_MULTIPLE) and set_values is not None:
                self.writes += 1
                self.write_ns.append(time.time_ns())
                regs = {address + i: int(v) for i, v in enumerate(set_values)}
                hb = regs.get(self.map.heartbeat)
                if hb is not None and hb != self._heartbeat:
                    self._heartbeat, self._heartbeat_at = hb, now
                block = [regs.get(self.map.setpoints + i, current[self.map.setpoints + i - start])
                         for i in range(2 * len(self.map.thrusters))]
                for d, n, a in zip(self._drives, *decode_setpoints(self.map, block)):
                    d.set_rpm, d.set_azimuth = n, a
            elif function_code == READ_INPUT:
                self.reads += 1
                tripped = self._tripped(now)
                values = encode_feedback(self.map, [d.rpm for d in self._drives], [d.azimuth for d in self._drives],
                                         [self._status(d, tripped) for d in self._drives])
                for i, v in enumerate(values):
                    current[self.map.feedback + i - start] = v

    def _trace(self, sending: bool, data: bytes) -> bytes:
        if sending:
            with self._lock:
                if time.monotonic() < self._silent_until:
                    return b""
        return data

    def _device(self) -> SimDevice:
        holding = max(self.map.heartbeat + 1, self.map.setpoints + 2 * len(self.map.thrusters))
        bits = [SimData(0, count=16, values=False, datatype=DataType.BITS)]
        return SimDevice(id=self.device_id, action=self._action,
                         simdata=(bits, bits, [SimData(0, count=holding, values=0, datatype=DataType.REGISTERS)],
                                  [SimData(0, count=self.map.feedback + self.map.feedback_count, values=0,
                                           datatype=DataType.REGISTERS)]))

    async def _open(self) -> Callable[[], Awaitable[None]]:
        server: ModbusTcpServer | ModbusSerialServer
        if self.serial_device is not None:
            server = ModbusSerialServer(self._device(), port=self.serial_device, baudrate=self.baudrate,
                                        trace_packet=self._trace)
        else:
            server = ModbusTcpServer(self._device(), address=(LOOPBACK, self._port), trace_packet=self._trace)
        await server.serve_forever(background=True)
        if self.serial_device is None:
            self._port = server.transport.sockets[0].getsockname()[1]  # type: ignore[attr-defined]
        return server.shutdown


class PtyPair:
    """Two pseudo-terminals joined like a null-modem cable: bytes written to one's device come
    out of the other's. :attr:`a` and :attr:`b` are the device paths (for the server and the
    client); a thread copies between the two master ends until :meth:`close`."""

    def __init__(self) -> None:
        self._fds = [os.openpty() for _ in range(2)]
        for _master, slave in self._fds:
            tty.setraw(slave)
        self.a, self.b = (os.ttyname(slave) for _master, slave in self._fds)
        self._stop = os.pipe()
        self._thread = threading.Thread(target=self._relay, name="pty-null-modem", daemon=True)
        self._thread.start()

    def _relay(self) -> None:
        (ma, _), (mb, _) = self._fds
        other = {ma: mb, mb: ma}
        while True:
            ready, _, _ = select.select([ma, mb, self._stop[0]], [], [])
            if self._stop[0] in ready:
                return
            for fd in ready:
                try:
                    os.write(other[fd], os.read(fd, 4096))
                except OSError:
                    return

    def close(self) -> None:
        os.write(self._stop[1], b"x")
        self._thread.join(5.0)
        for master, slave in self._fds:
            os.close(master)
            os.close(slave)
        os.close(self._stop[0])
        os.close(self._stop[1])

    def __enter__(self) -> PtyPair:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
