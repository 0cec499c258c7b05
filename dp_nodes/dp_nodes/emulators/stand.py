"""The emulated stand: the model in the tank behind an emulated QTM and an emulated ACS.

One process (``python -m dp_nodes.emulators.stand``), started by ``./dp run --profile
stand-emulated`` before the nodes: the scenario's vessel in its environment (sim_plant, imposed
mode) is moved, in real time at the plant's step, by the emulated drives' actual rpm and azimuth
(:mod:`.acs_server`, their first-order dynamics from the vessel file); the QTM emulator
(:mod:`.qtm_server`) reports its pose through the stand file's transform with the scenario's
mocap noise (seeded) and its marker losses (``qualisys.outages_s``, timed from the first frame
streamed), its drive faults (``drive_faults``) and link faults (``emulated_stand``: QTM
disconnects, ACS silences), on the same clock.
Both serve on 127.0.0.1 on free ports; the stand file the nodes are given
(``--out``) is the template's with those ports, the ACS on Modbus TCP. It runs until SIGINT or
SIGTERM, and then writes beside that file ``emulated_stand.json``: the wall-clock time of every
frame QTM sent and of every set-point write the ACS took (bench/live_loop.py's latencies), and of
each trip of the ACS's watchdog.

The nodes then run exactly as on the real stand: the same ``--stand`` backends, wall-clock time.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from static_tool.fields import dump_yaml

from ..config.scenario import Scenario, load_scenario
from ..config.stand import STAND_FILE, StandConfig, load_stand
from ..loop.runners import PlantRunner
from ..stand.qtm_frames import qtm_of_pose
from .acs_server import AcsEmulator, DriveModel
from .qtm_server import BodyPose, QtmEmulator

TIMING_FILE = "emulated_stand.json"
#: The emulated cameras' rate [Hz] (the node streams every tenth frame at 10 Hz).
CAMERA_HZ = 100.0
#: The ACS's watchdog: drives to zero when the heartbeat has not moved for this long [s].
WATCHDOG_S = 1.0


class EmulatedStand:
    def __init__(self, scenario: Scenario, stand: StandConfig, *, dt_s: float = 0.05) -> None:
        if stand.acs is None:
            raise ValueError(f"{stand.source}: acs = <missing>: the emulated stand needs an acs section")
        self.scenario = scenario
        self.stand = stand
        self.dt_s = dt_s
        self.plant = PlantRunner(scenario, dt_s, mode="imposed")
        names = scenario.thruster_names
        acs_map = stand.acs.map
        self.to_vessel = [acs_map.thrusters.index(n) for n in names]  # vessel index → map slot
        p = self.plant.model.thrusters
        drives = [DriveModel(float(p.rpm_time_constant_s[i]), float(p.rpm_rate_rpm_s[i]),
                             math.degrees(float(p.azimuth_rate_rad_s[i]))) for i in (names.index(n) for n in acs_map.thrusters)]
        self.acs = AcsEmulator(acs_map, drives, device_id=stand.acs.device_id, watchdog_s=WATCHDOG_S)
        self.rng = np.random.default_rng([scenario.seed, 7])
        q = scenario.qualisys
        self.noise = (q.position_noise_m, q.heading_noise_rad)
        self._lock = threading.Lock()
        self._eta = tuple(float(v) for v in self.plant.pose())
        self._first_s: float | None = None
        ef = scenario.emulated_stand
        events: list[tuple[float, Callable[[], None]]] = [
            *((f.at_s, partial(self.acs.fault, f.thruster)) for f in scenario.drive_faults),
            *((at, self._disconnect) for at in ef.qtm_disconnects_s),
            *((at, partial(self.acs.silence, seconds)) for at, seconds in ef.acs_silences_s)]
        self._events = sorted(events, key=lambda e: e[0])
        self.qtm = QtmEmulator(self._pose, bodies=(stand.qualisys.body,), camera_hz=CAMERA_HZ)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._physics, name="stand-physics", daemon=True)

    def _pose(self, camera_s: float) -> list[BodyPose]:
        if self._first_s is None:
            self._first_s = camera_s  # the first frame streamed: the run's start, near enough
        run_s = camera_s - self._first_s
        while self._events and self._events[0][0] <= run_s:  # the scenario's drive and link faults
            self._events.pop(0)[1]()
        if any(a <= run_s < b for a, b in self.scenario.qualisys.outages_s):  # the scenario's marker losses
            return [BodyPose((math.nan,) * 3, (math.nan,) * 3, math.nan)]
        with self._lock:
            x, y, psi = self._eta
        (xq, yq), yaw = qtm_of_pose(x + self.noise[0] * self.rng.standard_normal(),
                                    y + self.noise[0] * self.rng.standard_normal(),
                                    psi + self.noise[1] * self.rng.standard_normal(), self.stand.qualisys.transform)
        return [BodyPose((xq, yq, 0.0), (0.0, 0.0, yaw), 0.3)]

    def _disconnect(self) -> None:
        self.qtm.disconnect()

    def _physics(self) -> None:
        due = time.monotonic()
        while not self._stop.is_set():
            rpm, az = self.acs.actual()
            self.plant.step(np.array([rpm[k] for k in self.to_vessel]), np.array([az[k] for k in self.to_vessel]))
            with self._lock:
                self._eta = tuple(float(v) for v in self.plant.pose())
            due += self.dt_s
            if time.monotonic() - due > 1.0:  # fell a second behind (machine stalled): do not race to catch up
                due = time.monotonic()
            self._stop.wait(max(0.0, due - time.monotonic()))

    def start(self) -> EmulatedStand:
        self.acs.start()
        self.qtm.start()
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.qtm.stop()
        self.acs.stop()

    def stand_file(self, template: Path) -> str:
        """The template stand file with the emulators' addresses (the ACS on Modbus TCP)."""
        from static_tool.fields import read_yaml

        raw, _ = read_yaml(template)
        assert isinstance(raw, dict)
        raw = dict(raw)
        raw["qualisys"] = {**raw["qualisys"], "host": "127.0.0.1", "port": self.qtm.port}
        raw["acs"] = {**raw["acs"], "transport": "tcp", "host": "127.0.0.1", "port": self.acs.port}
        return "# written by dp_nodes.emulators.stand: the emulated stand's addresses\n" + dump_yaml(raw)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="the emulated stand (QTM and ACS emulators with the vessel behind them)")
    p.add_argument("--scenario", required=True, type=Path)
    p.add_argument("--stand", type=Path, default=STAND_FILE, help="the stand file to emulate (template)")
    p.add_argument("--out", required=True, type=Path, help="where to write the stand file with the emulators' ports")
    args = p.parse_args(argv)
    stopping = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopping.set())
    try:
        em = EmulatedStand(load_scenario(args.scenario), load_stand(args.stand)).start()
    except Exception as exc:  # one line first, as the nodes do
        print(f"dp stand emulator: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    try:
        tmp = args.out.with_suffix(".tmp")
        tmp.write_text(em.stand_file(args.stand), encoding="utf-8")
        tmp.replace(args.out)  # whole or not at all: the runner waits for it
        print(f"dp stand emulator: QTM on 127.0.0.1:{em.qtm.port}, ACS (Modbus TCP) on 127.0.0.1:{em.acs.port}",
              file=sys.stderr, flush=True)
        stopping.wait()
    finally:
        em.stop()
    timing = {"frames_sent": em.qtm.sent_ns, "acs_writes_ns": em.acs.write_ns, "acs_watchdog_trips_ns": em.acs.trips_ns,
              "qtm": f"127.0.0.1:{em.qtm.port}", "acs": f"127.0.0.1:{em.acs.port}"}
    args.out.with_name(TIMING_FILE).write_text(json.dumps(timing), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(None if len(sys.argv) > 1 else ["--help"]))
