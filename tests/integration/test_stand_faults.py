"""The whole stand profile against both emulators, with the faults a stand run meets staged by the
scenario: a 0.5-s marker loss (QTM sends NaN: published invalid, never passed on as numbers), a
QTM disconnect (invalid frames while it lasts, the link's alarm raised and cleared, frames again),
and an ACS that stops answering for half a second (a Modbus timeout: FAULT_COMM on every drive,
the alarm raised and cleared). Every reaction is read from the bag, where its alarm is."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO, runner_env
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

pytestmark = pytest.mark.slow
OK, ERROR = 0, 2  # diagnostic_msgs/DiagnosticStatus levels, as the bag decoder gives them


def _stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_marker_loss_qtm_disconnect_and_modbus_timeout_each_give_their_reaction_and_alarm(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                           "--duration", "12", "--set", "qualisys.outages_s=[[2.0, 2.5]]",
                           "--set", "emulated_stand={qtm_disconnects_s: [5.0], acs_silences_s: [[8.0, 0.5]]}",
                           "--out", str(out), "--no-cpu-latency-request"],
                          capture_output=True, text=True, env=runner_env(), cwd=REPO, timeout=300)
    assert proc.returncode in (0, 1), proc.stderr
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        msgs: dict[str, list] = {}
        for _, ch, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            msgs.setdefault(ch.topic, []).append(m)
    pose, force, feedback = msgs["/qualisys/pose"], msgs["/control/force"], msgs["/acs/feedback"]
    alarms = [(s.name, s.level, s.message) for m in msgs["/stand/alarms"] for s in m.status]

    # the marker loss: frames invalid with NaN, never numbers; no force that is not finite
    invalid = [m for m in pose if not m.valid]
    assert sum(math.isnan(m.x_m) for m in invalid) == len(invalid) >= 4
    assert all(math.isfinite(v) for m in force for v in (m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z))

    # the QTM disconnect: raised, then streaming again, and valid frames after it
    lost = next(i for i, a in enumerate(alarms) if a[0] == "qualisys" and "connection lost" in a[2])
    assert alarms[lost][1] == ERROR and any(a[0] == "qualisys" and a[1] == OK and "streaming" in a[2]
                                              for a in alarms[lost:])
    t_lost = _stamp(next(m for m in msgs["/stand/alarms"] if "connection lost" in m.status[0].message))
    assert any(m.valid for m in pose if _stamp(m) > t_lost + 1.0)

    # the Modbus timeout: FAULT_COMM on every drive (rpm unknown), raised and cleared, answers again
    comm = [m for m in feedback if all(t.status & 512 for t in m.thrusters)]
    assert comm and all(all(math.isnan(t.rpm) for t in m.thrusters) for m in comm)
    acs = [a for a in alarms if a[0] == "acs"]
    raised = next(i for i, a in enumerate(acs) if a[2].startswith("ACS:"))
    assert acs[raised][1] == ERROR and any("answering again" in a[2] and a[1] == OK for a in acs[raised:])
    again = _stamp(next(m for m in msgs["/stand/alarms"] if "answering again" in m.status[0].message))
    after = [m for m in feedback if again < _stamp(m) < again + 2.0]  # (the run's end stops the emulator too)
    assert after and not any(t.status & 512 for m in after for t in m.thrusters)
    assert np.isfinite([t.rpm for m in after for t in m.thrusters]).all()
