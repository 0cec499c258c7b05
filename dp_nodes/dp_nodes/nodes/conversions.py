"""Message ↔ numpy conversions: the only place that knows message field names.

Frames and units as the messages document them: eta = (x [m], y [m], ψ [rad]) in the tank frame,
nu = (u [m/s], v [m/s], r [rad/s]) and forces tau = (Fx [N], Fy [N], Mz [N·m]) in the body frame;
thruster arrays follow the vessel file's thruster order and are matched to messages by name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from numpy.typing import NDArray
from rosgraph_msgs.msg import Clock

from dp_msgs.msg import (
    ActuatorFeedback,
    ActuatorSetpoints,
    AllocationResult,
    DpStatus,
    Environment,
    LoadComponent,
    MocapPose,
    ObserverState,
    PlantTruth,
    StepAck,
    ThrusterAllocation,
    ThrusterCommand,
    ThrusterFeedback,
)

from ..loop.lockstep import NS
from ..loop.mocap_model import usable_frame
from ..stand.qtm_frames import StandFrame

Array = NDArray[np.float64]


def time_msg(t_ns: int) -> Time:
    return Time(sec=int(t_ns // NS), nanosec=int(t_ns % NS))


def ns_of(t: Time) -> int:
    return int(t.sec) * NS + int(t.nanosec)


def stamp_ns(msg: object) -> int:
    """Sim time [ns] of a message with a header (or a Clock)."""
    if isinstance(msg, Clock):
        return ns_of(msg.clock)
    return ns_of(msg.header.stamp)  # type: ignore[attr-defined]


def clock_msg(t_ns: int) -> Clock:
    return Clock(clock=time_msg(t_ns))


def _vec3(values: Sequence[float] | Array) -> list[float]:
    return np.asarray(values, dtype=float).reshape(3).tolist()  # type: ignore[no-any-return]


def _floats(values: Sequence[float] | Array) -> list[float]:
    return np.asarray(values, dtype=float).reshape(-1).tolist()  # type: ignore[no-any-return]


def ack_msg(node: str, step: int, t_ns: int) -> StepAck:
    return StepAck(node=node, step=int(step), stamp=time_msg(t_ns))


def pose_msg(t_ns: int, frame: int, camera_time_s: float, eta: Array, valid: bool, residual_m: float,
             frame_id: str = "tank") -> MocapPose:
    m = MocapPose()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = frame_id
    m.frame_number = int(frame)
    m.camera_time_s = float(camera_time_s)
    m.x_m, m.y_m, m.yaw_rad = (float(v) for v in eta)
    m.z_m = m.roll_rad = m.pitch_rad = 0.0
    m.residual_m = float(residual_m)
    m.valid = bool(valid)
    return m


def stand_pose_msg(t_ns: int, f: StandFrame, frame_id: str = "tank") -> MocapPose:
    """A QTM frame as received at ``t_ns`` (wall clock on the stand): every field of MocapPose."""
    m = pose_msg(t_ns, f.frame_number, f.camera_time_s, (f.x_m, f.y_m, f.yaw_rad), f.valid, f.residual_m, frame_id)
    m.z_m, m.roll_rad, m.pitch_rad = float(f.z_m), float(f.roll_rad), float(f.pitch_rad)
    return m


def eta_of_pose(m: MocapPose) -> tuple[Array, bool]:
    """(eta, usable?) of a motion-capture frame (:func:`~dp_nodes.loop.mocap_model.usable_frame`)."""
    return usable_frame(m.x_m, m.y_m, m.yaw_rad, m.valid)


def observer_msg(t_ns: int, eta_hat_tank: Array, nu_hat_body: Array, bias_hat_body: Array,
                 eta_w_hat_tank: Array) -> ObserverState:
    """The estimate as the message documents it: η̂ and η̂_w in the tank frame, ν̂ and b̂ in the body frame
    (the observer's tank-frame bias is rotated by its runner: ``ObserverOutput.bias_hat_body``)."""
    m = ObserverState()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = "tank"
    m.eta_hat, m.nu_hat, m.bias_hat, m.eta_wave_hat = (_vec3(v) for v in (eta_hat_tank, nu_hat_body, bias_hat_body,
                                                                          eta_w_hat_tank))
    return m


def arrays_of_observer(m: ObserverState) -> tuple[Array, Array, Array, Array]:
    """(eta_hat_tank, nu_hat_body, bias_hat_body, eta_w_hat_tank) of an estimate message."""
    return tuple(np.array(v, dtype=float) for v in (m.eta_hat, m.nu_hat, m.bias_hat, m.eta_wave_hat))  # type: ignore[return-value]


def wrench_msg(t_ns: int, tau: Array) -> WrenchStamped:
    m = WrenchStamped()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = "body"
    m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z = _vec3(tau)
    return m


def tau_of_wrench(m: WrenchStamped) -> Array:
    return np.array([m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z], dtype=float)


def allocation_msg(t_ns: int, method: str, names: Sequence[str], tx: Array, ty: Array, power_w: Array,
                   utilisation: Array, tau_demand: Array, tau_allocated: Array, feasible: bool,
                   balance_error: float, solve_time_s: float) -> AllocationResult:
    m = AllocationResult()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = "body"
    m.method = method
    m.thrusters = [
        ThrusterAllocation(name=n, tx_n=x, ty_n=y, thrust_n=math.hypot(x, y), azimuth_rad=math.atan2(y, x),
                           power_w=p, utilisation=u)
        for n, x, y, p, u in zip(names, _floats(tx), _floats(ty), _floats(power_w), _floats(utilisation))
    ]
    m.tau_demand, m.tau_allocated = _vec3(tau_demand), _vec3(tau_allocated)
    m.feasible = bool(feasible)
    m.balance_error = float(balance_error)
    m.total_power_w = float(np.sum(power_w))
    m.solve_time_s = float(solve_time_s)
    return m


def by_name(items: Sequence[object], names: Sequence[str], what: str) -> list[object]:
    """Reorder message items (with a ``name``) into the vessel's thruster order."""
    found = {it.name: it for it in items}
    missing = [n for n in names if n not in found]
    if missing:
        raise ValueError(f"{what}: no entry for thruster(s) {', '.join(missing)} (have {', '.join(found)})")
    return [found[n] for n in names]


def thrust_vectors_of_allocation(m: AllocationResult, names: Sequence[str]) -> tuple[Array, Array]:
    rows = by_name(m.thrusters, names, "AllocationResult")
    return (np.array([r.tx_n for r in rows], dtype=float),  # type: ignore[attr-defined]
            np.array([r.ty_n for r in rows], dtype=float))  # type: ignore[attr-defined]


def setpoints_msg(t_ns: int, names: Sequence[str], rpm: Array, azimuth_rad: Array) -> ActuatorSetpoints:
    m = ActuatorSetpoints()
    m.header.stamp = time_msg(t_ns)
    m.thrusters = [ThrusterCommand(name=n, rpm=r, azimuth_rad=a) for n, r, a in zip(names, _floats(rpm), _floats(azimuth_rad))]
    return m


def arrays_of_setpoints(m: ActuatorSetpoints, names: Sequence[str]) -> tuple[Array, Array]:
    rows = by_name(m.thrusters, names, "ActuatorSetpoints")
    return (np.array([r.rpm for r in rows], dtype=float),  # type: ignore[attr-defined]
            np.array([r.azimuth_rad for r in rows], dtype=float))  # type: ignore[attr-defined]


def feedback_msg(t_ns: int, names: Sequence[str], rpm: Array, azimuth_rad: Array, status: Sequence[int]) -> ActuatorFeedback:
    m = ActuatorFeedback()
    m.header.stamp = time_msg(t_ns)
    m.thrusters = [ThrusterFeedback(name=n, rpm=r, azimuth_rad=a, status=int(s))
                   for n, r, a, s in zip(names, _floats(rpm), _floats(azimuth_rad), status)]
    return m


def arrays_of_feedback(m: ActuatorFeedback, names: Sequence[str]) -> tuple[Array, Array, list[int]]:
    rows = by_name(m.thrusters, names, "ActuatorFeedback")
    return (np.array([r.rpm for r in rows], dtype=float),  # type: ignore[attr-defined]
            np.array([r.azimuth_rad for r in rows], dtype=float),  # type: ignore[attr-defined]
            [int(r.status) for r in rows])  # type: ignore[attr-defined]


def truth_msg(t_ns: int, eta: Array, nu: Array, nu_dot: Array, loads: Mapping[str, Array], tau_thrusters: Array) -> PlantTruth:
    m = PlantTruth()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = "tank"
    m.eta, m.nu, m.nu_dot, m.tau_thrusters = (_vec3(v) for v in (eta, nu, nu_dot, tau_thrusters))
    m.loads = [LoadComponent(name=k, tau=_vec3(v)) for k, v in loads.items()]
    return m


def eta_of_truth(m: PlantTruth) -> Array:
    return np.array(m.eta, dtype=float)


def environment_msg(t_ns: int, wave_elevation_m: float, current_speed_m_s: float, current_direction_rad: float,
                    wind_speed_m_s: float, wind_direction_rad: float, carriage_speed_m_s: float,
                    load_ramp: float) -> Environment:
    m = Environment()
    m.header.stamp = time_msg(t_ns)
    m.header.frame_id = "tank"
    m.wave_elevation_m = float(wave_elevation_m)
    m.current_speed_m_s = float(current_speed_m_s)
    m.current_direction_rad = float(current_direction_rad)
    m.wind_speed_m_s = float(wind_speed_m_s)
    m.wind_direction_rad = float(wind_direction_rad)
    m.carriage_speed_m_s = float(carriage_speed_m_s)
    m.load_ramp = float(load_ramp)
    return m


def status_msg(t_ns: int, mode: int, alarms: Sequence[str], eta_reference: Array, radius_m: float,
               radius_max_m: float, heading_error_rad: float, heading_error_max_rad: float, rms_radius_m: float,
               rms_heading_error_rad: float, elapsed_s: float, within_limits: bool) -> DpStatus:
    m = DpStatus()
    m.header.stamp = time_msg(t_ns)
    m.mode = int(mode)
    m.alarms = list(alarms)
    m.eta_reference = _vec3(eta_reference)
    m.radius_m, m.radius_max_m = float(radius_m), float(radius_max_m)
    m.heading_error_rad, m.heading_error_max_rad = float(heading_error_rad), float(heading_error_max_rad)
    m.rms_radius_m, m.rms_heading_error_rad = float(rms_radius_m), float(rms_heading_error_rad)
    m.elapsed_s = float(elapsed_s)
    m.within_limits = bool(within_limits)
    return m


def alarm_msg(t_ns: int, link: str, hardware_id: str, text: str, cleared: bool) -> DiagnosticArray:
    """A stand link's event as a ``diagnostic_msgs/DiagnosticArray`` of one status: level ERROR
    (raised) or OK (cleared), name the link, message the text."""
    m = DiagnosticArray()
    m.header.stamp = time_msg(t_ns)
    m.status = [DiagnosticStatus(level=DiagnosticStatus.OK if cleared else DiagnosticStatus.ERROR, name=link,
                                 message=text, hardware_id=hardware_id)]
    return m
