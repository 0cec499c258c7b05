"""Compare a plant model with a measured run: where it fails (model_validation_design.md §1, §3.3).

Three views, each with its horizon and initial-condition policy stated, as the anchors advise:

1. **k-step-ahead prediction** (MATLAB ``compare(data, sys, k)``): from start times every
   ``stride_s``, the plant is started from the smoothed measured state (η, ν from the kinematic
   RTS smoother, the same for every start) and driven by the *measured* rpm and thrust directions
   (the actuators' feedback, linear between samples, the short way round in angle, held over
   each plant step at its midpoint); its pose ``h`` seconds later is compared with the measured
   frame there, for h in ``horizons_s`` (1, 5, 20 s). Per DOF: RMSE, NRMSE = ‖y − ŷ‖ / ‖y − ȳ‖
   (MATLAB ``goodnessOfFit``) and FIT = 100 (1 − NRMSE) %; NRMSE_hold = ‖y − ŷ‖ / ‖y − y(t)‖
   (1 = no better than standing still). Heading errors are wrapped onto [−π, π).
2. **The actuator model** (set-points → rpm and direction): the drives' rate-limited lags of
   the model run free from the first feedback sample with the recorded set-points (held), and are
   compared with the feedback per thruster.
3. **The residual generalised force** f = M ν̂̇ − (τ_thr + Σ loads)(η̂, ν̂) (body frame, N, N,
   N·m) on a uniform 10 Hz grid: what the model misses to explain the smoothed motion. It is
   low-passed (zero-phase Butterworth at ``lowpass_hz``) before its statistics, because the
   smoother removes from ν̂̇ high frequencies that the measured thrust still has (the design
   note's "filter the equation", §3.2), and split by time window, each azimuthing thruster's
   sector, the sign of u, v, r and by frequency band (Welch PSD of the unfiltered residual).

Residual tests (MATLAB ``resid``): the autocorrelation of the 1-s prediction errors (starts
``stride_s`` apart) with its 99 % band ±2.58/√N and the Ljung–Box Q, and their
cross-correlation with each thruster's thrust at lags ≥ 0 (closed loop: negative lags are
feedback, not a defect) with the band for coloured signals, 2.58·√(Σ ρ_e ρ_u / N).

Of the wave loads only the mean drift is predicted (it depends on the sea state given, not on
the realisation, which is not measured): a wave run's first-order motion shows as error in the
wave band, its slowly varying drift as low-frequency residual. Current and wind come from the
environment given.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import signal, stats

from static_tool.kinematics import wrap_neg_pi

from ..dynamics import load_sum_series
from ..environment import EnvironmentSpec
from ..model import PlantModel
from ..simulator import Plant, PlantState
from ..thrusters import actuator_step, thrust_from_rpm, thruster_forces_series
from .measured import ActuatorSeries, MeasuredRun
from .smoothing import SmoothedMotion, SmootherSettings, smooth_pose

Array = NDArray[np.float64]
DOFS = ("x", "y", "psi")
FORCE_DOFS = ("X", "Y", "N")
#: The residual force's grid: the stand's 10 Hz.
RESIDUAL_RATE_HZ = 10.0
#: Frequency bands of the force residual [Hz] (below the slow-drift band … the wave band … noise).
BANDS_HZ = ((0.0, 0.02), (0.02, 0.1), (0.1, 0.3), (0.3, 1.0), (1.0, 5.0))
Z99 = 2.576


@dataclass(frozen=True)
class CompareSettings:
    """How the comparison is made (every number reported with it)."""

    horizons_s: tuple[float, ...] = (1.0, 5.0, 20.0)
    stride_s: float = 1.0
    dt_s: float = 0.05
    window_s: float = 60.0
    lowpass_hz: float = 0.1
    max_lag: int = 10
    match_tolerance_s: float = 0.15
    smoother: SmootherSettings = field(default_factory=SmootherSettings)

    def __post_init__(self) -> None:
        for h in self.horizons_s:
            if not h > 0.0 or abs(h / self.dt_s - round(h / self.dt_s)) > 1e-9:
                raise ValueError(f"horizon {h} s must be a positive multiple of dt_s = {self.dt_s} s")
        if abs(self.stride_s / self.dt_s - round(self.stride_s / self.dt_s)) > 1e-9 or self.stride_s <= 0.0:
            raise ValueError(f"stride_s {self.stride_s} must be a positive multiple of dt_s = {self.dt_s} s")


@dataclass(frozen=True)
class Predictions:
    """k-step predictions: per horizon, start times (K,), predicted and measured η (K, 3)."""

    horizon_s: float
    start_s: Array
    predicted: Array
    measured: Array
    at_start: Array

    @property
    def error(self) -> Array:
        """ŷ − y, heading wrapped [m, m, rad]."""
        e = self.predicted - self.measured
        e[:, 2] = wrap_neg_pi(e[:, 2])
        return e


@dataclass(frozen=True)
class CompareResult:
    """Everything :func:`compare_run` found; :meth:`summary` is its JSON form."""

    run: MeasuredRun
    settings: CompareSettings
    motion: SmoothedMotion
    predictions: tuple[Predictions, ...]
    grid_s: Array
    force_residual: Array
    force_residual_raw: Array
    force_supported: NDArray[np.bool_]
    actuators: dict[str, Any] | None
    summary_data: dict[str, Any]

    def summary(self) -> dict[str, Any]:
        return self.summary_data

    def horizon(self, h: float) -> Predictions:
        for p in self.predictions:
            if abs(p.horizon_s - h) < 1e-9:
                return p
        raise KeyError(h)


def thruster_order(run: MeasuredRun, model: PlantModel) -> NDArray[np.int64]:
    """Column of each model thruster in the run's arrays; refuses names the model lacks or misses."""
    names = model.thrusters.names
    extra = [n for n in run.thruster_names if n not in names]
    missing = [n for n in names if n not in run.thruster_names]
    if extra or missing:
        parts = []
        if extra:
            parts.append(f"the run has {', '.join(extra)}, which the model ({model.source}) lacks")
        if missing:
            parts.append(f"the model's {', '.join(missing)} are not in the run")
        raise ValueError(f"{run.source}: thrusters do not match: " + "; ".join(parts))
    return np.array([run.thruster_names.index(n) for n in names], dtype=np.int64)


