"""The null calibration and the block bootstrap of diagnose (sim_plant.validation.calibration),
against independent truth: the stacked normal equations against diagnose's own least squares, the
surrogates' spectra against the data's, the false-discovery rate on many datasets with nothing in
them, and the bootstrap spread against the analytic standard error of a regression."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_plant.validation.calibration import (
    Design,
    block_bootstrap,
    block_length,
    build_design,
    null_calibration,
    observed,
    phase_surrogates,
)
from sim_plant.validation.diagnose import Candidate, RunData, score

N_CANDIDATES = 12


def _coloured(rng: np.random.Generator, n: int, shape: tuple[int, ...], pole: float = 0.9) -> np.ndarray:
    """AR(1) noise along axis 0 (a low-passed residual's kind of correlation)."""
    e = rng.standard_normal((n,) + shape)
    out = np.empty_like(e)
    out[0] = e[0]
    for k in range(1, n):
        out[k] = pole * out[k - 1] + e[k]
    return out


def _dataset(seed: int, runs: int = 2, n: int = 600, effect: float = 0.0) -> tuple[list, list, np.ndarray]:
    """Residuals (n, 3) per run and N_CANDIDATES regressor blocks (n, 3, p), p = 1 or 2; the
    residual holds ``effect`` × candidate 0's first column plus coloured noise."""
    rng = np.random.default_rng(seed)
    phis = [[_coloured(rng, n, (3, 1 + g % 2)) for _ in range(runs)] for g in range(N_CANDIDATES)]
    ys = [_coloured(rng, n, (3,)) + effect * phis[0][k][:, :, 0] for k in range(runs)]
    return ys, phis, np.array([1.0, 0.5, 2.0])


def _n_eff(ys: list[np.ndarray], pole: float = 0.9) -> float:
    return sum(3 * len(y) for y in ys) * (1.0 - pole) / (1.0 + pole)  # AR(1): N (1 − ρ)/(1 + ρ)


def test_the_stacked_normal_equations_give_diagnoses_least_squares():
    ys, phis, w = _dataset(1, effect=0.3)
    n_eff = _n_eff(ys)
    design = build_design(ys, phis, w, n_eff, [0.0] * N_CANDIDATES)
    dbic, thetas = observed(design)
    data = [RunData(None, None, 0.0, None, y, np.ones(len(y), bool), np.zeros((len(y), 0))) for y in ys]  # type: ignore[arg-type]
    for g in range(N_CANDIDATES):
        keys = ("x_m_s", "y_m_s")[:phis[g][0].shape[2]]  # a current's: null values 0, so θ̂ is the parameter
        ref = score(Candidate("current", None, keys), phis[g], data, w, n_eff)
        assert dbic[g] == pytest.approx(ref.delta_bic, rel=1e-9, abs=1e-6)
        assert thetas[g] == pytest.approx([ref.parameters[k] for k in keys], rel=1e-9, abs=1e-12)


def test_phase_surrogates_keep_each_runs_spectra_and_cross_spectra():
    ys, phis, w = _dataset(2)
    design = build_design(ys, phis, w, _n_eff(ys), [0.0] * N_CANDIDATES)
    sur = phase_surrogates(design, 5, seed=0)
    for s in design.runs:
        a = np.fft.rfft(design.y[s].reshape(-1, 3), axis=0)
        for k in range(sur.shape[1]):
            b = np.fft.rfft(sur[s, k].reshape(-1, 3), axis=0)
            np.testing.assert_allclose(np.abs(b), np.abs(a), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(b[:, 0] * np.conj(b[:, 1]), a[:, 0] * np.conj(a[:, 1]), rtol=1e-8, atol=1e-8)
            assert not np.allclose(sur[s, k], design.y[s])
    np.testing.assert_array_equal(sur, phase_surrogates(design, 5, seed=0))  # seeded


def test_the_null_threshold_holds_false_discoveries_near_five_percent():
    """80 datasets with nothing in them: the data's largest ΔBIC passes its own calibrated threshold
    about 5 % of the time (binomial 80 × 0.05 = 4: 1 to 9 has probability 0.98), where the plain
    criterion (ΔBIC > 0) passes far more often — the many candidates screened."""
    passed = plain = 0
    for seed in range(80):
        ys, phis, w = _dataset(100 + seed, runs=1, n=400)
        design = build_design(ys, phis, w, _n_eff(ys), [0.0] * N_CANDIDATES)
        top = float(observed(design)[0].max())
        passed += top > null_calibration(design, count=100, seed=seed).threshold
        plain += top > 0.0
    assert 1 <= passed <= 9
    assert plain >= 2 * passed


def test_a_real_effect_passes_the_threshold_with_a_small_p_value():
    ys, phis, w = _dataset(3, effect=0.4)
    design = build_design(ys, phis, w, _n_eff(ys), [0.0] * N_CANDIDATES)
    dbic = observed(design)[0]
    null = null_calibration(design, count=100, seed=0)
    assert int(np.argmax(dbic)) == 0
    assert dbic[0] > null.threshold
    assert null.p_value(float(dbic[0])) == pytest.approx(1.0 / 101.0)


def test_the_bootstrap_spread_is_the_regressions_standard_error():
    """White noise (blocks of three samples, each one correlation time): the block bootstrap's
    spread of θ̂ is σ_e/√(Σ x²) (≈ 1 here) within sampling error; the true candidate ranks first
    in (nearly) every draw."""
    rng = np.random.default_rng(4)
    n = 2000
    x = rng.standard_normal((n, 3, 1))
    other = [rng.standard_normal((n, 3, 1)) for _ in range(3)]
    sigma_e = math.sqrt(3 * n)
    y = 5.0 * x[:, :, 0] + rng.standard_normal((n, 3)) * sigma_e
    w = np.ones(3)
    design = build_design([y], [[x]] + [[o] for o in other], w, 3.0 * n, [0.0] * 4)
    assert block_length(design) == 3  # three correlation times of one sample
    boot = block_bootstrap(design, draws=400, seed=0)
    analytic = sigma_e / math.sqrt(float(np.sum(x * x)))
    assert boot.spread(0)[0] == pytest.approx(analytic, rel=0.15)
    assert boot.first[0] >= 0.95


def test_blocks_are_shorter_than_a_run_over_eight():
    ys, phis, w = _dataset(5, runs=2, n=80)
    design = build_design(ys, phis, w, 3.0, [0.0] * N_CANDIDATES)  # N_eff tiny: 3 τ would be the whole run
    assert block_length(design) == 80 // 8
    assert isinstance(design, Design)
