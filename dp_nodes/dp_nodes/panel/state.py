"""What the operator panel shows, from the graph's messages as plain values (no rclpy).

- :class:`MocapStats`: over the last ``window_s`` of wall time, the frame rate, the frames the
  camera numbered but never sent (gaps in the counter, in the stream's own step: QTM at 10 Hz
  from a 100 Hz camera numbers 10, 20, 30 …), the invalid frames, and the marker residual.
- :class:`SignalHistory`: each plottable signal's recent samples, and :func:`amplitude_spectrum`
  of one, for tuning the observer's wave filter (where the wave-frequency peak sits).
- :class:`PanelState`: the latest of each topic and the operator's last command, as one JSON-able
  snapshot (NaN becomes null).
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..stand.acs_map import FAULT_COMM, FAULT_DEAD, FAULT_DRIVE, FAULT_OVERLOAD, STATUS_READY, STATUS_RUNNING

Array = NDArray[np.float64]

#: ThrusterFeedback's status bits (dp_msgs/msg/ThrusterFeedback.msg), by the names the panel shows.
STATUS_BITS = {STATUS_READY: "ready", STATUS_RUNNING: "running", FAULT_DRIVE: "drive fault", FAULT_COMM: "comm fault",
               FAULT_OVERLOAD: "overload", FAULT_DEAD: "dead"}
FAULT_MASK = FAULT_DRIVE | FAULT_COMM | FAULT_OVERLOAD | FAULT_DEAD
MODES = {0: "off", 1: "dp", 2: "manual", 3: "emergency_stop"}
#: The signals the spectrum can be taken of: (topic, field) → a label with its unit.
SIGNALS = {
    "pose.x": "x measured [m]", "pose.y": "y measured [m]", "pose.yaw": "heading measured [rad]",
    "observer.x": "x estimated [m]", "observer.y": "y estimated [m]", "observer.yaw": "heading estimated [rad]",
    "observer.u": "u estimated [m/s]", "observer.v": "v estimated [m/s]", "observer.r": "r estimated [rad/s]",
    "force.X": "force X demanded [N]", "force.Y": "force Y demanded [N]", "force.N": "moment N demanded [N m]",
}


def status_names(word: int) -> list[str]:
    """The set bits of a ThrusterFeedback status word, by name (unknown bits as hex)."""
    names = [n for b, n in STATUS_BITS.items() if word & b]
    rest = word & ~sum(STATUS_BITS)
    return names + ([f"0x{rest:x}"] if rest else [])


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


@dataclass
class MocapStats:
    """Motion-capture statistics over a sliding window of arrival times [s, wall clock]."""

    window_s: float = 10.0
    _frames: deque = field(default_factory=deque)  # (arrival_s, frame_number, valid, residual_m)

    def add(self, arrival_s: float, frame_number: int, valid: bool, residual_m: float) -> None:
        self._frames.append((arrival_s, int(frame_number), bool(valid), float(residual_m)))
        while self._frames and self._frames[0][0] < arrival_s - self.window_s:
            self._frames.popleft()

    def summary(self) -> dict:
        """rate_hz (frames received per second over the window), dropped (frames the counter
        skipped, in its own step), invalid (frames published invalid: untracked, poor fit, stale),
        residual_mean_m / residual_max_m over the valid frames, frames (in the window)."""
        f = list(self._frames)
        out: dict = {"frames": len(f), "window_s": self.window_s, "rate_hz": None, "dropped": 0,
                     "invalid": sum(not v for _, _, v, _ in f), "residual_mean_m": None, "residual_max_m": None}
        if len(f) >= 2 and f[-1][0] > f[0][0]:
            out["rate_hz"] = (len(f) - 1) / (f[-1][0] - f[0][0])
        numbers = np.array([n for _, n, _, _ in f], dtype=np.int64)
        steps = np.diff(numbers)
        steps = steps[steps > 0]  # a stale frame repeats the last number; a restart goes back
        if steps.size:
            step = int(steps.min())
            out["dropped"] = int(np.sum(steps // step - 1))
        res = [r for _, _, v, r in f if v and math.isfinite(r)]
        if res:
            out["residual_mean_m"], out["residual_max_m"] = float(np.mean(res)), float(np.max(res))
        return out


@dataclass
class SignalHistory:
    """The last ``keep`` samples (t [s], value) of each signal of :data:`SIGNALS`."""

    keep: int = 1200  # 2 min at 10 Hz: a wave peak at 0.5 Hz gets 60 periods
    _data: dict[str, deque] = field(default_factory=dict)

    def add(self, name: str, t_s: float, value: float) -> None:
        self._data.setdefault(name, deque(maxlen=self.keep)).append((float(t_s), float(value)))

    def samples(self, name: str) -> tuple[Array, Array]:
        d = list(self._data.get(name, ()))
        return np.array([t for t, _ in d], dtype=float), np.array([v for _, v in d], dtype=float)


def amplitude_spectrum(t_s: Sequence[float] | Array, x: Sequence[float] | Array) -> tuple[Array, Array]:
    """One-sided amplitude spectrum of a sampled signal: (frequency [Hz], amplitude [signal unit]).

    The samples (times need not be exactly uniform: wall-clock stamps jitter; non-finite values,
    e.g. invalid frames, are dropped) are interpolated onto a uniform grid at their median step,
    the mean is removed, a Hann window applied, and the amplitude scaled so that a sine of
    amplitude A gives a peak of A: |X_k|·2/Σw (Harris 1978).
    """
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(x, dtype=float)
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 8:
        return np.zeros(0), np.zeros(0)
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    dt = float(np.median(np.diff(t)))
    if not dt > 0.0:
        return np.zeros(0), np.zeros(0)
    n = int((t[-1] - t[0]) / dt) + 1
    grid = t[0] + dt * np.arange(n)
    u = np.interp(grid, t, v)
    w = np.hanning(n)
    spec = np.fft.rfft((u - u.mean()) * w)
    return np.asarray(np.fft.rfftfreq(n, dt), dtype=float), np.asarray(np.abs(spec) * 2.0 / w.sum(), dtype=float)


@dataclass
class PanelState:
    """The latest values of the graph as the panel shows them. Thread-safe: the node's callbacks
    write, the HTTP threads read."""

    thrusters: tuple[str, ...]
    mocap_window_s: float = 10.0
    lock: threading.Lock = field(default_factory=threading.Lock)
    mocap: MocapStats = field(init=False)
    history: SignalHistory = field(default_factory=SignalHistory)
    values: dict = field(default_factory=dict)
    log: deque = field(default_factory=lambda: deque(maxlen=20))  # the operator's commands and their answers

    def __post_init__(self) -> None:
        self.mocap = MocapStats(self.mocap_window_s)

    def pose(self, t_s: float, arrival_s: float, frame: int, camera_s: float, x: float, y: float, yaw: float,
             residual: float, valid: bool) -> None:
        with self.lock:
            self.mocap.add(arrival_s, frame, valid, residual)
            self.values["pose"] = {"t_s": t_s, "frame": frame, "camera_s": _num(camera_s), "x_m": _num(x),
                                   "y_m": _num(y), "yaw_deg": _num(math.degrees(yaw)), "residual_m": _num(residual),
                                   "valid": valid}
            for k, v in (("pose.x", x), ("pose.y", y), ("pose.yaw", yaw)):
                self.history.add(k, t_s, v)

    def observer(self, t_s: float, eta: Sequence[float], nu: Sequence[float]) -> None:
        with self.lock:
            self.values["observer"] = {"t_s": t_s, "x_m": _num(eta[0]), "y_m": _num(eta[1]),
                                       "yaw_deg": _num(math.degrees(eta[2])), "u_mps": _num(nu[0]),
                                       "v_mps": _num(nu[1]), "r_degps": _num(math.degrees(nu[2]))}
            for k, v in zip(("observer.x", "observer.y", "observer.yaw", "observer.u", "observer.v", "observer.r"),
                            (*eta, *nu)):
                self.history.add(k, t_s, v)

    def force(self, t_s: float, tau: Sequence[float]) -> None:
        with self.lock:
            self.values["force"] = {"t_s": t_s, "X_n": _num(tau[0]), "Y_n": _num(tau[1]), "N_nm": _num(tau[2])}
            for k, v in zip(("force.X", "force.Y", "force.N"), tau):
                self.history.add(k, t_s, v)

    def status(self, t_s: float, mode: int, alarms: Sequence[str], reference: Sequence[float], radius_m: float,
               radius_max_m: float, heading_error_rad: float, within: bool) -> None:
        with self.lock:
            self.values["status"] = {
                "t_s": t_s, "mode": MODES.get(mode, str(mode)), "alarms": list(alarms),
                "reference": {"x_m": _num(reference[0]), "y_m": _num(reference[1]),
                              "yaw_deg": _num(math.degrees(reference[2]))},
                "radius_m": _num(radius_m), "radius_max_m": _num(radius_max_m),
                "heading_error_deg": _num(math.degrees(heading_error_rad)), "within_limits": within}

    def allocation(self, t_s: float, method: str, feasible: bool, demand: Sequence[float],
                   allocated: Sequence[float]) -> None:
        with self.lock:
            self.values["allocation"] = {"t_s": t_s, "method": method, "feasible": feasible,
                                         "demand": [_num(v) for v in demand],
                                         "allocated": [_num(v) for v in allocated]}

    def setpoints(self, t_s: float, rpm: Sequence[float], azimuth_rad: Sequence[float]) -> None:
        with self.lock:
            self.values["setpoints"] = {"t_s": t_s, "rpm": [_num(v) for v in rpm],
                                        "azimuth_deg": [_num(math.degrees(a)) for a in azimuth_rad]}

    def feedback(self, t_s: float, rpm: Sequence[float], azimuth_rad: Sequence[float], status: Sequence[int]) -> None:
        with self.lock:
            self.values["feedback"] = {"t_s": t_s, "rpm": [_num(v) for v in rpm],
                                       "azimuth_deg": [_num(math.degrees(a)) for a in azimuth_rad],
                                       "status": [status_names(s) for s in status],
                                       "faults": [bool(s & FAULT_MASK) for s in status]}

    def link_event(self, wall_s: float, link: str, raised: bool, text: str) -> None:
        """A stand link's alarm raised or cleared (graph.yaml ``events.stand_alarms``)."""
        with self.lock:
            self.values.setdefault("links", {})[link] = {"wall_s": wall_s, "raised": raised, "message": text}

    def note(self, what: str, accepted: bool, message: str, wall_s: float) -> None:
        with self.lock:
            self.log.appendleft({"what": what, "accepted": accepted, "message": message, "wall_s": wall_s})

    def faults(self) -> list[str]:
        """Every fault and alarm in force: the DP status's alarms, the stand links' raised alarms,
        drives with fault bits, invalid motion capture, an allocation that is infeasible or
        rejected its demand."""
        out = list(self.values.get("status", {}).get("alarms", []))
        out += [f"{link}: {e['message']}" for link, e in self.values.get("links", {}).items() if e["raised"]]
        fb = self.values.get("feedback")
        if fb:
            out += [f"{n}: {', '.join(s for s in st if s not in ('ready', 'running'))}"
                    for n, st, f in zip(self.thrusters, fb["status"], fb["faults"]) if f]
        pose = self.values.get("pose")
        if pose and not pose["valid"]:
            out.append("motion capture: frame invalid")
        a = self.values.get("allocation")
        if a and (not a["feasible"] or a["method"].startswith("rejected")):
            out.append(f"allocation: {a['method']}{'' if a['feasible'] else ', demand not met'}")
        return out

    def snapshot(self, extra: dict | None = None) -> dict:
        with self.lock:
            return {"thrusters": list(self.thrusters), **self.values, "mocap": self.mocap.summary(),
                    "faults": self.faults(), "log": list(self.log), "signals": SIGNALS, **(extra or {})}

    def spectrum(self, name: str, max_hz: float | None = None) -> dict:
        """The amplitude spectrum of signal ``name`` (:data:`SIGNALS`) over its history, with its peak."""
        if name not in SIGNALS:
            raise KeyError(f"no signal {name!r} (have {', '.join(SIGNALS)})")
        with self.lock:
            t, v = self.history.samples(name)
        f, a = amplitude_spectrum(t, v)
        if max_hz is not None:
            keep = f <= max_hz
            f, a = f[keep], a[keep]
        peak = int(np.argmax(a[1:]) + 1) if a.size > 1 else None
        return {"signal": name, "label": SIGNALS[name], "samples": int(t.size),
                "duration_s": float(t[-1] - t[0]) if t.size > 1 else 0.0,
                "freq_hz": f.tolist(), "amplitude": a.tolist(),
                "peak_hz": float(f[peak]) if peak is not None else None,
                "peak_amplitude": float(a[peak]) if peak is not None else None}
