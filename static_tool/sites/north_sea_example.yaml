# An example Level 2-site environment at full scale (not from the dissertation): a moderate
# North Sea working condition, wind 15 m/s, Hs 3.0 m, Tp 8 s, current 0.5 m/s, all collinear,
# evaluated every 10 degrees.
name: North Sea example
wind_speed_m_s: 15.0
hs_m: 3.0
tp_s: 8.0
current_m_s: 0.5
