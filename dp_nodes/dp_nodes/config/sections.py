"""The scenario's sections for sim_plant and the control cores, read into their frozen dataclasses.

The one place in dp_nodes where a section mapping becomes parameters: the cores (``dp_nodes.core``)
receive dataclasses and never see a mapping. Vessel numbers come from the vessel file (its plant
model: M, D and the drives' bollard pulls), never from copies in code. Every error is an
:class:`~static_tool.errors.InputError` naming the file, the dotted field and the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim_plant.config import environment_from_mapping, load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.model import PlantModel
from static_tool.fields import FieldReader
from static_tool.vessel import Vessel, load_vessel

from ..core import indicators as ind
from ..core import mpc, pid
from ..core import observer as obs
from ..core.dynamic_allocation import (
    DEFAULT_FULL_THRUST_RAMP_S,
    DEFAULT_SLEW_DEG_S,
    DynamicAllocationParams,
    capacities_n,
)
from ..core.fixed_angle import FixedAngleParams
from ..core.mpc import MpcParams
from .fields import matrix3, per_thruster, scalar, vector

Array = NDArray[np.float64]
METHODS = ("qp", "fixed_angle")
#: The stand's station-keeping limits at model scale (dissertation Table 7.3: 5 m and 3° at full
#: scale, 0.14 m at 1:36), the default of a scenario's ``evaluation:`` section.
MODEL_RADIUS_LIMIT_M = 0.14
MODEL_HEADING_LIMIT_DEG = 3.0

_MODELS: dict[Path, PlantModel] = {}


def plant_model(vessel_path: Path) -> PlantModel:
    """The vessel file's plant model (read and validated once per process)."""
    key = Path(vessel_path).resolve()
    if key not in _MODELS:
        _MODELS[key] = load_plant_model(key)
    return _MODELS[key]


def environment(raw: object, source: str) -> EnvironmentSpec:
    """The ``environment:`` section (sim_plant validates it)."""
    return environment_from_mapping(raw, source, "environment")


def read_observer(raw: object, source: str, path: str, *, mass: ArrayLike, damping: ArrayLike) -> obs.ObserverParams:
    """Read an ``observer:`` section. All fields are optional::

        enabled: true                 # false = pass-through (test 27, "no observer")
        mass_matrix: [[..], [..], [..]]   # M = M_RB + M_A; default ``mass`` (the vessel's)
        damping_matrix: [[..], ...]   # D, positive (-D ν is the damping force); default ``damping``
        wave_damping: 0.3             # λ (one number or [x, y, ψ])
        wave_peak_rad_s: 5.0          # ω0
        notch_damping: 1.0            # ζ_n
        cutoff_ratio: 1.23            # ω_c / ω0
        K11: [..], K12: [..], K2: [..]   # override the computed wave-filter gains
        K3: [700, 1100, 1100]
        K4: 2000
        bias_time_constant_s: 1000
        bypass_velocity_time_s: 0.5

    Raises
    ------
    InputError
        Naming ``source``, the field and the value, e.g. for a damping matrix with the
        dissertation's negative sign or a notch damping not above λ.
    """
    r = FieldReader(source)
    obj = r.section(raw, path, {"enabled", "mass_matrix", "damping_matrix", "wave_damping", "wave_peak_rad_s",
                                "notch_damping", "cutoff_ratio", "K11", "K12", "K2", "K3", "K4",
                                "bias_time_constant_s", "bypass_velocity_time_s"})
    m = matrix3(r, obj, "mass_matrix", path, default=np.asarray(mass, dtype=float))
    d = matrix3(r, obj, "damping_matrix", path, default=np.asarray(damping, dtype=float))
    where_m = f"{path}.mass_matrix" if "mass_matrix" in obj else f"{path}.mass_matrix (default)"
    if not np.allclose(m, m.T, rtol=1e-9, atol=1e-12) or np.min(np.linalg.eigvalsh(0.5 * (m + m.T))) <= 0.0:
        raise r.fail(where_m, m.tolist(), "must be symmetric positive definite")
    where_d = f"{path}.damping_matrix" if "damping_matrix" in obj else f"{path}.damping_matrix (default)"
    if np.min(np.linalg.eigvalsh(0.5 * (d + d.T))) < 0.0:
        raise r.fail(where_d, d.tolist(), "must be dissipative (symmetric part positive semidefinite): the damping "
                     "force is -D nu, so D holds -X_u, -Y_v, ... (the dissertation prints the negative derivatives)")
    lam = vector(r, obj, "wave_damping", path, 3, default=obs.DEFAULT_WAVE_DAMPING, positive=True)
    w0 = vector(r, obj, "wave_peak_rad_s", path, 3, default=obs.DEFAULT_WAVE_PEAK_RAD_S, positive=True)
    zeta = vector(r, obj, "notch_damping", path, 3, default=obs.DEFAULT_NOTCH_DAMPING, positive=True)
    for i in range(3):
        if zeta[i] <= lam[i]:
            raise r.fail(f"{path}.notch_damping", zeta.tolist(), f"must exceed wave_damping ({lam.tolist()}) "
                         "for a notch (Fossen 2021)")
    ratio = r.number(obj, "cutoff_ratio", path, default=obs.DEFAULT_CUTOFF_RATIO, positive=True)
    if ratio <= 1.0:
        raise r.fail(f"{path}.cutoff_ratio", ratio, "must be > 1 (omega_c above omega_0, Fossen 2021)")
    k11, k12, k2 = obs.wave_filter_gains(lam, w0, ratio * w0, zeta)
    return obs.ObserverParams(
        mass=m,
        damping=d,
        wave_damping=lam,
        wave_peak_rad_s=w0,
        K11=vector(r, obj, "K11", path, 3, default=k11),
        K12=vector(r, obj, "K12", path, 3, default=k12),
        K2=vector(r, obj, "K2", path, 3, default=k2, minimum=0.0),
        K3=vector(r, obj, "K3", path, 3, default=obs.DEFAULT_K3, minimum=0.0),
        K4=vector(r, obj, "K4", path, 3, default=obs.DEFAULT_K4, minimum=0.0),
        bias_time_s=vector(r, obj, "bias_time_constant_s", path, 3, default=obs.DEFAULT_BIAS_TIME_S, positive=True),
        enabled=r.flag(obj, "enabled", path, default=True),
        bypass_velocity_time_s=r.number(obj, "bypass_velocity_time_s", path,
                                        default=obs.DEFAULT_BYPASS_VELOCITY_TIME_S, positive=True),
    )


