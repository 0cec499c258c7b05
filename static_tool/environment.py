"""Environmental conditions: the DNV DP-number table (Level 1/2) and site files (Level 2-site).

Everything returned here is **full scale**. A site file for a model-scale vessel is written at
model scale and converted with Froude's law (speeds ·√λ, Hs ·λ, Tp ·√λ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import dnv_tables as T
from .fields import FieldReader, read_yaml
from .loads import Environment


def dp_environment(dp_number: float) -> Environment:
    """Table 2-1 condition at a (possibly fractional) DP number, full scale.

    Between rows the wind speed, Hs, Tp and current are interpolated linearly (the standard
    gives no rule; this is used only for the fractional capability). Below DP 1 the period of
    DP 1 is used, since DP 0 has none.
    """
    if not 0.0 <= dp_number <= 11.0:
        raise ValueError(f"DP number {dp_number} outside 0..11")
    k = np.asarray(dp_number)
    tp = T.TP_S.copy()
    tp[0] = tp[1]
    return Environment(
        wind_speed_m_s=float(np.interp(k, T.DP_NUMBERS, T.WIND_SPEED_M_S)),
        hs_m=float(np.interp(k, T.DP_NUMBERS, T.HS_M)),
        tp_s=float(np.interp(k, T.DP_NUMBERS, tp)),
        current_m_s=float(np.interp(k, T.DP_NUMBERS, T.CURRENT_M_S)),
    )


@dataclass(frozen=True)
class Site:
    """A Level 2-site environment as written in the site file (the vessel's own scale).

    ``directions_deg`` are the environment directions to evaluate (from, clockwise from the
    bow); wind, current and waves come from that direction plus their own offset.
    """

    name: str
    wind_speed_m_s: float
    hs_m: float
    tp_s: float
    current_m_s: float
    directions_deg: tuple[float, ...]
    wind_offset_deg: float = 0.0
    current_offset_deg: float = 0.0
    waves_offset_deg: float = 0.0
    source: str = "<memory>"

    def environment(self, scale: float, factor: float = 1.0) -> Environment:
        """Full-scale :class:`Environment` with speeds and Hs multiplied by ``factor``."""
        v = math.sqrt(scale)
        return Environment(
            wind_speed_m_s=self.wind_speed_m_s * v * factor,
            hs_m=self.hs_m * scale * factor,
            tp_s=self.tp_s * v,
            current_m_s=self.current_m_s * v * factor,
            wind_offset_rad=math.radians(self.wind_offset_deg),
            current_offset_rad=math.radians(self.current_offset_deg),
            waves_offset_rad=math.radians(self.waves_offset_deg),
        )


_SITE_KEYS = {
    "name", "wind_speed_m_s", "hs_m", "tp_s", "current_m_s", "directions_deg",
    "wind_offset_deg", "current_offset_deg", "waves_offset_deg", "notes",
}


def load_site(path: str | Path) -> Site:
    """Read and validate a site YAML file (Level 2-site).

    Raises
    ------
    InputError
        Naming the file, the field and the value on any missing, unknown or invalid field.
    """
    raw, src = read_yaml(path)
    r = FieldReader(src)
    top = r.mapping(raw, "<top>")
    r.check_keys(top, "", _SITE_KEYS)
    hs = r.number(top, "hs_m", "", minimum=0.0)
    tp = r.number(top, "tp_s", "", default=0.0, minimum=0.0)
    if hs > 0 and tp <= 0:
        raise r.fail("tp_s", top.get("tp_s", "<missing>"), "a sea state with hs_m > 0 needs tp_s > 0")
    dirs = top.get("directions_deg", list(range(0, 360, 10)))
    if (not isinstance(dirs, list) or not dirs
            or not all(isinstance(d, (int, float)) and not isinstance(d, bool) and 0 <= d < 360 for d in dirs)):
        raise r.fail("directions_deg", dirs, "expected a non-empty list of angles in [0, 360)")
    return Site(
        name=str(top.get("name", Path(path).stem)),
        wind_speed_m_s=r.number(top, "wind_speed_m_s", "", minimum=0.0),
        hs_m=hs,
        tp_s=tp,
        current_m_s=r.number(top, "current_m_s", "", minimum=0.0),
        directions_deg=tuple(float(d) for d in dirs),
        wind_offset_deg=r.number(top, "wind_offset_deg", "", default=0.0),
        current_offset_deg=r.number(top, "current_offset_deg", "", default=0.0),
        waves_offset_deg=r.number(top, "waves_offset_deg", "", default=0.0),
        source=src,
    )
