"""A QTM real-time protocol server (TCP, little endian) for tests and the emulated stand.

Built from the protocol's public documentation (Qualisys, "QTM Real-time Server Protocol",
version 1.25), the part a 6-DOF client uses: every packet is ``[size u32][type u32][payload]``
(size counts the 8-byte header); on connection the server sends the command string
"QTM RT Interface connected"; the client's commands (type 1, NUL-terminated, case-insensitive)
are answered in order:

- ``Version 1.25`` → "Version set to 1.25";  ``QTMVersion``, ``ByteOrder``: their strings;
- ``GetState`` → an event packet (type 6, one byte: 3 "capture started" while streaming, 1 otherwise);
- ``GetParameters 6D|All`` → an XML packet (type 2) naming the rigid bodies (``The_6D/Body/Name``);
- ``StreamFrames Frequency:n|AllFrames|FrequencyDivisor:n COMPONENTS`` → data packets (type 3)
  from then on; ``StreamFrames Stop`` ends them (no answer);  ``GetCurrentFrame COMPONENTS`` → one;
- anything else → an error packet (type 0) "Parse error".

A data packet: timestamp i64 [µs], frame number u32, component count u32, then per component
size u32 (with its 8-byte header), type u32 and its data. 6DEuler (type 6) and 6DEulerRes
(type 12): body count i32, 2D drop rate u16, out-of-sync rate u16, and per body position 3×f32
[mm], Euler angles 3×f32 [deg] (and the residual f32 [mm]). An untracked body is NaN.

The camera runs at ``camera_hz`` whether or not anybody listens: the frame counter and the
timestamp advance with it, so dropped frames show as gaps, as on the stand. Faults on command
(thread-safe): :meth:`QtmEmulator.drop` (frames not sent), :meth:`~QtmEmulator.untrack` (NaN
pose), :meth:`~QtmEmulator.bad_residual` (a poor marker fit), :meth:`~QtmEmulator.stall`
(nothing sent for a while), :meth:`~QtmEmulator.disconnect` (every client dropped) and
:meth:`~QtmEmulator.refuse` (no new connections for a while).

It binds 127.0.0.1 only.
"""

from __future__ import annotations

import asyncio
import math
import struct
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

from .server_thread import ServerThread

LOOPBACK = "127.0.0.1"

_HEADER = struct.Struct("<II")
_DATA = struct.Struct("<qII")
_COMPONENT = struct.Struct("<II")
_BODIES = struct.Struct("<iHH")
_POS_EULER = struct.Struct("<6f")
_POS_EULER_RES = struct.Struct("<7f")

ERROR, COMMAND, XML, DATA, NO_MORE_DATA, EVENT = 0, 1, 2, 3, 4, 6
EVENT_CONNECTED, EVENT_CAPTURE_STARTED = 1, 3
COMPONENTS = {"6deuler": 6, "6deulerres": 12}


@dataclass(frozen=True)
class BodyPose:
    """One rigid body as QTM measures it: position [mm], Euler angles a1/a2/a3 [deg] (QTM's
    standard: about x, y, z), mean marker residual [mm]."""

    position_mm: tuple[float, float, float]
    euler_deg: tuple[float, float, float]
    residual_mm: float = 0.5


#: What the camera sees at camera time t [s]: one pose per body of :attr:`QtmEmulator.bodies`.
PoseSource = Callable[[float], list[BodyPose]]


def packet(kind: int, payload: bytes) -> bytes:
    return _HEADER.pack(_HEADER.size + len(payload), kind) + payload


def text_packet(kind: int, text: str) -> bytes:
    return packet(kind, text.encode() + b"\0")


def data_packet(timestamp_us: int, frame: int, components: list[str], poses: list[BodyPose]) -> bytes:
    parts = []
    for name in components:
        kind = COMPONENTS[name]
        body = bytearray(_BODIES.pack(len(poses), 0, 0))
        for p in poses:
            if kind == 12:
                body += _POS_EULER_RES.pack(*p.position_mm, *p.euler_deg, p.residual_mm)
            else:
                body += _POS_EULER.pack(*p.position_mm, *p.euler_deg)
        parts.append(_COMPONENT.pack(_COMPONENT.size + len(body), kind) + bytes(body))
    return packet(DATA, _DATA.pack(timestamp_us, frame, len(parts)) + b"".join(parts))