def read_controller(raw: object, source: str, path: str = "controller") -> pid.PidParams:
    """Read a ``controller:`` section (every field optional, defaults = prototype)::

        kp: [80, 80, 80]        # N/m, N/m, N·m/rad (one number or [x, y, ψ])
        ki: [0.3, 0.3, 0.1]     # N/(m·s), N/(m·s), N·m/(rad·s)
        kd: [70, 100, 100]      # N·s/m, N·s/m, N·m·s/rad
        tau_max: [.inf, .inf, .inf]      # body-frame saturation for the anti-windup [N, N, N·m]
        reference_rate_m_s: .inf         # reference smoothing, x and y
        reference_rate_deg_s: .inf       # reference smoothing, heading
        method: pid                      # pid | mpc (read_mpc; the PID's gains are kept either way)

    Raises
    ------
    InputError
        Naming ``source``, the field and the value (negative gain, wrong length, …).
    """
    r = FieldReader(source)
    obj = r.section(raw, path, {"kp", "ki", "kd", "tau_max", "reference_rate_m_s", "reference_rate_deg_s", "method",
                                "mpc"})
    rate_xy = scalar(r, obj, "reference_rate_m_s", path, default=math.inf, positive=True, allow_inf=True)
    rate_psi = scalar(r, obj, "reference_rate_deg_s", path, default=math.inf, positive=True, allow_inf=True)
    return pid.PidParams(
        Kp=vector(r, obj, "kp", path, 3, default=pid.PROTOTYPE_KP, minimum=0.0),
        Ki=vector(r, obj, "ki", path, 3, default=pid.PROTOTYPE_KI, minimum=0.0),
        Kd=vector(r, obj, "kd", path, 3, default=pid.PROTOTYPE_KD, minimum=0.0),
        tau_max_body=vector(r, obj, "tau_max", path, 3, default=math.inf, positive=True, allow_inf=True),
        reference_rate=np.array([rate_xy, rate_xy, math.radians(rate_psi)]),
    )


#: controller.method: the dissertation's two control laws
CONTROLLERS = ("pid", "mpc")


