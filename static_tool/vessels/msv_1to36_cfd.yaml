# Multi-Service Vessel 1:36 for the simulator (sim_plant): the CFD-identified hull.
# Hull, thrusters and failure groups come from msv_1to36.yaml; this file adds the sections that
# sim_plant reads (dynamics, hydrodynamics, actuators). MODEL SCALE, SI. Sources: the
# dissertation (Tables 3.1, 3.2, 3.4; §3.2.2) as digested in shared/reference/msv_1to36.md.
# msv_1to36_test.yaml is the same vessel with the test-identified hull (it uses this file as
# its base, so hydrodynamics and actuators have one source of truth).
base: msv_1to36.yaml
name: Multi-Service Vessel 1:36 model (CFD-identified hull)

dynamics:
  mass_kg: 239.1                # Table 3.1 (Aqwa listing: 1.1402e7 kg full scale = 238.4 kg)
  yaw_inertia_kg_m2: 132.0      # Table 3.1, about the CoG (Aqwa listing: 8.159e9 kg m2 = 131.6)
  # ASSUMPTION: the equations are written at the body origin (Lpp/2) with a diagonal M_RB, as
  # the dissertation's utility model (Eq. 3.3). The Aqwa listing puts the CoG 2.0 m (full scale)
  # = 0.056 m aft of Lpp/2; that offset is neglected here and in M_A and D (the thesis' numbers,
  # identified about an unstated point). The wave loads are moved to Lpp/2 exactly (sim_plant.aqwa).
  cog_x_m: 0.0
  added_mass:                   # Table 3.2, potential flow (Aqwa, omega -> 0)
    a11_kg: 13.0
    a22_kg: 157.0
    a26_kg_m: 24.0              # A26 = A62
    a66_kg_m2: 72.0
  damping:                      # Table 3.4, numerical analysis (STAR-CCM+), Eq. (3.8), as printed
    # ASSUMPTION (unit reading): the thesis' symbol list gives r in deg/s, so the yaw-rate
    # coefficients printed below are per deg/s; sim_plant converts them to rad/s
    # (Y_r, N_r x 180/pi; Y_|r|r, N_|r|r x (180/pi)^2): Y_r 1.891 kg m/s, Y_|r|r -111.6 kg m,
    # N_r -3.495 kg m2/s, N_|r|r -219.9 kg m2. The prototype simulator entered them as printed
    # (i.e. as if per rad/s): set yaw_rate_unit: rad_s to reproduce that.
    yaw_rate_unit: deg_s
    x_u_kg_s: -1.457
    x_abs_u_u_kg_m: -5.067
    y_v_kg_s: -1.333
    y_abs_v_v_kg_m: -145.613
    y_r_kg_m_s: 0.033
    y_abs_r_r_kg_m: -0.034
    n_v_kg_m_s: -4.502
    n_abs_v_v_kg: 67.308
    n_r_kg_m2_s: -0.061
    n_abs_r_r_kg_m2: -0.067
  # The utility model (3.7) neglects Coriolis-centripetal terms at DP speeds; switchable here.
  coriolis_rigid_body: false
  coriolis_added_mass: false
  current_acceleration: true    # M_A times the body-frame rate of the current, part of Eq. (3.1)

hydrodynamics:
  waves:
    model: aqwa
    # The prototype's Aqwa-LINE listing (full scale, sea water 1025 kg/m3), shipped with
    # sim_plant; Froude-scaled to this file's scale (36) and water density (1000 kg/m3).
    aqwa_listing: ../../sim_plant/data/msv_aqwa/ANALYSIS.LIS.gz
    # Body origin (Lpp/2, centreline) in the listing's axes [m, full scale]: Aqwa X = 0 is the
    # aft perpendicular (the keel runs X = 3.6 ... 98.75 m, Lpp = 98.70 m), Y = 0 the centreline.
    aqwa_body_origin_m: [49.35, 0.0]
    first_order: true           # Eq. (3.12)
    mean_drift: true            # Eq. (3.13)
    # Not in the dissertation's simulator (it kept the mean only): slowly varying drift from
    # the QTF diagonal by Newman's approximation.
    slow_drift: true
  wind:
    # The vessel's level2.wind table (msv_wind_coefficients.csv, the prototype's coefficients).
    # The stand has no wind (dissertation Asm. 10): scenarios leave the wind speed at 0.
    model: table

