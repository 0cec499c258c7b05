"""The operator panel: a web page on 127.0.0.1 over the nodes' own services, topics and parameters.

``./dp run SCENARIO --panel [PORT]`` starts it with the run; ``./dp panel RUN_DIR`` attaches it to
a run going on. The page (:mod:`dp_nodes.panel.server`) shows the live pose, the observer's
estimate and velocities, the force, the rpm and azimuth set-points and feedback, the DP status and
footprint, the motion-capture statistics (:class:`~dp_nodes.panel.state.MocapStats`), every fault
and alarm, and a chosen signal's spectrum; its controls go where the stand's operator would send
them:

==================  ==========================================================================
DP on/off, manual   the controller's ``set_mode`` service
emergency stop      ``set_mode`` 3 (the controller latches it; the bridge zeroes the rpm)
reference           the controller's ``set_reference`` service (absolute, or a nudge)
manual rpm/azimuth  ``operator.manual`` (dp_msgs/ActuatorSetpoints), re-sent at 10 Hz while
                    engaged: the bridge takes it in manual mode
joystick            ``operator.joy`` (sensor_msgs/Joy), forwarded as the page sends it (10 Hz
                    while deflected): the controller's force in manual mode
gains               the controller's parameters ``pid.kp``/``pid.ki``/``pid.kd`` (SetParameters),
                    read back after each change
recording           the recorder's ``set_recording`` service (pause / resume)
==================  ==========================================================================

The node only reads topics and calls services: it is not part of the control chain, and with it
gone nothing else changes but that the manual set-points and joystick time out.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from typing import Any

import numpy as np
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.clock import Clock, ClockType

from ..panel.server import PanelServer
from ..panel.state import MODES, PanelState
from . import conversions as cv
from .node_common import DpNode, message_class, qos_profile, run_node

GAINS = ("pid.kp", "pid.ki", "pid.kd")
SERVICE_TIMEOUT_S = 3.0
MANUAL_PERIOD_S = 0.1


class PanelNode(DpNode):
    node_key = "panel"
    rclpy_executor = True  # service clients: rclpy's executor serves them

    def __init__(self, args) -> None:
        super().__init__(args)
        self.names = self.scenario.thruster_names
        self.view = PanelState(tuple(self.names))
        self.sub("pose", self.on_pose)
        self.sub("observer", self.on_observer)
        self.sub("control_force", self.on_force)
        self.sub("dp_status", self.on_status)
        self.sub("allocation", self.on_allocation)
        self.sub("setpoints", self.on_setpoints)
        self.sub("feedback", self.on_feedback)
        for e in (self.graph.events or {}).values():
            self.sub_topic(e.name, e.type, self.on_link_event, qos_profile(e.qos))
        s = self.graph.services
        self.clients_ = {k: self.create_client(message_class(s[k].type), s[k].name)
                         for k in ("set_mode", "set_reference", "set_recording") if k in s}
        self.get_gains = self.create_client(GetParameters, "/controller/get_parameters")
        self.set_gains = self.create_client(SetParameters, "/controller/set_parameters")
        op = self.graph.operator
        if op is None:
            raise SystemExit(f"{self.graph.source}: operator = <missing>: the panel needs the operator's topics")
        q = qos_profile(self.graph.topic("setpoints").qos)
        self.joy_pub = self.create_publisher(message_class(op.joy.type), op.joy.name, q)
        self.manual_pub = self.create_publisher(message_class(op.manual.type), op.manual.name, q)
        self.manual: tuple[np.ndarray, np.ndarray] | None = None  # engaged: (rpm, azimuth [rad])
        self.gains: dict[str, list[float]] = {}
        self.recording = True
        self.latest_ns = 0
        self.lock = threading.Lock()
        self.create_timer(MANUAL_PERIOD_S, self.resend_manual, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.server = PanelServer(self, args.panel_port).start()
        # the runner and the tests read this line for the address
        self.get_logger().info(f"panel on {self.server.url}")
        print(f"panel on {self.server.url}", flush=True)

    # --- topics → the page ------------------------------------------------------------------------
    def _t(self, msg: Any) -> float:
        t = cv.stamp_ns(msg)
        self.latest_ns = max(self.latest_ns, t)
        return t / 1e9

    def on_pose(self, m) -> None:
        self.view.pose(self._t(m), time.monotonic(), m.frame_number, m.camera_time_s, m.x_m, m.y_m, m.yaw_rad,
                       m.residual_m, m.valid)

    def on_observer(self, m) -> None:
        eta, nu, _, _ = cv.arrays_of_observer(m)
        self.view.observer(self._t(m), eta.tolist(), nu.tolist())

    def on_force(self, m) -> None:
        self.view.force(self._t(m), cv.tau_of_wrench(m).tolist())

    def on_status(self, m) -> None:
        self.view.status(self._t(m), m.mode, list(m.alarms), list(m.eta_reference), m.radius_m, m.radius_max_m,
                         m.heading_error_rad, m.within_limits)

    def on_allocation(self, m) -> None:
        self.view.allocation(self._t(m), m.method, m.feasible, list(m.tau_demand), list(m.tau_allocated))

    def on_setpoints(self, m) -> None:
        rpm, az = cv.arrays_of_setpoints(m, self.names)
        self.view.setpoints(self._t(m), rpm.tolist(), az.tolist())

    def on_feedback(self, m) -> None:
        rpm, az, status = cv.arrays_of_feedback(m, self.names)
        self.view.feedback(self._t(m), rpm.tolist(), az.tolist(), status)

    def on_link_event(self, m) -> None:
        for st in m.status:
            self.view.link_event(cv.stamp_ns(m) / 1e9, st.name, st.level != st.OK, st.message)

    # --- the page's requests (HTTP threads) -------------------------------------------------------
    def state(self) -> dict:
        with self.lock:
            manual = None if self.manual is None else {"rpm": self.manual[0].tolist(),
                                                       "azimuth_deg": np.degrees(self.manual[1]).tolist()}
            extra = {"manual_engaged": manual, "gains": dict(self.gains), "recording": self.recording}
        return self.view.snapshot(extra)

    def spectrum(self, signal: str, max_hz: float | None) -> dict:
        return self.view.spectrum(signal, max_hz)

    def command(self, name: str, body: dict) -> tuple[bool, str]:
        handler = {"mode": self.cmd_mode, "reference": self.cmd_reference, "manual": self.cmd_manual,
                   "joy": self.cmd_joy, "gains": self.cmd_gains, "record": self.cmd_record}.get(name)
        if handler is None:
            raise KeyError(f"no command {name!r}")
        accepted, message = handler(body)
        if name != "joy" or not accepted:  # the joystick streams at 10 Hz: not a line each
            self.view.note(f"{name} {body}", accepted, message, time.time())
        return accepted, message

    def _call(self, client, request) -> Any:
        """A service call from an HTTP thread; the executor (main thread) completes the future."""
        if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            raise TimeoutError(f"service {client.srv_name} not available")
        future = client.call_async(request)
        deadline = time.monotonic() + SERVICE_TIMEOUT_S
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {client.srv_name}: no answer within {SERVICE_TIMEOUT_S} s")
            time.sleep(0.005)
        return future.result()

    def cmd_mode(self, body: dict) -> tuple[bool, str]:
        names = {v: k for k, v in MODES.items()}
        mode = body.get("mode")
        if mode not in names:
            return False, f"mode = {mode!r}: one of {', '.join(names)}"
        req = self.clients_["set_mode"].srv_type.Request(mode=names[mode])
        res = self._call(self.clients_["set_mode"], req)
        if res.accepted and mode != "manual":
            with self.lock:
                self.manual = None  # leaving manual releases the manual set-points
        return res.accepted, res.message

    def cmd_reference(self, body: dict) -> tuple[bool, str]:
        ref = self.view.values.get("status", {}).get("reference")
        if body.get("relative"):
            if ref is None or ref["x_m"] is None:
                return False, "no DP status yet: nothing to nudge from"
            x, y = ref["x_m"] + float(body.get("x_m", 0.0)), ref["y_m"] + float(body.get("y_m", 0.0))
            yaw = ref["yaw_deg"] + float(body.get("yaw_deg", 0.0))
        else:
            x, y, yaw = float(body["x_m"]), float(body["y_m"]), float(body["yaw_deg"])
        req = self.clients_["set_reference"].srv_type.Request(x_m=x, y_m=y, yaw_rad=math.radians(yaw))
        res = self._call(self.clients_["set_reference"], req)
        return res.accepted, res.message

    def cmd_manual(self, body: dict) -> tuple[bool, str]:
        if body.get("release"):
            with self.lock:
                self.manual = None
            return True, "manual set-points released"
        rpm = np.array(body["rpm"], dtype=float)
        az = np.radians(np.array(body["azimuth_deg"], dtype=float))
        n = len(self.names)
        if rpm.shape != (n,) or az.shape != (n,) or not (np.all(np.isfinite(rpm)) and np.all(np.isfinite(az))):
            return False, f"rpm = {body['rpm']}, azimuth_deg = {body['azimuth_deg']}: {n} finite numbers each"
        with self.lock:
            self.manual = (rpm, az)
        self.resend_manual()
        mode = self.view.values.get("status", {}).get("mode")
        return True, ("manual set-points engaged" + ("" if mode == "manual" else
                                                     f" (they act in manual mode; the mode is {mode})"))

    def resend_manual(self) -> None:
        with self.lock:
            manual = self.manual
        if manual is not None:
            self.manual_pub.publish(cv.setpoints_msg(self.latest_ns, self.names, manual[0], manual[1]))

    def cmd_joy(self, body: dict) -> tuple[bool, str]:
        axes = [float(v) for v in body["axes"]]
        if len(axes) != 3 or not all(math.isfinite(v) and -1.0 <= v <= 1.0 for v in axes):
            return False, f"axes = {body['axes']}: surge, sway, yaw, each in [-1, 1]"
        msg = message_class(self.graph.operator.joy.type)()  # type: ignore[union-attr]
        msg.header.stamp = cv.time_msg(self.latest_ns)
        msg.axes = axes
        self.joy_pub.publish(msg)
        return True, "joystick " + ", ".join(f"{v:+.2f}" for v in axes)

    def read_gains(self) -> dict[str, list[float]]:
        res = self._call(self.get_gains, GetParameters.Request(names=list(GAINS)))
        gains = {n: list(v.double_array_value) for n, v in zip(GAINS, res.values)}
        with self.lock:
            self.gains = gains
        return gains

    def cmd_gains(self, body: dict) -> tuple[bool, str]:
        if not body:
            self.read_gains()
            return True, "gains read"
        params = []
        for key, values in body.items():
            name = f"pid.{key}"
            if name not in GAINS:
                return False, f"{key}: one of kp, ki, kd"
            params.append(Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                                    double_array_value=[float(v) for v in values])))
        res = self._call(self.set_gains, SetParameters.Request(parameters=params))
        bad = [r.reason for r in res.results if not r.successful]
        gains = self.read_gains()
        if bad:
            return False, "; ".join(bad)
        return True, "gains " + ", ".join(f"{k} {gains[f'pid.{k}']}" for k in body)

    def cmd_record(self, body: dict) -> tuple[bool, str]:
        client = self.clients_.get("set_recording")
        if client is None:
            return False, "graph.yaml has no set_recording service"
        res = self._call(client, client.srv_type.Request(data=bool(body["on"])))
        if res.success:
            with self.lock:
                self.recording = bool(body["on"])
        return res.success, res.message

    def close(self) -> None:
        self.server.stop()


def main(argv: list[str] | None = None) -> int:
    return run_node(PanelNode, argv)


if __name__ == "__main__":
    sys.exit(main())
