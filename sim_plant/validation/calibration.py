"""How far to trust a diagnosis: the null calibration of the threshold and bootstrap stability.

Both work on the candidates' regressors computed once (diagnose.py: Φ_E = −∂r/∂θ_E by finite
differences, the expensive part), stacked over the runs' supported samples and weighted, so that
a calibration costs matrix products, not model evaluations.

**Null calibration** (model_validation_design.md §3.4, "calibrate the threshold"). Under "nothing
missing" the residual is coloured noise (smoothing error, process noise, slow disturbances) with
no alignment to any effect's regressor. Phase-randomised surrogates of the residual keep its
power spectrum per DOF and the cross-spectra between DOFs (one random phase per frequency, shared
by the three DOFs of a run; Theiler et al. 1992, the Fourier-transform surrogate) and destroy that
alignment; the statistic is the largest ΔBIC over *all* candidates (every hull-interaction grid
point included), so its 95th percentile over the surrogates is a threshold at which a residual
independent of every regressor gives a discovery in ≤ 5 % of runs, whatever the number of
candidates screened. A real residual with nothing missing is not quite independent of them (the
same smoothed motion enters both): diagnose.py keeps a floor beside this threshold.
A finding's p-value is the share of surrogates whose largest ΔBIC reaches its ΔBIC.

**Bootstrap stability**. A moving-block bootstrap (Künsch 1989) over time, blocks of three
integrated autocorrelation times drawn with replacement within each run: per draw every
candidate is refitted (normal equations summed over the drawn blocks) and ranked. A finding's
stability is the share of draws in which it ranks first; its uncertainty is the spread of θ̂ over
the draws (which, unlike the OLS covariance, knows the residual is correlated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Surrogates for the null threshold and draws for the bootstrap (seeded: results reproduce to the bit).
NULL_SURROGATES = 200
BOOTSTRAP_DRAWS = 200
#: The null threshold's quantile: a discovery on data with nothing missing at most this often.
FALSE_DISCOVERY_RATE = 0.05
#: Block length of the bootstrap in integrated autocorrelation times, and the fewest blocks a run
#: is cut into (a shorter block where three correlation times would leave fewer).
BLOCK_TIMES = 3.0
MIN_BLOCKS_PER_RUN = 8


@dataclass(frozen=True)
class Design:
    """Every candidate's regressors and the residual, weighted and stacked.

    ``y`` (N,) and ``x`` (N, C): rows are the supported samples of every run, the three DOFs of a
    sample in a row each (weighted by 1/σ per DOF); ``groups[g]`` the columns of candidate g,
    ``extra_p[g]`` its parameters counted beyond its columns (a profiled grid), ``runs[k]`` the row
    slice of run k, ``n_eff`` the effective sample size the ΔBIC uses.
    """

    y: Array
    x: Array
    groups: tuple[tuple[int, ...], ...]
    extra_p: tuple[float, ...]
    runs: tuple[slice, ...]
    n_eff: float


def weighted_rows(parts: list[Array], w: Array) -> Array:
    """(N, p) rows of the (n_k, 3, p) ``parts`` stacked over runs, a row per sample and DOF,
    each DOF's rows times ``w`` (3,)."""
    return np.concatenate([(a * w[None, :, None]).reshape(-1, a.shape[2]) for a in parts])


def stacked(ys: list[Array], xs: list[Array], w: Array) -> tuple[Array, Array]:
    """The weighted least-squares problem over runs: y (N,) and X (N, p) from the residuals
    ``ys[k]`` (n_k, 3) and regressors ``xs[k]`` (n_k, 3, p)."""
    return weighted_rows([y[:, :, None] for y in ys], w)[:, 0], weighted_rows(xs, w)


