"""The small stateful runners the nodes hold: each wraps one core's explicit ``step(state, input,
dt, params)`` so that the node only converts messages. No rclpy here: the in-process loop and the
tests use the same runners. Their parameters come from the scenario (:mod:`dp_nodes.config`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim_plant.simulator import Plant, PlantOutput
from sim_plant.thrusters import ActuatorBank, actuator_state_between
from static_tool.thrust import power_kw
from static_tool.vessel import Vessel

from ..config.scenario import Scenario
from ..config.sections import AllocationSettings, plant_model
from ..core import failsafe as fs
from ..core import indicators as ind
from ..core import mpc, pid
from ..core import observer as obs
from ..core.dynamic_allocation import AllocatorState, DynamicAllocator, capacities_n
from ..core.excitation import Excitation, ManualSegment
from ..core.fixed_angle import FixedAngleAllocator
from ..stand.acs_map import FAULT_DEAD, FAULT_DRIVE, STATUS_READY, STATUS_RUNNING
from .lockstep import NS

Array = NDArray[np.float64]
#: ThrusterFeedback status bits (dp_msgs/ThrusterFeedback)
#: The feedback bits that take a unit out of the allocation: its drive faulted, or it is dead.
DROP_BITS = FAULT_DRIVE | FAULT_DEAD


class DriveFaults:
    """The scenario's mid-run drive faults as a mask at a time [ns of run time]."""

    def __init__(self, scenario: Scenario) -> None:
        names = list(scenario.thruster_names)
        self.n = len(names)
        self._at = [(round(f.at_s * NS), names.index(f.thruster)) for f in scenario.drive_faults]

    def at(self, t_ns: int) -> NDArray[np.bool_]:
        mask = np.zeros(self.n, dtype=bool)
        for at, i in self._at:
            if t_ns >= at:
                mask[i] = True
        return mask


def dropped_by_feedback(status: list[int] | None) -> NDArray[np.bool_] | None:
    """Which units the drives' feedback status words (dp_msgs/ThrusterFeedback) take out of the
    allocation (:data:`DROP_BITS`); None without feedback."""
    if status is None:
        return None
    return np.array([bool(s & DROP_BITS) for s in status], dtype=bool)
#: Thrust below this share of capacity keeps the azimuth where it is [-] (no slewing for nothing)
HOLD_AZIMUTH_BELOW = 1e-4


class PlantRunner:
    """sim_plant's :class:`Plant` for a scenario."""

    def __init__(self, scenario: Scenario, dt_s: float, *, mode: str = "commanded") -> None:
        self.model = plant_model(scenario.vessel_path)
        self.plant = Plant(self.model, scenario.environment, dt_s=dt_s, eta0=scenario.initial_eta, mode=mode,
                           failed=scenario.failed_thrusters)
        self.dt_ns = round(dt_s * NS)
        self.k = 0  # plant steps taken
        # mid-run drive faults act on commanded drives; imposed ones are what a drive did (the
        # emulated stand's ACS, a replayed feedback), fault and all
        self.faults = DriveFaults(scenario if mode == "commanded" else replace(scenario, drive_faults=()))

    def faulted(self) -> NDArray[np.bool_]:
        """Which drives have faulted (scenario ``drive_faults``) by the time now."""
        return self.faults.at(self.k * self.dt_ns)

    def initial_command(self) -> tuple[Array, Array]:
        out = self.plant.output()
        return np.asarray(out.rpm, dtype=float).copy(), np.asarray(out.azimuth_rad, dtype=float).copy()

    def step(self, rpm: Array, azimuth_rad: Array) -> None:
        """One plant step; a faulted drive is told zero rpm (it runs down through its dynamics)."""
        off = self.faulted()
        self.plant.advance(np.where(off, 0.0, rpm) if off.any() else rpm, azimuth_rad)
        self.k += 1

    def pose(self) -> tuple[float, float, float]:
        """The pose now, x [m], y [m], ψ [rad] in the tank frame, without building the full output."""
        return self.plant.eta

    def output(self) -> PlantOutput:
        return self.plant.output()

    def status(self, out: PlantOutput) -> list[int]:
        """dp_msgs/ThrusterFeedback status bits of each drive (a faulted one: FAULT_DRIVE, not ready)."""
        words = []
        for dead, faulted, rpm in zip(out.failed, self.faulted().tolist(), out.rpm):
            running = STATUS_RUNNING if abs(rpm) > 0.0 else 0
            words.append(FAULT_DEAD if dead else FAULT_DRIVE | running if faulted else STATUS_READY | running)
        return words


    def step_imposed(self, start: tuple[Array, Array], end: tuple[Array, Array], fraction: float) -> None:
        """One step (imposed mode) with the actuators' state at ``fraction`` of the way from the
        feedback ``start`` = (rpm, azimuth) to ``end``: like the commanded mode, each step holds the
        state its start has."""
        self.plant.advance(*actuator_state_between(*start, *end, fraction))
        self.k += 1


