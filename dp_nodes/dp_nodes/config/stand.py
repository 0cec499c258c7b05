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
class StandConfig:
    source: str
    qualisys: QtmLink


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


def load_stand(path: str | Path = STAND_FILE) -> StandConfig:
    """Read and validate a stand file; raises :class:`InputError` naming file, field and value."""
    raw, source = read_yaml(path)
    r = FieldReader(source)
    top = r.mapping(raw, "<top>")
    r.check_keys(top, "", {"qualisys"})
    if "qualisys" not in top:
        raise r.fail("qualisys", "<missing>", "required section is missing")
    return StandConfig(source, _qualisys(r, top["qualisys"]))
