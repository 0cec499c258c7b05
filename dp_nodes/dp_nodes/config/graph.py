"""The graph configuration: topic names, types, rates, QoS and the lockstep step, read once.

``graph.yaml`` next to this module is the one source of these numbers; nodes, the runner, the
recorder and the tests all read it through :func:`load_graph`. Pure Python (no rclpy import), so
the runner and the tests can use it before any ROS process exists.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from static_tool.fields import FieldReader, read_yaml

GRAPH_FILE = Path(__file__).with_name("graph.yaml")
#: Replay, use (a): the topics the control computer reads from the world, and the nodes that run
#: against them (the replayer drives the clock in the plant's place).
REPLAYED = ("clock", "pose", "plant_actuators")
REPLAY_NODES = ("recorder", "observer", "controller", "allocator", "actuator_bridge", "replay")
#: Replay, use (b): the recorded world the plant is checked against — the measured motion capture
#: and the actuators' feedback (rpm and azimuth as they really were), which the plant takes as its
#: actuators' state; the plant drives the clock and the recorder files prediction and measurement.
REPLAYED_FOR_PLANT = ("pose", "feedback")
PLANT_REPLAY_NODES = ("recorder", "replay", "plant")
PLANT_REPLAY_TOPICS = ("clock", "truth", "environment", "plant_actuators", "pose", "feedback")
NODE_NAMES = ("recorder", "qualisys", "observer", "controller", "allocator", "actuator_bridge", "plant", "replay", "rerun",
              "panel")


@dataclass(frozen=True)
class QosSpec:
    reliability: str
    durability: str
    depth: int


@dataclass(frozen=True)
class TopicSpec:
    """One topic. ``rate_hz`` is in sim time; ``type`` is ``pkg/msg/Type``."""

    key: str
    name: str
    type: str
    publisher: str
    subscribers: tuple[str, ...]
    rate_hz: float
    qos: QosSpec


@dataclass(frozen=True)
class ServiceSpec:
    key: str
    name: str
    type: str
    server: str


@dataclass(frozen=True)
class OperatorSpec:
    """The operator's inputs from the panel (not recorded topics of the graph: they exist only
    while an operator drives): the joystick (``sensor_msgs/Joy``, axes surge, sway, yaw in
    [-1, 1]) that the controller turns into a force in manual mode, the manual rpm/azimuth
    set-points the bridge takes in manual mode, and how long [s, wall time] either stays in force
    after its last message."""

    joy: ServiceSpec
    manual: ServiceSpec
    timeout_s: float


@dataclass(frozen=True)
class EventSpec:
    """A topic of events, not of samples: published when something happens (an alarm raised or
    cleared), so outside the lockstep's counts; recorded in the bag like the graph's topics."""

    key: str
    name: str
    type: str
    publishers: tuple[str, ...]
    qos: QosSpec


@dataclass(frozen=True)
class GraphConfig:
    """Everything about the graph's wiring. Times in s (sim time)."""

    plant_dt_s: float
    step_s: float
    ack_topic: str
    answer_from: tuple[str, ...]
    answer_lag_steps: int
    answer_timeout_s: float
    ack_qos: QosSpec
    topics: dict[str, TopicSpec]
    services: dict[str, ServiceSpec]
    nodes: tuple[str, ...]
    source: str
    operator: OperatorSpec | None = None
    events: dict[str, EventSpec] | None = None

    @property
    def substeps(self) -> int:
        """Plant steps per lockstep step."""
        return round(self.step_s / self.plant_dt_s)

    def topic(self, key: str) -> TopicSpec:
        return self.topics[key]

    def every_n_plant_steps(self, key: str) -> int:
        """A topic's publishing period in plant steps."""
        return round(1.0 / (self.topics[key].rate_hz * self.plant_dt_s))


def _qos(r: FieldReader, raw: object, path: str) -> QosSpec:
    m = r.mapping(raw, path)
    r.check_keys(m, path, {"reliability", "durability", "depth"})
    depth = r.number(m, "depth", path, positive=True)
    if depth != int(depth):
        raise r.fail(f"{path}.depth", depth, "must be a whole number")
    return QosSpec(r.choice(m, "reliability", path, ("reliable", "best_effort")),
                   r.choice(m, "durability", path, ("volatile", "transient_local")), int(depth))


def _whole_multiple(r: FieldReader, where: str, value: float, unit: float, what: str) -> None:
    ratio = value / unit
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise r.fail(where, value, f"must be a whole multiple of {what} ({unit})")


