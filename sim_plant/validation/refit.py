"""A finding's parameters refitted in simulation error (model_validation_design.md §3.5).

diagnose fits an effect's parameters in *equation error*: to the residual force, computed from
the smoothed motion's acceleration. That estimate is biased wherever the smoothing is (noisy
accelerations, a filter's lag) and says nothing of what the user sees: how well the model
predicts. The refit therefore minimises the k-step prediction error itself, from the measured
state at each start (compare.py, view 1), over the effect's parameters within their physical
ranges, starting from the equation-error estimate:

    θ* = argmin_θ Σ_runs Σ_DOF  ‖ŷ_h(θ) − y‖² / ‖y − ȳ‖²    (h = :data:`REFIT_HORIZON_S`),

each DOF normalised by its spread on that run (the NRMSE² the user reads in compare), by
bounded trust-region least squares (scipy.optimize.least_squares, finite-difference Jacobian).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..effects import REGISTRY, apply_effects
from ..environment import EnvironmentSpec
from ..model import PlantModel
from .compare import CompareSettings, fit_metrics, predict_k_step
from .measured import MeasuredRun
from .smoothing import SmoothedMotion, smooth_pose

Array = NDArray[np.float64]
#: The horizon the refit minimises [s]: the 5-s prediction the issue judges an effect by.
REFIT_HORIZON_S = 5.0
#: Prediction starts every this many seconds (the refit's cost is one k-step run per evaluation).
REFIT_STRIDE_S = 2.0
#: Parameters held in the refit: widths (weakly identified by k-step errors) and a threshold (its
#: finite-difference gradient is zero or a jump).
FIXED_IN_REFIT = frozenset({("hull_interaction", "width_deg"), ("thruster_interaction", "width_deg"),
                            ("ventilation", "onset_fraction")})


@dataclass(frozen=True)
class Refit:
    """The refitted parameters (file units), the equation-error start, and the h-s NRMSE per run
    and DOF before (the model given), at the start and after."""

    effect: str
    thruster: str | None
    parameters: dict[str, float]
    start: dict[str, float]
    nrmse_before: list[dict[str, float]]
    nrmse_start: list[dict[str, float]]
    nrmse_after: list[dict[str, float]]
    evaluations: int

    def summary(self) -> dict[str, Any]:
        return {"effect": self.effect, "thruster": self.thruster, "parameters": self.parameters,
                "equation_error_parameters": self.start, "horizon_s": REFIT_HORIZON_S,
                "nrmse_before": self.nrmse_before, "nrmse_equation_error": self.nrmse_start,
                "nrmse_after": self.nrmse_after, "evaluations": self.evaluations}


def _nrmse(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]], motions: list[SmoothedMotion],
           settings: CompareSettings) -> tuple[Array, list[dict[str, float]]]:
    """Normalised errors (concatenated) and the NRMSE per run and DOF of the h-s predictions."""
    parts, table = [], []
    for (run, env, offset), motion in zip(runs, motions):
        pred = predict_k_step(model, env, run, motion, settings, env_offset_s=offset)[0]
        e = pred.error
        spread = np.linalg.norm(pred.measured - pred.measured.mean(axis=0), axis=0)
        parts.append((e / np.where(spread > 0.0, spread, 1.0)).ravel())
        table.append({dof: m["nrmse"] for dof, m in fit_metrics(pred).items()})
    return np.concatenate(parts), table


def refit(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]], effect: str,
          thruster: str | None, start: dict[str, float], settings: CompareSettings = CompareSettings()) -> Refit:
    """Refit ``effect`` (on ``thruster``) from the equation-error parameters ``start`` (file units)."""
    e = REGISTRY[effect]
    s = replace(settings, horizons_s=(REFIT_HORIZON_S,), stride_s=REFIT_STRIDE_S)
    motions = [smooth_pose(run.pose, s.smoother) for run, _, _ in runs]
    clipped = {p.key: min(max(float(start.get(p.key, p.default)), p.low), p.high) for p in e.parameters}
    free = [p for p in e.parameters if (effect, p.key) not in FIXED_IN_REFIT]
    evaluations = 0

    def with_values(theta: Array) -> PlantModel:
        values = dict(clipped)
        values.update({p.key: float(v) for p, v in zip(free, theta)})
        return apply_effects(model, [e.setting(thruster, **values)])

    def residuals(theta: Array) -> Array:
        nonlocal evaluations
        evaluations += 1
        return _nrmse(with_values(theta), runs, motions, s)[0]

    lo = np.array([p.low for p in free])
    hi = np.array([p.high for p in free])
    x0 = np.array([clipped[p.key] for p in free])
    # finite-difference steps of 1 % of the range (scipy's step is diff_step·max(1, |x|)): the
    # k-step error is smooth on that scale, and the step is far above its rounding
    sol = least_squares(residuals, x0, bounds=(lo, hi), x_scale=hi - lo,
                        diff_step=0.01 * (hi - lo) / np.maximum(1.0, np.abs(x0)), xtol=1e-4, ftol=1e-6, max_nfev=60)
    params = dict(clipped)
    params.update({p.key: float(v) for p, v in zip(free, sol.x)})
    before = _nrmse(model, runs, motions, s)[1]
    at_start = _nrmse(with_values(x0), runs, motions, s)[1]
    after = _nrmse(with_values(sol.x), runs, motions, s)[1]
    return Refit(effect, thruster, params, clipped, before, at_start, after, evaluations)


def held_out_nrmse(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]],
                   settings: CompareSettings = CompareSettings()) -> list[dict[str, float]]:
    """The :data:`REFIT_HORIZON_S`-s NRMSE per run and DOF (each run's own spread), predictions
    started every ``settings.stride_s``: what a refit is judged by on runs it was not fitted to."""
    s = replace(settings, horizons_s=(REFIT_HORIZON_S,))
    return _nrmse(model, runs, [smooth_pose(run.pose, s.smoother) for run, _, _ in runs], s)[1]


def summed_fall(before: list[dict[str, float]], after: list[dict[str, float]]) -> float:
    """1 − ΣΣ after / ΣΣ before over runs and DOFs [-]: the fall of the NRMSE summed over both."""
    total = [sum(sum(row.values()) for row in table) for table in (before, after)]
    return 1.0 - total[1] / total[0]
