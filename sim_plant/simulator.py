"""The simulated vessel in the tank: fixed-step RK4 of the hull with the thrusters' actuator dynamics.

One :meth:`Plant.step` advances dt (default 0.05 s, dissertation §3.2.2):

1. The thrust over [t, t + dt] is that of the actual actuator state at t (zero-order hold of
   the drives' output; in *imposed* mode, the rpm and azimuth given to this step).
2. RK4 of ẋ = f(t, x, τ_thr, params) (dynamics.py), the environment evaluated at the stages.
3. The drives move towards the commands (rate-limited first-order lags, thrusters.py); so a
   command given at t acts on the thrust from t + dt on.
4. The output at t + dt, with ν̇ the derivative there at the drives' new state — which is also
   the next step's first RK4 stage (reused: four derivative evaluations per step in all, the
   output's ν̇ included).

The state (:class:`PlantState`) is small, immutable and explicit: :attr:`Plant.state` and
:meth:`Plant.restore` give lockstep runs, branching and bit-identical replays. Everything else
(the model, the seeded wave excitation) is a deterministic function of the construction
arguments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.kinematics import wrap_pi_scalar

from .dynamics import PlantParams, WaveTerm, WindTerm, plant_derivative, plant_loads
from .environment import EnvironmentSpec
from .integrators import rk4_step
from .model import PlantModel, interaction_loss_factors
from .thrusters import ActuatorBank
from .waves import WaveExcitation, WaveLoadTable, wave_components

Array = NDArray[np.float64]
MODES = ("commanded", "imposed")


@dataclass(frozen=True)
class PlantState:
    """Complete dynamic state at step ``step`` (t = t0 + step·dt).

    ``eta`` (x [m], y [m], ψ [rad]) tank frame; ``nu`` (u [m/s], v [m/s], r [rad/s]) body frame;
    ``rpm`` and ``azimuth_rad`` the actual drive states, in the vessel file's thruster order.
    """

    step: int
    t_s: float
    eta: tuple[float, float, float]
    nu: tuple[float, float, float]
    rpm: tuple[float, ...]
    azimuth_rad: tuple[float, ...]


@dataclass(frozen=True)
class PlantOutput:
    """What the plant shows at one instant (SI; tank-frame angles CCW from tank +x).

    ``loads`` holds every enabled effect's generalised force (body frame, at the body origin),
    so that M ν̇ = τ_thrusters + Σ loads. Current and wind directions are where they go **to**
    (as dp_msgs/Environment); ``current_speed_m_s`` is the ramped speed acting on the hull, and
    ``wave_elevation_m`` (at the probe) includes the ramp like the wave loads.
    """

    t: float
    eta: Array
    nu: Array
    nu_dot: Array
    tau_thrusters: Array
    rpm: Array
    azimuth_rad: Array
    thrust_n: Array
    failed: NDArray[np.bool_]
    wave_elevation_m: float
    current_speed_m_s: float
    current_direction_rad: float
    wind_speed_m_s: float
    wind_direction_rad: float
    carriage_speed_m_s: float
    load_ramp: float
    _x: tuple[float, ...] = field(repr=False, compare=False, default=())
    _params: PlantParams | None = field(repr=False, compare=False, default=None)

    @cached_property
    def loads(self) -> dict[str, Array]:
        """Every enabled effect's load (X [N], Y [N], N [N·m]), body frame; computed on first use."""
        assert self._params is not None
        return {k: np.array(v) for k, v in plant_loads(self.t, self._x, self._params).items()}


def _floats(values: Sequence[float] | Array) -> list[float]:
    if isinstance(values, np.ndarray):
        return [float(v) for v in values.ravel().tolist()] if values.dtype != np.float64 else values.ravel().tolist()
    return [float(v) for v in values]


def _zero_table() -> WaveLoadTable:
    z = np.zeros((1, 2, 3))
    return WaveLoadTable(np.array([1.0, 2.0]), np.zeros(1), z.astype(complex), z, "no wave loads")


