"""The closed loop of the node graph in one process, without DDS: the same runners, in the same
order and with the same data dependencies as the lockstep graph (the observer reads the previous
tick's allocation and the allocator the previous tick's drive feedback, the bridge the plant's
actuator state of this tick, the plant integrates the next tick with this tick's set-points). Used
by the speed benchmark and to check the graph against an independent execution of the same models.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config.scenario import Scenario
from ..core import indicators as ind
from .lockstep import NS
from .mocap_model import TruthHistory, sample_frame
from .runners import AllocatorRunner, BridgeRunner, ControllerRunner, ObserverRunner, PlantRunner

Array = NDArray[np.float64]


@dataclass
class LoopRecord:
    """Per control tick: time [s], measured pose (NaN in a dropout), estimate, control force,
    allocated force, set-points; per plant step: time and true pose. ``lost_at_s``: the time [s]
    at which a run with ``until_lost`` ended outside its limits (None: it ran to its end)."""

    t: list[float] = field(default_factory=list)
    pose: list[Array] = field(default_factory=list)
    valid: list[bool] = field(default_factory=list)
    eta_hat: list[Array] = field(default_factory=list)
    tau_control: list[Array] = field(default_factory=list)
    tau_allocated: list[Array] = field(default_factory=list)
    thrust_n: list[Array] = field(default_factory=list)
    power_w: list[Array] = field(default_factory=list)
    rpm_cmd: list[Array] = field(default_factory=list)
    azimuth_cmd: list[Array] = field(default_factory=list)
    t_truth: list[float] = field(default_factory=list)
    eta_truth: list[Array] = field(default_factory=list)
    lost_at_s: float | None = None

    def arrays(self) -> dict[str, Array]:
        """The per-sample series as arrays."""
        return {k: np.asarray(v) for k, v in self.__dict__.items() if isinstance(v, list)}


def run_inprocess(scenario: Scenario, plant_dt_s: float = 0.05, tick_s: float = 0.1, *, record: bool = True,
                  until_lost: ind.IndicatorParams | None = None) -> LoopRecord:
    """Run ``scenario`` for its duration; returns what the graph's topics would carry.

    With ``until_lost``, the run ends at the first true pose of its evaluation window (t ≥
    ``start_s``) outside the radius or heading limit, or not finite: from there on the station is
    lost whatever follows (Eqs. 8.1–8.2 take the maximum), so the rest would only cost time. The
    record is then a prefix of the full run's, bit for bit, ending with that pose; ``lost_at_s``
    gives its time (None: the run went to its end).
    """
    substeps = round(tick_s / plant_dt_s)
    # times as the graph has them: integer nanoseconds of sim time divided once (the stamps)
    dt_ns, tick_ns = round(plant_dt_s * NS), round(tick_s * NS)
    plant = PlantRunner(scenario, plant_dt_s)
    obs = ObserverRunner(scenario, tick_s)
    ctrl = ControllerRunner(scenario, tick_s)
    alloc = AllocatorRunner(scenario, tick_s)
    bridge = BridgeRunner(scenario)
    rng = np.random.default_rng([scenario.seed, 1])
    history = TruthHistory(plant_dt_s, scenario.qualisys.latency_s)
    rec = LoopRecord()
    n_ticks = int(round(scenario.duration_s / tick_s)) + 1
    tau_prev = None
    dropped_prev = None  # the drives' feedback of the previous tick: faulted units (the allocator node's side input)
    k_plant = 0
    for k in range(n_ticks):
        t = k * tick_ns / NS
        history.add(k_plant * dt_ns / NS, plant.pose())
        frame = sample_frame(history, t, scenario.qualisys, rng)
        eta_hat_tank, nu_hat_body, _, _ = obs.step(frame.eta, frame.valid, tau_prev)
        if ctrl.at(t):   # a manual-thrust segment of the excitation: DP off, as the controller node
            tau = np.zeros(3)
            ctrl.hold()
        else:
            ctrl.drives_dropped(dropped_prev)
            tau = ctrl.dp_step(t, frame.valid, eta_hat_tank, nu_hat_body)
        ctrl.indicators(t, eta_hat_tank)
        a = alloc.step(tau, t, dropped_prev)
        rpm, az = bridge.setpoints(a.tx_n, a.ty_n, t)
        dropped_prev = plant.faulted() if scenario.drive_faults else None
        tau_prev = a.tau_allocated
        if record:
            rec.t.append(t)
            rec.pose.append(frame.eta)
            rec.valid.append(frame.valid)
            rec.eta_hat.append(eta_hat_tank)
            rec.tau_control.append(tau)
            rec.tau_allocated.append(np.asarray(a.tau_allocated, dtype=float))
            rec.thrust_n.append(np.hypot(a.tx_n, a.ty_n))
            rec.power_w.append(np.asarray(a.power_w, dtype=float))
            rec.rpm_cmd.append(rpm)
            rec.azimuth_cmd.append(az)
        if k == n_ticks - 1:
            break
        for j in range(substeps):
            plant.step(rpm, az)
            k_plant += 1
            pose = plant.pose()
            if j < substeps - 1:
                history.add(k_plant * dt_ns / NS, pose)
            if record:
                rec.t_truth.append(k_plant * dt_ns / NS)
                rec.eta_truth.append(np.array(pose))
            if until_lost is not None and _outside(k_plant * dt_ns / NS, pose, until_lost):
                rec.lost_at_s = k_plant * dt_ns / NS
                return rec
    return rec


def _outside(t_s: float, pose: ArrayLike, limits: ind.IndicatorParams) -> bool:
    """This true pose is evaluated (t ≥ start) and outside a limit, or not finite: the same
    deviation and comparisons as :func:`dp_nodes.core.indicators.indicators` on the record."""
    if t_s < limits.start_s:
        return False
    r, dpsi = ind.deviation(np.asarray(pose, dtype=float).reshape(1, 3), limits.eta_ref_tank)
    return not (float(r[0]) <= limits.radius_limit_m and abs(float(dpsi[0])) <= limits.heading_limit_rad)


def record_indicators(rec: dict[str, Array], params: ind.IndicatorParams) -> tuple[ind.Indicators, ind.Indicators]:
    """(the true footprint, the thrust and power) indicators of a :meth:`LoopRecord.arrays` record
    over ``params``' evaluation window: Eqs. (8.1)–(8.4) on the plant's pose, (8.5)–(8.7) on the
    allocated thrust magnitudes and power."""
    truth = ind.indicators(rec["t_truth"], rec["eta_truth"], params)
    forces = ind.indicators(rec["t"], np.zeros((len(rec["t"]), 3)), params, np.abs(rec["thrust_n"]), rec["power_w"])
    return truth, forces
