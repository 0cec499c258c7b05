"""DP capability sweeps: DNV-ST-0111 Levels 1, 2 and 2-site, intact and failure cases.

For each environment direction (from, clockwise from the bow) the environmental load, factored
by the DNV dynamic allowance (1.25, §3.2.2) and a separate user dynamic factor f_dyn, must be
balanced by the thrusters (allocation: :mod:`static_tool.allocation`).

Level 1/2: DP numbers 1, 2, … 11 are tried in turn; the DP number held is the last before the
first failure (§2.2.2). ``fraction`` is the continuous capability: the largest DP number, with
Table 2-1 interpolated between rows, that still holds (its integer part is the DP number).
Level 2-site: ``fraction`` is the largest factor on the site's wind speed, current speed and Hs
(Tp kept) that still holds, so ≥ 1 means the site is held.

All computation is at full scale; results are reported at the vessel file's own scale.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import NDArray

from . import dnv_tables as T
from .allocation import AllocationResult, QpAllocator, ThrusterAllocation
from .environment import Site, dp_environment
from .errors import InputError
from .loads import CoefficientTable, Environment, LoadBreakdown, LoadModel, WaveDriftTable
from .power_plant import PowerLimits, power_limits
from .regions import DEFAULT_TOLERANCE, ThrustRegion, build_regions
from .thrust import ventilation_factors
from .vessel import Vessel

Array = NDArray[np.float64]
LEVELS = ("1", "2", "2-site")
DEFAULT_DIRECTIONS_DEG = tuple(float(d) for d in range(0, 360, 10))


@dataclass(frozen=True)
class CapabilityOptions:
    """What to compute.

    Parameters
    ----------
    level
        ``"1"`` (DNV formulas only), ``"2"`` (the vessel file's Level 2 tables replace the
        formulas they cover), ``"2-site"`` (Level 2 models in the ``site`` environment).
    dnv_allowance
        Multiply environmental loads by the DNV dynamic allowance 1.25 (§3.2.2).
    f_dyn
        A further user dynamic factor on the environmental loads (e.g. from Level 3 runs).
    failure
        ``intact``, ``worst`` (intact + worst case), ``all`` (intact, every single thruster,
        every failure group, worst) or the name of one thruster, switchboard, prime mover or
        failure group (:func:`failure_cases`).
    power_dp_number
        DP number of the power-utilisation polar (Level 1/2).
    notation
        Level 1: give the DP capability-L1 notation. Its A and C are the least DP numbers within
        ±30° of the bow (§2.5.4), so ``directions_deg`` must hold one there; ``False`` for a
        sweep of single directions, which has none.
    """

    level: str = "1"
    site: Site | None = None
    dnv_allowance: bool = True
    f_dyn: float = 1.0
    directions_deg: tuple[float, ...] = DEFAULT_DIRECTIONS_DEG
    failure: str = "intact"
    power_dp_number: int = 6
    fraction_resolution: float = 0.01
    max_site_factor: float = 4.0
    polygon_tolerance: float = DEFAULT_TOLERANCE
    notation: bool = True

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise InputError("argument", "level", self.level, f"must be one of {', '.join(LEVELS)}")
        if self.level == "2-site" and self.site is None:
            raise InputError("argument", "site", None, "level 2-site needs a site file")
        if not (math.isfinite(self.f_dyn) and self.f_dyn > 0):
            raise InputError("argument", "f_dyn", self.f_dyn, "must be a finite number > 0")
        if not 0 <= self.power_dp_number <= 11:
            raise InputError("argument", "power_dp_number", self.power_dp_number, "must be 0..11")
        if self.level == "1" and self.notation:
            _bow_directions(self.directions_deg)

    @property
    def load_factor(self) -> float:
        """Total factor on the environmental loads."""
        return (T.DNV_DYNAMIC_ALLOWANCE if self.dnv_allowance else 1.0) * self.f_dyn


@dataclass(frozen=True)
class DirectionResult:
    """Capability in one environment direction. Loads and allocation at the vessel's scale.

    ``environment`` is the decisive condition (the highest DP number held, or the site),
    full scale; ``loads`` are its unfactored loads and ``allocation`` its allocation.
    """

    direction_deg: float
    dp_number: int | None
    fraction: float
    limiting_wind_m_s: float
    holds: bool
    environment: Environment
    loads: LoadBreakdown
    allocation: AllocationResult
    limiting_case: str = ""


@dataclass(frozen=True)
class CaseResult:
    """One intact or failure case over all directions."""

    name: str
    dead: tuple[str, ...]
    directions: tuple[DirectionResult, ...]
    power_utilisation: Array
    power_allocations: tuple[AllocationResult, ...]
    approximation_error: float
    subproblems: int
    worst_of: tuple[str, ...] = ()

    @property
    def directions_deg(self) -> Array:
        return np.array([d.direction_deg for d in self.directions])

    @property
    def dp_numbers(self) -> Array:
        return np.array([-1 if d.dp_number is None else d.dp_number for d in self.directions])

    @property
    def fractions(self) -> Array:
        return np.array([d.fraction for d in self.directions])

    @property
    def limiting_wind_m_s(self) -> Array:
        return np.array([d.limiting_wind_m_s for d in self.directions])


@dataclass(frozen=True)
class CapabilityResult:
    """The result of one capability run."""

    vessel: Vessel
    options: CapabilityOptions
    cases: dict[str, CaseResult]
    notation: tuple[int | None, int | None, int | None, int | None] | None
    load_models: dict[str, str]
    elapsed_s: float = 0.0
    notes: tuple[str, ...] = field(default=())

    @property
    def notation_text(self) -> str:
        if self.notation is None:
            if self.options.level == "1":
                return "n/a (no notation asked for)"
            return "n/a (DP capability notation is defined for Level 1)"
        parts = ["NA" if v is None else str(v) for v in self.notation]
        return f"DP capability-L1({', '.join(parts)})"


# --------------------------------------------------------------------------------------------


def load_model_for(vessel_full: Vessel, level: str) -> LoadModel:
    """The load model of ``level``: Level 1 formulas, with the vessel's tables from Level 2 on."""
    if level == "1":
        return LoadModel(vessel_full.hull)
    l2 = vessel_full.level2
    return LoadModel(
        vessel_full.hull,
        wind_table=CoefficientTable.from_csv(l2.wind) if l2.wind else None,
        current_table=CoefficientTable.from_csv(l2.current) if l2.current else None,
        wave_table=WaveDriftTable.from_csv(l2.waves) if l2.waves else None,
    )


