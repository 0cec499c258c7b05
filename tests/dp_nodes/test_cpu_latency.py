"""The CPU wake-up latency request of real-time runs: the value written, held while open, and a
refusal reported instead of raised."""

from __future__ import annotations

import os
import struct
from pathlib import Path

from dp_nodes.launch.cpu_latency import CpuLatencyRequest


def test_the_request_is_written_and_held_until_released(tmp_path: Path) -> None:
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    with CpuLatencyRequest(0, str(device)) as req:
        assert req.held and req.status == "held at 0 us"
        fd = req._fd
        assert fd is not None and os.fstat(fd).st_ino == device.stat().st_ino
    assert not req.held and req._fd is None
    assert struct.unpack("i", device.read_bytes()) == (0,)


def test_a_missing_device_is_reported_not_raised(tmp_path: Path) -> None:
    req = CpuLatencyRequest(0, str(tmp_path / "absent")).acquire()
    assert not req.held and req.status.startswith("refused:") and "absent" in req.status
    req.release()
    assert CpuLatencyRequest().status == "not requested"
