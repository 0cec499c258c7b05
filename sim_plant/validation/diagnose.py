"""Which effect is missing: screening the effect library against the residual force.

model_validation_design.md §3.4, in the force domain: the residual generalised force of the
baseline model, r(t) = M ν̂̇ − F_model (compare.py, view 3, low-passed), is regressed on each
candidate effect's regressor block Φ_E = −∂r/∂θ_E, the sensitivity of the model's force to the
effect's parameters at their null values, by finite differences of the same residual computation
(so the same smoothing and filter act on both sides, and an effect needs no regressor written by
hand). Per candidate (an effect, on one thruster for the per-thruster ones):

    θ̂ = argmin ‖W (r − Φ θ)‖²  (W: 1/σ per DOF, the baseline residual's rms),
    ΔBIC = N_eff ln(RSS₀ / RSS_E) − p ln N_eff,   N_eff = Σ_DOF N / (1 + 2 Σ_k ρ_k)

(ρ_k the residual's autocorrelation up to its first drop below 0.05: a low-passed residual has
few independent samples). Parameters that enter nonlinearly are profiled on a grid, each grid
point a candidate linear in the other parameter (``hull_interaction``'s centre and width,
:data:`PROFILES`: a wind's direction, a ventilation's onset); a grid counts in p as
ln(grid size)/ln N_eff. With two runs or more each candidate is also scored on every run held out
(fitted on the others): the explained share of the held-out residual.

A finding needs a ΔBIC above the null calibration's threshold (calibration.py: the 95th
percentile of the largest ΔBIC over all candidates on phase-randomised surrogates of the
residual), at least :data:`DELTA_BIC_THRESHOLD` (the surrogates alone let about one clean dataset
in seven through: bench/diagnose.py), a positive held-out share, and every fitted parameter
within the effect's physical range give or take a quarter of it (the ranking marks the others
``physical: false``). Its uncertainty (the bootstrap θ̂'s central 68 % half-range,
:func:`robust_sd`) and stability come from a block bootstrap over time (calibration.py).
``--apply``'s refit in simulation error is refit.py.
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
from .calibration import FALSE_DISCOVERY_RATE, block_bootstrap, block_length, build_design, null_calibration, stacked
from .compare import RESIDUAL_RATE_HZ, CompareSettings, force_residual
from .measured import MeasuredRun
from .smoothing import SmoothedMotion, smooth_pose

Array = NDArray[np.float64]
#: The least evidence a finding needs whatever the null calibration says (Kass & Raftery's "very strong").
DELTA_BIC_THRESHOLD = 10.0
#: hull_interaction's profile grid [deg]
HULL_CENTRES_DEG = tuple(float(c) for c in range(0, 360, 15))
HULL_WIDTHS_DEG = (15.0, 30.0, 60.0)
#: Effects diagnose does not screen, and why.
NOT_SCREENED = {"thruster_lag": "the drives' response: the residual uses the measured rpm and angles; "
                                "compare's actuator check (set-points -> feedback) is where it shows"}
#: Effects with a parameter that enters nonlinearly: screened on a grid of it (each grid point a
#: candidate, linear in the other parameter), the grid counting as ln(size)/ln N_eff parameters.
PROFILES: dict[str, tuple[str, str, tuple[float, ...]]] = {
    "wind": ("pressure_pa", "from_deg", tuple(float(a) for a in range(0, 360, 30))),
    "ventilation": ("loss", "onset_fraction", (0.4, 0.5, 0.6, 0.7, 0.8)),
}
#: How far beyond its physical range (a share of the range) a fitted parameter may lie and still be a finding.
PHYSICAL_MARGIN = 0.25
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
    frozenset({"wave_drift", "current"}): "runs at two wave heights (the drift goes with Hs squared, a current's load does not)",
    frozenset({"thruster_interaction", "hull_interaction"}): "runs with the upstream thruster stopped or turned away",
    frozenset({"thruster_interaction", "thrust_coefficient"}): "runs with the upstream thruster stopped or turned away",
}


@dataclass(frozen=True)
class Candidate:
    """One effect to try: its name, thruster (or None) and the parameters it fits (file units)."""

    effect: str
    thruster: str | None
    keys: tuple[str, ...]
    fixed: tuple[tuple[str, float], ...] = ()
    #: the size of the grid the fixed values are a point of (1: not profiled)
    grid_points: int = 1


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


def candidates(model: PlantModel, *, waves: bool = True) -> list[Candidate]:
    """Every effect of the library on every thruster it can act on, with the parameters screened
    (``waves``: some run has a sea state, without which ``wave_drift`` does nothing)."""
    tp = model.thrusters
    out: list[Candidate] = []
    for name, e in REGISTRY.items():
        if name in NOT_SCREENED:
            continue
        if name == "hull_interaction":
            continue  # profiled separately (nonlinear in centre and width)
        keys = tuple(p.key for p in e.parameters)
        if name == "wind" and model.wind is None:
            continue  # no wind coefficients to carry it
        if name == "wave_drift" and (model.waves is None or not waves):
            continue  # no drift table to carry it, or no sea state to drive it
        if name in PROFILES:
            linear, profiled, grid = PROFILES[name]
            for t in (tp.names if e.per_thruster else (None,)):
                out += [Candidate(name, t, (linear,), ((profiled, v),), len(grid)) for v in grid]
            continue
        if name == "thruster_interaction":
            keys = ("loss",)  # at the default width (λ enters linearly, the width does not)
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
    y, x = stacked(ys, xs, w)
    theta, *_ = np.linalg.lstsq(x, y, rcond=None)
    res = y - x @ theta
    rss0, rss = float(y @ y), float(res @ res)
    dof = max(len(y) - len(theta), 1)
    cov = np.linalg.pinv(x.T @ x) * rss / dof
    return np.asarray(theta, dtype=float), cov, rss0, rss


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
            y_k, x_k = stacked([ys[k]], [xs[k]], w)
            e_k = y_k - x_k @ th
            shares.append(1.0 - float(e_k @ e_k) / float(y_k @ y_k))
        held = float(np.mean(shares))
    base = _null(c)
    params = {k: base[k] + float(t) for k, t in zip(c.keys, theta)}
    params.update({k: v for k, v in c.fixed})
    unc = {k: float(math.sqrt(max(cov[i, i], 0.0)) * inflation) for i, k in enumerate(c.keys)}
    contribution = [phi @ theta for phi in phis]
    return Finding(c.effect, c.thruster, params, unc, dbic, 1.0 - rss / rss0, held, contribution)


def _hull_interaction(model: PlantModel, data: list[RunData], settings: CompareSettings
                      ) -> list[tuple[Candidate, list[Array]]]:
    """Per azimuthing thruster, the loss on a grid of centres (every 15°) and widths (15°, 30°,
    60°): each grid point's regressor is thrust_coefficient's (the same force direction) scaled
    by the bump (the grid's size in ``grid_points``)."""
    tp = model.thrusters
    out = []
    for i, name in enumerate(tp.names):
        if not tp.azimuthing[i]:
            continue
        base = regressors(model, Candidate("thrust_coefficient", name, ("kappa",)), data, settings)
        for c in HULL_CENTRES_DEG:
            for wd in HULL_WIDTHS_DEG:
                phis = []
                for phi, d in zip(base, data):
                    bump = np.exp((np.cos(d.azimuth[:, i] - math.radians(c)) - 1.0) / math.radians(wd) ** 2)
                    phis.append(-phi * bump[:, None, None])  # a loss λ is a thrust error κ = −λ·bump
                out.append((Candidate("hull_interaction", name, ("loss",), (("centre_deg", c), ("width_deg", wd)),
                                      len(HULL_CENTRES_DEG) * len(HULL_WIDTHS_DEG)), phis))
    return out


def _holds_out(f: Finding) -> bool:
    """No held-out check with one run; else the held-out runs' residual must shrink."""
    return f.held_out is None or f.held_out > 0.0


def _physical(f: Finding) -> bool:
    """Every fitted parameter within its effect's declared physical range (file units), widened by
    :data:`PHYSICAL_MARGIN` of the range at either end for the estimate's noise (a true value at a
    bound is estimated on both sides of it): a loss of 372 for a share of thrust, or a negative
    damping factor, fits the noise, not the vessel."""
    e = REGISTRY[f.effect]
    out = True
    for k, v in f.parameters.items():
        p = e.parameter(k)
        slack = PHYSICAL_MARGIN * (p.high - p.low)
        out = out and p.low - slack <= v <= p.high + slack
    return out


def _label(c: Candidate) -> str:
    return c.effect if c.thruster is None else f"{c.effect}:{c.thruster}"


def diagnose(model: PlantModel, runs: list[tuple[MeasuredRun, EnvironmentSpec, float]],
             settings: CompareSettings = CompareSettings(), *, seed: int = 0) -> dict[str, Any]:
    """Rank the library's effects by ΔBIC on the runs, calibrate the threshold on phase
    surrogates and the findings' stability by block bootstrap (module docstring); JSON-ready.
    ``seed`` seeds the surrogates and the draws (the result is a function of the data and it)."""
    data = prepare(model, runs, settings)
    allr = np.concatenate([d.residual[d.supported] for d in data])
    sigma = np.sqrt(np.mean(allr * allr, axis=0))
    w = 1.0 / np.where(sigma > 0.0, sigma, 1.0)
    n_eff = _n_eff(allr * w)
    # every candidate with its regressors; a profile's grid counts ln(size)/ln N_eff parameters more
    waves = any(env.waves is not None for _, env, _ in runs)
    with_phis = [(c, regressors(model, c, data, settings)) for c in candidates(model, waves=waves)]
    with_phis += _hull_interaction(model, data, settings)
    tried = [(c, phis, math.log(c.grid_points) / math.log(n_eff)) for c, phis in with_phis]
    scored = [score(c, phis, data, w, n_eff, extra_p=x) for c, phis, x in tried]
    labels = [_label(c) for c, _, _ in tried]
    # per label (an effect on a thruster) its best candidate: a hull grid point, or the only one
    best: dict[str, int] = {}
    for g, (lab, f) in enumerate(zip(labels, scored)):
        if lab not in best or f.delta_bic > scored[best[lab]].delta_bic:
            best[lab] = g
    design = build_design([d.residual[d.supported] for d in data],
                          [[phi[d.supported] for phi, d in zip(phis, data)] for _, phis, _ in tried],
                          w, n_eff, [x for _, _, x in tried])
    null = null_calibration(design, seed=seed)
    boot = block_bootstrap(design, seed=seed + 1)
    threshold = max(DELTA_BIC_THRESHOLD, null.threshold)
    findings = sorted(best.values(), key=lambda g: -scored[g].delta_bic)
    passed = [g for g in findings if scored[g].delta_bic > threshold and _holds_out(scored[g]) and _physical(scored[g])]
    out = []
    for g in passed[:5]:
        f = scored[g]
        same = []
        for h in findings[:10]:
            other = scored[h]
            if h == g:
                continue
            a = np.concatenate([x[d.supported].ravel() for x, d in zip(f.contribution, data)])
            b = np.concatenate([x[d.supported].ravel() for x, d in zip(other.contribution, data)])
            if np.std(a) > 0 and np.std(b) > 0 and abs(float(np.corrcoef(a, b)[0, 1])) > 0.9:
                same.append(labels[h])
        pairs = [CONFOUNDED.get(frozenset({f.effect, s.split(":")[0]})) for s in same]
        lab = labels[g]
        mine = [k for k, other in enumerate(labels) if other == lab]
        theta = boot.best_of(mine)
        unc = {k: robust_sd(theta[:, i]) for i, k in enumerate(tried[g][0].keys)}
        unc.update(_profile_spread(f, [tried[k][0] for k in boot.best_group(mine)]))
        out.append({**f.summary(), "uncertainty": unc, "ols_uncertainty": f.uncertainty,
                    "p_value": null.p_value(f.delta_bic), "stability": float(boot.first[mine].sum()),
                    "equivalent": sorted(set(same)), "separating_run": next((p for p in pairs if p), None)})
    return {"nothing_missing": not passed, "findings": out, "threshold_delta_bic": threshold,
            "null": {"surrogates": len(null.max_delta_bic), "quantile": 1.0 - FALSE_DISCOVERY_RATE,
                     "threshold_delta_bic": null.threshold, "floor_delta_bic": DELTA_BIC_THRESHOLD},
            "bootstrap": {"draws": len(boot.stats), "block_s": block_length(design) / RESIDUAL_RATE_HZ},
            "n_eff": n_eff, "runs": [d.run.name for d in data], "seed": seed,
            "ranking": [{"effect": scored[g].effect, "thruster": scored[g].thruster, "score": scored[g].delta_bic,
                         "held_out_explained": scored[g].held_out, "physical": _physical(scored[g])}
                        for g in findings[:15]],
            "not_screened": NOT_SCREENED}


def robust_sd(x: Array) -> float:
    """Half the central 68 % range of ``x`` (σ for a normal sample): the bootstrap's spread without
    the few draws whose blocks miss the one window that excites the effect (then the best grid
    point of a profile is one the data hardly constrain, and its θ̂ any number)."""
    lo, hi = np.percentile(np.asarray(x, dtype=float), [15.865525393145708, 84.13447460685429])
    return float(hi - lo) / 2.0


def _profile_spread(f: Finding, best_per_draw: list[Candidate]) -> dict[str, float]:
    """The uncertainty of a profiled parameter (a hull centre, a wind direction, an onset): the
    spread (:func:`robust_sd`) over the bootstrap draws of the best grid point, with a uniform error within one grid
    step; angles over the whole circle (a ``_deg`` key whose range is 360°) wrap."""
    out: dict[str, float] = {}
    if not best_per_draw or not best_per_draw[0].fixed or best_per_draw[0].grid_points == 1:
        return out
    e = REGISTRY[f.effect]
    if f.effect == "hull_interaction":
        grids = {"centre_deg": HULL_CENTRES_DEG}
    else:
        _, key, grid = PROFILES[f.effect]
        grids = {key: grid}
    for key, grid in grids.items():
        values = np.array([dict(c.fixed)[key] for c in best_per_draw])
        p = e.parameter(key)
        if key.endswith("_deg") and p.high - p.low >= 360.0:
            spread = float(np.degrees(robust_sd(np.angle(np.exp(1j * np.radians(values - f.parameters[key]))))))
        else:
            spread = robust_sd(values)
        out[key] = math.hypot(spread, (grid[1] - grid[0]) / math.sqrt(12.0))
    return out

