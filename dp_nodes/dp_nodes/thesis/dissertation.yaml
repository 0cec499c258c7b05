# The dissertation's results that ./dp reproduce-thesis compares with (shared/reference/msv_1to36.md,
# the thesis' Tables 7.4 and 8.2-8.4). Table 7.4 is at MODEL scale (the stand); Tables 8.2-8.4 are
# FULL scale as printed (kN, m). reproduce.py converts with the vessel file's Froude scale.
stand_tests:          # Table 7.4: r_max [m], dpsi_max [deg], kept; model scale
  test21: {r_m: 0.03, dpsi_deg: 0.3, kept: true}
  test22: {r_m: 0.02, dpsi_deg: 0.3, kept: true}
  test23: {r_m: 0.03, dpsi_deg: 0.2, kept: true}
  test24: {r_m: 0.05, dpsi_deg: 0.6, kept: true}
  test25: {r_m: 0.71, dpsi_deg: 16.3, kept: false}
  test27: {r_m: 0.58, dpsi_deg: 21.0, kept: false}
  test28: {r_m: 0.64, dpsi_deg: 24.7, kept: false}
  test29: {r_m: 0.56, dpsi_deg: 21.3, kept: false}
  test30: {r_m: 0.11, dpsi_deg: 5.8, kept: false}
conditions:           # Tables 8.2-8.4, full scale; each with the stand scenario and the site file it is
  current:
    scenario: test21
    site: stand_current.yaml
    static_t_total_kn: 10.1
    pid: {t_total_kn: 9.6, f_dyn: 0.94, r_m: 1.44, dpsi_deg: 0.0, kept: true, rms_r_m: 0.468, rms_dpsi_deg: 0.017}
    mpc: {t_total_kn: 9.5, f_dyn: 0.93, r_m: 0.72, dpsi_deg: 0.0, kept: true, rms_r_m: 0.468, rms_dpsi_deg: 0.009}
    experiment: {t_total_kn: 16.4, f_dyn: 1.61, r_m: 4.32, dpsi_deg: 3.0, kept: true, rms_r_m: 2.376, rms_dpsi_deg: 1.196}
  short_wave:
    scenario: test29
    site: stand_short_wave.yaml
    static_t_total_kn: 161.6
    pid: {t_total_kn: 110.2, f_dyn: 0.68, r_m: 17.64, dpsi_deg: 0.1, kept: false, rms_r_m: 6.480, rms_dpsi_deg: 0.06}
    mpc: {t_total_kn: 173.2, f_dyn: 1.07, r_m: 898.2, dpsi_deg: 4.5, kept: false, rms_r_m: 288.8, rms_dpsi_deg: 32.24}
    experiment: {t_total_kn: 114.7, f_dyn: 0.71, r_m: 20.52, dpsi_deg: 25.6, kept: false, rms_r_m: 9.756, rms_dpsi_deg: 11.06}
  long_wave:
    scenario: test30
    site: stand_long_wave.yaml
    static_t_total_kn: 45.9
    pid: {t_total_kn: 30.7, f_dyn: 0.67, r_m: 4.68, dpsi_deg: 0.1, kept: true, rms_r_m: 1.836, rms_dpsi_deg: 0.041}
    mpc: {t_total_kn: 32.9, f_dyn: 0.72, r_m: 3.24, dpsi_deg: 0.0, kept: true, rms_r_m: 1.692, rms_dpsi_deg: 0.010}
    experiment: {t_total_kn: 32.1, f_dyn: 0.70, r_m: 4.32, dpsi_deg: 6.1, kept: false, rms_r_m: 2.340, rms_dpsi_deg: 4.165}
