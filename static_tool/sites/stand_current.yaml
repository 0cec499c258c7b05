# Test stand condition of tests 21-24 (dissertation Table 7.1), 1:36 MODEL SCALE:
# current 0.030 m/s (0.18 m/s full scale), beam (90 deg). Use with msv_1to36.yaml.
name: stand current 0.030 m/s
wind_speed_m_s: 0.0
hs_m: 0.0
tp_s: 0.0
current_m_s: 0.030
directions_deg: [90, 270]
