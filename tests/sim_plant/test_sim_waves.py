"""Waves: JONSWAP, seeded realisations, the precomputed excitation against direct sums, drift, scaling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sim_plant.environment import WaveSpec
from sim_plant.waves import (
    WaveComponents,
    WaveExcitation,
    WaveLoadTable,
    froude_scale,
    jonswap_spectrum,
    parametric_wave_table,
    wave_components,
    wave_elevation,
)

H = 0.025  # half of the default step


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
@pytest.mark.parametrize("hs, tp", [(0.04, 0.92), (0.04, 1.60), (1.44, 5.52)])
def test_jonswap_m0_is_hs2_over_16(hs, tp, gamma):
    """∫S dω = Hs²/16 within 1 % (DNV-RP-C205's A_γ normalisation), and the peak is at ω_p."""
    wp = 2 * math.pi / tp
    m0 = sum(quad(lambda w: float(jonswap_spectrum([w], hs, tp, gamma)[0]), a, b, limit=200)[0]
             for a, b in ((0.0, wp), (wp, 3 * wp), (3 * wp, 60 * wp)))
    assert m0 == pytest.approx(hs**2 / 16.0, rel=0.01)
    w = np.linspace(0.5 * wp, 2 * wp, 30001)
    assert w[np.argmax(jonswap_spectrum(w, hs, tp, gamma))] == pytest.approx(wp, rel=1e-3)


def test_realised_elevation_variance_matches_m0():
    """A 30-min record's variance is the spectrum's m0 over the component range (±3 %), for several seeds."""
    tp, hs = 0.92, 0.04
    t = np.arange(0.0, 1800.0, 0.05)
    ratios = []
    for seed in range(5):
        spec = WaveSpec(hs, tp, 3.3, seed=seed)
        lo, hi = spec.omega_range_rad_s
        m0_range = quad(lambda w: float(jonswap_spectrum([w], hs, tp, 3.3)[0]), lo, hi, limit=200)[0]
        eta = wave_elevation(wave_components(spec), (1.0, -2.0), t)
        ratios.append(np.var(eta) / m0_range)
    assert np.all(np.abs(np.array(ratios) - 1.0) < 0.03)
    assert 0.97 < m0_range / (hs**2 / 16) < 0.995  # the default range holds ~98.5 % of the variance


def test_same_seed_same_sea_different_seed_different_sea():
    a, b = wave_components(WaveSpec(0.04, 0.92, seed=7)), wave_components(WaveSpec(0.04, 0.92, seed=7))
    c = wave_components(WaveSpec(0.04, 0.92, seed=8))
    for f in ("omega_rad_s", "amplitude_m", "phase_rad"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
        assert not np.array_equal(getattr(a, f), getattr(c, f))


def test_regular_wave():
    """spectrum: regular → one component, amplitude H/2 at 2π/T."""
    c = wave_components(WaveSpec(0.06, 1.2, spectrum="regular", seed=1))
    assert c.amplitude_m.tolist() == [0.03] and c.omega_rad_s[0] == pytest.approx(2 * math.pi / 1.2)
    eta = wave_elevation(c, (0.0, 0.0), np.linspace(0, 1.2, 2001))
    assert eta.max() == pytest.approx(0.03, rel=1e-5) and eta.min() == pytest.approx(-0.03, rel=1e-5)


def _direct_first_order(c: WaveComponents, table: WaveLoadTable, d: int, ref, t):
    rao, _ = table.at_frequencies(c.omega_rad_s)
    e = np.array([math.cos(c.going_to_rad), math.sin(c.going_to_rad)])
    ph = np.outer(t, c.omega_rad_s) + c.phase_rad - c.wavenumber_rad_m * (e @ ref)
    return (np.exp(1j * ph) * c.amplitude_m) @ rao[d]


def test_excitation_equals_direct_sums(cfd_model):
    """The block-precomputed first-order force and probe elevation equal the direct sums over components,
    across block boundaries and whatever order blocks and directions are requested in."""
    table = cfd_model.waves.table
    c = wave_components(WaveSpec(0.04, 0.92, seed=3, from_rad=0.4))
    ref, probe = np.array([0.3, -1.2]), (2.0, 0.5)
    exc = WaveExcitation(c, table, reference_m=tuple(ref), probe_m=probe, t0_s=5.0, half_step_s=H)
    exc.pair(5000, 7)  # a later block and another direction first
    first = exc.pair(1000, 3)  # and one chunk of two directions of a block the series spans
    j0, j1 = 900, 2300
    data, elev = exc.series(j0, j1)
    assert first == data[1000 - j0, 3:5, 0:3].ravel().tolist()
    t = 5.0 + np.arange(j0, j1) * H
    for d in (0, 3, 11):
        np.testing.assert_allclose(data[:, d, 3:6], _direct_first_order(c, table, d, ref, t).real, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(data[:, 12], data[:, 0])
    np.testing.assert_allclose(elev, wave_elevation(c, probe, t), rtol=0, atol=1e-12)
    again = WaveExcitation(c, table, reference_m=tuple(ref), probe_m=probe, t0_s=5.0, half_step_s=H)
    assert np.array_equal(again.series(j0, j1)[0], data)


def test_newman_slow_drift_two_components(cfd_model):
    """Two components: F = a1²D1 + a2²D2 + a1 a2 (D1 + D2) cos(Δω t + Δθ) exactly (Newman, arithmetic mean)."""
    table = cfd_model.waves.table
    w = np.array([6.0, 6.4])
    a = np.array([0.01, 0.007])
    eps = np.array([0.3, -1.1])
    c = WaveComponents(w, a, eps, w**2 / 9.81, going_to_rad=math.pi)
    exc = WaveExcitation(c, table, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0), t0_s=0.0, half_step_s=H)
    _, drift = table.at_frequencies(w)
    d = 3                                           # 90°: beam seas
    data, _ = exc.series(0, 4000)
    t = np.arange(4000) * H
    d1, d2 = drift[d, 0], drift[d, 1]
    mean = a[0] ** 2 * d1 + a[1] ** 2 * d2
    slow = a[0] * a[1] * (d1 + d2) * np.cos((w[0] - w[1]) * t + eps[0] - eps[1])[:, None]
    np.testing.assert_allclose(exc.mean_drift[d], mean, rtol=1e-12)
    np.testing.assert_allclose(data[:, d, 6:9], slow, rtol=0, atol=1e-12 * np.abs(mean).max())
    np.testing.assert_allclose(data[:, d, 0:3], data[:, d, 3:6] + data[:, d, 6:9] + mean, atol=1e-12)


def test_mean_drift_scales_with_amplitude_squared_from_the_table(cfd_model):
    """Regular wave at a tabulated frequency and direction: mean drift = D·a² from the table, no slow part;
    irregular sea: mean drift ∝ Hs² exactly."""
    table = cfd_model.waves.table
    k = 8
    w = table.frequencies_rad_s[k]
    for amp in (0.01, 0.02):
        c = WaveComponents(np.array([w]), np.array([amp]), np.array([0.2]), np.array([w * w / 9.81]), 0.0)
        exc = WaveExcitation(c, table, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0), t0_s=0.0, half_step_s=H)
        np.testing.assert_allclose(exc.mean_drift[:12], amp**2 * table.drift[:, k, :], rtol=1e-12)
        assert np.max(np.abs(exc.series(0, 500)[0][..., 6:9])) < 1e-12 * np.max(np.abs(exc.mean_drift))
    means = []
    for hs in (0.02, 0.04):
        c = wave_components(WaveSpec(hs, 0.92, seed=4))
        means.append(WaveExcitation(c, table, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0), t0_s=0.0,
                                    half_step_s=H).mean_drift)
    np.testing.assert_allclose(means[1], 4.0 * means[0], rtol=1e-12)