def read_mpc(raw: object, source: str, path: str = "controller", *, mass: Array, damping: Array) -> MpcParams | None:
    """The MPC of a ``controller:`` section with ``method: mpc`` (None for the PID)::

        method: mpc
        mpc:                             # every field optional, defaults = the prototype's
          horizon: 20                    # steps
          step_s: 0.5                    # [s]
          force_max: [40, 70, 70]        # [N, N, N·m], within the allocation's box
          position_max: [0.2, 0.2]       # [m], soft
          heading_max_deg: 3             # soft
          speed_max: [0.3, 0.3]          # [m/s], soft
          yaw_rate_max_deg_s: 2          # soft
          delta_weight: [0.1, 0.5, 0.1]  # λ_MPC per axis
          slack_weight: 1000
          disturbance_time_s: 20         # .inf: no disturbance estimate

    ``mass``/``damping`` are the prediction model's M and D_L (the plant model's, one source of numbers).
    """
    r = FieldReader(source)
    obj = r.section(raw, path, {"kp", "ki", "kd", "tau_max", "reference_rate_m_s", "reference_rate_deg_s", "method",
                                "mpc"})
    method = r.choice(obj, "method", path, CONTROLLERS, default="pid")
    if method != "mpc":
        if "mpc" in obj:
            raise r.fail(f"{path}.mpc", "<section>", f"only with {path}.method mpc (it is {method})")
        return None
    where = f"{path}.mpc"
    m = r.section(obj.get("mpc"), where, {"horizon", "step_s", "force_max", "position_max", "heading_max_deg",
                                          "speed_max", "yaw_rate_max_deg_s", "delta_weight", "slack_weight",
                                          "disturbance_time_s"})
    horizon = r.number(m, "horizon", where, default=float(mpc.PROTOTYPE_HORIZON), positive=True)
    if horizon != int(horizon):
        raise r.fail(f"{where}.horizon", horizon, "must be a whole number of steps")
    pos = vector(r, m, "position_max", where, 2, default=mpc.PROTOTYPE_POSITION_MAX[:2], positive=True)
    spd = vector(r, m, "speed_max", where, 2, default=mpc.PROTOTYPE_SPEED_MAX[:2], positive=True)
    psi = scalar(r, m, "heading_max_deg", where, default=math.degrees(mpc.PROTOTYPE_POSITION_MAX[2]), positive=True)
    rate = scalar(r, m, "yaw_rate_max_deg_s", where, default=math.degrees(mpc.PROTOTYPE_SPEED_MAX[2]), positive=True)
    return MpcParams(
        mass=mass, damping=damping, horizon=int(horizon),
        step_s=scalar(r, m, "step_s", where, default=mpc.PROTOTYPE_STEP_S, positive=True),
        force_max=vector(r, m, "force_max", where, 3, default=mpc.PROTOTYPE_FORCE_MAX, positive=True),
        position_max=np.array([*pos, math.radians(psi)]),
        speed_max=np.array([*spd, math.radians(rate)]),
        delta_weight=vector(r, m, "delta_weight", where, 3, default=mpc.PROTOTYPE_DELTA_WEIGHT, positive=True),
        slack_weight=scalar(r, m, "slack_weight", where, default=mpc.DEFAULT_SLACK_WEIGHT, positive=True),
        disturbance_time_s=scalar(r, m, "disturbance_time_s", where, default=mpc.DEFAULT_DISTURBANCE_TIME_S,
                                  positive=True, allow_inf=True),
    )


def read_dynamic_allocation(raw: object, source: str, path: str, vessel: Vessel) -> DynamicAllocationParams:
    """Read the QP allocation section (all optional)::

        slew_deg_s: 90                    # one number or {thruster: number}; .inf = none
        thrust_rate_n_s: {Thr1: 1.5, ...} # default capacity / full_thrust_ramp_s
        full_thrust_ramp_s: 3.33
        change_weight: 0.0

    Raises
    ------
    InputError
        Naming ``source``, the field and the value.
    """
    r = FieldReader(source)
    obj = r.section(raw, path, {"slew_deg_s", "thrust_rate_n_s", "full_thrust_ramp_s", "change_weight"})
    names = [t.name for t in vessel.thrusters]
    slew = per_thruster(r, obj, "slew_deg_s", path, names, default=DEFAULT_SLEW_DEG_S, positive=True,
                        allow_inf=True)
    ramp = scalar(r, obj, "full_thrust_ramp_s", path, default=DEFAULT_FULL_THRUST_RAMP_S, positive=True)
    caps = capacities_n(vessel)
    if "thrust_rate_n_s" in obj:
        rate = per_thruster(r, obj, "thrust_rate_n_s", path, names, default=math.nan, positive=True,
                            allow_inf=True)
        rate = np.where(np.isnan(rate), caps / ramp, rate)
    else:
        rate = caps / ramp
    return DynamicAllocationParams(rate, np.radians(slew), scalar(r, obj, "change_weight", path, default=0.0, minimum=0.0))


