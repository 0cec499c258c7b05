# Multi-Service Vessel (MSV), full scale.
# Source: dissertation Tables A.3 (hull) and A.5 (thrusters), Fig. A.4 (layout). Frame and units
# as in rescue_vessel.yaml (DNV-ST-0111 body frame, origin Lpp/2 / centreline / base line).
name: Multi-Service Vessel
scale: 1.0
water_density_kg_m3: 1026.0
hull:
  lpp_m: 98.70
  breadth_m: 23.40
  draft_m: 6.50
  los_m: 108.34
  x_los_m: -0.13
  bow_angle_deg: 26.4
  c_wl_aft: 1.081
  frontal_wind_area_m2: 611.0
  lateral_wind_area_m2: 1769.0
  x_lateral_wind_m: 6.035
  lateral_current_area_m2: 667.4
  x_lateral_current_m: 1.107
# Level 2 (used with --level 2 / 2-site only): the wind-tunnel coefficients the dissertation's
# prototype used for the MSV (measured on the similar RV, App. A), copied from
# shared/reference/msv_aqwa/wind_coefficients.csv. Normalisation in static_tool.loads.CoefficientTable.
level2:
  wind: msv_wind_coefficients.csv
skegs:
  - {x_m: -47.85, y_m: 0.0}
thrusters:
  - name: Thr1
    description: Azimuth thruster, port side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -49.35
    y_m: 7.000
    z_m: 2.050
    diameter_m: 2.880
    brake_power_kw: 2250
  - name: Thr2
    description: Azimuth thruster, starboard side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -49.35
    y_m: -7.000
    z_m: 2.050
    diameter_m: 2.880
    brake_power_kw: 2250
  - name: Thr3
    description: Bow tunnel thruster I
    type: tunnel
    tunnel_inlet: broken
    x_m: 38.640
    y_m: 0.000
    z_m: 2.000
    diameter_m: 2.750
    brake_power_kw: 1620
  - name: Thr4
    description: Bow tunnel thruster II
    type: tunnel
    tunnel_inlet: broken
    x_m: 42.490
    y_m: 0.000
    z_m: 2.300
    diameter_m: 2.750
    brake_power_kw: 1620
# ASSUMPTION: redundancy groups are not given in the dissertation; one switchboard per side,
# each with one azimuth and one tunnel, is assumed. Single-thruster failures are evaluated too.
failure_groups:
  - name: port_switchboard
    thrusters: [Thr1, Thr3]
  - name: starboard_switchboard
    thrusters: [Thr2, Thr4]
