"""The motion-capture client: frames of one rigid body from QTM, with Qualisys' own SDK (qtm-rt).

A session connects to the configured host (and no other), asks for the protocol version, reads
the 6-DOF parameters to find the rigid body's index by name, and streams
``frequency:<rate_hz> 6deulerres`` over TCP; each frame becomes a :class:`StandFrame`
(:func:`~.qtm_frames.frame_of_qtm`: pose in the DP's frames, or invalid with the reason). When
the connection is lost, refused, or a command is not answered within ``timeout_s``, the session
ends, ``on_event(text, False)`` says why, and a new one starts ``reconnect_s`` later, until
:meth:`stop`; ``on_event(text, True)`` when frames stream again (the alarm cleared).

The stand's 2016 software took the frames over UDP; qtm-rt streams over the TCP connection it
opened, which also tells a lost link from a quiet one.

The sessions run on an asyncio loop in a thread of their own; ``on_frame`` and ``on_event`` are
called from that thread.
"""

from __future__ import annotations

import asyncio
import threading
import xml.etree.ElementTree as ET
from collections.abc import Callable
from typing import Any

import qtm_rt

from ..config.stand import QtmLink
from .qtm_frames import StandFrame, frame_of_qtm, invalid_frame

COMPONENT = "6deulerres"


def body_index(parameters_xml: bytes | str, name: str) -> int | None:
    """The index of rigid body ``name`` among the 6-DOF bodies of QTM's parameters (``The_6D``:
    ``Body/Name`` from protocol 1.21, ``Name`` directly under it before), or None."""
    root = ET.fromstring(parameters_xml)
    six = root.find(".//The_6D")
    if six is None:
        return None
    names = [e.text or "" for e in six.findall("./Body/Name")] or [e.text or "" for e in six.findall("./Name")]
    return names.index(name) if name in names else None


def frame_of_packet(packet: Any, index: int, link: QtmLink) -> StandFrame:
    """The frame of body ``index`` in a qtm-rt packet with the 6DEulerRes component."""
    got = packet.get_6d_euler_residual()
    if got is None or index >= len(got[1]):
        return invalid_frame(packet.framenumber, packet.timestamp * 1e-6, "no body")
    position, euler, residual = got[1][index]
    return frame_of_qtm(packet.framenumber, packet.timestamp, (position.x, position.y, position.z),
                        (euler.a1, euler.a2, euler.a3), residual.residual, link.transform, link.max_residual_m)


class QtmStream:
    """Sessions with QTM in a background thread (module docstring)."""

    def __init__(self, link: QtmLink, on_frame: Callable[[StandFrame], None],
                 on_event: Callable[[str, bool], None] = lambda _text, _cleared: None) -> None:
        self.link = link
        self.on_frame = on_frame
        self.on_event = on_event
        self.sessions = 0
        self._loop = asyncio.new_event_loop()
        self._stopping: asyncio.Event | None = None
        self._thread = threading.Thread(target=self._run, name="qtm-client", daemon=True)

    def start(self) -> QtmStream:
        self._thread.start()
        return self

    @property
    def started(self) -> bool:
        return self._thread.ident is not None  # set once start() has run the thread

    def stop(self) -> None:
        """End the session (``streamframes stop``, then close) and the thread."""
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._request_stop)
            self._thread.join(self.link.timeout_s + 2.0)

    def _request_stop(self) -> None:
        if self._stopping is not None:
            self._stopping.set()

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._sessions())
        finally:
            self._loop.close()

    async def _sessions(self) -> None:
        self._stopping = asyncio.Event()
        while not self._stopping.is_set():
            why = await self._session()
            if self._stopping.is_set():
                break
            self.on_event(f"QTM {self.link.host}:{self.link.port}: {why}; reconnecting in {self.link.reconnect_s:g} s", False)
            try:
                await asyncio.wait_for(self._stopping.wait(), self.link.reconnect_s)
            except asyncio.TimeoutError:
                pass

    async def _session(self) -> str:
        """One connection, from connect to loss; returns why it ended."""
        assert self._stopping is not None
        lost = asyncio.Event()
        link = self.link
        try:
            conn = await asyncio.wait_for(
                qtm_rt.connect(link.host, link.port, version=link.protocol_version, timeout=link.timeout_s,
                               on_disconnect=lambda _exc: lost.set()), link.timeout_s)
        except asyncio.TimeoutError:
            return "no answer to connect"
        if conn is None:
            return "connection refused or version not accepted"
        self.sessions += 1
        try:
            index = body_index(await conn.get_parameters(["6d"]), link.body)
            if index is None:
                return f"no rigid body named {link.body!r} in the QTM project"
            self.on_event(f"QTM {link.host}:{link.port}: streaming {link.body!r} at {link.rate_hz:g} Hz", True)
            await conn.stream_frames(frames=f"frequency:{link.rate_hz:g}", components=[COMPONENT],
                                     on_packet=lambda p: self.on_frame(frame_of_packet(p, index, link)))
            stop_task = asyncio.ensure_future(self._stopping.wait())
            lost_task = asyncio.ensure_future(lost.wait())
            await asyncio.wait({stop_task, lost_task}, return_when=asyncio.FIRST_COMPLETED)
            stop_task.cancel()
            lost_task.cancel()
            if lost.is_set():
                return "connection lost"
            await conn.stream_frames_stop()
            return "stopped"
        except (asyncio.TimeoutError, qtm_rt.QRTCommandException, ET.ParseError, ConnectionError) as exc:
            return f"session failed ({type(exc).__name__}: {exc})"
        finally:
            if conn.has_transport():
                conn.disconnect()