FailureCase = tuple[str, frozenset[int], frozenset[str]]


def failure_cases(vessel: Vessel, failure: str) -> list[FailureCase]:
    """(name, dead thruster indices, lost switchboards and prime movers) of every failure case
    that ``failure`` asks for.

    The single failures are each thruster and, with a power plant, each switchboard and prime
    mover. ``worst`` needs all the cases the worst case is taken over: the failure groups if the
    vessel defines any (DNV §2.4.7), else the single failures.
    """
    none: frozenset[str] = frozenset()
    singles: list[FailureCase] = [(t.name, frozenset({i}), none) for i, t in enumerate(vessel.thrusters)]
    plant = vessel.power_plant
    if plant is not None:
        singles += [(name, frozenset(), frozenset({name})) for name in (*plant.switchboards, *plant.prime_movers)]
    groups: list[FailureCase] = [(g.name, frozenset(vessel.thruster_index(n) for n in g.thrusters), g.lost_power)
                                 for g in vessel.failure_groups]
    if failure == "intact":
        return []
    if failure == "worst":
        return groups or singles
    if failure == "all":
        names = {n for n, _, _ in singles}
        return singles + [(n if n not in names else f"group {n}", d, lost) for n, d, lost in groups]
    for case in singles + groups:
        if case[0] == failure:
            return [case]
    have = ", ".join([c[0] for c in singles] + [c[0] for c in groups])
    raise InputError("argument", "failure", failure,
                     f"not intact/worst/all nor a thruster, switchboard, prime mover or failure group ({have})")


def case_regions(vessel_full: Vessel, dead: frozenset[int], lost: frozenset[str], *, level: str,
                 tolerance: float) -> tuple[frozenset[int], tuple[ThrustRegion, ...], PowerLimits | None]:
    """(every dead thruster, the thrust regions, the power limits) of one failure case of a
    full-scale vessel: the thrusters ``dead``, and those the ``lost`` switchboards and prime movers
    leave without power (:func:`static_tool.power_plant.power_limits`)."""
    unpowered, limits = power_limits(vessel_full.power_plant, [t.name for t in vessel_full.thrusters],
                                     [t.brake_power_kw for t in vessel_full.thrusters], lost)
    regions = build_regions(vessel_full, dead | unpowered, level=1 if level == "1" else 2, tolerance=tolerance)
    return dead | unpowered, regions, limits