def read_fixed_angle(raw: object, source: str, path: str, vessel: Vessel) -> FixedAngleParams:
    """Read the stand allocation section::

        angles_deg: {Thr1: 315, Thr2: 252}     # every rotating thruster (thrust angle, CCW from +x)
        lumped: [[Thr3, Thr4]]                  # default: all tunnels in one group
        weights: {Thr3: 0.5, Thr4: 0.5}         # split within a group (default equal)
        max_thrust_n: {Thr1: 5.0, ...}          # optional ahead capacities [N] (default none)
        astern_thrust_n: {Thr1: 4.5, ...}       # optional astern capacities [N], 0 = not astern

    Raises
    ------
    InputError
        Naming ``source``, the field and the value.
    """
    r = FieldReader(source)
    obj = r.section(raw, path, {"angles_deg", "lumped", "weights", "max_thrust_n", "astern_thrust_n"})
    names = [t.name for t in vessel.thrusters]
    rot = [t.name for t in vessel.thrusters if t.rotates]
    if rot and "angles_deg" not in obj:
        raise r.fail(f"{path}.angles_deg", "<missing>", f"give the fixed angle of {', '.join(rot)}")
    if rot:
        r.mapping(obj["angles_deg"], f"{path}.angles_deg")
    ang = per_thruster(r, obj, "angles_deg", path, rot) if rot else np.zeros(0)
    lumped = None
    if "lumped" in obj:
        lumped = []
        for gi, g in enumerate(r.items(obj, "lumped", path, required=True)):
            where = f"{path}.lumped[{gi}]"
            if not isinstance(g, list) or not g:
                raise r.fail(where, g, "expected a list of thruster names")
            for n in g:
                if n not in names:
                    raise r.fail(where, n, f"no thruster of that name (have: {', '.join(names)})")
                if n in rot:
                    raise r.fail(where, n, "a rotating thruster has its own fixed angle and cannot be lumped")
            lumped.append([str(n) for n in g])
    weights = None
    if "weights" in obj:
        w = per_thruster(r, obj, "weights", path, names, default=1.0, positive=True)
        weights = dict(zip(names, w.tolist()))
    caps = None
    if "max_thrust_n" in obj:
        c = per_thruster(r, obj, "max_thrust_n", path, names, default=math.inf, positive=True, allow_inf=True)
        caps = dict(zip(names, c.tolist()))
    astern = None
    if "astern_thrust_n" in obj:
        # a name left out keeps the vessel file's reading (NaN marks it here)
        c = per_thruster(r, obj, "astern_thrust_n", path, names, default=math.nan, minimum=0.0, allow_inf=True)
        astern = {n: v for n, v in zip(names, c.tolist()) if not math.isnan(v)}
    return FixedAngleParams.for_vessel(vessel, {n: math.radians(a) for n, a in zip(rot, ang)}, lumped=lumped,
                                       weights=weights, max_thrust_n=caps, astern_thrust_n=astern)


def read_evaluation(raw: object, source: str, path: str, eta_ref_tank: ArrayLike,
                    max_total_power_w: float | None = None) -> ind.IndicatorParams:
    """Read an ``evaluation:`` section (``radius_limit_m``, ``heading_limit_deg``, ``start_s``,
    ``max_total_power_w``; all optional: the stand's model-scale limits, from t = 0).

    Raises
    ------
    InputError
        Naming ``source``, the field and the value.
    """
    r = FieldReader(source)
    obj = r.section(raw, path, _EVALUATION_KEYS)
    power = max_total_power_w
    if "max_total_power_w" in obj:
        power = scalar(r, obj, "max_total_power_w", path, positive=True)
    radius_m, heading_deg = _limits(r, obj, path)
    return ind.IndicatorParams(
        np.asarray(eta_ref_tank, dtype=float),
        radius_m,
        math.radians(heading_deg),
        r.number(obj, "start_s", path, default=0.0, minimum=0.0),
        power,
    )


_EVALUATION_KEYS = {"radius_limit_m", "heading_limit_deg", "start_s", "max_total_power_w"}


