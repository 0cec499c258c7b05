# Multi-Service Vessel 1:36 with the THRUST READING OF THE DISSERTATION'S PROTOTYPE SIMULATOR:
# its coefficients a of T = a n^2 read per propeller rpm squared and its 1200 rpm limit
# (1.24 N per azimuth, 3.17 / 3.05 N per tunnel). msv_1to36_cfd.yaml reads the azimuths' a per
# motor rpm (2:1 gear) and rates every unit at its Froude-scaled brake power; docs/thrust_model.md
# says why. Kept to reproduce the prototype's figures, and as the model the model-validation
# benchmark (bags/hidden, tests of diagnose) was built on: those cases test a method, and a
# 4x stronger azimuth would move their excitation runs out of the tank.
base: msv_1to36_cfd.yaml
name: Multi-Service Vessel 1:36 model (CFD-identified hull, the prototype's thrust reading)

actuators:
  interaction_losses: false
  defaults:
    max_rpm: 1200.0             # the prototype simulator's limit
    rpm_rate_rpm_s: 360.0
    azimuth_rate_deg_s: 90.0
    rpm_time_constant_s: 0.2    # ASSUMPTION as msv_1to36_cfd.yaml
    azimuth_time_constant_s: 0.2
  thrusters:
    - name: Thr1
      thrust_coefficient_n_per_rpm2: 8.632e-7
    - name: Thr2
      thrust_coefficient_n_per_rpm2: 8.632e-7
    - name: Thr3
      thrust_coefficient_n_per_rpm2: 2.204e-6
    - name: Thr4
      thrust_coefficient_n_per_rpm2: 2.121e-6
