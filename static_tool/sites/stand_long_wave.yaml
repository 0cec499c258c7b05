# Test stand condition of test 30 (Table 7.1), 1:36 MODEL SCALE: JONSWAP Hs 0.04 m, Tp 1.60 s
# (full scale Hs 1.44 m, Tp 9.20 s... the dissertation prints 9.20 s for Tp 1.60 s x 6 = 9.6 s;
# kept as the stand's model-scale value), beam seas.
name: stand long wave Hs 0.04 m Tp 1.60 s
wind_speed_m_s: 0.0
hs_m: 0.04
tp_s: 1.60
current_m_s: 0.0
directions_deg: [90, 270]
