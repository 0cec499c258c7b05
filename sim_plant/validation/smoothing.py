"""Motion from measured pose: a kinematic Rauch–Tung–Striebel smoother, model-free.

Each of x, y, ψ (ψ unwrapped) is a white-jerk (constant-acceleration) process, Bar-Shalom et al.
(2001) §6.2.3: state (p, ṗ, p̈), transition F(h) = [[1, h, h²/2], [0, 1, h], [0, 0, 1]], process
noise q·Q(h), Q(h) = [[h⁵/20, h⁴/8, h³/6], [h⁴/8, h³/3, h²/2], [h³/6, h²/2, h]] [unit²/s⁵·s⁵ …],
measurement p + N(0, σ²). The Kalman filter runs forward over the sample times as they are
(jitter kept; an invalid frame is a prediction without update, so gaps widen the covariance),
the RTS pass backward. q per axis is the maximum of the forward filter's innovation likelihood
over a log grid (the design note's "process noise by maximum likelihood"), so the same code suits
a quiet station-keeping run and an excitation run. Using no vessel model keeps the model's own
error out of the motion it is judged against (model_validation_design.md §3.2).

Body quantities (x forward, y port, ψ CCW): u = cψ ẋ + sψ ẏ, v = −sψ ẋ + cψ ẏ, r = ψ̇ and
u̇ = cψ ẍ + sψ ÿ + r v, v̇ = −sψ ẍ + cψ ÿ − r u, ṙ = ψ̈ (η̇ = R(ψ)ν differentiated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .measured import PoseSeries

Array = NDArray[np.float64]
#: Jerk spectral densities tried per axis (the maximum-likelihood grid), position [m²/s⁵].
Q_GRID_POS = tuple(10.0 ** k for k in np.arange(-9.0, -1.9, 0.5))
#: The same for heading [rad²/s⁵].
Q_GRID_YAW = tuple(10.0 ** k for k in np.arange(-9.0, -1.9, 0.5))


#: The smallest measurement noise assumed [m or rad] (a noise-free record would make the filter singular).
SIGMA_FLOOR = 1e-6


@dataclass(frozen=True)
class SmootherSettings:
    """Measurement noise of the motion capture (1σ; None: estimated from the record itself, see
    :func:`noise_of`) and the q grids searched."""

    sigma_position_m: float | None = None
    sigma_heading_rad: float | None = None
    q_grid_position: tuple[float, ...] = Q_GRID_POS
    q_grid_heading: tuple[float, ...] = Q_GRID_YAW


def noise_of(t_s: Array, z: Array, valid: NDArray[np.bool_]) -> float:
    """1σ of white measurement noise on ``z`` from its second differences over consecutive valid
    frames: Δ²z = noise·(1, −2, 1) + O(a h²), variance 6σ² for the noise; a robust scale (MAD) so
    that manoeuvres and the odd outlier do not count. At 10 Hz a model's accelerations add
    ~a·0.01 s², far below a millimetre."""
    zv, tv = z[valid], t_s[valid]
    h = np.diff(tv)
    ok = (h[:-1] < 0.15) & (h[1:] < 0.15)
    d2 = (zv[2:] - 2.0 * zv[1:-1] + zv[:-2])[ok]
    if len(d2) < 10:
        return 1e-3
    mad = float(np.median(np.abs(d2 - np.median(d2))))
    return max(mad / 0.6745 / np.sqrt(6.0), SIGMA_FLOOR)


@dataclass(frozen=True)
class SmoothedMotion:
    """Smoothed pose and its derivatives at the pose sample times.

    ``eta``, ``eta_dot``, ``eta_ddot``: (N, 3) tank frame (ψ unwrapped) [m, m/s, m/s² and rad …];
    ``sigma_eta``: (N, 3) their 1σ [m, rad]; ``q``: the jerk density chosen per axis; ``sigma``:
    the measurement noise used per axis [m, m, rad]; ``nu``,
    ``nu_dot``: (N, 3) body frame. ``supported``: False before the first and after the last valid
    frame, and inside gaps longer than ``max_gap_s`` (estimates there are extrapolations).
    """

    t_s: Array
    eta: Array
    eta_dot: Array
    eta_ddot: Array
    sigma_eta: Array
    q: tuple[float, float, float]
    sigma: tuple[float, float, float]
    nu: Array
    nu_dot: Array
    supported: NDArray[np.bool_]

    def at(self, t_s: float) -> tuple[Array, Array]:
        """(η, ν) at ``t_s``, linear between the samples [m, rad; m/s, rad/s]."""
        eta = np.array([np.interp(t_s, self.t_s, self.eta[:, j]) for j in range(3)])
        nu = np.array([np.interp(t_s, self.t_s, self.nu[:, j]) for j in range(3)])
        return eta, nu


def _matrices(h: float) -> tuple[Array, Array]:
    f = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    q = np.array([[h**5 / 20.0, h**4 / 8.0, h**3 / 6.0], [h**4 / 8.0, h**3 / 3.0, h**2 / 2.0],
                  [h**3 / 6.0, h**2 / 2.0, h]])
    return f, q


def _forward(t_s: Array, z: Array, valid: NDArray[np.bool_], sigma: float,
             q: Array) -> tuple[Array, Array, Array, Array, Array]:
    """Kalman filter of one axis for each jerk density in ``q`` (G,) at once.

    Returns filtered and predicted states (G, N, 3) and covariances (G, N, 3, 3), and the
    log-likelihood of the innovations (G,). The first valid measurement starts the filter with a
    diffuse velocity and acceleration.
    """
    n, g = len(t_s), len(q)
    r = sigma * sigma
    first = int(np.argmax(valid))
    xs_f = np.zeros((g, n, 3))
    ps_f = np.zeros((g, n, 3, 3))
    xs_p = np.zeros((g, n, 3))
    ps_p = np.zeros((g, n, 3, 3))
    x = np.tile(np.array([z[first], 0.0, 0.0]), (g, 1))
    p = np.tile(np.diag([r, 1.0, 1.0]), (g, 1, 1))
    qg = q[:, None, None]
    loglik = np.zeros(g)
    for k in range(n):
        if k > 0:
            f, qm = _matrices(float(t_s[k] - t_s[k - 1]))
            x = x @ f.T
            p = f @ p @ f.T + qg * qm
        xs_p[:, k], ps_p[:, k] = x, p
        if valid[k]:
            s = p[:, 0, 0] + r
            innov = z[k] - x[:, 0]
            gain = p[:, :, 0] / s[:, None]
            x = x + gain * innov[:, None]
            p = p - gain[:, :, None] * p[:, None, 0, :]
            if k > first:
                loglik -= 0.5 * (np.log(2.0 * np.pi * s) + innov * innov / s)
        xs_f[:, k], ps_f[:, k] = x, p
    return xs_f, ps_f, xs_p, ps_p, loglik


def rts_smooth(t_s: Array, z: Array, valid: NDArray[np.bool_], sigma: float, q: float) -> tuple[Array, Array, float]:
    """RTS smoother of one axis; returns (states (N, 3): p, ṗ, p̈; covariances (N, 3, 3);
    log-likelihood of the forward filter's innovations). ``z`` (N,) is used where ``valid``."""
    xs_f, ps_f, xs_p, ps_p, ll = _forward(t_s, z, valid, sigma, np.array([q]))
    xf, pf, xp, pp = xs_f[0], ps_f[0], xs_p[0], ps_p[0]
    xs, ps = xf.copy(), pf.copy()
    for k in range(len(t_s) - 2, -1, -1):
        f, _ = _matrices(float(t_s[k + 1] - t_s[k]))
        c = np.linalg.solve(pp[k + 1], f @ pf[k]).T  # P_f Fᵀ P_p⁻¹ (P_p symmetric)
        xs[k] = xf[k] + c @ (xs[k + 1] - xp[k + 1])
        ps[k] = pf[k] + c @ (ps[k + 1] - pp[k + 1]) @ c.T
    return xs, ps, float(ll[0])


def _best_q(t: Array, z: Array, valid: NDArray[np.bool_], sigma: float, grid: tuple[float, ...]) -> tuple[float, Array, Array]:
    """The grid's maximum-likelihood q and the smoothed states and covariances with it."""
    ll = _forward(t, z, valid, sigma, np.array(grid))[4]
    q = float(grid[int(np.argmax(ll))])
    xs, ps, _ = rts_smooth(t, z, valid, sigma, q)
    return q, xs, ps


def smooth_pose(pose: PoseSeries, settings: SmootherSettings = SmootherSettings(), *,
                max_gap_s: float = 1.0) -> SmoothedMotion:
    """Smoothed η, η̇, η̈ and body ν, ν̇ of a pose series (see the module docstring)."""
    t = pose.t_s
    valid = pose.valid
    if valid.sum() < 3:
        raise ValueError("fewer than three valid pose frames to smooth")
    psi = pose.eta_tank[:, 2].copy()
    psi[valid] = np.unwrap(psi[valid])
    out, cov, qs, sigmas = [], [], [], []
    for z, sigma, grid in ((pose.eta_tank[:, 0], settings.sigma_position_m, settings.q_grid_position),
                           (pose.eta_tank[:, 1], settings.sigma_position_m, settings.q_grid_position),
                           (psi, settings.sigma_heading_rad, settings.q_grid_heading)):
        sigma = noise_of(t, z, valid) if sigma is None else sigma
        sigmas.append(sigma)
        q, xs, ps = _best_q(t, np.where(valid, z, 0.0), valid, sigma, grid)
        out.append(xs)
        cov.append(ps)
        qs.append(q)
    eta = np.stack([o[:, 0] for o in out], axis=1)
    eta_dot = np.stack([o[:, 1] for o in out], axis=1)
    eta_ddot = np.stack([o[:, 2] for o in out], axis=1)
    sigma_eta = np.sqrt(np.stack([c[:, 0, 0] for c in cov], axis=1))
    c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    u = c * eta_dot[:, 0] + s * eta_dot[:, 1]
    v = -s * eta_dot[:, 0] + c * eta_dot[:, 1]
    r = eta_dot[:, 2]
    u_dot = c * eta_ddot[:, 0] + s * eta_ddot[:, 1] + r * v
    v_dot = -s * eta_ddot[:, 0] + c * eta_ddot[:, 1] - r * u
    supported = _supported(t, valid, max_gap_s)
    return SmoothedMotion(t_s=t, eta=eta, eta_dot=eta_dot, eta_ddot=eta_ddot, sigma_eta=sigma_eta,
                          q=(qs[0], qs[1], qs[2]), sigma=(sigmas[0], sigmas[1], sigmas[2]), nu=np.stack([u, v, r], axis=1),
                          nu_dot=np.stack([u_dot, v_dot, eta_ddot[:, 2]], axis=1), supported=supported)


def _supported(t: Array, valid: NDArray[np.bool_], max_gap_s: float) -> NDArray[np.bool_]:
    """True where a valid frame lies within ``max_gap_s`` / 2 on both sides (or is the sample)."""
    tv = t[valid]
    idx = np.searchsorted(tv, t)
    before = np.where(idx > 0, t - tv[np.maximum(idx - 1, 0)], np.inf)
    after = np.where(idx < len(tv), tv[np.minimum(idx, len(tv) - 1)] - t, np.inf)
    exact = valid
    return exact | ((before + after <= max_gap_s) & np.isfinite(before) & np.isfinite(after))
