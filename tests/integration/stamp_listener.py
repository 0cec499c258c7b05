"""Test helper, run as a process: subscribe (raw) to topics and write, per message, the wall time
it arrived [s, monotonic] and its stamp [ns] to a JSON file. Prints ``ready`` once subscribed;
ends when no message came for ``--idle`` seconds after the first, or after ``--timeout``."""

from __future__ import annotations

import argparse
import json
import struct
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

_TIME = struct.Struct("<iI")  # builtin_interfaces/Time after the 4-byte CDR header


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", required=True)
    p.add_argument("--idle", type=float, default=2.0)
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("topics", nargs="+", help="NAME=pkg/msg/Type")
    args = p.parse_args()
    rclpy.init()
    node = rclpy.create_node("stamp_listener", start_parameter_services=False, enable_rosout=False)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    got: list[tuple[str, float, int]] = []
    for spec in args.topics:
        name, type_name = spec.split("=")
        pkg, kind, cls = type_name.split("/")
        msg_type = getattr(__import__(f"{pkg}.{kind}", fromlist=[cls]), cls)

        def on_msg(data: bytes, name: str = name) -> None:
            now = time.monotonic()
            sec, nsec = _TIME.unpack_from(data, 4)
            got.append((name, now, sec * 1_000_000_000 + nsec))

        node.create_subscription(msg_type, name, on_msg, qos, raw=True)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    print("ready", flush=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < args.timeout:
        ex.spin_once(timeout_sec=0.05)
        if got and time.monotonic() - got[-1][1] > args.idle:
            break
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(got, f)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
