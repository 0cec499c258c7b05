# Rescue Vessel (RV), full scale.
# Source: dissertation "Ship dynamic positioning capability prognosis", Tables A.3 (hull) and
# A.4 (thrusters), Fig. A.3 (layout). Frame: DNV-ST-0111 body frame, origin at Lpp/2, centreline,
# base line; x forward, y to port, z up. Lengths m, areas m2, power kW (brake power, DNV §3.9.2).
name: Rescue Vessel
scale: 1.0
water_density_kg_m3: 1026.0
hull:
  lpp_m: 86.56
  breadth_m: 18.80
  draft_m: 5.00
  los_m: 95.85
  x_los_m: -0.13
  bow_angle_deg: 27.4
  c_wl_aft: 1.034
  frontal_wind_area_m2: 391.7
  lateral_wind_area_m2: 1203.3
  x_lateral_wind_m: 6.014
  lateral_current_area_m2: 440.9
  x_lateral_current_m: 4.717
skegs:
  - {x_m: -37.8, y_m: 0.0}
thrusters:
  - name: Thr1
    description: Main azimuth thruster, port side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -41.076
    y_m: 4.690
    z_m: 1.540
    diameter_m: 3.100
    brake_power_kw: 1325
  - name: Thr2
    description: Main azimuth thruster, starboard side
    type: azimuth
    propeller: open
    reverse: false
    x_m: -41.076
    y_m: -4.690
    z_m: 1.540
    diameter_m: 3.100
    brake_power_kw: 1325
  - name: Thr3
    description: Bow azimuth thruster (ducted, below the base line, i.e. retractable)
    type: azimuth
    propeller: ducted
    reverse: false
    x_m: 34.120
    y_m: 0.000
    z_m: -1.100
    diameter_m: 1.650
    brake_power_kw: 880
  - name: Thr4
    description: Bow tunnel thruster I
    type: tunnel
    tunnel_inlet: broken
    x_m: 37.120
    y_m: 0.000
    z_m: 2.000
    diameter_m: 1.740
    brake_power_kw: 900
  - name: Thr5
    description: Bow tunnel thruster II
    type: tunnel
    tunnel_inlet: broken
    x_m: 40.720
    y_m: 0.000
    z_m: 2.000
    diameter_m: 1.740
    brake_power_kw: 900
# ASSUMPTION: the dissertation does not list the RV's redundancy groups. Two switchboards, each
# feeding one main azimuth and one tunnel, with the bow azimuth on the port board, is a typical
# DP-2 split and is used here; single-thruster failures are always evaluated in addition.
failure_groups:
  - name: port_switchboard
    thrusters: [Thr1, Thr3, Thr4]
  - name: starboard_switchboard
    thrusters: [Thr2, Thr5]
