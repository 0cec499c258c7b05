"""The Aqwa listing reader: numbers picked by hand from ANALYSIS.LIS, and the convention conversion."""

from __future__ import annotations

import gzip
import math

import numpy as np
import pytest

from sim_plant.aqwa import read_aqwa_listing, wave_load_table
from static_tool.errors import InputError

LAM, RHO = 36.0, 1000.0 / 1025.0


@pytest.fixture(scope="module")
def listing(aqwa_path):
    return read_aqwa_listing(aqwa_path)


def test_grid_and_global_parameters(listing):
    assert len(listing.frequencies_rad_s) == 20
    assert listing.frequencies_rad_s[0] == 0.18850 and listing.frequencies_rad_s[-1] == 2.26509
    assert listing.frequencies_rad_s[9] == 1.17214
    assert listing.directions_deg.tolist() == list(range(-180, 181, 30))
    assert (listing.water_depth_m, listing.water_density_kg_m3, listing.gravity_m_s2) == (1000.0, 1025.0, 9.807)
    assert listing.mass_kg == 1.1402e7
    assert listing.cog_m.tolist() == [47.351, 0.0, 2.28]


@pytest.mark.parametrize("direction, freq, dof, amp, phase", [
    (-180.0, 0, 0, 4.14e5, 93.43),     # "33.33 0.188  -180.00  4.14E+05   93.43 ..."
    (-180.0, 0, 5, 5.91e2, -73.59),
    (-90.0, 1, 1, 1.66e6, 90.18),      # "21.10 0.298 ... 1.66E+06   90.18"
    (90.0, 0, 0, 2.49e4, 179.38),      # "33.33 0.188    90.00  2.49E+04  179.38"
    (90.0, 0, 1, 6.70e5, -89.99),
    (90.0, 1, 1, 1.66e6, -89.82),
    (150.0, 0, 5, 9.63e5, -129.56),
    (-120.0, 19, 0, 3.05e5, 155.24),   # "2.77 2.265 ... 3.05E+05  155.24" (direction -120)
])
def test_froude_krylov_plus_diffraction_values(listing, direction, freq, dof, amp, phase):
    d = listing.directions_deg.tolist().index(direction)
    assert listing.excitation_amplitude[d, freq, dof] == amp
    assert listing.excitation_phase_deg[d, freq, dof] == phase


@pytest.mark.parametrize("direction, freq, dof, value", [
    (-180.0, 0, 0, -3.25e2),           # SURGE(X) 0.188 first column
    (0.0, 5, 0, 2.37e4),               # SURGE(X) 0.735, direction 0
    (150.0, 3, 0, -4.77e3),            # SURGE(X) continuation page: 0.516, 150
    (-150.0, 8, 1, -1.43e5),           # SWAY(Y) 1.063
    (90.0, 8, 1, 4.17e5),
    (120.0, 7, 5, 3.36e6),             # YAW(RZ) continuation page: 0.954, 120
    (180.0, 19, 5, -3.18e4),           # YAW(RZ) 2.265, 180
])
def test_wave_drift_values(listing, direction, freq, dof, value):
    d = listing.directions_deg.tolist().index(direction)
    assert listing.drift[d, freq, dof] == value


def test_added_mass_values_and_the_dissertations_table(listing):
    """ADDED MASS at 0.1885 rad/s; Froude-scaled it is close to Table 3.2 (potential flow, ω → 0)."""
    a = listing.added_mass
    assert a[0, 1, 1] == 7.7700e6 and a[0, 5, 5] == 4.5165e9 and a[0, 1, 5] == 4.2324e7 and a[1, 0, 0] == 7.29e5
    scale = LAM**3 / RHO
    assert a[0, 1, 1] / scale == pytest.approx(157.0, rel=0.05)
    assert a[0, 5, 5] / (scale * LAM**2) == pytest.approx(72.0, rel=0.05)
    assert a[0, 1, 5] / (scale * LAM) == pytest.approx(24.0, rel=0.05)


def test_conversion_to_body_conventions(listing):
    """α = 180° − θ; loads about Lpp/2 (CoG 2.0 m aft); phase from the CoG to Lpp/2; Froude to 1:36."""
    origin = (49.35, 0.0)
    t = wave_load_table(listing, body_origin_m=origin, scale=LAM, water_density_kg_m3=1000.0)
    np.testing.assert_allclose(np.rad2deg(t.directions_rad), np.arange(0, 360, 30), atol=1e-12)
    np.testing.assert_allclose(t.frequencies_rad_s, listing.frequencies_rad_s * 6.0)
    dirs = listing.directions_deg.tolist()
    i90, im180 = dirs.index(90.0), dirs.index(-180.0)
    beam, head = 3, 0                                  # α = 90° (from starboard), 0° (head)
    dx = 47.351 - 49.35
    # mean drift: beam seas from starboard push to port (+y), head seas push aft (−x)
    f2, m2 = RHO / LAM, RHO / LAM**2
    np.testing.assert_allclose(t.drift[beam, :, 1], listing.drift[i90, :, 1] * f2, rtol=1e-12)
    np.testing.assert_allclose(t.drift[beam, :, 2], (listing.drift[i90, :, 5] + dx * listing.drift[i90, :, 1]) * m2,
                               rtol=1e-12)
    assert np.all(t.drift[beam, 3:, 1] > 0) and np.all(t.drift[head, :, 0] < 0)
    # first order: beam seas need no phase shift (the CoG is on the wave crest line through Lpp/2)
    h = listing.excitation_rao
    np.testing.assert_allclose(t.rao[beam, :, 1], h[i90, :, 1] * RHO / LAM**2, rtol=1e-12)
    k = listing.frequencies_rad_s**2 / listing.gravity_m_s2
    shift = np.exp(-1j * k * math.cos(math.pi) * dx)   # wave going to −x reaches the CoG (aft) later
    np.testing.assert_allclose(t.rao[head, :, 0], h[im180, :, 0] * shift * RHO / LAM**2, rtol=1e-12)
    assert abs(np.angle(shift[-1])) > 0.5  # the shift matters in short waves


def test_incomplete_listing_is_an_input_error(aqwa_path, tmp_path):
    with gzip.open(aqwa_path, "rt", encoding="latin-1") as fh:
        head = fh.read().splitlines()[:18000]
    bad = tmp_path / "TRUNCATED.LIS"
    bad.write_text("\n".join(head), encoding="latin-1")
    with pytest.raises(InputError, match="FROUDE KRYLOV \\+ DIFFRACTION FORCES") as e:
        read_aqwa_listing(bad)
    assert e.value.source == str(bad)
    with pytest.raises(InputError, match="cannot read"):
        read_aqwa_listing(tmp_path / "missing.LIS")