def load_graph(path: str | Path = GRAPH_FILE) -> GraphConfig:
    """Read and validate ``graph.yaml``; errors name the file, field and value."""
    raw, source = read_yaml(path)
    r = FieldReader(source)
    top = r.mapping(raw, "<top>")
    r.check_keys(top, "", {"plant", "lockstep", "qos", "topics", "services", "nodes", "operator", "events"})
    nodes = r.items(top, "nodes", "", required=True)
    for i, n in enumerate(nodes):
        if n not in NODE_NAMES:
            raise r.fail(f"nodes[{i}]", n, f"unknown node (have {', '.join(NODE_NAMES)})")
    plant = r.mapping(top.get("plant"), "plant")
    dt = r.number(plant, "dt_s", "plant", positive=True)
    ls = r.mapping(top.get("lockstep"), "lockstep")
    step = r.number(ls, "step_s", "lockstep", positive=True)
    _whole_multiple(r, "lockstep.step_s", step, dt, "plant.dt_s")
    qos_raw = r.mapping(top.get("qos"), "qos")
    qos = {k: _qos(r, v, f"qos.{k}") for k, v in qos_raw.items()}
    for name in ("data", "ack"):
        if name not in qos:
            raise r.fail(f"qos.{name}", "<missing>", "the default data QoS and the lockstep handshake's are required")
    topics = {}
    for key, raw_t in r.mapping(top.get("topics"), "topics").items():
        path = f"topics.{key}"
        t = r.mapping(raw_t, path)
        r.check_keys(t, path, {"name", "type", "publisher", "subscribers", "rate_hz", "qos"})
        rate = r.number(t, "rate_hz", path, positive=True)
        period_steps = 1.0 / (rate * dt)
        if abs(period_steps - round(period_steps)) > 1e-9 or round(period_steps) < 1:
            raise r.fail(f"{path}.rate_hz", rate, f"the period 1/rate must be a whole multiple of plant.dt_s ({dt} s)")
        qname = r.text(t, "qos", path, default="data")
        if qname not in qos:
            raise r.fail(f"{path}.qos", qname, f"no such QoS profile (have {', '.join(qos)})")
        typ = r.text(t, "type", path)
        if typ.count("/") != 2 or "/msg/" not in typ:
            raise r.fail(f"{path}.type", typ, "expected pkg/msg/Type")
        subs = r.items(t, "subscribers", path, required=True)
        for i, n in enumerate(subs):
            if n not in NODE_NAMES:
                raise r.fail(f"{path}.subscribers[{i}]", n, f"unknown node (have {', '.join(NODE_NAMES)})")
        topics[key] = TopicSpec(key, r.text(t, "name", path), typ, r.choice(t, "publisher", path, NODE_NAMES),
                                tuple(subs), rate, qos[qname])
    services = {}
    for key, raw_s in r.mapping(top.get("services", {}), "services").items():
        path = f"services.{key}"
        s = r.mapping(raw_s, path)
        r.check_keys(s, path, {"name", "type", "server"})
        services[key] = ServiceSpec(key, r.text(s, "name", path), r.text(s, "type", path),
                                    r.choice(s, "server", path, NODE_NAMES))
    operator = None
    if "operator" in top:
        op = r.mapping(top["operator"], "operator")
        r.check_keys(op, "operator", {"joy", "manual", "timeout_s"})
        ends = {}
        for key in ("joy", "manual"):
            e = r.mapping(op.get(key), f"operator.{key}")
            r.check_keys(e, f"operator.{key}", {"name", "type"})
            ends[key] = ServiceSpec(key, r.text(e, "name", f"operator.{key}"), r.text(e, "type", f"operator.{key}"), "panel")
        operator = OperatorSpec(ends["joy"], ends["manual"], r.number(op, "timeout_s", "operator", positive=True))
    events = {}
    for key, raw_e in r.mapping(top.get("events", {}), "events").items():
        path = f"events.{key}"
        e = r.mapping(raw_e, path)
        r.check_keys(e, path, {"name", "type", "publishers", "qos"})
        pubs = r.items(e, "publishers", path, required=True)
        for i, n in enumerate(pubs):
            if n not in NODE_NAMES:
                raise r.fail(f"{path}.publishers[{i}]", n, f"unknown node (have {', '.join(NODE_NAMES)})")
        qname = r.text(e, "qos", path, default="ack")
        if qname not in qos:
            raise r.fail(f"{path}.qos", qname, f"no such QoS profile (have {', '.join(qos)})")
        events[key] = EventSpec(key, r.text(e, "name", path), r.text(e, "type", path), tuple(pubs), qos[qname])
    answer_from = r.items(ls, "answer_from", "lockstep", required=True)
    for i, n in enumerate(answer_from):
        if n not in nodes or n == "plant":
            raise r.fail(f"lockstep.answer_from[{i}]", n, "must name a node of the graph other than the plant")
    lag = r.number(ls, "answer_lag_steps", "lockstep", default=0.0, minimum=0.0)
    if lag != int(lag):
        raise r.fail("lockstep.answer_lag_steps", lag, "must be a whole number")
    return GraphConfig(dt, step, r.text(ls, "ack_topic", "lockstep"), tuple(answer_from), int(lag),
                       r.number(ls, "answer_timeout_s", "lockstep", positive=True), qos["ack"], topics, services,
                       tuple(nodes), source, operator, events)