def make_plant(scenario: Scenario, dt_s: float, *, imposed: bool = False) -> PlantRunner:
    return PlantRunner(scenario, dt_s, mode="imposed" if imposed else "commanded")


class ObserverRunner:
    """The passive observer at the control tick."""

    def __init__(self, scenario: Scenario, dt_s: float) -> None:
        self.params: obs.ObserverParams = scenario.observer
        self.dt = dt_s
        self.state = obs.ObserverState.initial()

    def step(self, eta: Array, usable: bool, tau: Any) -> tuple[Array, Array, Array, Array]:
        """(η̂ tank, ν̂ body, b̂ body, η̂_w tank): what ``dp_msgs/ObserverState`` publishes, in its frames."""
        tau_body = np.zeros(3) if tau is None else np.asarray(tau, dtype=float).reshape(3)
        eta_in = eta if usable else np.full(3, np.nan)
        out, self.state = obs.step(self.state, obs.ObserverInput(eta_in, tau_body, usable), self.dt, self.params)
        return out.eta_hat_tank, out.nu_hat_body, out.bias_hat_body, out.eta_w_hat_tank


def allocation_force_box(settings: AllocationSettings, failed: tuple[str, ...] | list[str] = ()) -> tuple[Array, Array]:
    """(lower, upper) body force [N, N, N·m] the scenario's allocation can give along each axis,
    without the ``failed`` thrusters (:func:`dp_nodes.core.mpc.force_box`): the MPC's force bounds."""
    vessel = settings.vessel
    dead = [t.name in failed for t in vessel.thrusters]
    cap = capacities_n(vessel)
    fa = settings.fixed_angle
    if settings.method == "fixed_angle" and fa is not None:
        return mpc.force_box(vessel, capacity_n=cap, failed=dead, fixed_angles_rad=fa.angles_rad,
                             min_thrust_n=fa.min_thrust_n, max_thrust_n=fa.max_thrust_n)
    return mpc.force_box(vessel, capacity_n=cap, failed=dead)


