"""Thrust of one actuator: nominal thrust, ventilation, power and rudder (reference §4, §5, §8).

Expected numbers are the reference's §9.1 "Thrust" and "Ventilation check" vectors or hand
computations of the reference formulas written out below.
"""

import math

import numpy as np
import pytest
from scipy.stats import norm

from static_tool import thrust
from static_tool.vessel import Thruster

#: Half a unit of the table's last digit (0.01 kN).
HALF_DIGIT_N = 5.0


def make(**fields) -> Thruster:
    """A thruster at the origin; position does not enter the nominal thrust."""
    base = dict(name="T", x_m=0.0, y_m=0.0, z_m=0.0)
    base.update(fields)
    return Thruster(**base)


def hand_nominal(eta1, eta2, d_m, p_b_kw, eta_m):
    """Reference §4.1: T = η1·η2·(D·P_B·η_M)^(2/3) [N]."""
    return eta1 * eta2 * (d_m * p_b_kw * eta_m) ** (2.0 / 3.0)


# ---------------------------------------------------------------------------------------------
# Nominal thrust, §9.1 "Thrust"


def test_ducted_fpp_azimuth_forward():
    """Ducted FPP azimuth D 3 m, 2000 kW: η1 1200, η2 1, η_M 0.93 gives 377.52 kN."""
    t = make(type="azimuth", propeller="ducted", diameter_m=3.0, brake_power_kw=2000.0, motor="azimuth")
    got = thrust.nominal_thrust_n(t)
    assert got == pytest.approx(377.52e3, abs=HALF_DIGIT_N)
    assert got == pytest.approx(hand_nominal(1200.0, 1.0, 3.0, 2000.0, 0.93), rel=1e-12)


def test_azimuth_has_no_reverse():
    """Azimuths turn rather than reverse (reference §4.1): reverse thrust is 0 even with reverse true."""
    t = make(type="azimuth", propeller="ducted", diameter_m=3.0, brake_power_kw=2000.0, motor="azimuth",
             reverse=True)
    assert thrust.nominal_thrust_n(t, reverse=True) == 0.0


def test_ducted_fpp_reverse_on_shaft_line():
    """Ducted FPP astern (η2 0.7, Table 3-3), D 3 m, 2000 kW, gives 264.26 kN.

    The §9.1 vector 264.26 kN = 0.7 × 377.52 kN assumes η_M = 0.93 (the azimuth value); the
    shaft-line default 0.97 would give 271.79 kN. So the motor is set to ``azimuth`` explicitly.
    """
    t = make(type="shaft", propeller="ducted", pitch="fpp", reverse=True, diameter_m=3.0,
             brake_power_kw=2000.0, motor="azimuth")
    assert thrust.nominal_thrust_n(t) == pytest.approx(377.52e3, abs=HALF_DIGIT_N)
    rev = thrust.nominal_thrust_n(t, reverse=True)
    assert rev == pytest.approx(264.26e3, abs=HALF_DIGIT_N)
    assert rev == pytest.approx(hand_nominal(1200.0, 0.7, 3.0, 2000.0, 0.93), rel=1e-12)


def test_shaft_line_without_reverse_gives_no_astern_thrust():
    """A shaft propeller with reverse false has no astern thrust."""
    t = make(type="shaft", propeller="open", reverse=False, diameter_m=3.0, brake_power_kw=2000.0, motor="shaft")
    assert thrust.nominal_thrust_n(t, reverse=True) == 0.0


@pytest.mark.parametrize(
    "inlet, eta2, expected_n",
    [("rounded", 1.07, 135.77e3), ("broken", 1.00, 126.89e3)],
)
def test_tunnel_inlets(inlet, eta2, expected_n):
    """Tunnel D 2 m, 900 kW, η1 900, η_M 0.93 and the Table 3-2 inlet η2, the same both ways."""
    t = make(type="tunnel", propeller="tunnel", tunnel_inlet=inlet, reverse=True, diameter_m=2.0,
             brake_power_kw=900.0, motor="tunnel")
    fwd = thrust.nominal_thrust_n(t)
    assert fwd == pytest.approx(expected_n, abs=HALF_DIGIT_N)
    assert fwd == pytest.approx(hand_nominal(900.0, eta2, 2.0, 900.0, 0.93), rel=1e-12)
    assert thrust.nominal_thrust_n(t, reverse=True) == fwd


def test_open_azimuth():
    """Open azimuth D 1.8 m, 800 kW: η1 800, η_M 0.93 gives 97.20 kN."""
    t = make(type="azimuth", propeller="open", diameter_m=1.8, brake_power_kw=800.0, motor="azimuth")
    got = thrust.nominal_thrust_n(t)
    assert got == pytest.approx(97.20e3, abs=HALF_DIGIT_N)
    assert got == pytest.approx(hand_nominal(800.0, 1.0, 1.8, 800.0, 0.93), rel=1e-12)


