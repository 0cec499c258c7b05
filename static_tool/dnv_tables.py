"""Tables of DNV-ST-0111 (Dec 2021) used by Level 1.

Sources: ``shared/reference/dnv_st_0111_level1.md`` §2 (Table 2-1), §4 (Tables 3-1 to 3-4),
§5 (Tables 3-5, 3-6). Everything here is full scale, SI except where the name says otherwise.
"""

from __future__ import annotations

import numpy as np

#: Table 2-1: DP capability number (= Beaufort number) 0..11.
DP_NUMBERS = np.arange(12)
#: Mean wind speed 10 m above sea level, upper limit of the Beaufort band [m/s].
WIND_SPEED_M_S = np.array([0.0, 1.5, 3.4, 5.4, 7.9, 10.7, 13.8, 17.1, 20.7, 24.4, 28.4, 32.6])
#: Significant wave height [m].
HS_M = np.array([0.0, 0.1, 0.4, 0.8, 1.3, 2.1, 3.1, 4.2, 5.7, 7.4, 9.5, 12.1])
#: Peak period [s]; DP 0 has none (NaN), its wave load is zero by definition.
TP_S = np.array([np.nan, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.0, 10.0, 10.5, 11.5, 12.0])
#: Current speed, uniform over depth [m/s].
CURRENT_M_S = np.array([0.0, 0.25, 0.50, 0.75, 0.75, 0.75, 0.75, 0.75, 0.75, 0.75, 0.75, 0.75])

#: Tp = 1.4049 Tz for Pierson-Moskowitz (§3.3.3).
TP_OVER_TZ = 1.4049

RHO_AIR_KG_M3 = 1.226
RHO_SEA_KG_M3 = 1026.0
G_M_S2 = 9.81

#: DNV dynamic allowance on environmental loads (§3.2.2).
DNV_DYNAMIC_ALLOWANCE = 1.25

#: β_misc, flat 10 % thrust loss (§3.9.3).
BETA_MISC = 0.9

#: Table 3-1, η1 by (actuator type, propeller). Keys are the vessel file's vocabulary.
ETA1 = {
    ("azimuth", "open"): 800.0,
    ("pod", "open"): 800.0,
    ("shaft", "open"): 800.0,
    ("azimuth", "contra_rotating"): 950.0,
    ("pod", "contra_rotating"): 950.0,
    ("shaft", "contra_rotating"): 950.0,
    ("azimuth", "ducted"): 1200.0,
    ("pod", "ducted"): 1200.0,
    ("shaft", "ducted"): 1200.0,
    ("tunnel", "tunnel"): 900.0,
    ("cycloidal", "cycloidal"): 900.0,
}

#: Table 3-2, η2 of tunnels by inlet shape (same in both directions).
ETA2_TUNNEL = {"broken": 1.00, "rounded": 1.07, "other": 0.93}

#: Table 3-3, η2 in reverse for other actuators, by (pitch, propeller).
ETA2_REVERSE = {
    ("fpp", "open"): 0.9,
    ("fpp", "contra_rotating"): 0.9,
    ("fpp", "ducted"): 0.7,
    ("cpp", "open"): 0.65,
    ("cpp", "contra_rotating"): 0.65,
    ("cpp", "ducted"): 0.5,
}

#: Table 3-4, η_M by motor/transmission kind.
ETA_M = {
    "cycloidal": 0.91,
    "pm_cycloidal": 0.97,
    "tunnel": 0.93,
    "azimuth": 0.93,
    "rim_driven": 0.995,
    "shaft": 0.97,
    "pod": 0.98,
}

#: Table 3-5, rudder profile factor k1.
RUDDER_K1 = {
    "naca": 1.1,
    "hollow": 1.35,
    "flat": 1.1,
    "fishtail": 1.4,
    "flap": 1.65,
    "nozzle": 1.9,
    "mixed": 1.21,
}

#: Ventilation constants kV1..kV5 (§3.9.4).
KV1, KV2, KV3, KV4, KV5 = 2.0, 1.5, 15.2, 0.85, 0.38

#: Largest rudder angle the §3.10 formulas accept [deg].
RUDDER_FORMULA_MAX_DEG = 30.0
