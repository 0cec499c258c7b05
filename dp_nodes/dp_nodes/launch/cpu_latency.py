"""Real-time runs: ask Linux to keep every CPU's wake-up latency at zero while the run lasts.

This is the kernel's PM QoS interface. While a process holds ``/dev/cpu_dma_latency`` open with a
32-bit value written to it, no CPU enters an idle state whose exit latency is longer than that
many µs. cyclictest and the usual real-time set-up guides do the same. Closing the file, or the
process ending, drops the request.

Why the stand needs it: the chain wakes from idle at 10 Hz for each motion-capture frame, and on
the project's machine (a KVM guest, haltpoll idle driver) code that ran 100 ms ago runs 5–20×
slower on a vCPU that has halted in between. With the request held, the idle vCPUs poll instead:
measurement → set-point p99 mostly 3.2–3.6 ms, against 3.9–4.9 ms without it (measured there;
bench/graph_speed.py prints both). The price is idle CPUs that spin during a real-time run.
"""

from __future__ import annotations

import os
import struct

DEVICE = "/dev/cpu_dma_latency"


class CpuLatencyRequest:
    """Hold a PM QoS CPU-latency request of ``latency_us`` while open (a context manager).

    ``status`` says what happened: ``"held at 0 us"``, or why not (no such device, not
    permitted); the run goes on either way.
    """

    def __init__(self, latency_us: int = 0, device: str = DEVICE) -> None:
        self.latency_us = int(latency_us)
        self.device = device
        self._fd: int | None = None
        self.status = "not requested"

    def acquire(self) -> CpuLatencyRequest:
        """Open the device and write the latency; on failure only :attr:`status` says why."""
        try:
            fd = os.open(self.device, os.O_WRONLY)
        except OSError as exc:
            self.status = f"refused: {self.device}: {exc.strerror or exc}"
            return self
        try:
            os.write(fd, struct.pack("i", self.latency_us))
        except OSError as exc:
            os.close(fd)
            self.status = f"refused: writing {self.device}: {exc.strerror or exc}"
            return self
        self._fd = fd
        self.status = f"held at {self.latency_us} us"
        return self

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> CpuLatencyRequest:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