@pytest.mark.parametrize("kind, propeller, eta_m", [("azimuth", "open", 0.93), ("tunnel", "tunnel", 0.93),
                                                      ("shaft", "open", 0.97)])
def test_default_motor_is_table_3_4_value_of_the_type(kind, propeller, eta_m):
    """A Thruster built without ``motor`` uses the Table 3-4 η_M of its own type."""
    t = make(type=kind, propeller=propeller, diameter_m=2.0, brake_power_kw=900.0, reverse=True)
    eta1 = {"open": 800.0, "tunnel": 900.0}[propeller]
    eta2 = 0.93 if kind == "tunnel" else 1.0  # tunnel_inlet defaults to "other"
    assert thrust.nominal_thrust_n(t) == pytest.approx(hand_nominal(eta1, eta2, 2.0, 900.0, eta_m), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Ventilation, §9.1 "Ventilation check"


def test_ventilation_check_vector(round_hull):
    """AZ x −40 m, z 1.8 m, D 3 m at BF 6 (Hs 3.1, Tp 8.5), beam: A 0.8092, σ 2.2881, β_vent 0.9849.

    PLF 7.779 means T_nominal = (15.2·7.779)²·D³ ≈ 377.5 kN, i.e. the ducted 2000 kW azimuth above.
    """
    t = make(type="azimuth", propeller="ducted", diameter_m=3.0, brake_power_kw=2000.0, motor="azimuth",
             x_m=-40.0, z_m=1.8)
    hs, tp, d = 3.1, 8.5, math.pi / 2
    # independent evaluation of reference §4.2
    t_nom = hand_nominal(1200.0, 1.0, 3.0, 2000.0, 0.93)
    plf = math.sqrt(t_nom / 3.0**3) / 15.2
    bf = 1.0 + 0.38 * d / math.pi
    c = 1.0 + 0.4 * (-40.0) / 80.0
    a = 0.85 * bf * c
    tz = tp / 1.4049
    t0 = 0.64 * math.sqrt(80.0) / tz
    sigma = 0.25 * (a * hs * min(t0, 1.0) + max(plf - 1.0, 0.0))
    xi = 6.0 - 1.8
    arg = 2.0 * 2.0 * xi / 3.0 - 1.5 * sigma
    assert plf == pytest.approx(7.779, abs=5e-4)
    assert a == pytest.approx(0.8092, abs=5e-5)
    assert sigma == pytest.approx(2.2881, abs=1e-4)  # 2.28818…: the reference truncates this digit
    assert arg == pytest.approx(2.1678, abs=1e-4)  # the reference carried σ rounded: 5.6 − 1.5·2.2881
    expected = norm.cdf(arg)
    assert expected == pytest.approx(0.9849, abs=5e-5)

    got = float(thrust.ventilation_factor(t, round_hull, hs, tp, d))
    assert got == pytest.approx(expected, rel=1e-10)
    # wave direction enters only through its fold: from port (270°) is the same as from starboard
    assert float(thrust.ventilation_factor(t, round_hull, hs, tp, 3 * math.pi / 2)) == pytest.approx(got, rel=1e-12)


def test_ventilation_without_waves_keeps_loading_term(round_hull):
    """With Hs = 0 only the propeller-loading term is left in σ (reference §4.2)."""
    t = make(type="azimuth", propeller="ducted", diameter_m=3.0, brake_power_kw=2000.0, motor="azimuth",
             x_m=-40.0, z_m=1.8)
    plf = math.sqrt(hand_nominal(1200.0, 1.0, 3.0, 2000.0, 0.93) / 27.0) / 15.2
    expected = norm.cdf(2.0 * 2.0 * 4.2 / 3.0 - 1.5 * 0.25 * (plf - 1.0))
    assert float(thrust.ventilation_factor(t, round_hull, 0.0, float("nan"), 0.0)) == pytest.approx(expected,
                                                                                                  rel=1e-10)


def test_ventilation_worse_for_shallower_thruster(round_hull):
    """Less submergence ξ = T − z means more ventilation loss (smaller β_vent)."""
    deep = make(type="azimuth", propeller="open", diameter_m=2.0, brake_power_kw=1000.0, motor="azimuth", z_m=2.0)
    shallow = make(type="azimuth", propeller="open", diameter_m=2.0, brake_power_kw=1000.0, motor="azimuth", z_m=4.0)
    b_deep = float(thrust.ventilation_factor(deep, round_hull, 4.2, 9.0, 0.0))
    b_shallow = float(thrust.ventilation_factor(shallow, round_hull, 4.2, 9.0, 0.0))
    assert 0.0 < b_shallow < b_deep < 1.0


# ---------------------------------------------------------------------------------------------
# Power at part thrust, reference §8


def test_power_law():
    """P = P_B·u^1.5: [MO]'s 70.05 % of a 1325 kW unit is 777 kW; full thrust uses exactly P_B."""
    assert float(thrust.power_kw(1325.0, 0.7005)) == pytest.approx(777.0, abs=0.5)
    assert float(thrust.power_kw(1325.0, 1.0)) == 1325.0
    assert float(thrust.power_kw(1325.0, 0.0)) == 0.0
    u = np.array([0.1, 0.25, 0.5, 0.9])
    np.testing.assert_allclose(thrust.power_kw(2000.0, u), 2000.0 * u * np.sqrt(u), rtol=1e-14)


def test_power_law_inverts_nominal_thrust():
    """P_B·u^1.5 equals (u·T_n/(η1η2))^1.5/(η_M·D), the inverse of the §3.9.2 thrust formula."""
    t = make(type="azimuth", propeller="open", diameter_m=1.8, brake_power_kw=800.0, motor="azimuth")
    t_n = thrust.nominal_thrust_n(t)
    for u in (0.3, 0.7, 1.0):
        expected = (u * t_n / 800.0) ** 1.5 / (0.93 * 1.8)
        assert float(thrust.power_kw(800.0, u)) == pytest.approx(expected, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Rudder behind a propeller, reference §5


def _shaft_with_rudder(**fields) -> Thruster:
    base = dict(type="shaft", propeller="open", diameter_m=2.5, brake_power_kw=1500.0, motor="shaft",
                rudder="naca", rudder_area_m2=2.5**2)
    base.update(fields)
    return make(**base)


def test_rudder_coefficients_naca_full_area():
    """A_r = D², NACA (k1 1.1), no nozzle: C_Y = 0.0126·1.1 per degree, C_x = 0.02·C_Y."""
    c_y, c_x = thrust.rudder_coefficients(_shaft_with_rudder())
    assert c_y == pytest.approx(0.0126 * 1.1, rel=1e-12)
    assert c_x == pytest.approx(0.02 * 0.0126 * 1.1, rel=1e-12)


def test_rudder_fan_at_30_degrees():
    """A_r = D², NACA, α = ±30° gives (0.7505, ±0.4158)·T (reference §5 example)."""
    angles, force = thrust.rudder_fan(_shaft_with_rudder(), 7)
    assert math.degrees(angles[0]) == pytest.approx(-30.0)
    assert math.degrees(angles[-1]) == pytest.approx(30.0)
    assert force[-1, 0] == pytest.approx(0.7505, abs=5e-5)
    assert force[-1, 1] == pytest.approx(0.4158, abs=5e-5)
    assert force[0, 0] == pytest.approx(0.7505, abs=5e-5)
    assert force[0, 1] == pytest.approx(-0.4158, abs=5e-5)
    mid = len(angles) // 2
    assert angles[mid] == 0.0 and tuple(force[mid]) == (1.0, 0.0)


def test_rudder_fan_limited_by_rudder_max_and_nozzle_factor():
    """α is capped at the rudder's own maximum; a fixed nozzle multiplies C_Y by k2 = 1.15."""
    t = _shaft_with_rudder(rudder_max_deg=20.0, behind_nozzle=True, propeller="ducted")
    angles, force = thrust.rudder_fan(t, 5)
    c_y = 0.0126 * 1.1 * 1.15
    assert math.degrees(angles[-1]) == pytest.approx(20.0)
    assert force[-1, 1] == pytest.approx(c_y * 20.0, rel=1e-12)
    assert force[-1, 0] == pytest.approx(1.0 - 0.02 * c_y * 400.0, rel=1e-12)


def _vent_by_hand(x_m, z_m, d_m, p_kw, lpp, draft, hs, tp, wave_dir):
    """Reference §4.2 written out for an open azimuth (η1 800, η_M 0.93), Φ by erf."""
    t_nom = 800.0 * (d_m * p_kw * 0.93) ** (2.0 / 3.0)
    plf = math.sqrt(t_nom / d_m**3) / 15.2
    fold = abs((wave_dir + math.pi) % (2 * math.pi) - math.pi)
    bf = 1.0 + 0.38 * fold / math.pi if fold <= math.pi / 2 else 1.38 - 0.38 * fold / math.pi
    c = 1.0 if x_m >= 0 else 1.0 + 0.4 * x_m / lpp
    t0 = 0.64 * math.sqrt(lpp) / (tp / 1.4049)
    sigma = 0.25 * (0.85 * bf * c * hs * min(t0, 1.0) + max(plf - 1.0, 0.0))
    arg = 2.0 * 2.0 * (draft - z_m) / d_m - 1.5 * sigma
    return 0.5 * math.erfc(-arg / math.sqrt(2.0)), plf, t0


@pytest.mark.parametrize("x_m", [30.0, -30.0])                  # C = 1 forward of Lpp/2, 1 + 0.4 x/Lpp aft
@pytest.mark.parametrize("d_m, p_kw", [(2.0, 1000.0), (8.0, 100.0)])   # PLF above and below 1
@pytest.mark.parametrize("wave_deg", [30.0, 150.0, 250.0])     # both B_f ranges, and from port
@pytest.mark.parametrize("tp", [6.0, 14.0])                    # T0 above and below 1
def test_ventilation_factor_over_every_branch_by_hand(round_hull, x_m, d_m, p_kw, wave_deg, tp):
    t = make(type="azimuth", propeller="open", diameter_m=d_m, brake_power_kw=p_kw, motor="azimuth", x_m=x_m, z_m=2.0)
    want, plf, t0 = _vent_by_hand(x_m, 2.0, d_m, p_kw, round_hull.lpp_m, round_hull.draft_m, 2.5, tp, math.radians(wave_deg))
    assert (plf > 1.0) == (d_m == 2.0) and (t0 > 1.0) == (tp == 6.0)
    assert float(thrust.ventilation_factor(t, round_hull, 2.5, tp, math.radians(wave_deg))) == pytest.approx(want, rel=1e-12)


def _vent_shaft_by_hand(t_nom_n, hull, hs, tp, x_m, z_m, d_m, wave_dir):
    """Reference §4.2 for a unit at x_m, z_m, D d_m with nominal thrust ``t_nom_n`` [N]."""
    plf = math.sqrt(t_nom_n / d_m**3) / 15.2
    fold = abs((wave_dir + math.pi) % (2 * math.pi) - math.pi)
    bf = 1.0 + 0.38 * fold / math.pi if fold <= math.pi / 2 else 1.38 - 0.38 * fold / math.pi
    c = 1.0 if x_m >= 0 else 1.0 + 0.4 * x_m / hull.lpp_m
    t0 = 0.64 * math.sqrt(hull.lpp_m) / (tp / 1.4049)
    sigma = 0.25 * (0.85 * bf * c * hs * min(t0, 1.0) + max(plf - 1.0, 0.0))
    return norm.cdf(2.0 * 2.0 * (hull.draft_m - z_m) / d_m - 1.5 * sigma)


def test_ventilation_plf_is_per_direction(round_hull):
    """§3.9.4: PLF from the nominal thrust of the direction considered. A ducted FPP shaft line
    (377.52 kN ahead, 0.7 × that astern, Table 3-3) ventilates less astern; before, the larger
    nominal thrust set PLF both ways. A tunnel (the same η2 both ways) and an azimuth (no astern
    mode) keep one value."""
    shaft = make(type="shaft", propeller="ducted", pitch="fpp", reverse=True, diameter_m=3.0,
                 brake_power_kw=2000.0, motor="azimuth", x_m=-40.0, z_m=3.0)
    ahead_n = hand_nominal(1200.0, 1.0, 3.0, 2000.0, 0.93)
    args = (round_hull, 3.1, 8.5, 0.3)
    ahead = float(thrust.ventilation_factor(shaft, *args))
    astern = float(thrust.ventilation_factor(shaft, *args, reverse=True))
    assert ahead == pytest.approx(_vent_shaft_by_hand(ahead_n, round_hull, 3.1, 8.5, -40.0, 3.0, 3.0, 0.3), rel=1e-10)
    assert astern == pytest.approx(_vent_shaft_by_hand(0.7 * ahead_n, round_hull, 3.1, 8.5, -40.0, 3.0, 3.0, 0.3),
                                   rel=1e-10)
    assert astern > ahead + 1e-3
    tunnel = make(type="tunnel", propeller="tunnel", tunnel_inlet="rounded", reverse=True, diameter_m=2.0,
                  brake_power_kw=800.0, motor="tunnel", z_m=3.0)
    azimuth = make(type="azimuth", propeller="open", diameter_m=3.0, brake_power_kw=2000.0, motor="azimuth", z_m=3.0)
    for unit in (tunnel, azimuth):
        assert float(thrust.ventilation_factor(unit, *args, reverse=True)) == float(thrust.ventilation_factor(unit, *args))
    pairs = thrust.ventilation_factors((shaft, tunnel), round_hull, 3.1, 8.5, 0.3)
    assert pairs.shape == (2, 2) and tuple(pairs[0]) == (ahead, astern)