class ControllerRunner:
    """The control law at the control tick (``controller.method``: the PID, or the MPC), the
    reference, and the live DNV indicators."""

    def __init__(self, scenario: Scenario, dt_s: float) -> None:
        self.params: pid.PidParams = scenario.controller
        self.dt = dt_s
        self.state = pid.PidState.initial()
        self.reference = np.asarray(scenario.reference_eta, dtype=float).copy()
        self.eval_params: ind.IndicatorParams = scenario.evaluation
        self.ind_state = ind.IndicatorState.initial()
        self.last: ind.Indicators | None = None
        self.excitation: Excitation = scenario.excitation
        self._step_index = -1
        self.failsafe_params: fs.FailSafeParams = scenario.failsafe
        self.failsafe = fs.FailSafeState.initial()
        self.failsafe_alarm: str | None = None
        vessel = scenario.allocation.vessel
        cap = np.asarray(capacities_n(vessel), dtype=float)
        lever = np.abs([t.x_m for t in vessel.thrusters])
        self.joystick_full_scale = 0.5 * np.array([cap.sum(), cap.sum(), float(np.sum(cap * lever))])
        self.mpc: mpc.MpcController | None = None
        self._allocation = scenario.allocation
        self._failed = tuple(scenario.failed_thrusters)
        self._lost: tuple[str, ...] = self._failed
        if scenario.mpc is not None:  # its force bounds: what the allocation gives without the failed units
            lo, hi = allocation_force_box(scenario.allocation, self._failed)
            self.mpc = mpc.MpcController(scenario.mpc, dt_s, lo, hi)

    def drives_dropped(self, dropped: NDArray[np.bool_] | None) -> None:
        """The drives the allocator drops this tick (their feedback reports a fault, the allocator's
        side input): the MPC's force box loses them (the allocator's capacity fed back as its force
        bounds). The PID needs nothing."""
        if self.mpc is None or dropped is None:
            return
        names = [t.name for t in self._allocation.vessel.thrusters]
        lost = tuple(sorted({*self._failed, *(n for n, d in zip(names, dropped) if d)}))
        if lost != self._lost:
            self._lost = lost
            self.mpc.set_force_box(*allocation_force_box(self._allocation, lost))

    def at(self, t_s: float) -> bool:
        """The excitation schedule at run time ``t_s`` [s]: the reference step in force becomes
        the reference (once, when it starts); True while a manual-thrust segment holds DP off."""
        k = self.excitation.reference_index(t_s)
        if k != self._step_index:
            self._step_index = k
            if k >= 0:
                self.set_reference(np.array(self.excitation.reference_steps[k].eta, dtype=float))
        return self.excitation.manual_at(t_s) is not None

    def step(self, eta_hat: Array, nu_hat: Array) -> Array:
        if self.mpc is not None:
            return self.mpc.step(eta_hat, nu_hat, self.reference)
        out, self.state = pid.step(self.state, pid.PidInput(eta_hat, nu_hat, self.reference), self.dt, self.params)
        return np.asarray(out.tau_body, dtype=float)

    def dp_step(self, t_s: float, position_usable: bool, eta_hat: Array, nu_hat: Array) -> Array:
        """The DP force at ``t_s`` with the position guard (:mod:`~dp_nodes.core.failsafe`): the
        PID's while the position is trusted, the held and then ramped force while it is lost. An
        estimate that is not finite is rejected (the last force, an alarm) and counts as a tick
        without a usable position."""
        finite = all(math.isfinite(v) for v in (*eta_hat.tolist(), *nu_hat.tolist()))
        out, self.failsafe = fs.assess(self.failsafe, t_s, position_usable and finite, self.failsafe_params)
        self.failsafe_alarm = out.alarm
        if out.lost:
            return fs.held(self.failsafe, out)
        if not finite:  # rejected, never passed on: the last DP force for this tick
            self.failsafe_alarm = "observer estimate not finite: rejected, the last force held"
            return np.array(self.failsafe.last_tau)
        tau = self.step(eta_hat, nu_hat)
        self.failsafe = fs.passed(self.failsafe, tau)
        return tau

    def joystick_tau(self, axes: Array) -> Array:
        """The force [N, N, N·m, body] of joystick ``axes`` (surge, sway, yaw, each in [-1, 1]):
        full deflection is half of what the thrusters give together along that axis (Σ capacity
        for X and Y, Σ capacity·|x| about z), leaving the allocation room to balance."""
        return np.clip(np.asarray(axes, dtype=float), -1.0, 1.0) * self.joystick_full_scale

    def hold(self) -> None:
        """Not in DP: forget the integral (the MPC its last force and disturbance) so that DP
        starts again without a kick."""
        self.state = pid.PidState.initial()
        if self.mpc is not None:
            self.mpc.reset()

    def set_reference(self, ref: Array) -> None:
        self.reference = np.asarray(ref, dtype=float).copy()
        self.eval_params = ind.IndicatorParams(self.reference, self.eval_params.radius_limit_m,
                                               self.eval_params.heading_limit_rad, self.eval_params.start_s,
                                               self.eval_params.max_total_power_w)

    def indicators(self, t_s: float, eta: Array) -> ind.Indicators:
        self.last, self.ind_state = ind.accumulate(self.ind_state, t_s, eta, self.eval_params)
        return self.last

    def alarms(self, i: ind.Indicators) -> list[str]:
        out = [self.failsafe_alarm] if self.failsafe_alarm else []
        if i.radius_m > self.eval_params.radius_limit_m:
            out.append(f"position: {i.radius_m:.3f} m from the reference (limit {self.eval_params.radius_limit_m} m)")
        if abs(i.heading_error_rad) > self.eval_params.heading_limit_rad:
            out.append(f"heading: {math.degrees(i.heading_error_rad):.1f} deg off "
                       f"(limit {math.degrees(self.eval_params.heading_limit_rad):.1f} deg)")
        return out

    def summary(self) -> dict[str, float | bool]:
        i = self.last
        if i is None:
            return {"samples": 0}
        return {"samples": i.n_samples, "radius_max_m": i.radius_max_m,
                "heading_error_max_deg": math.degrees(i.heading_error_max_rad), "rms_radius_m": i.rms_radius_m,
                "rms_heading_error_deg": math.degrees(i.rms_heading_error_rad), "within_limits": i.within_limits}


@dataclass(frozen=True)
class TickAllocation:
    """One tick's allocation as the allocator node publishes it (vessel order; N, W, rad)."""

    method: str
    tx_n: Array
    ty_n: Array
    power_w: Array
    utilisation: Array
    tau_demand: Array
    tau_allocated: Array
    feasible: bool
    balance_error: float
    solve_time_s: float


