"""Thrust capacity of one actuator: DNV-ST-0111 §3.9-§3.10 (reference §4-§5, §8).

Full scale. Thrust in N, brake power in kW (the DNV formula's unit) and power results in kW.
Thrust angles follow §3.8.2: 0 = thrust forward (+x), counter-clockwise (π/2 = thrust to port).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dnv_tables import (
    BETA_MISC,
    ETA1,
    ETA2_REVERSE,
    ETA2_TUNNEL,
    ETA_M,
    KV1,
    KV2,
    KV3,
    KV4,
    KV5,
    RUDDER_FORMULA_MAX_DEG,
    RUDDER_K1,
    TP_OVER_TZ,
)
from .kinematics import wrap_neg_pi
from .vessel import Hull, Thruster, Vessel

Array = NDArray[np.float64]


def nominal_thrust_n(thruster: Thruster, *, reverse: bool = False) -> float:
    """Nominal thrust T = η1·η2·(D·P)^(2/3), P = P_B·η_M, §3.9.2 [N].

    ``reverse=True`` gives the astern value (Table 3-3); 0 when the unit has no reverse mode.
    Tunnels use the inlet η2 of Table 3-2 both ways; azimuths and pods run forward only.
    """
    eta1 = ETA1[(thruster.type, thruster.propeller)]
    if thruster.type == "tunnel":
        eta2 = ETA2_TUNNEL[thruster.tunnel_inlet]
    elif thruster.type == "cycloidal":
        eta2 = 1.0
    elif reverse:
        if not thruster.reverse or thruster.rotates:
            return 0.0
        eta2 = ETA2_REVERSE[(thruster.pitch, thruster.propeller)]
    else:
        eta2 = 1.0
    power_kw = thruster.brake_power_kw * ETA_M[thruster.motor]
    return eta1 * eta2 * (thruster.diameter_m * power_kw) ** (2.0 / 3.0)


def ventilation_factor(
    thruster: Thruster, hull: Hull, hs_m: float, tp_s: float, wave_dir_rad: ArrayLike, *, reverse: bool = False
) -> Array:
    """β_vent, thrust loss by ventilation/emergence, §3.9.4 (2021 form) [-].

    ``wave_dir_rad`` is the wave direction (from, clockwise from bow); only its fold |dir|
    matters. PLF uses the nominal thrust of the direction considered, as the standard words it:
    ahead, or astern with ``reverse`` (a shaft line's astern η2 of Table 3-3 is below 1, so it
    ventilates less astern; a unit without an astern mode keeps its ahead value). Both other DNV
    implementations take the larger of the two for both directions.
    With ``hs_m == 0`` the wave term is dropped (σ from loading alone).
    """
    d = np.abs(wrap_neg_pi(wave_dir_rad))
    immersion, load_term, c = _ventilation_constants(thruster, hull, reverse)
    return _beta_vent(immersion, load_term, c, hull, hs_m, tp_s, d)


def ventilation_factors(thrusters: tuple[Thruster, ...], hull: Hull, hs_m: float, tp_s: float,
                        wave_dir_rad: float) -> Array:
    """:func:`ventilation_factor` of several thrusters for one sea state and wave direction,
    (N, 2): ahead, astern. One array expression for all (a sweep asks this once per demand);
    each element is computed as :func:`ventilation_factor` computes it, bit for bit."""
    key = (thrusters, hull)
    consts = _VENT_CONSTANTS.get(key)
    if consts is None:
        rows = np.array([_ventilation_constants(t, hull, astern) for t in thrusters for astern in (False, True)])
        consts = _VENT_CONSTANTS[key] = (rows[:, 0], rows[:, 1], rows[:, 2])
    d = np.abs(wrap_neg_pi(wave_dir_rad))
    return _beta_vent(consts[0], consts[1], consts[2], hull, hs_m, tp_s, d).reshape(len(thrusters), 2)


#: (thrusters, hull) → the per-unit constants of :func:`_ventilation_constants`, ahead and astern.
_VENT_CONSTANTS: dict[tuple[tuple[Thruster, ...], Hull], tuple[Array, Array, Array]] = {}


def _ventilation_constants(thruster: Thruster, hull: Hull, reverse: bool) -> tuple[float, float, float]:
    """(KV1·2·ξ/D, max(PLF − 1, 0), the position factor c of the wave term) of one unit, §3.9.4."""
    xi = hull.draft_m - thruster.z_m
    t_nom = nominal_thrust_n(thruster, reverse=True) if reverse else 0.0
    t_nom = t_nom if t_nom > 0.0 else nominal_thrust_n(thruster)
    plf = math.sqrt(t_nom / thruster.diameter_m**3) / KV3
    c = 1.0 if thruster.x_m >= 0 else 1.0 + 0.4 * thruster.x_m / hull.lpp_m
    return KV1 * 2.0 * xi / thruster.diameter_m, max(plf - 1.0, 0.0), c


def _beta_vent(immersion: Array | float, load_term: Array | float, c: Array | float, hull: Hull, hs_m: float,
               tp_s: float, d: Array) -> Array:
    """β_vent = Φ(KV1·2ξ/D − KV2·σ), σ = (wave term + load term) / 4, §3.9.4, at the folded wave
    direction ``d`` [rad] (Φ: the standard normal distribution function)."""
    # here, not at the top: scipy.special costs 0.05-0.1 s of import in every command, and only a
    # vessel whose file switches ventilation on calls this (math.erfc would differ in the last bits)
    from scipy.special import ndtr

    if hs_m == 0.0:
        wave_term = np.zeros_like(c * d)
    else:
        bf = np.where(d <= np.pi / 2, 1.0 + KV5 * d / np.pi, (1.0 + KV5) - KV5 * d / np.pi)
        tz = tp_s / TP_OVER_TZ
        t0 = 0.64 * math.sqrt(hull.lpp_m) / tz
        wave_term = KV4 * bf * c * hs_m * min(t0, 1.0)
    sigma = 0.25 * (wave_term + load_term)
    return np.asarray(ndtr(immersion - KV2 * sigma), dtype=float)


def rudder_coefficients(thruster: Thruster) -> tuple[float, float]:
    """(C_Y per degree, C_x per degree²) of a rudder behind a propeller at zero speed, §3.10."""
    k1 = RUDDER_K1[thruster.rudder]
    k2 = 1.15 if thruster.behind_nozzle else 1.0
    c_y = 0.0126 * k1 * k2 * thruster.rudder_area_m2 / thruster.diameter_m**2
    return c_y, 0.02 * c_y


def rudder_fan(thruster: Thruster, n_points: int) -> tuple[Array, Array]:
    """Unit-thrust force fan of a propeller with rudder, §3.10.

    Returns (angles of the rudder [rad], (n, 2) force per unit effective propeller thrust),
    for rudder angles from -α_max to +α_max with α_max = min(rudder_max, 30°).
    """
    c_y, c_x = rudder_coefficients(thruster)
    a_max = min(thruster.rudder_max_deg, RUDDER_FORMULA_MAX_DEG)
    alpha_deg = np.linspace(-a_max, a_max, n_points)
    force = np.stack([1.0 - c_x * alpha_deg**2, c_y * alpha_deg], axis=-1)
    return np.deg2rad(alpha_deg), force


def power_kw(brake_power_kw: ArrayLike, utilisation: ArrayLike) -> Array:
    """Power at part thrust, P = P_B · u^1.5 with u = delivered / available thrust (reference §8) [kW]."""
    return np.asarray(brake_power_kw, dtype=float) * np.abs(np.asarray(utilisation, dtype=float)) ** 1.5


#: Loss factor of §3.9.3 that applies to every actuator.
MISC_LOSS = BETA_MISC


def rated_thrust_n(vessel: Vessel, i: int, *, reverse: bool = False) -> float:
    """The thrust the static tool credits unit ``i`` of ``vessel`` with before losses, at the
    vessel's own scale [N]: its measured bollard pull (``thrust_n`` / ``thrust_reverse_n``, Level 2)
    where the vessel file gives one, else the §3.9.2 nominal thrust of the Froude-scaled full-scale
    unit divided by the force scale. 0 astern for a unit that does not reverse.

    The simulator rates a power-limited drive at this thrust (sim_plant.config), so the two agree
    on each unit's maximum thrust.
    """
    t = vessel.thrusters[i]
    measured = t.thrust_reverse_n if reverse else t.thrust_n
    if measured is not None:
        return measured
    full = vessel.full_scale().thrusters[i]
    return nominal_thrust_n(full, reverse=reverse) / vessel.force_scale


def fixed_angle_astern_thrust_n(vessel: Vessel, i: int) -> float:
    """The astern thrust of steerable unit ``i`` held at a fixed angle with its propeller run
    astern, at the vessel's own scale [N]: the measured ``thrust_reverse_n`` where given, else
    the §3.9.2 formula with Table 3-3's reverse η2 for its pitch and propeller (0.9 for an open
    FPP), i.e. η2 times :func:`rated_thrust_n`.

    DNV-ST-0111 credits a steerable unit ahead thrust only (it turns instead of reversing), so the
    static capability never uses this. The stand's allocation does (dissertation Eqs. 7.1–7.3:
    azimuths at fixed angles, the signed thrust of a square system), and the simulator rates a
    drive that runs astern by it (sim_plant.config).
    """
    t = vessel.thrusters[i]
    if not t.rotates:
        raise ValueError(f"{t.name} does not steer: its astern thrust is rated_thrust_n(reverse=True)")
    if t.thrust_reverse_n is not None:
        return t.thrust_reverse_n
    eta2 = ETA2_REVERSE.get((t.pitch, t.propeller))
    if eta2 is None:
        raise ValueError(f"{t.name}: Table 3-3 has no reverse eta2 for a {t.pitch} {t.propeller} propeller; "
                         "give its thrust_reverse_n")
    return eta2 * rated_thrust_n(vessel, i)