class Plant:
    """The vessel of a :class:`PlantModel` in an :class:`EnvironmentSpec`, stepped at a fixed dt.

    Parameters
    ----------
    model, environment
        What is simulated.
    dt_s
        Step [s].
    eta0, nu0
        Initial pose (tank frame: x, y [m], ψ [rad]) and velocity (body frame).
    t0_s
        Time of the initial state [s]; the load ramp and the wave record start here.
    mode
        ``"commanded"``: :meth:`step` takes rpm/azimuth set-points that pass through the drive
        dynamics. ``"imposed"``: it takes the actual rpm/azimuth (replay of recorded actuator
        feedback), applied as given for that step.
    rpm0, azimuth0_rad
        Initial drive states (default 0 rpm; azimuthing units at 0 rad, fixed ones at theirs).
    failed
        Names of dead thrusters: no thrust whatever they are told (and, with the model's
        interaction losses on, the others lose thrust when they flush them).
    """

    def __init__(
        self,
        model: PlantModel,
        environment: EnvironmentSpec,
        *,
        dt_s: float = 0.05,
        eta0: ArrayLike = (0.0, 0.0, 0.0),
        nu0: ArrayLike = (0.0, 0.0, 0.0),
        t0_s: float = 0.0,
        mode: str = "commanded",
        rpm0: ArrayLike | None = None,
        azimuth0_rad: ArrayLike | None = None,
        failed: Sequence[str] = (),
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, not {mode!r}")
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, not {dt_s}")
        tp = model.thrusters
        unknown = [n for n in failed if n not in tp.names]
        if unknown:
            raise ValueError(f"failed thrusters {unknown} not in the vessel ({', '.join(tp.names)})")
        self.model = model
        self.environment = environment
        self.dt_s = float(dt_s)
        self.t0_s = float(t0_s)
        self.mode = mode
        self.failed = tuple(n in failed for n in tp.names)
        if model.interaction_losses:  # on top of the effects' losses (ones without)
            tp = replace(tp, loss_factor=tp.loss_factor * interaction_loss_factors(model.vessel, self.failed))
        self.thruster_params = tp
        self.bank = ActuatorBank(tp, self.failed, self.dt_s)
        eta = tuple(float(v) for v in np.asarray(eta0, dtype=float).reshape(3))
        nu = tuple(float(v) for v in np.asarray(nu0, dtype=float).reshape(3))

        env = environment
        self.excitation: WaveExcitation | None = None
        wave_term = None
        if env.waves is not None:
            table = model.waves.table if model.waves is not None else _zero_table()
            names = tuple(e.name for e in model.effects if e.name.startswith("wave_")
                          and not (e.name == "wave_drift_slow" and env.waves.drift == "mean"))
            gain = model.waves.drift_gain if model.waves is not None else 1.0
            weights = tuple((1.0 if n == "wave_first_order" else gain) if n in names else 0.0
                            for n in ("wave_first_order", "wave_drift_mean", "wave_drift_slow"))
            self.excitation = WaveExcitation(wave_components(env.waves), table, reference_m=(eta[0], eta[1]),
                                             probe_m=env.probe_m, t0_s=self.t0_s, half_step_s=0.5 * self.dt_s,
                                             weights=weights)  # type: ignore[arg-type]
            if model.waves is not None:
                wave_term = WaveTerm(self.excitation, env.waves.from_rad, names, drift_gain=gain)
        wind_term = None
        if model.wind is not None and (env.wind.speed_m_s > 0.0 or model.fan_wind[0] > 0.0):
            wind_term = WindTerm(model.wind, env.wind.speed_m_s, env.wind.from_rad, model.fan_wind)
        self.params = PlantParams(model, env, t0_s=self.t0_s, dt_s=self.dt_s, waves=wave_term, wind=wind_term)
        vx, vy = self.params.vcx, self.params.vcy  # the environment's, and the model's own (an effect)
        self._current_speed = math.hypot(vx, vy)
        self._current_dir = math.atan2(vy, vx) if self._current_speed > 0.0 else env.current.going_to_rad
        self._wind_to = wrap_pi_scalar(env.wind.from_rad + math.pi)

        n = tp.count
        rpm = [0.0] * n if rpm0 is None else [float(v) for v in np.asarray(rpm0, dtype=float).reshape(n)]
        if azimuth0_rad is None:
            az = tp.fixed_azimuth_rad.tolist()
        else:
            given = np.asarray(azimuth0_rad, dtype=float).reshape(n)
            az = np.where(tp.azimuthing, given, tp.fixed_azimuth_rad).tolist()
        rpm = [0.0 if f else v for v, f in zip(rpm, self.failed)]
        self._state: PlantState | None = None
        self._output: PlantOutput | None = None
        self._step = 0
        self._t = self.t0_s
        self._x: tuple[float, ...] = eta + nu
        self._rpm: list[float] = rpm
        self._az: list[float] = az
        self._failed_array = np.array(self.failed, dtype=bool)
        self._failed_array.flags.writeable = False
        self._set(PlantState(0, self.t0_s, eta, nu, tuple(rpm), tuple(az)))  # type: ignore[arg-type]

    # -- state -----------------------------------------------------------------------------------
    @property
    def state(self) -> PlantState:
        """The current state (immutable; keep it to :meth:`restore` later)."""
        if self._state is None:
            x = self._x
            self._state = PlantState(self._step, self._t, (x[0], x[1], x[2]), (x[3], x[4], x[5]),
                                     tuple(self._rpm), tuple(self._az))
        return self._state

    @property
    def eta(self) -> tuple[float, float, float]:
        """The pose now: x [m], y [m], ψ [rad] in the tank frame (cheaper than :attr:`state`)."""
        x = self._x
        return x[0], x[1], x[2]

    def restore(self, state: PlantState) -> None:
        """Continue from ``state`` (of this plant, or of one built with the same arguments)."""
        self._set(state)

    def _set(self, state: PlantState) -> None:
        self._state = state
        self._step = state.step
        self._t = state.t_s
        self._x = tuple(state.eta) + tuple(state.nu)
        self._rpm = list(state.rpm)
        self._az = list(state.azimuth_rad)
        self._thrust, self._tau = self.bank.forces(self._rpm, self._az)
        self._k1 = plant_derivative(state.t_s, self._x, self._tau, self.params)
        self._output = None

    # -- stepping --------------------------------------------------------------------------------
    def advance(self, rpm: Sequence[float] | Array, azimuth_rad: Sequence[float] | Array,
                extra_tau: Sequence[float] | None = None) -> None:
        """Advance one dt; ``rpm`` [rpm] and ``azimuth_rad`` [rad] per thruster, vessel-file order.

        Commanded mode: set-points (rpm clipped to the drive's range; the azimuth of fixed units
        is ignored). Imposed mode: the actual values over this step (failed units stay at 0).
        ``extra_tau``: a body-frame force (X [N], Y [N], N [N·m]) held over this step beside the
        thrust (a disturbance no effect models: synthetic truths). :meth:`step` is the same and
        returns the output.
        """
        rpm_l = _floats(rpm)
        az_l = _floats(azimuth_rad)
        if len(rpm_l) != self.bank.n or len(az_l) != self.bank.n:
            raise ValueError(f"expected {self.bank.n} rpm and {self.bank.n} azimuth values, got {len(rpm_l)} and {len(az_l)}")
        params = self.params
        if self.mode == "imposed":
            self._rpm = [0.0 if f else v for v, f in zip(rpm_l, self.failed)]
            self._az = [b if steer else fixed for b, steer, fixed in zip(az_l, self.bank.az, self.bank.az_fixed)]
            self._thrust, self._tau = self.bank.forces(self._rpm, self._az)
            self._k1 = plant_derivative(self._t, self._x, self._tau, params)
        if extra_tau is None:
            x = rk4_step(plant_derivative, self._t, self._x, self._tau, params, self.dt_s, self._k1)
        else:
            tau = (self._tau[0] + extra_tau[0], self._tau[1] + extra_tau[1], self._tau[2] + extra_tau[2])
            x = rk4_step(plant_derivative, self._t, self._x, tau, params, self.dt_s)
        if self.mode == "commanded":
            self._rpm, self._az = self.bank.step(self._rpm, self._az, rpm_l, az_l)
            self._thrust, self._tau = self.bank.forces(self._rpm, self._az)
        self._step += 1
        self._t = self.t0_s + self._step * self.dt_s
        self._x = x
        self._k1 = plant_derivative(self._t, x, self._tau, params)
        self._state = None
        self._output = None

    def step(self, rpm: Sequence[float] | Array, azimuth_rad: Sequence[float] | Array) -> PlantOutput:
        """:meth:`advance`, then the output at the new time."""
        self.advance(rpm, azimuth_rad)
        return self.output()

    def output(self) -> PlantOutput:
        """The output at the current state (built on first request, then kept)."""
        if self._output is None:
            self._output = self._make_output()
        return self._output

    def _make_output(self) -> PlantOutput:
        p = self.params
        ramp, _ = p.ramp(self._t)
        n = self.bank.n
        flat = np.array([*self._x, *self._k1[3:], *self._tau, *self._rpm, *self._az, *self._thrust])
        flat.flags.writeable = False
        elevation = 0.0
        if self.excitation is not None:
            elevation = ramp * self.excitation.probe_elevation(2 * self._step)
        return PlantOutput(
            t=self._t,
            eta=flat[0:3],
            nu=flat[3:6],
            nu_dot=flat[6:9],
            tau_thrusters=flat[9:12],
            rpm=flat[12:12 + n],
            azimuth_rad=flat[12 + n:12 + 2 * n],
            thrust_n=flat[12 + 2 * n:12 + 3 * n],
            failed=self._failed_array,
            wave_elevation_m=elevation,
            current_speed_m_s=ramp * self._current_speed if p.has_current else 0.0,
            current_direction_rad=self._current_dir,
            wind_speed_m_s=self.environment.wind.speed_m_s,
            wind_direction_rad=self._wind_to,
            carriage_speed_m_s=self.environment.carriage_speed_m_s,
            load_ramp=ramp,
            _x=self._x,
            _params=p,
        )