actuators:
  # The dissertation did not put the CFD thruster-hull losses (App. B) in its simulator;
  # DNV-ST-0111 skeg/flushing losses can be switched on here (off = as the prototype).
  interaction_losses: false
  # THE THRUST MODEL (docs/thrust_model.md has the whole argument). Every rpm in dp-stand is the
  # PROPELLER's: the stand's ACS map, the drives' feedback, the allocation and this file. The
  # azimuths have 3000 rpm motors behind a 2:1 gear (1500 propeller rpm); the tunnels are read as
  # direct drives. T = a n|n| (Eq. 3.9).
  defaults:
    max_rpm: 1500.0             # the drives' limit (3000 rpm motors, 2:1), as the stand's ACS map
    # Each unit is rated at its Froude-scaled brake power: its rpm limit is where a n^2 reaches the
    # static tool's DNV-ST-0111 nominal thrust (5.53 N azimuth, 4.85 N tunnel), at most max_rpm.
    # So the simulator and the static tool agree on each unit's maximum thrust (Thr4's drive binds
    # first: 4.77 N, 1.6 % short). The prototype's 1200 rpm limit is not adopted.
    power_limited: true
    # The prototype simulator's rates (msv_1to36.md): 6 rev/s per s = 360 rpm/s, azimuth slew 90 deg/s.
    rpm_rate_rpm_s: 360.0
    azimuth_rate_deg_s: 90.0
    # ASSUMPTION: the time constants of Eqs. (3.10)-(3.11) are not printed ("chosen to match the
    # stand"); 0.2 s each, so that the rate limits above shape every large step.
    rpm_time_constant_s: 0.2
    azimuth_time_constant_s: 0.2
  thrusters:
    # Azimuths: the prototype's a = 8.632e-7 is per MOTOR rpm squared (its units were not stated),
    # i.e. 4 x 8.632e-7 = 3.4528e-6 N per propeller rpm squared: K_T0 = T/(rho n^2 D^4) = 0.30, an
    # ordinary open propeller at bollard pull, and the pair's pull at 1500 rpm 15.5 N ("less than
    # 20 N", Fig. 3.17). Read per propeller rpm it would give K_T0 = 0.076 and 1.24 N at 1200 rpm,
    # and the units could not reach their nominal thrust below 2530 rpm.
    # The azimuths' servo drives (Mitsubishi MR-J3, App. C) run both ways. The stand's allocation
    # holds the azimuths at fixed angles and solves a square system for signed thrusts (Eqs.
    # 7.1-7.3), so a propeller is run astern whenever its thrust comes out negative; with forward
    # thrust only, 40/320 deg cannot give side force without surge and the stand could not have
    # held the beam seas of tests 25-30 (docs/thrust_model.md). Astern they are rated at Table 3-3's
    # reverse eta2 of an open FPP (0.9 of ahead: 4.98 N at 1201 rpm); the astern a is not printed,
    # ASSUMPTION: the ahead one. The static tool (DNV) still credits them ahead thrust only.
    - name: Thr1
      thrust_coefficient_n_per_rpm2: 3.4528e-6
      runs_astern: true
    - name: Thr2
      thrust_coefficient_n_per_rpm2: 3.4528e-6
      runs_astern: true
    # Tunnels: the prototype's coefficients per propeller rpm: K_T0 0.23 / 0.22 (broken inlets) and
    # the nominal thrust at 1483 / 1512 rpm; a 2:1 reading would give K_T0 0.93, no tunnel does.
    # ASSUMPTION: they push equally both ways (no separate astern coefficient printed).
    - name: Thr3
      thrust_coefficient_n_per_rpm2: 2.204e-6
    - name: Thr4
      thrust_coefficient_n_per_rpm2: 2.121e-6