class AllocatorRunner:
    """The scenario's allocation method at the control tick (with its state for the rate limits)."""

    def __init__(self, scenario: Scenario, dt_s: float) -> None:
        self.settings: AllocationSettings = scenario.allocation
        self.vessel: Vessel = self.settings.vessel
        self.dt = dt_s
        names = [t.name for t in self.vessel.thrusters]
        self._names = names
        self.failed = [n in scenario.failed_thrusters for n in names]
        self._failed0 = list(self.failed)  # the scenario's failure case; a faulted drive adds to it per tick
        self.capacity = capacities_n(self.vessel)
        self._rotates = np.array([t.rotates for t in self.vessel.thrusters])
        self.brake_kw = np.array([t.brake_power_kw for t in self.vessel.thrusters])
        if self.settings.method == "qp":
            self.qp = DynamicAllocator(self.vessel, self.settings.qp)
            self.qp.warm_up(self.failed)
            for i in range(len(names)):  # a drive may fault mid-run: its case ready before it does
                if not self.failed[i]:
                    self.qp.warm_up([f or j == i for j, f in enumerate(self.failed)])
            self.state = AllocatorState.zero(len(names))
        else:
            fa = self.settings.fixed_angle
            assert fa is not None
            self.fixed = self._fixed_first = FixedAngleAllocator(self.vessel, fa)
            self._fixed_steps = []
            for a in scenario.excitation.angle_steps:  # the schedule's angles, prepared once
                angles = fa.angles_rad.copy()
                angles[self._rotates] = a.angles_rad
                self._fixed_steps.append(FixedAngleAllocator(self.vessel, replace(fa, angles_rad=angles)))
        self.excitation: Excitation = scenario.excitation
        self._xy = np.array([[t.x_m, t.y_m] for t in self.vessel.thrusters], dtype=float)

    def _manual(self, m: ManualSegment, tau: Array) -> TickAllocation:
        """The segment's thrust vectors (failed units give none), with what they sum to. The QP's
        rate limits then start from them when DP takes over again: they are where the drives are."""
        tx, ty = m.vectors()
        off = np.asarray(self.failed, dtype=bool)
        tx, ty = np.where(off, 0.0, tx), np.where(off, 0.0, ty)
        if self.settings.method == "qp":
            self.state = AllocatorState(tx, ty, np.where(self._rotates, np.asarray(m.azimuth_rad), self.state.angle_rad))
        thrust = np.hypot(tx, ty)
        util = thrust / self.capacity
        allocated = np.array([tx.sum(), ty.sum(), float(np.sum(self._xy[:, 0] * ty - self._xy[:, 1] * tx))])
        return TickAllocation("manual thrust (excitation schedule)", tx, ty, 1000.0 * power_kw(self.brake_kw, util),
                              util, np.asarray(tau, dtype=float), allocated, True, 0.0, 0.0)

    def step(self, tau: Array, t_s: float | None = None, dropped: NDArray[np.bool_] | None = None) -> TickAllocation:
        """One tick's allocation of ``tau`` (body frame); ``t_s`` [s], the run time, for the
        excitation schedule (manual thrust, the fixed angles in force). A demand that is not
        finite is rejected: no thrust this tick, said in the method. ``dropped``: units the
        drives' feedback reports faulted (:func:`dropped_by_feedback`): allocated without them
        this tick, said in the method."""
        drop = [] if dropped is None else [bool(d) and not f for d, f in zip(dropped.tolist(), self._failed0)]
        self.failed = [f or d for f, d in zip(self._failed0, drop)] if any(drop) else list(self._failed0)
        a = self._step(tau, t_s)
        if any(drop):
            a = replace(a, method=f"{a.method}; without {', '.join(n for n, d in zip(self._names, drop) if d)} "
                                  "(drive fault)")
        return a

    def _step(self, tau: Array, t_s: float | None) -> TickAllocation:
        if not all(math.isfinite(v) for v in np.asarray(tau, dtype=float).tolist()):
            zero = np.zeros(len(self.failed))
            return TickAllocation(f"rejected: demand {np.asarray(tau).tolist()} not finite", zero, zero.copy(),
                                  zero.copy(), zero.copy(), np.zeros(3), np.zeros(3), False, 0.0, 0.0)
        if t_s is not None and not self.excitation.empty:
            m = self.excitation.manual_at(t_s)
            if m is not None:
                return self._manual(m, tau)
            if self.settings.method != "qp":
                k = self.excitation.angle_index(t_s)
                self.fixed = self._fixed_steps[k] if k >= 0 else self._fixed_first
        if self.settings.method == "qp":
            a, self.state = self.qp.step(self.state, tau, self.dt, failed=self.failed)
            return TickAllocation(a.method, a.tx_n, a.ty_n, a.power_w, a.utilisation, a.tau_demand, a.tau_allocated,
                                  a.feasible, a.balance_error, a.solve_time_s)
        f = self.fixed.allocate(tau, self.failed)
        util = f.thrust_n / self.capacity
        power = 1000.0 * power_kw(self.brake_kw, util)
        scale = max(1.0, *(abs(v) for v in f.tau_demand.tolist()))
        # ‖residual‖ as np.linalg.norm computes it (√(r·r)), without its per-call checks
        return TickAllocation(f.method, f.tx_n, f.ty_n, power, util, f.tau_demand, f.tau_allocated, f.feasible,
                              math.sqrt(float(f.residual @ f.residual)) / scale, f.solve_time_s)


