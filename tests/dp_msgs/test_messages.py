"""dp_msgs: every interface has the agreed fields, round-trips exactly through CDR, and crosses processes.

Needs the built workspace (``./dp setup``; ``./dp python -m pytest tests/dp_msgs``).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from dp_nodes.launch.ros_env import child_env
from tests.msg_values import Filler, assert_same, differs_from_default, msg_class

# rosidl_parser's lark-parser 0.12 imports sre_parse (deprecated in 3.11) when a type support first loads
pytestmark = pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")

# The interface contract of the node graph, in .msg syntax (the lead's brief, in the files' order).
MESSAGES = {
    "MocapPose": "std_msgs/Header header; uint32 frame_number; float64 camera_time_s; float64 x_m; float64 y_m;"
    " float64 z_m; float64 roll_rad; float64 pitch_rad; float64 yaw_rad; float64 residual_m; bool valid",
    "ThrusterCommand": "string name; float64 rpm; float64 azimuth_rad",
    "ActuatorSetpoints": "std_msgs/Header header; ThrusterCommand[] thrusters",
    "ThrusterFeedback": "string name; float64 rpm; float64 azimuth_rad; uint32 status",
    "ActuatorFeedback": "std_msgs/Header header; ThrusterFeedback[] thrusters",
    "ThrusterAllocation": "string name; float64 tx_n; float64 ty_n; float64 thrust_n; float64 azimuth_rad;"
    " float64 power_w; float64 utilisation",
    "AllocationResult": "std_msgs/Header header; string method; ThrusterAllocation[] thrusters;"
    " float64[3] tau_demand; float64[3] tau_allocated; bool feasible; float64 balance_error;"
    " float64 total_power_w; float64 solve_time_s",
    "ObserverState": "std_msgs/Header header; float64[3] eta_hat; float64[3] nu_hat; float64[3] bias_hat;"
    " float64[3] eta_wave_hat",
    "LoadComponent": "string name; float64[3] tau",
    "PlantTruth": "std_msgs/Header header; float64[3] eta; float64[3] nu; float64[3] nu_dot; LoadComponent[] loads;"
    " float64[3] tau_thrusters",
    "Environment": "std_msgs/Header header; float64 wave_elevation_m; float64 current_speed_m_s;"
    " float64 current_direction_rad; float64 wind_speed_m_s; float64 wind_direction_rad;"
    " float64 carriage_speed_m_s; float64 load_ramp",
    "DpStatus": "std_msgs/Header header; uint8 mode; string[] alarms; float64[3] eta_reference; float64 radius_m;"
    " float64 radius_max_m; float64 heading_error_rad; float64 heading_error_max_rad; float64 rms_radius_m;"
    " float64 rms_heading_error_rad; float64 elapsed_s; bool within_limits",
    "StepAck": "string node; uint64 step; builtin_interfaces/Time stamp",
}
SERVICES = {
    "SetReference": ("float64 x_m; float64 y_m; float64 yaw_rad", "bool accepted; string message"),
    "SetMode": ("uint8 mode", "bool accepted; string message"),
    "RunSummary": ("", "bool ok; string summary_json"),
}
MODES = {"MODE_OFF": 0, "MODE_DP": 1, "MODE_MANUAL": 2, "MODE_EMERGENCY_STOP": 3}
STATUS_BITS = {"STATUS_READY": 1, "STATUS_RUNNING": 2, "FAULT_DRIVE": 256, "FAULT_COMM": 512,
               "FAULT_OVERLOAD": 1024, "FAULT_DEAD": 2048}

_IDL_NAMES = {"float64": "double", "bool": "boolean"}


def _idl_type(msg_type: str) -> str:
    """A .msg field type as rosidl's ``get_fields_and_field_types`` spells it."""
    base, bracket, rest = msg_type.partition("[")
    base = _IDL_NAMES.get(base, base)
    if base[0].isupper():
        base = f"dp_msgs/{base}"
    if not bracket:
        return base
    return f"sequence<{base}>" if rest == "]" else f"{base}[{rest}"


def _fields(spec: str) -> list[tuple[str, str]]:
    pairs = [item.split() for item in spec.split(";") if item.strip()]
    return [(name, _idl_type(t)) for t, name in pairs]


def _all_types() -> list[tuple[str, Any]]:
    types = [(name, msg_class(name)) for name in MESSAGES]
    for name in SERVICES:
        srv = msg_class(name, "srv")
        types += [(f"{name}.Request", srv.Request), (f"{name}.Response", srv.Response)]
    return types


@pytest.mark.parametrize("name, spec", MESSAGES.items())
def test_message_has_exactly_the_agreed_fields_in_order(name, spec):
    assert list(msg_class(name).get_fields_and_field_types().items()) == _fields(spec)


@pytest.mark.parametrize("name, specs", SERVICES.items())
def test_service_has_exactly_the_agreed_request_and_response(name, specs):
    srv = msg_class(name, "srv")
    assert list(srv.Request.get_fields_and_field_types().items()) == _fields(specs[0])
    assert list(srv.Response.get_fields_and_field_types().items()) == _fields(specs[1])