def test_froude_scaling_round_trip_and_factors(cfd_model):
    table = cfd_model.waves.table
    full = froude_scale(table, 36.0, 1025.0 / 1000.0)
    back = froude_scale(full, 1.0 / 36.0, 1000.0 / 1025.0)
    np.testing.assert_allclose(back.frequencies_rad_s, table.frequencies_rad_s, rtol=1e-14)
    np.testing.assert_allclose(back.rao, table.rao, rtol=1e-13)
    np.testing.assert_allclose(back.drift, table.drift, rtol=1e-13)
    np.testing.assert_allclose(full.frequencies_rad_s * 6.0, table.frequencies_rad_s, rtol=1e-14)
    q = 1025.0 / 1000.0
    np.testing.assert_allclose(full.rao[..., :2], table.rao[..., :2] * 36**2 * q, rtol=1e-14)
    np.testing.assert_allclose(full.rao[..., 2], table.rao[..., 2] * 36**3 * q, rtol=1e-14)
    np.testing.assert_allclose(full.drift[..., :2], table.drift[..., :2] * 36 * q, rtol=1e-14)
    np.testing.assert_allclose(full.drift[..., 2], table.drift[..., 2] * 36**2 * q, rtol=1e-14)


def test_direction_interpolation_is_rao_interpolation(cfd_model):
    """Interpolating the precomputed loads between two tabulated directions equals computing them with
    the RAO and QTF interpolated linearly in direction (the sums are linear in them)."""
    from sim_plant.dynamics import WaveTerm

    table = cfd_model.waves.table
    c = wave_components(WaveSpec(0.04, 0.92, seed=9, n_components=60))
    names = ("wave_first_order", "wave_drift_mean", "wave_drift_slow")
    exc = WaveExcitation(c, table, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0), t0_s=0.0, half_step_s=H)
    term = WaveTerm(exc, from_rad=0.0, names=names)
    frac = 0.3
    alpha = math.radians(60.0 + 30.0 * frac)        # between the tabulated 60° and 90°
    # a table on the components' own frequencies holding, at every direction, the RAO and QTF
    # interpolated linearly between 60° and 90°: its loads do not depend on the direction
    rao, drift = table.at_frequencies(c.omega_rad_s)
    n_d = len(table.directions_rad)
    mixed = WaveLoadTable(c.omega_rad_s, table.directions_rad,
                          np.repeat(((1 - frac) * rao[2] + frac * rao[3])[None], n_d, axis=0),
                          np.repeat(((1 - frac) * drift[2] + frac * drift[3])[None], n_d, axis=0), "mixed")
    ref = WaveTerm(WaveExcitation(c, mixed, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0), t0_s=0.0, half_step_s=H),
                   from_rad=0.0, names=names)
    for j in (0, 17, 2047, 3001):
        got, want = term.parts(j, alpha, 1.0), ref.parts(j, 0.0, 1.0)
        for name in names:
            np.testing.assert_allclose(got[name], want[name], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(term.load(j, alpha, 0.5), 0.5 * np.sum([want[n] for n in names], axis=0),
                                   rtol=1e-9, atol=1e-12)


def test_parametric_fallback_long_wave_limit_and_symmetry(cfd_model):
    """Box Froude–Krylov: head-sea surge force → ρ g k V in long waves; no surge force or yaw moment in
    beam seas; mirror symmetry port/starboard; drift follows DNV L1 (pushed along the waves)."""
    v = cfd_model.vessel
    table = parametric_wave_table(v)
    full = froude_scale(table, v.scale, 1026.0 / v.water_density_kg_m3)
    k0 = full.frequencies_rad_s[0] ** 2 / 9.81
    h = v.full_scale().hull
    vol = h.lpp_m * h.breadth_m * h.draft_m
    fk = 1026.0 * 9.81 * k0 * vol
    assert abs(full.rao[0, 0, 0]) == pytest.approx(fk, rel=0.02)       # α = 0: head seas
    beam = 9                                                           # α = 90° (36 directions)
    assert abs(full.rao[beam, 0, 0]) < 1e-6 * fk and abs(full.rao[beam, 0, 2]) < 1e-6 * fk * h.lpp_m
    mirror = 36 - 7                                                    # α = 70° ↔ 290°
    np.testing.assert_allclose(table.rao[mirror, :, 0], table.rao[7, :, 0], rtol=1e-10)
    np.testing.assert_allclose(table.rao[mirror, :, 1], -table.rao[7, :, 1], rtol=1e-10)
    assert np.all(table.drift[0, :, 0] <= 0) and np.all(table.drift[beam, :, 1] >= 0)


def test_parametric_and_aqwa_tables_share_the_phase_convention(cfd_model):
    """Long head waves: the surge force lags the crest by 90° (F = Re(H a e^{iωt}), H = A e^{−iφ}) in the
    closed-form Froude–Krylov table and in the converted Aqwa table alike; in long beam waves from
    starboard the sway force leads the crest by 90° in both."""
    fk = parametric_wave_table(cfd_model.vessel)
    aq = cfd_model.waves.table
    assert np.angle(fk.rao[0, 0, 0]) == pytest.approx(-math.pi / 2, abs=1e-9)
    assert np.angle(aq.rao[0, 0, 0]) == pytest.approx(-math.pi / 2, abs=math.radians(6.0))
    beam_fk, beam_aq = fk.rao[9, 0, 1], aq.rao[3, 0, 1]
    assert np.angle(beam_fk) == pytest.approx(math.pi / 2, abs=1e-9)
    assert np.angle(beam_aq) == pytest.approx(math.pi / 2, abs=math.radians(6.0))


def test_drift_mean_holds_the_second_order_load_at_its_mean(cfd_model):
    """``environment.waves.drift: mean`` (the dissertation's Eq. 3.13): the plant's loads on a vessel
    held still have a zero slowly varying part, the same first-order and mean-drift loads as the vessel
    file's model, and so a second-order load that is constant once the ramp is over."""
    import dataclasses

    from sim_plant.dynamics import plant_loads
    from sim_plant.environment import EnvironmentSpec
    from sim_plant.simulator import Plant

    spec = WaveSpec(0.04, 0.92, seed=5, n_components=60, from_rad=math.radians(90.0))
    full = Plant(cfd_model, EnvironmentSpec(waves=spec, ramp_time_s=0.0))
    mean = Plant(cfd_model, EnvironmentSpec(waves=dataclasses.replace(spec, drift="mean"), ramp_time_s=0.0))
    x = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    second = []
    for t in np.arange(0.0, 60.0, 0.55):
        a, b = plant_loads(float(t), x, full.params), plant_loads(float(t), x, mean.params)
        assert b["wave_drift_slow"] == (0.0, 0.0, 0.0)
        for name in ("wave_first_order", "wave_drift_mean"):
            np.testing.assert_allclose(b[name], a[name], rtol=1e-12, atol=1e-15)
        second.append(b["wave_drift_mean"])
    second = np.array(second)
    assert np.ptp(second, axis=0) == pytest.approx([0.0, 0.0, 0.0], abs=1e-15) and abs(second[0, 1]) > 0.0
    slow = np.array([plant_loads(float(t), x, full.params)["wave_drift_slow"] for t in np.arange(0.0, 60.0, 0.55)])
    assert np.std(slow[:, 1]) > 0.1 * abs(second[0, 1])  # what the switch takes away is not nothing
