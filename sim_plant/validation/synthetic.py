"""Stand-like measured runs from a simulation: the plant driven open loop by set-points, sampled as the
stand samples it (motion capture with noise, stamp jitter and dropped frames; drive feedback;
the set-points sent). The truth for testing validation and for hidden-effect datasets.

Excitation (model_validation_design.md §1.6: station keeping does not excite the hull):
:func:`prbs_setpoints` switches each thruster's rpm between random levels at random intervals
(a pseudo-random binary-like sequence), the azimuths held at given angles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from static_tool.kinematics import R_tank_from_body, wrap_neg_pi

from ..environment import EnvironmentSpec
from ..model import PlantModel
from ..simulator import Plant
from .measured import ActuatorSeries, MeasuredRun, PoseSeries

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SamplingSpec:
    """How the stand samples a run: rates [Hz], 1σ noise [m, rad, rpm], stamp jitter [s] (uniform,
    ±jitter/2 about the sample's time: a latency is the ``mocap_latency`` effect, not jitter), the
    probability that a camera frame is invalid."""

    pose_rate_hz: float = 10.0
    position_noise_m: float = 5e-4
    heading_noise_rad: float = float(np.radians(0.05))
    rpm_noise: float = 0.0
    jitter_s: float = 0.002
    invalid_probability: float = 0.005


@dataclass(frozen=True)
class SlowDisturbance:
    """A slowly varying force on the hull that no effect of the library models (tank circulation,
    seiching, a carriage's wake): first-order Gauss–Markov processes, stationary 1σ ``force_n`` in
    tank X and Y [N] and ``moment_nm`` in yaw [N·m], time constant ``time_constant_s`` [s];
    exact discretisation d_{k+1} = a d_k + σ √(1 − a²) ε_k, a = e^{−dt/T}, started stationary."""

    force_n: float = 0.0
    moment_nm: float = 0.0
    time_constant_s: float = 60.0

    @property
    def active(self) -> bool:
        return self.force_n > 0.0 or self.moment_nm > 0.0

    def sample(self, steps: int, dt_s: float, rng: np.random.Generator) -> Array:
        """(steps, 3) tank-frame X, Y [N] and N [N·m], one value per step."""
        a = float(np.exp(-dt_s / self.time_constant_s))
        sigma = np.array([self.force_n, self.force_n, self.moment_nm])
        e = rng.standard_normal((steps, 3))
        out = np.empty((steps, 3))
        out[0] = sigma * e[0]
        b = sigma * np.sqrt(1.0 - a * a)
        for k in range(1, steps):
            out[k] = a * out[k - 1] + b * e[k]
        return out


#: make-hidden's disturbance: a few per cent of the thrust a hidden effect takes, over a minute.
STAND_DISTURBANCE = SlowDisturbance(force_n=0.004, moment_nm=0.002, time_constant_s=60.0)


@dataclass(frozen=True)
class Setpoints:
    """Commanded rpm and azimuth [rad] (S, n) from times ``t_s`` (S,) on, held."""

    t_s: Array
    rpm: Array
    azimuth_rad: Array


def prbs_setpoints(model: PlantModel, duration_s: float, *, seed: int, rpm_fraction: float = 0.6,
                   hold_s: tuple[float, float] = (3.0, 8.0), azimuth_deg: dict[str, float] | None = None,
                   step_s: float = 0.1) -> Setpoints:
    """Each thruster's rpm jumps to a new uniform random level in ±rpm_fraction·max_rpm (0..+ for units
    that do not reverse) after a random hold in ``hold_s``; azimuths fixed (``azimuth_deg`` by name,
    default 0 for azimuthing units). On a ``step_s`` grid (the ACS's 10 Hz)."""
    rng = np.random.default_rng(seed)
    tp = model.thrusters
    t = np.arange(0.0, duration_s + 1e-9, step_s)
    rpm = np.zeros((len(t), tp.count))
    for i in range(tp.count):
        k = 0
        while k < len(t):
            hold = int(rng.uniform(*hold_s) / step_s)
            lo = tp.rpm_min[i] * rpm_fraction
            level = rng.uniform(lo, tp.rpm_max[i] * rpm_fraction)
            rpm[k:k + hold, i] = level
            k += hold
    az = np.array([np.radians((azimuth_deg or {}).get(n, 0.0)) if tp.azimuthing[i] else tp.fixed_azimuth_rad[i]
                   for i, n in enumerate(tp.names)])
    return Setpoints(t, rpm, np.tile(az, (len(t), 1)))


def simulate_run(model: PlantModel, env: EnvironmentSpec, setpoints: Setpoints, *, name: str, seed: int,
                 sampling: SamplingSpec = SamplingSpec(), dt_s: float = 0.05,
                 eta0: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 disturbance: SlowDisturbance = SlowDisturbance()) -> MeasuredRun:
    """The run the stand would record of ``model`` in ``env`` under ``setpoints`` (see the module docstring).

    The pose is sampled every 1/pose_rate_hz through the model's measurement (latency, lever arm,
    heading bias: sim_plant.measurement), stamped within ±``jitter_s``/2 of its time; feedback at the same
    ticks (the drives' actual rpm and angle); set-points as given. ``disturbance`` acts on the
    hull beside the thrust (drawn from its own generator: the same seed gives the same noise
    with or without it).
    """
    rng = np.random.default_rng(seed)
    push = (disturbance.sample(int(round(float(setpoints.t_s[-1]) / dt_s)), dt_s, np.random.default_rng([seed, 1]))
            if disturbance.active else None)
    plant = Plant(model, env, dt_s=dt_s, eta0=eta0, azimuth0_rad=setpoints.azimuth_rad[0])
    per_sample = int(round(1.0 / (sampling.pose_rate_hz * dt_s)))
    duration = float(setpoints.t_s[-1])
    n_steps = int(round(duration / dt_s))
    t_samples, rpm, az = [], [], []
    trajectory = np.zeros((n_steps + 1, 3))
    sp_idx = 0
    for k in range(n_steps + 1):
        t = k * dt_s
        trajectory[k] = plant.eta
        if k % per_sample == 0:
            st = plant.state
            t_samples.append(t)
            rpm.append(st.rpm)
            az.append(st.azimuth_rad)
        if k == n_steps:
            break
        while sp_idx + 1 < len(setpoints.t_s) and setpoints.t_s[sp_idx + 1] <= t + 1e-9:
            sp_idx += 1
        if push is None:
            plant.advance(setpoints.rpm[sp_idx], setpoints.azimuth_rad[sp_idx])
        else:
            plant.advance(setpoints.rpm[sp_idx], setpoints.azimuth_rad[sp_idx],
                          tuple(R_tank_from_body(float(trajectory[k, 2])).T @ push[k]))
    ts = np.array(t_samples)
    stamps = ts + rng.uniform(-0.5 * sampling.jitter_s, 0.5 * sampling.jitter_s, len(ts))  # zero mean: no latency
    # what the camera shows at each frame: the state d earlier, seen from the tracked point
    meas = model.measurement
    t_grid = np.arange(n_steps + 1) * dt_s
    psi_track = np.unwrap(trajectory[:, 2])
    seen = np.clip(ts - meas.latency_s, 0.0, None)
    e = np.stack([np.interp(seen, t_grid, trajectory[:, 0]), np.interp(seen, t_grid, trajectory[:, 1]),
                  np.interp(seen, t_grid, psi_track)], axis=1)
    e = meas.measured(e)
    e = e + rng.normal(0.0, 1.0, e.shape) * np.array([sampling.position_noise_m, sampling.position_noise_m,
                                                       sampling.heading_noise_rad])
    e[:, 2] = wrap_neg_pi(e[:, 2])
    valid = rng.uniform(size=len(ts)) >= sampling.invalid_probability
    pose = PoseSeries(stamps, e, valid, np.arange(1, len(ts) + 1), np.full(len(ts), 2e-4))
    fb_rpm = np.array(rpm) + rng.normal(0.0, sampling.rpm_noise, (len(ts), model.thrusters.count))
    feedback = ActuatorSeries(stamps + 1e-4, fb_rpm, np.array(az), np.full(fb_rpm.shape, 3))
    sp = ActuatorSeries(setpoints.t_s + 5e-5, setpoints.rpm, setpoints.azimuth_rad, np.zeros(setpoints.rpm.shape, dtype=np.int64))
    return MeasuredRun(name=name, source=f"<simulated {name}>", thruster_names=model.thrusters.names, pose=pose,
                       feedback=feedback, setpoints=sp)



#: Fixed azimuth pairs (deg) excitation runs cycle through: the thesis' stand settings and others.
AZIMUTH_PAIRS = ((315.0, 45.0), (252.0, 315.0), (40.0, 320.0), (180.0, 0.0), (135.0, 225.0), (90.0, 270.0))
#: The truth's step: 5x finer than the models it is compared with, whose plant holds the thrust over
#: a 0.05 s step, which would otherwise look like a 25 ms latency (no inverse crime).
TRUTH_DT_S = 0.01


def excitation_runs(truth: PlantModel, count: int, duration_s: float, seed: int, *,
                    sampling: SamplingSpec = SamplingSpec(), env: EnvironmentSpec = EnvironmentSpec(),
                    disturbance: SlowDisturbance = SlowDisturbance(),
                    pairs: tuple[tuple[float, float], ...] = AZIMUTH_PAIRS,
                    rpm_fraction: float = 0.6) -> list[MeasuredRun]:
    """``count`` runs of :func:`prbs_setpoints` excitation (rpm levels within ±``rpm_fraction`` of
    the maximum), run k with the azimuths (of the first two azimuthing units) fixed at ``pairs[k]``
    (cycling; default :data:`AZIMUTH_PAIRS`) [deg], deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    steer = [n for n, a in zip(truth.thrusters.names, truth.thrusters.azimuthing) if a][:2]
    out = []
    for k in range(count):
        pair = pairs[k % len(pairs)]
        sp = prbs_setpoints(truth, duration_s, seed=int(rng.integers(1 << 31)), azimuth_deg=dict(zip(steer, pair)),
                            rpm_fraction=rpm_fraction)
        out.append(simulate_run(truth, env, sp, name=f"run_{k:02d}", seed=int(rng.integers(1 << 31)),
                                sampling=sampling, dt_s=TRUTH_DT_S, disturbance=disturbance))
    return out


#: The effects and parameter ranges diagnose's detection rates are measured over (the seeded test
#: tests/sim_plant/test_diagnose_rates.py and bench/diagnose.py): (effect, thruster, main
#: parameter, its range [file unit], the other parameters). Ranges: what the stand plausibly
#: hides, from a loss that matters to one that dominates.
DETECTION_CASES: tuple[tuple[str, str | None, str, tuple[float, float], dict[str, float]], ...] = (
    ("thrust_coefficient", "Thr1", "kappa", (-0.4, -0.15), {}),
    ("hull_interaction", "Thr1", "loss", (0.3, 0.6), {"centre_deg": 315.0}),
    ("mocap_latency", None, "delay_s", (0.1, 0.3), {}),
    ("current", None, "x_m_s", (0.01, 0.03), {}),
    ("lever_arm", None, "x_m", (0.1, 0.3), {}))
#: One dataset of a detection trial: runs of this length [s], at the first azimuth pairs.
DETECTION_RUNS, DETECTION_RUN_S = 3, 45.0
