"""Lockstep bookkeeping, free of rclpy: which tick a node may process, and which answers the plant
still waits for.

Every lockstep step k is the control tick at sim time t_k = k · step. A node processes tick k
when its *trigger* message stamped t_k has arrived and, in lockstep, also each *side input* it
reads at a fixed tick offset (e.g. the observer reads the allocation of tick k − 1). Waiting for
those exact stamps, instead of "the latest message", is what makes a lockstep run independent of
DDS delivery order across topics and so reproducible to the bit. In real time the node takes the
latest side input it has and never waits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

NS = 1_000_000_000


def stamp_ns(sec: int, nanosec: int) -> int:
    return int(sec) * NS + int(nanosec)


@dataclass
class TickInputs:
    """Pairs a trigger message with the side inputs of the same tick (lockstep) or the latest
    ones (real time). Stamps are sim time [ns]; ``offsets`` in ticks (−1: the previous tick)."""

    step_ns: int
    lockstep: bool
    offsets: dict[str, int]
    start_ns: int = 0
    _triggers: dict[int, Any] = field(default_factory=dict)
    _side: dict[str, dict[int, Any]] = field(default_factory=dict)
    _latest: dict[str, Any] = field(default_factory=dict)

    def tick_of(self, t_ns: int) -> int:
        return round((t_ns - self.start_ns) / self.step_ns)

    def add_side(self, key: str, t_ns: int, msg: Any) -> list[tuple[int, Any, dict[str, Any]]]:
        self._side.setdefault(key, {})[t_ns] = msg
        self._latest[key] = msg
        return self._ready()

    def add_trigger(self, t_ns: int, msg: Any) -> list[tuple[int, Any, dict[str, Any]]]:
        self._triggers[t_ns] = msg
        return self._ready()

    def _ready(self) -> list[tuple[int, Any, dict[str, Any]]]:
        """Ticks now complete, oldest first: (t_ns, trigger, {key: side message or None})."""
        out = []
        for t in sorted(self._triggers):
            sides: dict[str, Any] = {}
            complete = True
            for key, off in self.offsets.items():
                want = t + off * self.step_ns
                if not self.lockstep:
                    sides[key] = self._latest.get(key)
                elif want < self.start_ns:
                    sides[key] = None  # before the first tick: there is nothing to wait for
                elif want in self._side.get(key, {}):
                    sides[key] = self._side[key][want]
                else:
                    complete = False
                    break
            if not complete:
                break  # ticks are processed in order
            out.append((t, self._triggers.pop(t), sides))
            for key, off in self.offsets.items():
                old = self._side.get(key, {})
                for s in [s for s in old if s < t + off * self.step_ns]:
                    del old[s]
        return out


#: StepAck.step of a node's "every writer of mine is matched to the readers of this run" — the clock
#: driver starts the clock only when each node has said so (discovery alone, a topic's endpoints
#: being known, does not mean that a writer will deliver to a reader yet).
READY_STEP = 2**64 - 1


@dataclass
class AnswerBook:
    """The plant's record of which node has answered which step."""

    nodes: tuple[str, ...]
    _answered: dict[str, int] = field(default_factory=dict)

    def answer(self, node: str, step: int) -> None:
        if node in self.nodes:
            self._answered[node] = max(step, self._answered.get(node, -1))

    def missing(self, step: int) -> list[str]:
        return [n for n in self.nodes if self._answered.get(n, -1) < step]


def expected_count(rate_hz: float, start_ns: int, t_ns: int) -> int:
    """Messages a topic of ``rate_hz`` publishes in [start, t] when it ticks at start, start + 1/rate, …"""
    if t_ns < start_ns:
        return 0
    return math.floor((t_ns - start_ns) * rate_hz / NS + 1e-6) + 1


def all_present(counts: dict[str, int], rates: dict[str, float], start_ns: int, t_ns: int) -> bool:
    """Has every topic delivered all its messages up to ``t_ns``? (the recorder's answer rule)"""
    return all(counts.get(key, 0) >= expected_count(rate, start_ns, t_ns) for key, rate in rates.items())