Demand = tuple[Array, Array, LoadBreakdown]


#: Environment's fields, in order: a demand's cache key (dataclasses.astuple deep-copies: 3 % of a sweep).
_ENVIRONMENT_FIELDS = tuple(f.name for f in fields(Environment))


class Demands:
    """The demands of one vessel, load model and options by environment and direction, each
    computed once: they do not depend on the failure case, so the cases of a sweep share them
    (and the DP-number steps, the same in every case, are computed before the cases fork).
    Keyed by the floats' bits, so that a hit is the very value a computation would give."""

    def __init__(self, vessel_full: Vessel, options: CapabilityOptions, loads: LoadModel) -> None:
        self.vessel = vessel_full
        self.options = options
        self.load_model = loads
        self._known: dict[tuple[str, ...], Demand] = {}

    def __call__(self, env: Environment, beta_rad: float) -> Demand:
        """(thrust demand [N, N, N·m], ventilation factor per thruster, unfactored loads); the
        arrays are the caller's own."""
        key = (*(float(getattr(env, name)).hex() for name in _ENVIRONMENT_FIELDS), float(beta_rad).hex())
        known = self._known.get(key)
        if known is None:
            known = self._known[key] = self._compute(env, beta_rad)
        tau, vent, loads = known
        return tau.copy(), vent.copy(), loads

    def _compute(self, env: Environment, beta_rad: float) -> Demand:
        loads = self.load_model.loads(env, beta_rad)
        tau = -self.options.load_factor * loads.total
        wave_dir = beta_rad + env.waves_offset_rad
        if self.vessel.interactions.ventilation:
            vent = ventilation_factors(self.vessel.thrusters, self.vessel.hull, env.hs_m, env.tp_s, wave_dir)
        else:
            vent = np.ones((len(self.vessel.thrusters), 2))
        return tau, vent, loads


class CaseEvaluator:
    """Feasibility and allocation of one failure case at any environment and direction.

    ``lost`` switchboards and prime movers derate what they feed (a thruster left without power
    is dead, :func:`static_tool.power_plant.power_limits`). ``demands``: shared with other cases
    of the same vessel, load model and options (default: this case's own).
    """

    def __init__(self, vessel_full: Vessel, dead: frozenset[int], options: CapabilityOptions, loads: LoadModel,
                 lost: frozenset[str] = frozenset(), demands: Demands | None = None):
        self.vessel = vessel_full
        self.options = options
        self.demand = demands if demands is not None else Demands(vessel_full, options, loads)
        self.dead, self.regions, limits = case_regions(vessel_full, dead, lost, level=options.level,
                                                       tolerance=options.polygon_tolerance)
        self.allocator = QpAllocator(self.regions, power=limits)

    def holds(self, env: Environment, beta_rad: float) -> bool:
        tau, vent, _ = self.demand(env, beta_rad)
        return self.allocator.feasible(tau, vent)

    def allocate(self, env: Environment, beta_rad: float) -> tuple[AllocationResult, LoadBreakdown]:
        tau, vent, loads = self.demand(env, beta_rad)
        return self.allocator.allocate(tau, vent), loads