def test_status_bits_and_mode_constants_have_the_agreed_values():
    DpStatus, ThrusterFeedback, SetMode = msg_class("DpStatus"), msg_class("ThrusterFeedback"), msg_class("SetMode", "srv")
    bits = [getattr(ThrusterFeedback, name) for name in STATUS_BITS]
    assert bits == list(STATUS_BITS.values())
    assert all(b > 0 and b & (b - 1) == 0 for b in bits) and len(set(bits)) == len(bits)  # single, distinct bits
    for name, value in MODES.items():
        assert getattr(DpStatus, name) == value == getattr(SetMode.Request, name)


@pytest.mark.parametrize("name, cls", _all_types(), ids=[n for n, _ in _all_types()])
def test_non_default_values_round_trip_exactly_through_cdr(name, cls):
    msg = Filler().message(cls)
    assert differs_from_default(msg, cls()), "the filler must set every field away from its default"
    data = serialize_message(msg)
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation, what MCAP "cdr" expects
    back = deserialize_message(data, cls)
    assert_same(msg, back, name)
    assert back == msg
    # Not bytes == bytes: the serializer leaves CDR alignment padding uninitialised (seen for SetMode),
    # so equal messages can differ in their padding bytes; the values and the size may not.
    again = serialize_message(back)
    assert len(again) == len(data)
    assert_same(msg, deserialize_message(again, cls), name)


# --- two processes over DDS (LOCALHOST discovery) ------------------------------------------------

_CHILD = """
import faulthandler, json, signal, sys, time
faulthandler.register(signal.SIGUSR1)  # the test asks for the stacks if the child does not stop
# SIGINT raises KeyboardInterrupt even when this process inherited it ignored (a background job of a
# non-interactive shell does, and the interpreter then keeps it ignored)
signal.signal(signal.SIGINT, signal.default_int_handler)
import rclpy
from rclpy.context import Context
from rclpy.signals import SignalHandlerOptions
from dp_msgs.msg import MocapPose

values = json.loads(sys.argv[1])
ctx = Context()
# Python's own SIGINT handling: KeyboardInterrupt in this thread, then the clean-up below (rclpy's
# handler would shut the context down and pass the signal on to the inherited disposition)
rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
node = rclpy.create_node("mocap_test_publisher", context=ctx)
pub = node.create_publisher(MocapPose, "/test/mocap_pose", 10)
msg = MocapPose(**{k: v for k, v in values.items() if k not in ("sec", "nanosec", "frame_id")})
msg.header.stamp.sec, msg.header.stamp.nanosec = values["sec"], values["nanosec"]
msg.header.frame_id = values["frame_id"]
try:
    while True:
        pub.publish(msg)
        time.sleep(0.05)
except KeyboardInterrupt:
    pass
finally:
    node.destroy_node()
    ctx.try_shutdown()
"""

POSE = {
    "sec": 1_765_000_000, "nanosec": 123_456_789, "frame_id": "tank",
    "frame_number": 4_000_000_001, "camera_time_s": 12345.678901234, "x_m": 1 / 3, "y_m": -0.0123456789,
    "z_m": 1e-300, "roll_rad": -math.pi / 7, "pitch_rad": math.ldexp(1.0, -40), "yaw_rad": math.pi,
    "residual_m": 0.00042, "valid": True,
}


@pytest.fixture
def domain_id(monkeypatch: pytest.MonkeyPatch) -> int:
    """This run's domain (./dp gives every run its own); discovery stays on loopback."""
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return int(os.environ.get("ROS_DOMAIN_ID") or os.getpid() % 90 + 10)


@pytest.fixture
def context(domain_id: int) -> Iterator[Context]:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


def test_mocap_pose_from_a_child_process_arrives_with_exact_values(context, domain_id, tmp_path):
    MocapPose = msg_class("MocapPose")
    # a scrubbed base: child_env alone must make the plain venv interpreter find rclpy and dp_msgs
    base = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": os.environ.get("HOME", "/tmp")}
    env = child_env(base, domain_id=domain_id)
    received: list[Any] = []
    node = rclpy.create_node("mocap_test_subscriber", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(MocapPose, "/test/mocap_pose", received.append, qos)
    err_path = tmp_path / "child_stderr.txt"
    with open(err_path, "wb") as err:  # a file, not a pipe: a child writing to a full pipe would block
        proc = subprocess.Popen([sys.executable, "-c", _CHILD, json.dumps(POSE)], env=env,
                                stdout=subprocess.DEVNULL, stderr=err)
    try:
        deadline = time.monotonic() + 60.0  # a hang guard: the child's start-up is the machine's
        while not received and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        if not received:
            proc.kill()
            proc.wait()
            pytest.fail(f"no MocapPose within 60 s; child rc={proc.returncode}, stderr: {err_path.read_text()[-2000:]}")
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.send_signal(signal.SIGUSR1)  # its Python stacks into the stderr file
                time.sleep(1.0)
                proc.kill()
                proc.wait()
        executor.shutdown()
        node.destroy_node()
    got = received[0]
    assert (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) == (POSE["sec"], POSE["nanosec"], "tank")
    for field in ("frame_number", "camera_time_s", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad",
                  "residual_m", "valid"):
        assert getattr(got, field) == POSE[field], field
    # the child shut down cleanly on SIGINT
    assert proc.returncode == 0, f"child rc {proc.returncode}; its stderr:\n{err_path.read_text()[-3000:]}"
