"""The stand file (dp_nodes.config.stand): the shipped one reads, and a bad one is refused in one
line naming the file, the field and the value."""

from __future__ import annotations

import pytest

from dp_nodes.config.stand import STAND_FILE, load_stand
from static_tool.errors import InputError


def test_the_shipped_stand_file_reads():
    stand = load_stand(STAND_FILE)
    q, a = stand.qualisys, stand.acs
    assert (q.host, q.port, q.body, q.rate_hz) == ("127.0.0.1", 22223, "MSV", 10.0)
    assert a is not None and a.map.thrusters == ("Thr1", "Thr2", "Thr3", "Thr4") and a.map.contiguous()


Q = "qualisys: {host: h, body: MSV}\n"


@pytest.mark.parametrize("text, field, value", [
    ("qualisys: {host: 127.0.0.1}\n", "qualisys.body", "<missing>"),
    ("qualisys: {host: 'a b', body: MSV}\n", "qualisys.host", "a b"),
    ("qualisys: {host: h, body: MSV, port: 70000}\n", "qualisys.port", "70000"),
    ("qualisys: {host: h, body: MSV, stale_s: 0}\n", "qualisys.stale_s", "0"),
    ("qualisys: {host: h, body: MSV, transform: {qtm_yaw_deg: x}}\n", "qualisys.transform.qtm_yaw_deg", "x"),
    ("qualisys: {host: h, body: MSV, transform: {body_offset_m: [1, 2, 3]}}\n", "qualisys.transform.body_offset_m", ""),
    ("qualisys: {host: h, body: MSV, rate: 10}\n", "qualisys.rate", "10"),
    ("qualisys: {host: h, body: MSV}\nmodbus: {}\n", "modbus", ""),
    (Q + "acs: {transport: rs485, thrusters: [Thr1]}\n", "acs.transport", "rs485"),
    (Q + "acs: {transport: tcp, thrusters: [Thr1, Thr1]}\n", "acs.thrusters", "Thr1"),
    (Q + "acs: {transport: tcp, thrusters: [Thr1], timeout_s: 0.1}\n", "acs.timeout_s", "0.1"),
    (Q + "acs: {transport: tcp, thrusters: [Thr1, Thr2], registers: {heartbeat: 3, setpoints: 1}}\n",
     "acs.registers.heartbeat", "3"),
    (Q + "acs: {transport: rtu, thrusters: [Thr1], serial: {parity: X}}\n", "acs.serial.parity", "X"),
])
def test_a_bad_stand_file_is_refused_naming_file_field_and_value(tmp_path, text, field, value):
    bad = tmp_path / "stand.yaml"
    bad.write_text(text)
    with pytest.raises(InputError) as err:
        load_stand(bad)
    line = str(err.value)
    assert str(bad) in line and field in line and value in line and "\n" not in line