def parameters_xml(bodies: tuple[str, ...], camera_hz: float) -> str:
    names = "".join(f"<Body><Name>{n}</Name><Color R=\"255\" G=\"0\" B=\"0\"/></Body>" for n in bodies)
    return (f"<QTM_Parameters_Ver_1.25><General><Frequency>{camera_hz:g}</Frequency></General>"
            f"<The_6D><Bodies>{len(bodies)}</Bodies>{names}</The_6D></QTM_Parameters_Ver_1.25>")


class _Client:
    def __init__(self, writer: asyncio.StreamWriter) -> None:
        self.writer = writer
        self.components: list[str] = []
        self.divisor = 0  # 0: not streaming; n: every n-th camera frame

    def send(self, data: bytes) -> None:
        if not self.writer.is_closing():
            self.writer.write(data)


class QtmEmulator(ServerThread):
    """The server, in a thread of its own with its own event loop (:meth:`start` / :meth:`stop`)."""

    thread_name = "QTM emulator"

    def __init__(self, pose_source: PoseSource, bodies: tuple[str, ...] = ("MSV",), *, camera_hz: float = 100.0,
                 port: int = 0, version: str = "2023.1 (dp-stand emulator)") -> None:
        self.pose_source = pose_source
        self.bodies = bodies
        self.camera_hz = camera_hz
        self.version = version
        super().__init__(port)
        self._lock = threading.Lock()
        self._drop = self._untrack = self._bad_residual = 0
        self._stall_until = self._refuse_until = 0.0
        self._clients: list[_Client] = []
        self.frame = 0
        self.frames_sent = 0
        self.sent_ns: list[tuple[int, int]] = []  # (frame number, wall clock [ns]) of each frame sent
        self.connections = 0
        self.commands: list[str] = []

    # --- faults -----------------------------------------------------------------------------------
    def drop(self, frames: int) -> None:
        """The next ``frames`` camera frames are not sent (the counter still advances)."""
        with self._lock:
            self._drop += frames

    def untrack(self, frames: int) -> None:
        """The next ``frames`` frames carry NaN for every body (markers lost)."""
        with self._lock:
            self._untrack += frames

    def bad_residual(self, frames: int) -> None:
        """The next ``frames`` frames carry a finite pose with a 50 mm residual (a poor fit)."""
        with self._lock:
            self._bad_residual += frames

    def stall(self, seconds: float) -> None:
        """Nothing is sent for ``seconds`` (QTM busy); the camera keeps counting."""
        with self._lock:
            self._stall_until = time.monotonic() + seconds

    def refuse(self, seconds: float) -> None:
        """New connections are closed at once for ``seconds`` (QTM restarting)."""
        with self._lock:
            self._refuse_until = time.monotonic() + seconds

    def disconnect(self) -> None:
        """Every client's connection is closed now."""
        self._loop.call_soon_threadsafe(self._close_all)

    def streaming_clients(self) -> int:
        return sum(c.divisor > 0 for c in list(self._clients))

    # --- server -----------------------------------------------------------------------------------
    def _close_all(self) -> None:
        for c in list(self._clients):
            c.writer.close()
        self._clients.clear()

    async def _open(self) -> Callable[[], Awaitable[None]]:
        server = await asyncio.start_server(self._serve, LOOPBACK, self._port)
        self._port = server.sockets[0].getsockname()[1]
        self._loop.create_task(self._camera())

        async def close() -> None:
            server.close()
            self._close_all()
            await server.wait_closed()

        return close

    async def _camera(self) -> None:
        period = 1.0 / self.camera_hz
        t0 = time.monotonic()
        while True:
            self.frame += 1
            due = t0 + self.frame * period
            await asyncio.sleep(max(0.0, due - time.monotonic()))
            self._tick(self.frame, (self.frame - 1) * period)

    def _tick(self, frame: int, camera_s: float) -> None:
        streaming = [c for c in self._clients if c.divisor and frame % c.divisor == 0]
        if not streaming:
            return
        with self._lock:
            if time.monotonic() < self._stall_until:
                return
            if self._drop:
                self._drop -= 1
                return
            untracked, bad = self._untrack > 0, self._untrack == 0 and self._bad_residual > 0
            self._untrack -= untracked
            self._bad_residual -= bad
        poses = self.pose_source(camera_s)
        if untracked:
            poses = [BodyPose((math.nan,) * 3, (math.nan,) * 3, math.nan) for _ in poses]
        elif bad:
            poses = [BodyPose(p.position_mm, p.euler_deg, 50.0) for p in poses]
        # the time before the send: taken after it, a thread switch in between can put it after the
        # chain's answer to this very frame (bench/live_loop.py would count a missed period)
        self.sent_ns.append((frame, time.time_ns()))
        for c in streaming:
            c.send(data_packet(round(camera_s * 1e6), frame, c.components, poses))
            self.frames_sent += 1

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        with self._lock:
            refused = time.monotonic() < self._refuse_until
        if refused:
            writer.close()
            return
        client = _Client(writer)
        self._clients.append(client)
        self.connections += 1
        client.send(text_packet(COMMAND, "QTM RT Interface connected"))
        try:
            while True:
                size, kind = _HEADER.unpack(await reader.readexactly(_HEADER.size))
                payload = await reader.readexactly(size - _HEADER.size)
                if kind == COMMAND:
                    self._command(client, payload.rstrip(b"\0").decode(errors="replace").strip())
                else:
                    client.send(text_packet(ERROR, "Command parse error"))
                await writer.drain()
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            if client in self._clients:
                self._clients.remove(client)
            writer.close()

    def _command(self, client: _Client, text: str) -> None:
        self.commands.append(text)
        words = text.split()
        verb = words[0].lower() if words else ""
        args = [w.lower() for w in words[1:]]
        if verb == "version" and args:
            client.send(text_packet(COMMAND, f"Version set to {words[1]}"))
        elif verb == "qtmversion":
            client.send(text_packet(COMMAND, f"QTM Version is {self.version}"))
        elif verb == "byteorder":
            client.send(text_packet(COMMAND, "Byte order is little endian"))
        elif verb == "getstate":
            client.send(packet(EVENT, bytes([EVENT_CAPTURE_STARTED if client.divisor else EVENT_CONNECTED])))
        elif verb == "getparameters" and args and set(args) <= {"6d", "all", "general"}:
            client.send(text_packet(XML, parameters_xml(self.bodies, self.camera_hz)))
        elif verb == "streamframes" and args == ["stop"]:
            client.divisor = 0
        elif verb == "streamframes" and len(args) >= 2 and self._stream(client, args[0], args[1:]):
            pass
        elif verb == "getcurrentframe" and args and all(a in COMPONENTS for a in args):
            client.send(data_packet(round((self.frame - 1) / self.camera_hz * 1e6), self.frame, args,
                                    self.pose_source((self.frame - 1) / self.camera_hz)))
        else:
            client.send(text_packet(ERROR, "Parse error"))

    def _stream(self, client: _Client, rate: str, components: list[str]) -> bool:
        if not all(c in COMPONENTS for c in components):
            return False
        kind, _, value = rate.partition(":")
        try:
            if kind == "allframes":
                divisor = 1
            elif kind == "frequency":
                divisor = max(1, round(self.camera_hz / float(value)))
            elif kind == "frequencydivisor":
                divisor = max(1, int(value))
            else:
                return False
        except ValueError:
            return False
        client.components = components
        client.divisor = divisor
        return True


def still(position_mm: tuple[float, float, float] = (0.0, 0.0, 0.0), yaw_deg: float = 0.0) -> PoseSource:
    """A pose source for one body at rest."""
    pose = [BodyPose(position_mm, (0.0, 0.0, yaw_deg))]
    return lambda _t: pose
