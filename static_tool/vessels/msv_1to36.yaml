# Multi-Service Vessel, 1:36 model of the CTO S.A. DP test stand (towing tank, fresh water).
# Numbers are MODEL SCALE: Table A.3/A.5 of the dissertation divided by the Froude scale factors
# (length 36, area 36^2, power 36^3.5 * rho_sea/rho_fresh), cross-checked against
# shared/reference/msv_1to36.md (Lpp 2.74, B 0.65, T 0.18, thrusters at x -1.3708 / 1.0733 /
# 1.1803, y +-0.1944, D 80 / 76 mm). static_tool Froude-scales this file back to full scale for the
# DNV formulas (Vessel.full_scale) and reports results at model scale.
name: Multi-Service Vessel 1:36 model
scale: 36.0
# ASSUMPTION: tank water is fresh, 1000 kg/m3 (the force scale is then 36^3 * 1026/1000 = 47 869).
water_density_kg_m3: 1000.0
hull:
  lpp_m: 2.74167
  breadth_m: 0.65
  draft_m: 0.18056
  los_m: 3.00944
  x_los_m: -0.00361
  bow_angle_deg: 26.4
  c_wl_aft: 1.081
  # Table A.3 / 36^2. The prototype's wind model used 0.47 and 1.39 m2 (msv_1to36.md); the
  # 1.39 differs by 2 % from the scaled 1.365 and is not adopted, to keep one source of truth.
  frontal_wind_area_m2: 0.47145
  lateral_wind_area_m2: 1.36497
  x_lateral_wind_m: 0.16764
  lateral_current_area_m2: 0.51497
  x_lateral_current_m: 0.03075
# Level 2 (used with --level 2 / 2-site only): the wind-tunnel coefficients the dissertation's
# prototype used for the MSV (measured on the similar RV, App. A), copied from
# shared/reference/msv_aqwa/wind_coefficients.csv. Normalisation in static_tool.loads.CoefficientTable.
level2:
  wind: msv_wind_coefficients.csv
skegs:
  - {x_m: -1.32917, y_m: 0.0}
thrusters:
  - name: Thr1
    description: Azimuth thruster, port side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -1.37083
    y_m: 0.19444
    z_m: 0.05694
    diameter_m: 0.080
    # 2250 kW Froude-scaled = 7.83 W; the prototype's Level 1 input rounded it to 8 W.
    brake_power_kw: 0.0078339
  - name: Thr2
    description: Azimuth thruster, starboard side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -1.37083
    y_m: -0.19444
    z_m: 0.05694
    diameter_m: 0.080
    brake_power_kw: 0.0078339
  - name: Thr3
    description: Bow tunnel thruster I
    type: tunnel
    tunnel_inlet: broken
    x_m: 1.07333
    y_m: 0.0
    z_m: 0.05556
    diameter_m: 0.07639
    # 1620 kW Froude-scaled = 5.64 W; the prototype's Level 1 input used 5 W.
    brake_power_kw: 0.0056404
  - name: Thr4
    description: Bow tunnel thruster II
    type: tunnel
    tunnel_inlet: broken
    x_m: 1.18028
    y_m: 0.0
    z_m: 0.06389
    diameter_m: 0.07639
    brake_power_kw: 0.0056404
# ASSUMPTION: as msv.yaml, one group per side.
failure_groups:
  - name: port_switchboard
    thrusters: [Thr1, Thr3]
  - name: starboard_switchboard
    thrusters: [Thr2, Thr4]
