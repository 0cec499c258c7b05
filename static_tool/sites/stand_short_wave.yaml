# Test stand condition of tests 25-29 (Table 7.1), 1:36 MODEL SCALE: JONSWAP Hs 0.04 m,
# Tp 0.92 s (full scale Hs 1.44 m, Tp 5.52 s), beam seas. Level 2-site uses the mean drift only.
name: stand short wave Hs 0.04 m Tp 0.92 s
wind_speed_m_s: 0.0
hs_m: 0.04
tp_s: 0.92
current_m_s: 0.0
directions_deg: [90, 270]
