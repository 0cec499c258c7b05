"""A single-threaded executor for the stand's nodes that keeps its wait set between wake-ups.

rclpy's :class:`~rclpy.executors.SingleThreadedExecutor` rebuilds the wait set, and wraps each
callback in a coroutine Task, on every wake-up: about 100 µs of Python per message here, which is
most of a hop of the control chain and most of the recorder's CPU in lockstep. The C++ events
executor of ``rclpy.experimental`` would avoid it, but in the Jazzy 7.1.6 wheel its timers never
fire. The stand's nodes use plain callbacks only (subscriptions, timers, services and the QoS
event handlers rclpy gives every node; no clients, coroutines or callback groups), so this
executor waits on the same rcl wait set and calls them directly, in the order rclpy would
(QoS events, timers, subscriptions, services).
It rebuilds its entity lists only when a node's set of entities changes (a timer created later).

It uses rclpy's own C bindings (``rclpy.impl.implementation_singleton``), as rclpy's executors
do; their calls are pinned with rclpy (requirements-ros.txt), and a node with an entity this
executor does not serve is refused when it is added, not silently skipped.
"""

from __future__ import annotations

from typing import Any

from rclpy.event_handler import EventHandler
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription


class StandExecutor(Executor):
    """Runs the subscription, timer and service callbacks of its nodes in the calling thread."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._key: tuple = ()
        self._wait_set: Any = None

    def add_node(self, node: Any) -> bool:
        unsupported = [kind for kind, entities in (("client", node.clients), ("guard condition", node.guards))
                       if list(entities)]
        unsupported += [type(w).__name__ for w in node.waitables if not isinstance(w, EventHandler)]
        if unsupported:
            raise RuntimeError(f"StandExecutor: node {node.get_name()} has a {', '.join(unsupported)}, which it does "
                               "not serve; use rclpy's SingleThreadedExecutor for it")
        return super().add_node(node)

    def _rebuild(self, key: tuple) -> None:
        nodes = self.get_nodes()
        self._timers = [t for n in nodes for t in n.timers]
        self._subs = [s for n in nodes for s in n.subscriptions]
        self._services = [s for n in nodes for s in n.services]
        self._events = [w for n in nodes for w in n.waitables]
        self._guards = [self._guard, self._sigint_gc]
        n_events = sum(w.get_num_entities().num_events for w in self._events)
        self._wait_set = _rclpy.WaitSet(len(self._subs), len(self._guards), len(self._timers), 0,
                                        len(self._services), n_events, self._context.handle)
        self._key = key

    def _entity_key(self) -> tuple:
        return tuple((tuple(n.timers), tuple(n.subscriptions), tuple(n.services), tuple(n.waitables))
                     for n in self.get_nodes())

    def spin_once(self, timeout_sec: float | None = None) -> None:
        key = self._entity_key()
        if key != self._key or self._wait_set is None:
            self._rebuild(key)
        ws = self._wait_set
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        for g in self._guards:
            ws.add_guard_condition(g.handle)
        for t in self._timers:
            ws.add_timer(t.handle)
        for s in self._services:
            ws.add_service(s.handle)
        for w in self._events:
            w.add_to_wait_set(ws)
        ws.wait(-1 if timeout_sec is None or timeout_sec < 0 else int(timeout_sec * 1e9))
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        for w in self._events:
            if w.is_ready(ws):  # a QoS event: its handler is a plain function, so one send() runs it
                try:
                    w.execute(w.take_data()).send(None)
                except StopIteration:
                    pass
        if self._timers:
            ready = ws.get_ready_entities("timer")
            for t in self._timers:
                if t.handle.pointer in ready and t.handle.is_timer_ready():
                    t.handle.call_timer()
                    t.callback()
        ready = ws.get_ready_entities("subscription")
        for s in self._subs:
            if s.handle.pointer in ready:
                taken = s.handle.take_message(s.msg_type, s.raw)
                if taken is not None:
                    if s._callback_type is Subscription.CallbackType.MessageOnly:
                        s.callback(taken[0])
                    else:
                        s.callback(*taken)
        if self._services:
            ready = ws.get_ready_entities("service")
            for s in self._services:
                if s.handle.pointer in ready:
                    request, header = s.handle.service_take_request(s.srv_type.Request)
                    if header is not None:
                        s.send_response(s.callback(request, s.srv_type.Response()), header)