class BridgeRunner:
    """Thrust vectors → rpm and azimuth set-points through the thruster model (T = a·n|n|).

    An azimuthing unit points along its thrust vector; below ``HOLD_AZIMUTH_BELOW`` of its
    capacity it keeps the last direction (no chasing the angle of a vanishing vector). Under the
    stand's fixed-angle allocation it stays at its fixed angle and a vector against that angle is
    thrust astern (negative rpm), never a turn: the stand controlled revolutions only during a
    run. A fixed unit gives the vector's component along its axis. Per thruster on floats.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.params = p = plant_model(scenario.vessel_path).thrusters
        self.capacity = capacities_n(scenario.allocation.vessel)
        self.azimuth = np.asarray(p.fixed_azimuth_rad, dtype=float).copy()
        self._bank = ActuatorBank(p, (False,) * p.count, 1.0)  # for its scalar thrust → rpm only
        self._steer = p.azimuthing.tolist()
        self._hold = (HOLD_AZIMUTH_BELOW * np.asarray(self.capacity, dtype=float)).tolist()
        self._axis = list(zip(np.cos(p.fixed_azimuth_rad).tolist(), np.sin(p.fixed_azimuth_rad).tolist()))
        self.excitation: Excitation = scenario.excitation
        self._slot = {i: k for k, i in enumerate(i for i, s in enumerate(self._steer) if s)}  # unit → its angle in a step
        fa = scenario.allocation.fixed_angle if scenario.allocation.method == "fixed_angle" else None
        self._fixed_angles: tuple[float, ...] | None = None if fa is None else \
            tuple(float(fa.angles_rad[i]) for i in self._slot)

    def setpoints(self, tx: Array, ty: Array, t_s: float | None = None, *, stopped: bool = False) -> tuple[Array, Array]:
        """(rpm, azimuth [rad]) set-points; ``t_s`` [s], the run time: once an azimuth-schedule
        step is in force (and no manual segment), each rotating unit is set to its angle whatever
        its thrust, as the stand turns the pair — a vanishing vector has no direction to give.
        ``stopped``: the emergency stop is on: zero rpm at once, whatever the allocation (its
        rate limits would take the thrust down over several ticks), the azimuths held."""
        if stopped or not all(math.isfinite(v) for v in (*np.asarray(tx).tolist(), *np.asarray(ty).tolist())):
            return np.zeros(len(self._steer)), self.azimuth.copy()  # (a thrust that is not finite: rejected)
        az = self.azimuth.tolist()
        fixed: tuple[float, ...] | None = None
        manual = t_s is not None and self.excitation.manual_at(t_s) is not None
        if t_s is not None and self.excitation.angle_steps and not manual:
            k = self.excitation.angle_index(t_s)
            fixed = self.excitation.angle_steps[k].angles_rad if k >= 0 else None
        if fixed is None and not manual:
            fixed = self._fixed_angles
        thrust = []
        for i, (x, y) in enumerate(zip(np.asarray(tx, dtype=float).tolist(), np.asarray(ty, dtype=float).tolist())):
            if self._steer[i]:
                mag = math.hypot(x, y)
                if fixed is not None:
                    az[i] = b = fixed[self._slot[i]]
                    if x * math.cos(b) + y * math.sin(b) < 0.0:
                        mag = -mag  # against the fixed angle: astern
                elif mag > self._hold[i]:
                    az[i] = math.atan2(y, x)
                thrust.append(mag)
            else:
                c, s = self._axis[i]
                thrust.append(x * c + y * s)
        self.azimuth = np.array(az)
        return np.array(self._bank.rpm_for_thrust(thrust)), np.array(az)

    @staticmethod
    def status(plant_status: list[int]) -> list[int]:
        return list(plant_status)