def actuators_at(series: ActuatorSeries, t_s: Array, order: NDArray[np.int64]) -> tuple[Array, Array]:
    """(rpm, azimuth [rad]) (len(t), n) at times ``t_s``: linear in rpm, the short way in angle,
    held beyond the ends; columns in ``order``."""
    t = series.t_s
    rpm = np.stack([np.interp(t_s, t, series.rpm[:, i]) for i in order], axis=1)
    az_unwrapped = np.unwrap(series.azimuth_rad[:, order], axis=0)
    az = np.stack([np.interp(t_s, t, az_unwrapped[:, k]) for k in range(len(order))], axis=1)
    return rpm, wrap_neg_pi(az)


def predictable(model: PlantModel, env: EnvironmentSpec) -> tuple[PlantModel, EnvironmentSpec]:
    """The model and environment with the wave loads a measured run lets us predict: the mean
    drift of the sea state (it depends on H_s, T_p and the heading alone), not the first-order
    force or the slowly varying drift (they need the realisation, which the stand does not record)."""
    w = model.waves
    if env.waves is None or w is None or not w.mean_drift:
        return model, dataclasses.replace(env, waves=None)
    return dataclasses.replace(model, waves=dataclasses.replace(w, first_order=False, slow_drift=False)), env


def _plant(model: PlantModel, env: EnvironmentSpec, dt_s: float, env_offset_s: float) -> Plant:
    """An imposed-mode plant with the predictable loads (:func:`predictable`) whose clock reads
    run time t at step round((t + env_offset_s) / dt), so that the environment's ramp sees its own time."""
    m, e = predictable(model, env)
    return Plant(m, e, dt_s=dt_s, mode="imposed", t0_s=-env_offset_s)