def build_design(ys: list[Array], phis_per_candidate: list[list[Array]], w: Array, n_eff: float,
                 extra_p: list[float]) -> Design:
    """``ys[k]`` (n_k, 3) the residual on run k's supported samples, ``phis_per_candidate[g][k]``
    (n_k, 3, p_g) candidate g's regressors there, ``w`` (3,) the weights."""
    y = weighted_rows([yy[:, :, None] for yy in ys], w)[:, 0]
    cols, groups, start = [], [], 0
    for phis in phis_per_candidate:
        x = weighted_rows(phis, w)
        cols.append(x)
        groups.append(tuple(range(start, start + x.shape[1])))
        start += x.shape[1]
    runs, row = [], 0
    for yy in ys:
        runs.append(slice(row, row + 3 * len(yy)))
        row += 3 * len(yy)
    return Design(y, np.concatenate(cols, axis=1), tuple(groups), tuple(extra_p), tuple(runs), n_eff)


def _solve(g: Array, h: Array) -> Array:
    """θ of the normal equations g θ = h (..., p, p) (..., p), least-norm where g is singular."""
    try:
        return np.asarray(np.linalg.solve(g, h[..., None])[..., 0], dtype=float)
    except np.linalg.LinAlgError:  # a regressor that is zero on these runs (a unit never reversed, say)
        return np.asarray(np.einsum("...ij,...j->...i", np.linalg.pinv(g), h), dtype=float)


def delta_bic(rss0: Array, rss: Array, p: float, n_eff: float) -> Array:
    """ΔBIC = N_eff ln(RSS₀/RSS) − p ln N_eff (diagnose.py's criterion), elementwise."""
    return n_eff * np.log(rss0 / np.maximum(rss, 1e-300)) - p * math.log(n_eff)


def group_statistics(d: Design, gram: Array, h: Array, yy: Array) -> tuple[Array, list[Array]]:
    """ΔBIC (..., G) and θ̂ per group from the Gram matrix ``gram`` (..., C, C), ``h`` = Xᵀy
    (..., C) and ``yy`` = yᵀy (...): RSS = yᵀy − hᵀθ̂ of each group's least-squares fit."""
    out = np.empty(yy.shape + (len(d.groups),))
    thetas = []
    for k, cols in enumerate(d.groups):
        ix = np.asarray(cols)
        theta = _solve(gram[..., ix[:, None], ix[None, :]], h[..., ix])
        rss = yy - np.einsum("...i,...i->...", h[..., ix], theta)
        out[..., k] = delta_bic(yy, rss, len(cols) + d.extra_p[k], d.n_eff)
        thetas.append(theta)
    return out, thetas


def observed(d: Design) -> tuple[Array, list[Array]]:
    """ΔBIC and θ̂ per group on the data itself (equal to diagnose.score's, by construction)."""
    return group_statistics(d, d.x.T @ d.x, d.x.T @ d.y, np.asarray(d.y @ d.y))


def phase_surrogates(d: Design, count: int, seed: int) -> Array:
    """(N, count) Fourier-transform surrogates of ``d.y``: per run, each DOF's spectrum with
    random phases shared by the DOFs (DC kept; the Nyquist term's sign kept for an even length)."""
    rng = np.random.default_rng(seed)
    out = np.empty((len(d.y), count))
    for s in d.runs:
        y = d.y[s].reshape(-1, 3)
        n = len(y)
        spec = np.fft.rfft(y, axis=0)                       # (F, 3)
        phase = rng.uniform(0.0, 2.0 * math.pi, size=(count, spec.shape[0]))
        phase[:, 0] = 0.0
        if n % 2 == 0:
            phase[:, -1] = 0.0
        rot = np.exp(1j * phase)                           # (count, F)
        sur = np.fft.irfft(spec[None, :, :] * rot[:, :, None], n=n, axis=1)   # (count, n, 3)
        out[s] = sur.reshape(count, -1).T
    return out


@dataclass(frozen=True)
class NullCalibration:
    """The largest ΔBIC over all candidates on each surrogate, and the threshold it gives."""

    max_delta_bic: Array
    threshold: float

    def p_value(self, delta_bic_value: float) -> float:
        """Share of surrogates whose largest ΔBIC reaches ``delta_bic_value`` ((k+1)/(n+1))."""
        k = int(np.count_nonzero(self.max_delta_bic >= delta_bic_value))
        return (k + 1) / (len(self.max_delta_bic) + 1)


