"""Which effect is missing: screening the effect library against the residual force (first version).

model_validation_design.md §3.4, in the force domain: the residual generalised force of the
baseline model, r(t) = M ν̂̇ − F_model (compare.py, view 3, low-passed), is regressed on each
candidate effect's regressor block Φ_E = −∂r/∂θ_E, the sensitivity of the model's force to the
effect's parameters at their null values, by finite differences of the same residual computation
(so the same smoothing and filter act on both sides, and an effect needs no regressor written by
hand). Per candidate (an effect, on one thruster for the per-thruster ones):

    θ̂ = argmin ‖W (r − Φ θ)‖²  (W: 1/σ per DOF, the baseline residual's rms),
    ΔBIC = N_eff ln(RSS₀ / RSS_E) − p ln N_eff,   N_eff = Σ_DOF N / (1 + 2 Σ_k ρ_k)

(ρ_k the residual's autocorrelation up to its first drop below 0.05: a low-passed residual has
few independent samples). ``hull_interaction``'s centre and width are profiled on a grid (their
grid counts in p as ln(grid size)/ln N_eff). With two runs or more each candidate is also scored on
every run held out (fitted on the others): the explained share of the held-out residual.

Not yet (issue 13 stays open): the null calibration of the threshold by parametric bootstrap,
block-bootstrap stability, the refit in simulation error; until then a finding needs ΔBIC above
:data:`DELTA_BIC_THRESHOLD` (Kass & Raftery's "very strong") and a positive held-out share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..effects import REGISTRY, apply_effects
from ..environment import EnvironmentSpec
from ..model import PlantModel
from .compare import CompareSettings, force_residual
from .measured import MeasuredRun
from .smoothing import SmoothedMotion, smooth_pose

Array = NDArray[np.float64]
DELTA_BIC_THRESHOLD = 10.0
#: Effects the force residual cannot see: the drives' response is checked on the actuator channels
#: (the prediction and the residual use the measured rpm and angles).
NOT_IN_FORCE = ("thruster_lag",)
#: Finite-difference steps per parameter, in the file unit (small against the range, large against rounding).
STEP_FRACTION = 1e-3
#: What the data cannot tell apart and the run that would (design note §2.5), by effect name.
CONFOUNDED: dict[frozenset[str], str] = {
    frozenset({"thrust_coefficient", "hull_interaction"}): "runs at other fixed azimuth angles, or a slow azimuth sweep",
    frozenset({"mocap_latency", "added_mass"}): "multisine thrust over 0.02-0.3 Hz, and a timing calibration",
    frozenset({"current", "thrust_coefficient"}): "a slow 360 deg heading rotation under DP",
    frozenset({"coriolis", "coupled_damping"}): "runs at several surge speeds and at u = 0",
    frozenset({"heading_bias", "azimuth_offset"}): "a tunnel-only run (a heading bias turns their force too)",
    frozenset({"damping", "current"}): "runs at several current speeds with the same rpm",
}


@dataclass(frozen=True)
class Candidate:
    """One effect to try: its name, thruster (or None) and the parameters it fits (file units)."""

    effect: str
    thruster: str | None
    keys: tuple[str, ...]
    fixed: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class RunData:
    run: MeasuredRun
    environment: EnvironmentSpec
    env_offset_s: float
    motion: SmoothedMotion
    residual: Array          # (G, 3) baseline residual, low-passed
    supported: NDArray[np.bool_]
    azimuth: Array           # (G, n) measured thrust directions on the residual's grid [rad]


@dataclass(frozen=True)
class Finding:
    effect: str
    thruster: str | None
    parameters: dict[str, float]
    uncertainty: dict[str, float]
    delta_bic: float
    explained: float
    held_out: float | None
    contribution: list[Array] = field(repr=False, default_factory=list)

    def summary(self) -> dict[str, Any]:
        return {"effect": self.effect, "thruster": self.thruster, "parameters": self.parameters,
                "uncertainty": self.uncertainty, "score": self.delta_bic, "explained": self.explained,
                "held_out_explained": self.held_out}


def candidates(model: PlantModel) -> list[Candidate]:
    """Every effect of the library on every thruster it can act on, with the parameters screened."""
    tp = model.thrusters
    out: list[Candidate] = []
    for name, e in REGISTRY.items():
        if name in NOT_IN_FORCE:
            continue
        if name == "hull_interaction":
            continue  # profiled separately (nonlinear in centre and width)
        keys = tuple(p.key for p in e.parameters)
        if name == "coriolis":
            out += [Candidate(name, None, ("rigid_body",), (("added_mass", 0.0),)),
                    Candidate(name, None, ("added_mass",), (("rigid_body", 0.0),))]
            continue
        if not e.per_thruster:
            out.append(Candidate(name, None, keys))
            continue
        for i, t in enumerate(tp.names):
            if name == "reverse_thrust" and tp.rpm_min[i] >= 0.0:
                continue
            if name == "azimuth_offset" and not tp.azimuthing[i]:
                continue
            out.append(Candidate(name, t, keys))
    return out


def prepare(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]],
            settings: CompareSettings = CompareSettings()) -> list[RunData]:
    """Smooth each run once and compute the baseline's residual force."""
    out = []
    for run, env, offset in runs:
        motion = smooth_pose(run.pose, settings.smoother)
        _, f, _, ok, _, az = force_residual(model, env, run, motion, settings, env_offset_s=offset)
        out.append(RunData(run, env, offset, motion, f, ok, az))
    return out