def _bisect(holds: Callable[[float], bool], lo: float, hi: float, resolution: float) -> float:
    """Largest x in [lo, hi] with ``holds(x)``, given ``holds(lo)`` and not ``holds(hi)``."""
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if holds(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _scale_allocation(res: AllocationResult, vessel: Vessel) -> AllocationResult:
    """An allocation computed at full scale, expressed at ``vessel``'s own scale."""
    if vessel.scale == 1.0:
        return res
    f, p = vessel.force_scale, vessel.power_scale
    moment = np.array(vessel.load_scale)
    rows = tuple(replace(t, tx_n=t.tx_n / f, ty_n=t.ty_n / f, thrust_n=t.thrust_n / f, power_kw=t.power_kw / p)
                 for t in res.thrusters)
    groups = tuple((name, used / p, usable / p) for name, used, usable in res.power_groups)
    return replace(res, demand=res.demand / moment, thrusters=rows, total_power_kw=res.total_power_kw / p,
                   residual=res.residual / moment, power_groups=groups)


def _scale_loads(loads: LoadBreakdown, vessel: Vessel) -> LoadBreakdown:
    if vessel.scale == 1.0:
        return loads
    m = np.array(vessel.load_scale)
    return LoadBreakdown(loads.wind / m, loads.current / m, loads.waves / m)


def _sweep_case(name: str, dead_names: tuple[str, ...], ev: CaseEvaluator, vessel: Vessel,
                options: CapabilityOptions) -> CaseResult:
    results = []
    power_util = []
    power_allocs = []
    brake_total = sum(t.brake_power_kw for t in ev.vessel.thrusters)
    for d_deg in options.directions_deg:
        beta = math.radians(d_deg)
        if options.level == "2-site":
            assert options.site is not None
            site = options.site

            def site_holds(x: float, site: Site = site, beta: float = beta) -> bool:
                return ev.holds(site.environment(vessel.scale, x), beta)

            holds = site_holds(1.0)
            if site_holds(options.max_site_factor):
                frac = options.max_site_factor
            elif holds:
                frac = _bisect(site_holds, 1.0, options.max_site_factor, options.fraction_resolution)
            else:
                frac = _bisect(site_holds, 0.0, 1.0, options.fraction_resolution)
            env = site.environment(vessel.scale, 1.0 if holds else frac)
            dp: int | None = None
            wind = env.wind_speed_m_s / vessel.speed_scale
            power_env = site.environment(vessel.scale, 1.0)
        else:
            dp = 0
            for k in range(1, 12):
                if not ev.holds(dp_environment(k), beta):
                    break
                dp = k
            def dp_holds(s: float, beta: float = beta) -> bool:
                return ev.holds(dp_environment(s), beta)

            frac = 11.0 if dp == 11 else _bisect(dp_holds, float(dp), float(dp + 1), options.fraction_resolution)
            env = dp_environment(dp)
            holds = dp >= 1
            wind = float(T.WIND_SPEED_M_S[dp]) / vessel.speed_scale
            power_env = dp_environment(options.power_dp_number)
        alloc, loads = ev.allocate(env, beta)
        results.append(DirectionResult(d_deg, dp, float(frac), wind, bool(holds), env,
                                       _scale_loads(loads, vessel), _scale_allocation(alloc, vessel), name))
        p_alloc, _ = ev.allocate(power_env, beta)
        power_util.append(p_alloc.total_power_kw / brake_total if p_alloc.feasible else math.nan)
        power_allocs.append(_scale_allocation(p_alloc, vessel))
    return CaseResult(name, dead_names, tuple(results), np.array(power_util), tuple(power_allocs),
                      max(r.approximation_error for r in ev.regions), ev.allocator.n_subproblems)


def _worst_of(cases: list[CaseResult], name: str = "worst") -> CaseResult:
    """Per-direction minimum over ``cases`` (by fraction, which orders DP number too)."""
    dirs = []
    power = []
    allocs = []
    for k in range(len(cases[0].directions)):
        c = min(cases, key=lambda cr: cr.directions[k].fraction)
        dirs.append(c.directions[k])
        pw = [cr.power_utilisation[k] for cr in cases]
        power.append(math.nan if any(math.isnan(p) for p in pw) else max(pw))
        allocs.append(max(cases, key=lambda cr: np.nan_to_num(cr.power_utilisation[k], nan=np.inf)).power_allocations[k])
    # no single set of dead thrusters: each direction's limiting case is in `limiting_case`
    return CaseResult(name, (), tuple(dirs), np.array(power), tuple(allocs),
                      max(c.approximation_error for c in cases), max(c.subproblems for c in cases),
                      tuple(c.name for c in cases))


def _bow_directions(directions_deg: Sequence[float]) -> NDArray[np.bool_]:
    """Which of ``directions_deg`` lie within ±30° of the bow, the directions of the notation's A
    and C (§2.5.4); none is an error naming them."""
    d = np.mod(np.asarray(directions_deg, dtype=float), 360.0)
    bow = (d >= 330.0) | (d <= 30.0)
    if not bow.any():
        raise InputError("argument", "directions_deg", [float(x) for x in directions_deg],
                         "the notation's A and C need a direction within 30 deg of the bow (330..30); "
                         "add one, or ask for no notation (notation=False)")
    return bow


def _notation(intact: CaseResult, worst: CaseResult | None) -> tuple[int | None, int | None, int | None, int | None]:
    def pair(case: CaseResult) -> tuple[int, int]:
        bow = _bow_directions(case.directions_deg.tolist())
        dp = case.dp_numbers
        return int(dp[bow].min()), int(dp.min())

    a, b = pair(intact)
    if worst is None:
        return a, b, None, None
    c, d = pair(worst)
    return a, b, c, d


def notation_of(intact: CaseResult, worst: CaseResult | None = None) -> tuple[int | None, int | None, int | None,
                                                                               int | None]:
    """The DP capability-L1 notation of an intact case (and a worst failure case)."""
    return _notation(intact, worst)


@dataclass(frozen=True)
class _Sweep:
    """What every case of one capability run shares (a forked worker inherits it)."""

    vessel: Vessel
    full: Vessel
    options: CapabilityOptions
    loads: LoadModel
    demands: Demands

    def case(self, spec: FailureCase) -> CaseResult:
        """One intact or failure case over all directions: its own evaluator, so its own solver
        state (warm starts, cuts), whatever ran before it in this process."""
        name, dead, lost = spec
        ev = CaseEvaluator(self.full, dead, self.options, self.loads, lost, self.demands)
        dead_names = tuple(self.full.thrusters[i].name for i in sorted(ev.dead)) if dead or lost else ()
        return _sweep_case(name, dead_names, ev, self.vessel, self.options)


#: The run a forked worker computes cases of (set in the parent just before the fork).
_FORKED: _Sweep | None = None


def _forked_case(spec: FailureCase) -> CaseResult:
    assert _FORKED is not None
    return _FORKED.case(spec)


def _cases(sweep: _Sweep, specs: list[FailureCase], jobs: int) -> list[CaseResult]:
    """Each case of ``specs``, in their order, on up to ``jobs`` processes forked from this one
    (they inherit the imports and the shared load model: no start-up, no pickled input). A case
    depends only on its own evaluator, so the results are those of a serial run, bit for bit."""
    global _FORKED
    jobs = min(jobs, len(specs))
    if jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [sweep.case(spec) for spec in specs]
    if sweep.options.level != "2-site":  # the DP-number steps of every case, computed once
        for d_deg in sweep.options.directions_deg:
            for k in range(12):
                sweep.demands(dp_environment(k), math.radians(d_deg))
    _FORKED = sweep
    try:
        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            return pool.map(_forked_case, specs, chunksize=1)
    finally:
        _FORKED = None


def default_jobs() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def capability(vessel: Vessel, options: CapabilityOptions = CapabilityOptions(), *, jobs: int = 1) -> CapabilityResult:
    """Run a capability sweep of ``vessel`` (at its own scale) as ``options`` say; the intact and
    failure cases on up to ``jobs`` processes (:func:`default_jobs`: every core; the same result)."""
    t0 = time.perf_counter()
    full = vessel.full_scale()
    loads = load_model_for(full, options.level)
    intact: FailureCase = ("intact", frozenset(), frozenset())
    sweep = _Sweep(vessel, full, options, loads, Demands(full, options, loads))
    done = _cases(sweep, [intact, *failure_cases(full, options.failure)], jobs)
    cases = {"intact": done[0]}
    failed = done[1:]
    worst = None
    if options.failure in ("worst", "all"):
        pool = failed
        if options.failure == "all":
            group_names = {g.name for g in full.failure_groups}
            pool = [c for c in failed if c.name in group_names or c.name.removeprefix("group ") in group_names] or failed
        worst = _worst_of(pool)
    if options.failure != "worst":
        cases.update({c.name: c for c in failed})
    if worst is not None:
        cases["worst"] = worst
    notation = _notation(cases["intact"], worst) if options.level == "1" and options.notation else None
    return CapabilityResult(vessel, options, cases, notation, loads.description, time.perf_counter() - t0)


def allocate_demand(vessel: Vessel, demand: Array, *, dead: frozenset[int] = frozenset(), level: str = "1",
                    ventilation: Array | None = None, tolerance: float = DEFAULT_TOLERANCE,
                    lost: frozenset[str] = frozenset()) -> AllocationResult:
    """One allocation of ``demand`` (Fx [N], Fy [N], Mz [N·m]) at the vessel's own scale, with the
    thrusters ``dead`` and the switchboards and prime movers ``lost``."""
    _, regions, limits = case_regions(vessel.full_scale(), dead, lost, level=level, tolerance=tolerance)
    m = np.array(vessel.load_scale)
    res = QpAllocator(regions, power=limits).allocate(np.asarray(demand, dtype=float) * m, ventilation)
    return _scale_allocation(res, vessel)


__all__ = [
    "CapabilityOptions", "CapabilityResult", "CaseResult", "DirectionResult", "ThrusterAllocation",
    "capability", "allocate_demand", "failure_cases", "load_model_for", "CaseEvaluator",
]