def null_calibration(d: Design, count: int = NULL_SURROGATES, seed: int = 0,
                     rate: float = FALSE_DISCOVERY_RATE) -> NullCalibration:
    """Threshold on ΔBIC = the (1 − rate) quantile of the largest ΔBIC over phase surrogates."""
    ys = phase_surrogates(d, count, seed)
    gram = d.x.T @ d.x
    h = (d.x.T @ ys).T                                     # (count, C)
    yy = np.einsum("ij,ij->j", ys, ys)
    stats, _ = group_statistics(d, np.broadcast_to(gram, (count,) + gram.shape), h, yy)
    mx = stats.max(axis=1)
    return NullCalibration(mx, float(np.quantile(mx, 1.0 - rate, method="higher")))


def block_length(d: Design) -> int:
    """Samples per bootstrap block: :data:`BLOCK_TIMES` integrated autocorrelation times
    (rows/N_eff samples: N_eff counts each DOF's samples), at most the shortest run over
    :data:`MIN_BLOCKS_PER_RUN`, at least one sample."""
    shortest = min((s.stop - s.start) // 3 for s in d.runs)
    return max(1, min(math.ceil(BLOCK_TIMES * len(d.y) / d.n_eff), shortest // MIN_BLOCKS_PER_RUN))


@dataclass(frozen=True)
class Bootstrap:
    """ΔBIC (draws, G) and θ̂ per group (draws, p_g) of every draw; ``first`` the share of draws
    in which each group ranks first."""

    stats: Array
    thetas: list[Array]
    first: Array

    def best_group(self, groups: list[int]) -> Array:
        """Per draw, which of ``groups`` (one effect on one thruster over a grid, say) scores best."""
        ix = np.asarray(groups)
        return np.asarray(ix[self.stats[:, ix].argmax(axis=1)])

    def best_of(self, groups: list[int]) -> Array:
        """θ̂ (draws, p) of the best of ``groups`` in each draw (all with the same parameters)."""
        pick = self.best_group(groups)
        return np.stack([self.thetas[g][k] for k, g in enumerate(pick)])

    def spread(self, g: int) -> Array:
        """Standard deviation of group g's θ̂ over the draws, per parameter."""
        return np.asarray(np.std(self.thetas[g], axis=0, ddof=1))


def block_bootstrap(d: Design, draws: int = BOOTSTRAP_DRAWS, seed: int = 0) -> Bootstrap:
    """Moving-block bootstrap within runs (non-overlapping blocks of :func:`block_length`
    samples drawn with replacement, as many as the run has): per draw every group refitted."""
    rng = np.random.default_rng(seed)
    rows = 3 * block_length(d)
    starts_per_run = [np.arange(s.start, s.stop, rows) for s in d.runs]
    # Gram, Xᵀy, yᵀy per block: a draw sums them with the counts it drew
    blocks = [(b, min(b + rows, s.stop)) for s, starts in zip(d.runs, starts_per_run) for b in starts]
    gb = np.stack([d.x[a:b].T @ d.x[a:b] for a, b in blocks])
    hb = np.stack([d.x[a:b].T @ d.y[a:b] for a, b in blocks])
    sb = np.array([float(d.y[a:b] @ d.y[a:b]) for a, b in blocks])
    counts = np.zeros((draws, len(blocks)))
    first = 0
    for starts in starts_per_run:
        n = len(starts)
        pick = rng.integers(0, n, size=(draws, n))
        for k in range(draws):
            counts[k, first:first + n] += np.bincount(pick[k], minlength=n)
        first += n
    stats, thetas = group_statistics(d, np.einsum("db,bij->dij", counts, gb), counts @ hb, counts @ sb)
    share = np.bincount(stats.argmax(axis=1), minlength=len(d.groups)) / draws
    return Bootstrap(stats, thetas, share)