def _residual(model: PlantModel, d: RunData, settings: CompareSettings) -> Array:
    return force_residual(model, d.environment, d.run, d.motion, settings, env_offset_s=d.env_offset_s)[1]


def _null(c: Candidate) -> dict[str, float]:
    """Parameter values (file units) at which the candidate's effect does nothing."""
    e = REGISTRY[c.effect]
    values = {p.key: p.default for p in e.parameters}
    for p in e.parameters:
        if p.key.endswith("_factor"):
            values[p.key] = 1.0
        elif c.effect == "coriolis":
            values[p.key] = 0.0
        elif p.key in c.keys:
            values[p.key] = 0.0 if p.low <= 0.0 <= p.high else p.low
    values.update(dict(c.fixed))
    return values


def regressors(model: PlantModel, c: Candidate, data: list[RunData], settings: CompareSettings) -> list[Array]:
    """Φ per run (G, 3, p): −∂r/∂θ for each of the candidate's parameters [N or N·m per file unit]."""
    e = REGISTRY[c.effect]
    base = _null(c)
    out = [np.zeros((len(d.residual), 3, len(c.keys))) for d in data]
    for j, key in enumerate(c.keys):
        p = e.parameter(key)
        step = 1.0 if c.effect == "coriolis" else STEP_FRACTION * (p.high - p.low)
        values = dict(base)
        values[key] = values[key] + step
        perturbed = apply_effects(model, [e.setting(c.thruster, **values)])
        for k, d in enumerate(data):
            out[k][:, :, j] = (d.residual - _residual(perturbed, d, settings)) / step
    return out