def _measured_at(run: MeasuredRun, t_s: Array, tol_s: float) -> Array:
    """The measured η at ``t_s`` (linear between the two valid frames around it, ψ unwrapped);
    NaN where either is farther than ``tol_s``."""
    p = run.pose
    tv = p.t_s[p.valid]
    ev = p.eta_tank[p.valid].copy()
    ev[:, 2] = np.unwrap(ev[:, 2])
    idx = np.clip(np.searchsorted(tv, t_s), 1, len(tv) - 1)
    t0, t1 = tv[idx - 1], tv[idx]
    ok = (t_s - t0 <= tol_s) & (t1 - t_s <= tol_s) & (t_s >= tv[0]) & (t_s <= tv[-1])
    w = np.where(t1 > t0, (t_s - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)[:, None]
    out = ev[idx - 1] * (1.0 - w) + ev[idx] * w
    out[~ok] = np.nan
    return out


def predict_k_step(model: PlantModel, env: EnvironmentSpec, run: MeasuredRun, motion: SmoothedMotion,
                   settings: CompareSettings = CompareSettings(), *, env_offset_s: float = 0.0) -> tuple[Predictions, ...]:
    """k-step-ahead predictions for every horizon (see the module docstring, view 1).

    ``env_offset_s``: the environment's time at the run's t = 0 (a project bag's first stamp in
    sim time, where the scenario's load ramp started at 0; 0 for a stand bag).
    """
    order = thruster_order(run, model)
    dt = settings.dt_s
    plant = _plant(model, env, dt, env_offset_s)
    steps = [int(round(h / dt)) for h in settings.horizons_s]
    longest = max(steps)
    t_lo = max(run.pose.t_s[run.pose.valid][0], run.feedback.t_s[0])
    t_hi = min(run.pose.t_s[run.pose.valid][-1], run.feedback.t_s[-1]) - longest * dt
    stride = int(round(settings.stride_s / dt))
    k0 = int(math.ceil(t_lo / dt - 1e-9))
    k1 = int(math.floor(t_hi / dt + 1e-9))
    starts = np.arange(k0, k1 + 1, stride) * dt
    fb_gaps = np.diff(run.feedback.t_s)
    big = fb_gaps > 0.3
    gap_lo, gap_hi = run.feedback.t_s[:-1][big], run.feedback.t_s[1:][big]
    mot_t = motion.t_s
    ok_start = np.interp(starts, mot_t, motion.supported.astype(float)) > 0.999
    for a, b in zip(gap_lo, gap_hi):
        ok_start &= ~((starts < b) & (starts + longest * dt > a))
    starts = starts[ok_start]
    # actuator state over every plant step's midpoint, on the run's dt grid
    # the model's measurement: a frame stamped t shows the state at t − d, seen from the tracked point
    meas = model.measurement
    lag = meas.latency_s
    grid_k = np.arange(k0, k1 + longest + 1)
    mid_rpm, mid_az = actuators_at(run.feedback, np.asarray(grid_k * dt - lag, dtype=float), order)
    rpm_l, az_l = mid_rpm.tolist(), mid_az.tolist()
    start_rpm, start_az = actuators_at(run.feedback, starts - lag, order)
    pred = {s: np.full((len(starts), 3), np.nan) for s in steps}
    at_start = np.zeros((len(starts), 3))
    for i, t0 in enumerate(starts):
        eta_m, nu_m = motion.at(float(t0))
        at_start[i] = eta_m
        eta0, nu0 = meas.state_of(eta_m, nu_m) if not meas.ideal else (eta_m, nu_m)
        step0 = int(round((t0 + env_offset_s) / dt))
        plant.restore(PlantState(step0, float(t0), tuple(eta0.tolist()), tuple(nu0.tolist()),
                                 tuple(start_rpm[i].tolist()), tuple(start_az[i].tolist())))
        g = int(round(t0 / dt)) - k0
        for j in range(1, longest + 1):
            plant.advance(rpm_l[g + j - 1], az_l[g + j - 1])
            if j in pred:
                pred[j][i] = meas.measured(np.array(plant.eta)) if not meas.ideal else plant.eta
    out = []
    for h, s in zip(settings.horizons_s, steps):
        observed = _measured_at(run, starts + h, settings.match_tolerance_s)
        keep = np.isfinite(observed).all(axis=1)
        p = pred[s][keep]
        m = observed[keep]
        p[:, 2] = m[:, 2] + wrap_neg_pi(p[:, 2] - m[:, 2])  # the same turn as the measurement
        a = at_start[keep].copy()
        a[:, 2] = m[:, 2] + wrap_neg_pi(a[:, 2] - m[:, 2])
        out.append(Predictions(h, starts[keep], p, m, a))
    return tuple(out)


def fit_metrics(pred: Predictions) -> dict[str, dict[str, float]]:
    """RMSE, NRMSE, FIT % and NRMSE_hold per DOF (units: m, m, deg for the RMSE)."""
    e = pred.error
    y = pred.measured
    out: dict[str, dict[str, float]] = {}
    for j, dof in enumerate(DOFS):
        n = len(e)
        if n < 2:
            out[dof] = {"rmse": math.nan, "nrmse": math.nan, "fit_percent": math.nan, "nrmse_hold": math.nan, "n": n}
            continue
        err = float(np.linalg.norm(e[:, j]))
        spread = float(np.linalg.norm(y[:, j] - y[:, j].mean()))
        moved = float(np.linalg.norm(y[:, j] - pred.at_start[:, j]))
        nrmse = err / spread if spread > 0.0 else math.inf
        scale = math.degrees(1.0) if dof == "psi" else 1.0
        out[dof] = {"rmse": scale * err / math.sqrt(n), "nrmse": nrmse, "fit_percent": 100.0 * (1.0 - nrmse),
                    "nrmse_hold": err / moved if moved > 0.0 else math.inf, "n": n}
    return out


def actuator_check(model: PlantModel, run: MeasuredRun, dt_s: float) -> dict[str, Any] | None:
    """View 2: the model's drives from the recorded set-points vs the feedback (None without set-points).

    Per thruster: rpm RMSE [rpm], rpm FIT %, direction RMSE [deg] (azimuthing units only).
    """
    if run.setpoints is None or run.setpoints.count == 0:
        return None
    order = thruster_order(run, model)
    tp = model.thrusters
    fb, sp = run.feedback, run.setpoints
    t_a = max(fb.t_s[0], sp.t_s[0])
    times = np.arange(t_a, fb.t_s[-1] + 1e-9, dt_s)
    rpm0, az0 = actuators_at(fb, np.array([t_a]), order)
    rpm, az = rpm0[0], az0[0]
    sp_idx = np.searchsorted(sp.t_s, times, side="right") - 1
    traj_rpm = np.zeros((len(times), len(order)))
    traj_az = np.zeros((len(times), len(order)))
    for k in range(len(times)):
        traj_rpm[k], traj_az[k] = rpm, az
        j = sp_idx[k]
        rpm, az = actuator_step(rpm, az, sp.rpm[j, order], sp.azimuth_rad[j, order], dt_s, tp)
    sel = (fb.t_s >= t_a) & (fb.t_s <= times[-1])
    tf = fb.t_s[sel]
    out: dict[str, Any] = {}
    for k, i in enumerate(order):
        name = tp.names[k]
        pr = np.interp(tf, times, traj_rpm[:, k])
        me = fb.rpm[sel, i]
        e = pr - me
        spread = float(np.linalg.norm(me - me.mean()))
        entry: dict[str, float | int | None] = {
            "rpm_rmse": float(np.sqrt(np.mean(e * e))),
            "rpm_fit_percent": 100.0 * (1.0 - float(np.linalg.norm(e)) / spread) if spread > 0.0 else None,
            "n": int(sel.sum()),
        }
        if tp.azimuthing[k]:
            pa = np.interp(tf, times, np.unwrap(traj_az[:, k]))
            ea = wrap_neg_pi(pa - fb.azimuth_rad[sel, i])
            entry["azimuth_rmse_deg"] = math.degrees(float(np.sqrt(np.mean(ea * ea))))
        out[name] = entry
    return out


def force_residual(model: PlantModel, env: EnvironmentSpec, run: MeasuredRun, motion: SmoothedMotion,
                   settings: CompareSettings, *,
                   env_offset_s: float = 0.0) -> tuple[Array, Array, Array, NDArray[np.bool_], Array, Array]:
    """View 3: (grid t, filtered f, raw f, supported, rpm, azimuth on the grid); f (G, 3) [N, N, N·m]."""
    order = thruster_order(run, model)
    plant = _plant(model, env, settings.dt_s, env_offset_s)
    lo = max(motion.t_s[0], run.feedback.t_s[0])
    hi = min(motion.t_s[-1], run.feedback.t_s[-1])
    grid = np.arange(math.ceil(lo * RESIDUAL_RATE_HZ) / RESIDUAL_RATE_HZ, hi + 1e-9, 1.0 / RESIDUAL_RATE_HZ)
    cols = [np.interp(grid, motion.t_s, motion.eta[:, j]) for j in range(3)]
    cols += [np.interp(grid, motion.t_s, motion.nu[:, j]) for j in range(3)]
    x = np.stack(cols, axis=1)
    nu_dot = np.stack([np.interp(grid, motion.t_s, motion.nu_dot[:, j]) for j in range(3)], axis=1)
    supported = np.interp(grid, motion.t_s, motion.supported.astype(float)) > 0.999
    # the smoother's and the zero-phase filter's ends: half a filter period at either end is not used
    edge = 0.5 / settings.lowpass_hz
    supported &= (grid >= grid[0] + edge) & (grid <= grid[-1] - edge)
    meas = model.measurement
    if not meas.ideal:  # the body origin's motion; ν̇ of the point differs from the origin's by ṙ × l
        eta_o, nu_o = meas.state_of(x[:, :3], x[:, 3:])
        lx, ly = meas.lever_arm_m
        cb, sb = np.cos(meas.heading_bias_rad), np.sin(meas.heading_bias_rad)
        ud = cb * nu_dot[:, 0] - sb * nu_dot[:, 1] + nu_dot[:, 2] * ly
        vd = sb * nu_dot[:, 0] + cb * nu_dot[:, 1] - nu_dot[:, 2] * lx
        x, nu_dot = np.hstack([eta_o, nu_o]), np.stack([ud, vd, nu_dot[:, 2]], axis=1)
    rpm, az = actuators_at(run.feedback, grid - meas.latency_s, order)
    # M ν̂̇ − (τ_thr + Σ loads): the terms plant_derivative sums, over the whole grid at once
    tau = thruster_forces_series(rpm, az, plant.thruster_params)
    raw = nu_dot @ model.mass_matrix.T - tau - load_sum_series(grid, x, plant.params)
    filtered = raw.copy()
    if len(grid) > 30:
        sos = signal.butter(4, settings.lowpass_hz, fs=10.0, output="sos")
        filtered = signal.sosfiltfilt(sos, raw, axis=0)
    return grid, filtered, raw, supported, rpm, az


def _rms(a: Array) -> float:
    return float(np.sqrt(np.mean(a * a))) if len(a) else math.nan


def _splits(grid: Array, f: Array, raw: Array, ok: NDArray[np.bool_], motion: SmoothedMotion, az: Array,
            model: PlantModel, settings: CompareSettings) -> dict[str, Any]:
    fo, go = f[ok], grid[ok]
    out: dict[str, Any] = {"rms": {d: _rms(fo[:, j]) for j, d in enumerate(FORCE_DOFS)},
                           "mean": {d: float(fo[:, j].mean()) if len(fo) else math.nan for j, d in enumerate(FORCE_DOFS)}}
    windows = []
    w = settings.window_s
    for a in np.arange(go[0] if len(go) else 0.0, (go[-1] if len(go) else 0.0), w):
        sel = (go >= a) & (go < a + w)
        if sel.sum() > 10:
            windows.append({"from_s": float(a), "to_s": float(a + w),
                            **{d: _rms(fo[sel, j]) for j, d in enumerate(FORCE_DOFS)}})
    out["time_windows"] = windows
    sectors: dict[str, list[dict[str, Any]]] = {}
    tp = model.thrusters
    for k, name in enumerate(tp.names):
        if not tp.azimuthing[k]:
            continue
        # 45° sectors centred on 0°, 45°, …: the angles a stand fixes its azimuths at fall mid-sector
        centre = (np.floor(np.mod(np.degrees(az[ok, k]) + 22.5, 360.0) / 45.0) * 45.0).astype(int)
        rows = []
        for c in range(0, 360, 45):
            sel = centre == c
            if sel.any():
                rows.append({"sector_deg": [(c - 22.5) % 360.0, c + 22.5], "centre_deg": c, "n": int(sel.sum()),
                             **{d: _rms(fo[sel, j]) for j, d in enumerate(FORCE_DOFS)},
                             **{f"mean_{d}": float(fo[sel, j].mean()) for j, d in enumerate(FORCE_DOFS)}})
        sectors[name] = rows
    out["azimuth_sectors"] = sectors
    nu = np.stack([np.interp(go, motion.t_s, motion.nu[:, j]) for j in range(3)], axis=1)
    signs = {}
    for j, vel in enumerate(("u", "v", "r")):
        for label, sel in (("positive", nu[:, j] > 0.0), ("negative", nu[:, j] < 0.0)):
            signs[f"{vel}_{label}"] = {"n": int(sel.sum()), **{d: _rms(fo[sel, i]) for i, d in enumerate(FORCE_DOFS)}}
    out["velocity_sign"] = signs
    bands = []
    if len(raw) > 64:
        freq, psd = signal.welch(raw, fs=10.0, nperseg=min(len(raw), 1024), axis=0, detrend="constant")
        df = freq[1] - freq[0]
        for f_lo, f_hi in BANDS_HZ:
            sel = (freq >= f_lo) & (freq < f_hi)
            bands.append({"band_hz": [f_lo, f_hi], **{d: float(np.sqrt(np.sum(psd[sel, j]) * df))
                                                  for j, d in enumerate(FORCE_DOFS)}})
    out["frequency_bands"] = bands
    return out


def _acf(e: Array, lags: int) -> Array:
    e = e - e.mean()
    d = float(np.dot(e, e))
    return np.array([float(np.dot(e[k:], e[:len(e) - k])) / d if d > 0 else 0.0 for k in range(lags + 1)])


def residual_tests(pred: Predictions, run: MeasuredRun, model: PlantModel, max_lag: int) -> dict[str, Any]:
    """Whiteness (ACF, Ljung–Box) of the prediction errors and their cross-correlation with each
    thruster's thrust at lags 0..max_lag (the error after the thrust), 99 % bands."""
    e = pred.error
    n = len(e)
    out: dict[str, Any] = {"horizon_s": pred.horizon_s, "n": n, "band_99": Z99 / math.sqrt(n) if n else math.nan}
    if n <= max_lag + 2:
        out["too_short"] = True
        return out
    order = thruster_order(run, model)
    rpm, _ = actuators_at(run.feedback, pred.start_s, order)
    thrust = thrust_from_rpm(rpm, model.thrusters)
    per_dof = {}
    for j, dof in enumerate(DOFS):
        rho = _acf(e[:, j], max_lag)
        q = n * (n + 2) * float(np.sum(rho[1:] ** 2 / (n - np.arange(1, max_lag + 1))))
        cross = {}
        for k, name in enumerate(model.thrusters.names):
            u = thrust[:, k] - thrust[:, k].mean()
            ee = e[:, j] - e[:, j].mean()
            den = math.sqrt(float(np.dot(u, u)) * float(np.dot(ee, ee)))
            if den == 0.0:
                continue
            r_eu = [float(np.dot(ee[lag:], u[:n - lag])) / den for lag in range(max_lag + 1)]
            rho_u = _acf(thrust[:, k], max_lag)
            p_sum = float(rho[0] * rho_u[0] + 2.0 * np.sum(rho[1:] * rho_u[1:]))
            band = Z99 * math.sqrt(max(p_sum, 1.0) / n)
            cross[name] = {"ccf": r_eu, "band_99": band, "outside": int(np.sum(np.abs(r_eu) > band))}
        per_dof[dof] = {"acf": rho[1:].tolist(), "outside_band": int(np.sum(np.abs(rho[1:]) > out["band_99"])),
                        "ljung_box_q": q, "p_value": float(stats.chi2.sf(q, max_lag)), "cross_thrust": cross}
    out["dofs"] = per_dof
    return out


def compare_run(model: PlantModel, env: EnvironmentSpec, run: MeasuredRun,
                settings: CompareSettings = CompareSettings(), *, env_offset_s: float = 0.0) -> CompareResult:
    """All three views of one run (module docstring); :meth:`CompareResult.summary` for JSON.
    ``env_offset_s`` as in :func:`predict_k_step`."""
    thruster_order(run, model)
    motion = smooth_pose(run.pose, settings.smoother)
    preds = predict_k_step(model, env, run, motion, settings, env_offset_s=env_offset_s)
    grid, f, raw, ok, _, az = force_residual(model, env, run, motion, settings, env_offset_s=env_offset_s)
    act = actuator_check(model, run, settings.dt_s)
    summary: dict[str, Any] = {
        "run": run.name, "source": run.source, "model": model.source, "duration_s": run.duration_s,
        "notes": list(run.notes),
        "settings": {"horizons_s": list(settings.horizons_s), "stride_s": settings.stride_s, "dt_s": settings.dt_s,
                     "initial_state": "RTS-smoothed measured eta, nu at each start",
                     "input": "measured rpm and azimuth (actuator feedback)",
                     "force_lowpass_hz": settings.lowpass_hz, "smoother_q": list(motion.q),
                     "measurement_noise": list(motion.sigma)},
        "k_step": {f"{p.horizon_s:g}": fit_metrics(p) for p in preds},
        "actuators": act,
        "force_residual": _splits(grid, f, raw, ok, motion, az, model, settings),
        "residual_tests": residual_tests(preds[0], run, model, settings.max_lag) if preds else None,
    }
    return CompareResult(run=run, settings=settings, motion=motion, predictions=preds, grid_s=grid,
                         force_residual=f, force_residual_raw=raw, force_supported=ok, actuators=act,
                         summary_data=summary)