def _limits(r: FieldReader, obj: dict[str, object], path: str) -> tuple[float, float]:
    return (r.number(obj, "radius_limit_m", path, default=MODEL_RADIUS_LIMIT_M, positive=True),
            r.number(obj, "heading_limit_deg", path, default=MODEL_HEADING_LIMIT_DEG, positive=True))


def evaluation_limits(raw_scenario: object | None, source: str) -> tuple[float, float]:
    """(radius limit [m], heading limit [deg]) of a scenario mapping (its ``evaluation:`` section,
    read as :func:`read_evaluation` reads it), for the Rerun views of a run. Without a scenario (a
    bag of the real stand has none) or without the fields: the model-scale defaults.

    Raises
    ------
    InputError
        Naming ``source``, the field and the value.
    """
    if raw_scenario is None:
        return MODEL_RADIUS_LIMIT_M, MODEL_HEADING_LIMIT_DEG
    r = FieldReader(source)
    obj = r.section(r.mapping(raw_scenario, "<top>").get("evaluation"), "evaluation", _EVALUATION_KEYS)
    return _limits(r, obj, "evaluation")


def observer(raw: object, source: str, vessel_path: Path) -> obs.ObserverParams:
    """The ``observer:`` section; M and D default to the plant model's (one source of numbers)."""
    m = plant_model(vessel_path)
    return read_observer(raw, source, "observer", mass=m.mass_matrix, damping=m.damping.linear_matrix())


def controller(raw: object, source: str) -> pid.PidParams:
    return read_controller(raw, source, "controller")


def controller_mpc(raw: object, source: str, vessel_path: Path) -> MpcParams | None:
    """The ``controller:`` section's MPC (None: the PID); M and D_L are the plant model's."""
    m = plant_model(vessel_path)
    return read_mpc(raw, source, "controller", mass=m.mass_matrix, damping=m.damping.linear_matrix())


@dataclass(frozen=True)
class AllocationSettings:
    """``allocation:``: ``method`` qp (the simulator's, Eqs. 5.22–5.24) or fixed_angle (the stand's,
    Eqs. 7.1–7.3), with each method's own sub-section."""

    method: str
    qp: DynamicAllocationParams
    fixed_angle: FixedAngleParams | None
    vessel: Vessel  # with the drives' bollard pulls (drive_limited_vessel)


def drive_limited_vessel(vessel: Vessel, vessel_path: Path) -> Vessel:
    """The vessel with each thruster's bollard pull set to what its drive model can deliver,
    a·n_max² forward and a_rev·n_min² astern (the plant's thrusters, sim_plant.thrusters), so that
    the allocation never asks for more than the simulated (or real) drives give. DNV's nominal
    thrust formula is for the static capability, not for these model-scale drives."""
    p = plant_model(vessel_path).thrusters
    fwd = p.thrust_coefficient_n_per_rpm2 * p.rpm_max**2
    rev = p.reverse_thrust_coefficient_n_per_rpm2 * np.minimum(p.rpm_min, 0.0) ** 2
    thrusters = tuple(replace(t, thrust_n=float(f), thrust_reverse_n=float(b)) for t, f, b in zip(vessel.thrusters, fwd, rev))
    return replace(vessel, thrusters=thrusters)


def allocation(raw: object, source: str, vessel_path: Path) -> AllocationSettings:
    r = FieldReader(source)
    m = r.section(raw, "allocation", {"method", "qp", "fixed_angle"})
    method = r.choice(m, "method", "allocation", METHODS, default="qp")
    vessel = drive_limited_vessel(load_vessel(vessel_path), vessel_path)
    fixed = None
    if method == "fixed_angle" or "fixed_angle" in m:
        fa = dict(r.mapping(m.get("fixed_angle") or {}, "allocation.fixed_angle"))
        # the drives' limits, ahead and astern, unless the scenario gives its own
        fa.setdefault("max_thrust_n", {t.name: t.thrust_n for t in vessel.thrusters})
        fa.setdefault("astern_thrust_n", {t.name: t.thrust_reverse_n for t in vessel.thrusters})
        fixed = read_fixed_angle(fa, source, "allocation.fixed_angle", vessel)
    return AllocationSettings(method, read_dynamic_allocation(m.get("qp"), source, "allocation.qp", vessel), fixed, vessel)


def evaluation(raw: object, source: str, vessel: Vessel, reference: Array) -> ind.IndicatorParams:
    total_w = 1000.0 * sum(t.brake_power_kw for t in vessel.thrusters)
    return read_evaluation(raw, source, "evaluation", reference, max_total_power_w=total_w)
