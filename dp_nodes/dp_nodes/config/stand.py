"""The stand file (``config/stand.yaml``): the real stand's links, read into frozen dataclasses.

Every error is an :class:`~static_tool.errors.InputError` naming the file, the field and the value.
"""

from __future__ import annotations

import ipaddress
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from static_tool.fields import FieldReader, read_yaml

from ..stand.acs_map import AcsMap
from ..stand.qtm_frames import FrameTransform
from .fields import vector

STAND_FILE = Path(__file__).with_name("stand.yaml")


@dataclass(frozen=True)
class QtmLink:
    """How the qualisys node reaches QTM and reads its frames."""

    host: str
    port: int
    protocol_version: str
    body: str
    rate_hz: float
    stale_s: float
    max_residual_m: float
    timeout_s: float
    reconnect_s: float
    transform: FrameTransform


@dataclass(frozen=True)
class SerialLine:
    device: str
    baudrate: int
    parity: str
    stopbits: int
    bytesize: int


@dataclass(frozen=True)
class AcsLink:
    """How the actuator bridge reaches the ACS: the line, the exchange's timing and the map."""

    transport: str                # "rtu" or "tcp"
    serial: SerialLine
    host: str
    port: int
    device_id: int
    rate_hz: float
    timeout_s: float
    setpoint_timeout_s: float
    map: AcsMap


@dataclass(frozen=True)
class StandConfig:
    source: str
    qualisys: QtmLink
    acs: AcsLink | None


_QTM = {"host", "port", "protocol_version", "body", "rate_hz", "stale_s", "max_residual_m", "timeout_s",
        "reconnect_s", "transform"}
_TRANSFORM = {"qtm_origin_m", "qtm_yaw_deg", "body_offset_m", "body_yaw_deg"}


def _host(r: FieldReader, m: dict[str, Any], where: str) -> str:
    host = r.text(m, "host", where)
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if not all(part and part.replace("-", "").isalnum() for part in host.split(".")):
            raise r.fail(f"{where}.host", host, "expected an IP address or a host name") from None
    return host


def _port(r: FieldReader, m: dict[str, Any], key: str, where: str, default: int) -> int:
    value = r.number(m, key, where, default=default, positive=True)
    if value != int(value) or value > 65535:
        raise r.fail(f"{where}.{key}", m.get(key), "expected a TCP port, 1-65535")
    return int(value)


def _transform(r: FieldReader, raw: object, where: str) -> FrameTransform:
    m = r.section(raw, where, _TRANSFORM)
    o = vector(r, m, "qtm_origin_m", where, 2, default=0.0)
    b = vector(r, m, "body_offset_m", where, 2, default=0.0)
    return FrameTransform((float(o[0]), float(o[1])), math.radians(r.number(m, "qtm_yaw_deg", where, default=0.0)),
                          (float(b[0]), float(b[1])), math.radians(r.number(m, "body_yaw_deg", where, default=0.0)))


def _qualisys(r: FieldReader, raw: object) -> QtmLink:
    where = "qualisys"
    m = r.section(raw, where, _QTM)
    version = m.get("protocol_version", "1.25")
    if not isinstance(version, (str, int, float)) or not str(version).replace(".", "", 1).isdigit():
        raise r.fail(f"{where}.protocol_version", version, 'expected a version such as "1.25"')
    return QtmLink(
        host=_host(r, m, where), port=_port(r, m, "port", where, 22223), protocol_version=str(version),
        body=r.text(m, "body", where),
        rate_hz=r.number(m, "rate_hz", where, default=10.0, positive=True),
        stale_s=r.number(m, "stale_s", where, default=0.3, positive=True),
        max_residual_m=r.number(m, "max_residual_m", where, default=0.005, positive=True),
        timeout_s=r.number(m, "timeout_s", where, default=2.0, positive=True),
        reconnect_s=r.number(m, "reconnect_s", where, default=1.0, positive=True),
        transform=_transform(r, m.get("transform"), f"{where}.transform"))