def _n_eff(r: Array) -> float:
    total = 0.0
    for j in range(3):
        x = r[:, j] - r[:, j].mean()
        den = float(np.dot(x, x))
        if den == 0.0:
            continue
        s = 0.0
        for k in range(1, len(x) // 2):
            rho = float(np.dot(x[k:], x[:-k])) / den
            if rho < 0.05:
                break
            s += rho
        total += len(x) / (1.0 + 2.0 * s)
    return max(total, 3.0)


def _fit(ys: list[Array], xs: list[Array], w: Array) -> tuple[Array, Array, float, float]:
    """Weighted LS over runs: (θ̂, covariance, RSS₀, RSS) of ‖W(y − Xθ)‖²."""
    y = np.concatenate([(yy * w).reshape(-1) for yy in ys])
    x = np.concatenate([(xx * w[None, :, None]).reshape(-1, xx.shape[2]) for xx in xs])
    theta, *_ = np.linalg.lstsq(x, y, rcond=None)
    res = y - x @ theta
    rss0, rss = float(y @ y), float(res @ res)
    dof = max(len(y) - len(theta), 1)
    cov = np.linalg.pinv(x.T @ x) * rss / dof
    return theta, cov, rss0, rss


def score(c: Candidate, phis: list[Array], data: list[RunData], w: Array, n_eff: float,
          extra_p: float = 0.0) -> Finding:
    ys = [d.residual[d.supported] for d in data]
    xs = [phi[d.supported] for phi, d in zip(phis, data)]
    theta, cov, rss0, rss = _fit(ys, xs, w)
    p = len(c.keys) + extra_p
    dbic = n_eff * math.log(rss0 / max(rss, 1e-300)) - p * math.log(n_eff)
    inflation = math.sqrt(sum(len(y) * 3 for y in ys) / n_eff)  # OLS errors are too small on correlated residuals
    held = None
    if len(data) > 1:
        shares = []
        for k in range(len(data)):
            rest = [i for i in range(len(data)) if i != k]
            th, *_ = _fit([ys[i] for i in rest], [xs[i] for i in rest], w)
            y_k = (ys[k] * w).reshape(-1)
            e_k = y_k - (xs[k] * w[None, :, None]).reshape(-1, len(th)) @ th
            shares.append(1.0 - float(e_k @ e_k) / float(y_k @ y_k))
        held = float(np.mean(shares))
    base = _null(c)
    params = {k: base[k] + float(t) for k, t in zip(c.keys, theta)}
    params.update({k: v for k, v in c.fixed})
    unc = {k: float(math.sqrt(max(cov[i, i], 0.0)) * inflation) for i, k in enumerate(c.keys)}
    contribution = [phi @ theta for phi in phis]
    return Finding(c.effect, c.thruster, params, unc, dbic, 1.0 - rss / rss0, held, contribution)


def _hull_interaction(model: PlantModel, data: list[RunData], settings: CompareSettings, w: Array,
                      n_eff: float) -> list[Finding]:
    """Per azimuthing thruster: the loss profiled over centre (every 15°) and width (15°, 30°, 60°)
    from thrust_coefficient's regressor, which is the same force direction scaled by the bump."""
    tp = model.thrusters
    out = []
    centres = np.arange(0.0, 360.0, 15.0)
    widths = (15.0, 30.0, 60.0)
    for i, name in enumerate(tp.names):
        if not tp.azimuthing[i]:
            continue
        base = regressors(model, Candidate("thrust_coefficient", name, ("kappa",)), data, settings)
        best = None
        for c in centres:
            for wd in widths:
                phis = []
                for phi, d in zip(base, data):
                    bump = np.exp((np.cos(d.azimuth[:, i] - math.radians(c)) - 1.0) / math.radians(wd) ** 2)
                    phis.append(-phi * bump[:, None, None])  # a loss λ is a thrust error κ = −λ·bump
                cand = Candidate("hull_interaction", name, ("loss",), (("centre_deg", c), ("width_deg", wd)))
                f = score(cand, phis, data, w, n_eff, extra_p=math.log(len(centres) * len(widths)) / math.log(n_eff))
                if best is None or f.delta_bic > best.delta_bic:
                    best = f
        assert best is not None
        out.append(best)
    return out


def diagnose(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]],
             settings: CompareSettings = CompareSettings()) -> dict[str, Any]:
    """Rank the library's effects by ΔBIC on the runs (see the module docstring); JSON-ready."""
    data = prepare(model, runs, settings)
    allr = np.concatenate([d.residual[d.supported] for d in data])
    sigma = np.sqrt(np.mean(allr * allr, axis=0))
    w = 1.0 / np.where(sigma > 0.0, sigma, 1.0)
    n_eff = _n_eff(allr * w)
    findings = [score(c, regressors(model, c, data, settings), data, w, n_eff) for c in candidates(model)]
    findings += _hull_interaction(model, data, settings, w, n_eff)
    findings.sort(key=lambda f: -f.delta_bic)
    passed = [f for f in findings if f.delta_bic > DELTA_BIC_THRESHOLD and (f.held_out is None or f.held_out > 0.0)]
    out = []
    for f in passed[:5]:
        same = []
        for g in findings[:10]:
            if g is f or g.effect == f.effect and g.thruster == f.thruster:
                continue
            a = np.concatenate([x[d.supported].ravel() for x, d in zip(f.contribution, data)])
            b = np.concatenate([x[d.supported].ravel() for x, d in zip(g.contribution, data)])
            if np.std(a) > 0 and np.std(b) > 0 and abs(float(np.corrcoef(a, b)[0, 1])) > 0.9:
                same.append(g.effect if g.thruster is None else f"{g.effect}:{g.thruster}")
        pairs = [CONFOUNDED.get(frozenset({f.effect, s.split(":")[0]})) for s in same]
        out.append({**f.summary(), "equivalent": sorted(set(same)),
                    "separating_run": next((p for p in pairs if p), None)})
    return {"nothing_missing": not passed, "findings": out, "threshold_delta_bic": DELTA_BIC_THRESHOLD,
            "n_eff": n_eff, "runs": [d.run.name for d in data],
            "ranking": [{"effect": f.effect, "thruster": f.thruster, "score": f.delta_bic,
                         "held_out_explained": f.held_out} for f in findings[:15]],
            "not_yet": "null calibration, bootstrap stability and the refit in simulation error (issue 13)"}
