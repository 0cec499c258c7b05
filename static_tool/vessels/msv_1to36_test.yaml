# Multi-Service Vessel 1:36 for the simulator (sim_plant): the test-identified hull.
# Everything but the hull dynamics (hydrodynamics, actuators, and through it hull, thrusters,
# failure groups of msv_1to36.yaml) comes from msv_1to36_cfd.yaml. MODEL SCALE, SI.
# Sources: the dissertation's model-test columns of Tables 3.2 and 3.4 (msv_1to36.md).
base: msv_1to36_cfd.yaml
name: Multi-Service Vessel 1:36 model (test-identified hull)

dynamics:
  mass_kg: 239.1                # Table 3.1
  yaw_inertia_kg_m2: 132.0      # Table 3.1 (the thesis suspects the model's I_z, §3.3.2)
  cog_x_m: 0.0                  # as msv_1to36_cfd.yaml
  added_mass:                   # Table 3.2, model tests
    a11_kg: 11.0
    a22_kg: 151.0
    # ASSUMPTION: A26 was not identified in the tests; taken as 0 (the potential-flow value is 24).
    a26_kg_m: 0.0
    a66_kg_m2: 24.0
  damping:                      # Table 3.4, experiment, Eq. (3.8), as printed
    # ASSUMPTION (unit reading): r in deg/s as in the thesis' symbol list, converted by sim_plant:
    # N_r -0.688 kg m2/s, N_|r|r -315.1 kg m2 (see msv_1to36_cfd.yaml).
    yaw_rate_unit: deg_s
    x_u_kg_s: -0.9
    x_abs_u_u_kg_m: -10.1
    y_v_kg_s: -6.2
    y_abs_v_v_kg_m: -240.1
    # Not identified in the tests (coupled terms): 0. The diagonal terms absorb them (§3.3.2).
    y_r_kg_m_s: 0.0
    y_abs_r_r_kg_m: 0.0
    n_v_kg_m_s: 0.0
    n_abs_v_v_kg: 0.0
    n_r_kg_m2_s: -0.012
    n_abs_r_r_kg_m2: -0.096
  coriolis_rigid_body: false
  coriolis_added_mass: false
  current_acceleration: true