_ACS = {"transport", "serial", "host", "port", "device_id", "rate_hz", "timeout_s", "setpoint_timeout_s", "registers",
        "thrusters", "rpm_per_count", "azimuth_deg_per_count", "rpm_limit"}
_SERIAL = {"device", "baudrate", "parity", "stopbits", "bytesize"}


def _integer(r: FieldReader, m: dict[str, Any], key: str, where: str, default: int, low: int, high: int) -> int:
    value = r.number(m, key, where, default=default)
    if value != int(value) or not low <= value <= high:
        raise r.fail(f"{where}.{key}", m.get(key), f"expected a whole number, {low}-{high}")
    return int(value)


def _serial(r: FieldReader, raw: object, where: str) -> SerialLine:
    m = r.section(raw, where, _SERIAL)
    return SerialLine(r.text(m, "device", where, default="/dev/ttyUSB0"),
                      _integer(r, m, "baudrate", where, 19200, 300, 4_000_000),
                      r.choice(m, "parity", where, ("N", "E", "O"), default="N"),
                      _integer(r, m, "stopbits", where, 1, 1, 2), _integer(r, m, "bytesize", where, 8, 7, 8))


def _acs(r: FieldReader, raw: object) -> AcsLink:
    where = "acs"
    m = r.section(raw, where, _ACS)
    regs = r.section(m.get("registers"), f"{where}.registers", {"heartbeat", "setpoints", "feedback"})
    names = r.items(m, "thrusters", where, required=True)
    if not names or not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(names):
        raise r.fail(f"{where}.thrusters", names, "expected the thrusters' names, each once")
    heartbeat = _integer(r, regs, "heartbeat", f"{where}.registers", 0, 0, 65535)
    setpoints = _integer(r, regs, "setpoints", f"{where}.registers", 1, 0, 65535 - 2 * len(names))
    if setpoints <= heartbeat < setpoints + 2 * len(names):
        raise r.fail(f"{where}.registers.heartbeat", heartbeat, "lies among the set-point registers")
    acs_map = AcsMap(tuple(names), heartbeat, setpoints,
                     _integer(r, regs, "feedback", f"{where}.registers", 0, 0, 65535 - 3 * len(names)),
                     r.number(m, "rpm_per_count", where, default=1.0, positive=True),
                     r.number(m, "azimuth_deg_per_count", where, default=0.1, positive=True),
                     r.number(m, "rpm_limit", where, default=1500.0, positive=True))
    rate = r.number(m, "rate_hz", where, default=10.0, positive=True)
    timeout = r.number(m, "timeout_s", where, default=0.03, positive=True)
    if timeout >= 1.0 / rate:
        raise r.fail(f"{where}.timeout_s", timeout, f"must be shorter than the cycle (1/rate_hz = {1.0 / rate:g} s)")
    return AcsLink(r.choice(m, "transport", where, ("rtu", "tcp")), _serial(r, m.get("serial"), f"{where}.serial"),
                   _host(r, m, where) if "host" in m else "127.0.0.1", _port(r, m, "port", where, 502),
                   _integer(r, m, "device_id", where, 1, 0, 247), rate, timeout,
                   r.number(m, "setpoint_timeout_s", where, default=0.5, positive=True), acs_map)


def load_stand(path: str | Path = STAND_FILE) -> StandConfig:
    """Read and validate a stand file; raises :class:`InputError` naming file, field and value."""
    raw, source = read_yaml(path)
    r = FieldReader(source)
    top = r.mapping(raw, "<top>")
    r.check_keys(top, "", {"qualisys", "acs"})
    if "qualisys" not in top:
        raise r.fail("qualisys", "<missing>", "required section is missing")
    return StandConfig(source, _qualisys(r, top["qualisys"]), _acs(r, top["acs"]) if "acs" in top else None)
