"""Nonlinear passive observer with wave filter (dissertation §5.2, Eqs. 5.1–5.16; Fossen 2021 Ch. 13).

Canonical form of Fossen (2021, §13.x "passive observer"), with one sign convention: the damping
matrix ``D`` is positive (semi)definite and the damping force is ``-D ν``::

    ỹ   = y - η̂ - η̂_w                          measured minus estimated pose (Eq. 5.1), ψ wrapped
    ξ̇̂   = η̂_w + K11 ỹ                          wave filter, integral state (Eq. 5.4)
    η̇̂_w = -ω0² ξ̂ - 2 λ ω0 η̂_w + K12 ỹ        wave filter, wave-frequency pose (Eq. 5.2)
    η̇̂   = R(ψ) ν̂ + K2 ỹ                        (Eq. 5.13)
    ḃ̂   = -T⁻¹ b̂ + K3 ỹ                         bias in the tank frame (Eq. 5.11)
    M ν̇̂ = -D ν̂ + Rᵀ(ψ) b̂ + τ + Rᵀ(ψ) K4 ỹ      (Eq. 5.8)

The dissertation prints Eq. (5.8) as ``M⁻¹(D + …)`` with D holding the (negative) hydrodynamic
derivatives X_u, Y_v, …; here D = −[[X_u, 0, 0], [0, Y_v, Y_r], [0, N_v, N_r]] is positive and a
damping matrix whose symmetric part is not positive semidefinite is refused. Eq. (5.9)'s
nonlinear damping is not in the observer (Fossen's passivity proof is for the linear model).

Wave-filter gains (Fossen 2021, the notch/low-pass design; per DOF i)::

    K11_i = -2 (ζ_n,i - λ_i) ω_c,i / ω0_i      K12_i = 2 ω0_i (ζ_n,i - λ_i)      K2_i = ω_c,i

so that η̂/y = ω_c (s² + 2λω0 s + ω0²) / ((s² + 2ζ_n ω0 s + ω0²)(s + ω_c)) without the ν loop: a
notch at ω0 of depth λ/ζ_n and a low-pass at ω_c. The dissertation prints K11 = -λ ω_c/ω0 (Eq. 5.6)
and K12 = 2ω0(1 - λ) (Eq. 5.7), i.e. ζ_n = 1 in K12; its K11 does not give that notch, so Fossen's
K11 is used. ``R(ψ)`` uses the measured heading (Fossen), the estimated one when dead-reckoning.

Discretisation: the measurement y and τ are held over the step and the (then linear, ψ frozen)
system is integrated by the implicit trapezoidal rule (Tustin). Eqs. (5.3), (5.5), (5.10) are the
explicit form of the same rule; the implicit one is stable for any dt (A-stable), so a 10 Hz
update with ω_c·dt ≈ 0.6 and an undamped-looking wave filter while dead-reckoning stay bounded.
An invalid or NaN measurement is not injected (K = 0 for
that step: dead reckoning on the model) and is reported in the output; a NaN never enters the
state. With ``enabled = false`` (test 27, "no observer") the measurement passes through and ν̂ is a
low-pass-filtered finite difference.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.kinematics import R_tank_from_body, wrap_pi, wrap_pi_scalar

from .arrays import frozen

Array = NDArray[np.float64]

# Defaults: the prototype simulator's observer input (msv_1to36.md, "Parameters the prototype
# simulator used"), the only set given in SI at model scale. The thesis' Eq. (5.15) K4 =
# diag(0.1, 0.1, 0.01) is Fossen's textbook (non-dimensional) example: with the model's 252 kg it
# would give a velocity-estimate time constant of about a minute.
DEFAULT_WAVE_DAMPING = 0.3         # λ [-] (prototype; the thesis calls 0.1 typical)
DEFAULT_WAVE_PEAK_RAD_S = 5.0      # ω0 [rad/s] (prototype)
DEFAULT_NOTCH_DAMPING = 1.0        # ζ_n [-] (Fossen 2021)
DEFAULT_CUTOFF_RATIO = 1.23        # ω_c / ω0 (Eq. 5.7 text; Fossen 2021)
DEFAULT_K3 = (700.0, 1100.0, 1100.0)   # [N/(m·s), N/(m·s), N·m/(rad·s)] (prototype)
DEFAULT_K4 = (2000.0, 2000.0, 2000.0)  # [N/m, N/m, N·m/rad] (prototype)
DEFAULT_BIAS_TIME_S = 1000.0       # T [s] (Eq. 5.13 text and prototype)
DEFAULT_BYPASS_VELOCITY_TIME_S = 0.5   # low-pass of the finite-difference velocity with the observer off

_XI, _WAVE, _ETA, _BIAS, _NU = (slice(3 * k, 3 * k + 3) for k in range(5))
_N = 15


def wave_filter_gains(wave_damping: ArrayLike, wave_peak_rad_s: ArrayLike, cutoff_rad_s: ArrayLike,
                      notch_damping: ArrayLike = DEFAULT_NOTCH_DAMPING) -> tuple[Array, Array, Array]:
    """(K11, K12, K2) diagonals of Fossen's (2021) wave-filter/notch design, per DOF.

    Parameters
    ----------
    wave_damping
        λ, damping ratio of the 2nd-order wave model [-].
    wave_peak_rad_s
        ω0, wave model peak frequency [rad/s].
    cutoff_rad_s
        ω_c > ω0, low-pass cut-off [rad/s] (typically 1.23 ω0).
    notch_damping
        ζ_n > λ, damping of the notch's zeros-to-poles pair [-] (typically 1).
    """
    lam = np.broadcast_to(np.asarray(wave_damping, dtype=float), (3,))
    w0 = np.broadcast_to(np.asarray(wave_peak_rad_s, dtype=float), (3,))
    wc = np.broadcast_to(np.asarray(cutoff_rad_s, dtype=float), (3,))
    zeta = np.broadcast_to(np.asarray(notch_damping, dtype=float), (3,))
    return -2.0 * (zeta - lam) * wc / w0, 2.0 * w0 * (zeta - lam), wc.copy()


@dataclass(frozen=True, eq=False)
class ObserverParams:
    """Parameters of the passive observer; see the module docstring for the equations.

    Vectors are per DOF (x, y, ψ) of the tank frame; gains are the diagonals of Fossen's K matrices.
    Units: K2 [1/s]; K3 [N/(m·s)] (x, y) and [N·m/(rad·s)] (ψ); K4 [N/m], [N·m/rad]; M [kg, kg·m²];
    D [kg/s, kg·m/s, kg·m²/s]; frequencies [rad/s]; time constants [s].
    """

    mass: Array
    damping: Array
    wave_damping: Array
    wave_peak_rad_s: Array
    K11: Array
    K12: Array
    K2: Array
    K3: Array
    K4: Array
    bias_time_s: Array
    enabled: bool = True
    bypass_velocity_time_s: float = DEFAULT_BYPASS_VELOCITY_TIME_S
    mass_inv: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("mass", "damping", "wave_damping", "wave_peak_rad_s", "K11", "K12", "K2", "K3", "K4",
                     "bias_time_s"):
            object.__setattr__(self, name, frozen(getattr(self, name)))
        object.__setattr__(self, "mass_inv", frozen(np.linalg.inv(self.mass)))

    @classmethod
    def design(cls, *, mass: ArrayLike, damping: ArrayLike,
               wave_damping: ArrayLike = DEFAULT_WAVE_DAMPING, wave_peak_rad_s: ArrayLike = DEFAULT_WAVE_PEAK_RAD_S,
               notch_damping: ArrayLike = DEFAULT_NOTCH_DAMPING, cutoff_ratio: float = DEFAULT_CUTOFF_RATIO,
               K3: ArrayLike = DEFAULT_K3, K4: ArrayLike = DEFAULT_K4, bias_time_s: ArrayLike = DEFAULT_BIAS_TIME_S,
               enabled: bool = True,
               bypass_velocity_time_s: float = DEFAULT_BYPASS_VELOCITY_TIME_S) -> ObserverParams:
        """Parameters with the wave-filter gains computed from λ, ω0, ω_c = ``cutoff_ratio``·ω0 and ζ_n.

        ``mass`` (M = M_RB + M_A) and ``damping`` (D, positive) are the vessel's, from its file
        (the plant model's ``mass_matrix`` and ``damping.linear_matrix()``): never numbers in code.
        """
        w0 = np.broadcast_to(np.asarray(wave_peak_rad_s, dtype=float), (3,))
        k11, k12, k2 = wave_filter_gains(wave_damping, w0, cutoff_ratio * w0, notch_damping)
        return cls(np.asarray(mass, dtype=float), np.asarray(damping, dtype=float),
                   np.broadcast_to(np.asarray(wave_damping, dtype=float), (3,)), w0, k11, k12, k2,
                   np.broadcast_to(np.asarray(K3, dtype=float), (3,)), np.broadcast_to(np.asarray(K4, dtype=float), (3,)),
                   np.broadcast_to(np.asarray(bias_time_s, dtype=float), (3,)), enabled, bypass_velocity_time_s)


@dataclass(frozen=True, eq=False)
class ObserverInput:
    """One measurement: pose in the tank frame (x [m], y [m], ψ [rad]), its validity, and the body
    force τ (Fx [N], Fy [N], Mz [N·m]) applied (allocated) over the step that ends with it."""

    eta_tank: Array
    tau_body: Array
    valid: bool = True


@dataclass(frozen=True, eq=False)
class ObserverState:
    """Estimator state; ``initialised`` is False until the first valid measurement.

    ``xi`` is the wave filter's integral state ξ̂, ``eta_w`` the wave-frequency pose η̂_w [m, m, rad],
    ``eta`` the low-frequency pose η̂ (ψ in (-π, π]), ``bias`` b̂ in the tank frame [N, N, N·m], ``nu``
    the body velocity ν̂ [m/s, m/s, rad/s]. ``last_eta`` and ``velocity_tank`` serve the bypass mode.
    """

    xi: Array
    eta_w: Array
    eta: Array
    bias: Array
    nu: Array
    initialised: bool = False
    time_since_measurement_s: float = 0.0
    last_eta: Array | None = None
    velocity_tank: Array | None = None

    #: the state as one read-only (15,) vector, the fields being views of it (set by :meth:`of_vector`)
    packed: Array | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("xi", "eta_w", "eta", "bias", "nu", "last_eta", "velocity_tank"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, frozen(getattr(self, name)))

    @classmethod
    def initial(cls) -> ObserverState:
        z = np.zeros(3)
        return cls(z, z, z, z, z)

    @classmethod
    def of_vector(cls, x: Array, time_since_measurement_s: float) -> ObserverState:
        """An initialised state from [ξ̂, η̂_w, η̂, b̂, ν̂] (15,), taken over (made read-only, not copied)."""
        x.setflags(write=False)
        s = object.__new__(cls)
        s.__dict__.update(xi=x[_XI], eta_w=x[_WAVE], eta=x[_ETA], bias=x[_BIAS], nu=x[_NU], initialised=True,
                          time_since_measurement_s=time_since_measurement_s, last_eta=None, velocity_tank=None,
                          packed=x)  # every field, as __init__ would set them (frozen: not through __setattr__)
        return s

    def vector(self) -> Array:
        """[ξ̂, η̂_w, η̂, b̂, ν̂] (15,)."""
        return np.concatenate([self.xi, self.eta_w, self.eta, self.bias, self.nu])


@dataclass(frozen=True, eq=False)
class ObserverOutput:
    """Estimates after a step: η̂ (tank, [m, m, rad]), ν̂ (body), b̂ [N, N, N·m], η̂_w (tank).

    The bias is the state's, in the tank frame (``bias_hat_tank``, Eq. 5.11), and in the body
    frame (``bias_hat_body`` = Rᵀ(ψ̂) b̂, ψ̂ the estimate's heading), the force it adds in Eq. (5.8)
    and what ``dp_msgs/ObserverState.bias_hat`` carries.

    ``measurement_used`` is False when the measurement was invalid/NaN and the observer
    dead-reckoned; ``tau_valid`` False when τ had a NaN and zero was used instead; ``innovation``
    is ỹ (zero when dead-reckoning).
    """

    eta_hat_tank: Array
    nu_hat_body: Array
    bias_hat_tank: Array
    bias_hat_body: Array
    eta_w_hat_tank: Array
    measurement_used: bool
    dead_reckoning: bool
    initialised: bool
    tau_valid: bool
    innovation_tank: Array
    time_since_measurement_s: float


def _output(s: ObserverState, used: bool, tau_ok: bool, innovation: Array) -> ObserverOutput:
    # the state's arrays are read-only: the output shares them
    bias_body = frozen(R_tank_from_body(float(s.eta[2])).T @ s.bias)  # Rᵀ(ψ̂) b̂
    return ObserverOutput(s.eta, s.nu, s.bias, bias_body, s.eta_w, used, not used, s.initialised, tau_ok, innovation,
                          s.time_since_measurement_s)


@functools.lru_cache(maxsize=16)
def _heading_free_part(params: ObserverParams, inject: bool) -> tuple[Array, Array, Array]:
    """(A₀, B₀, K4) of :func:`continuous_system`: everything that does not depend on ψ (cached per
    parameter set; the ψ blocks are filled in per step)."""
    A = np.zeros((_N, _N))
    B = np.zeros((_N, 6))
    Minv = params.mass_inv
    w0 = params.wave_peak_rad_s
    A[_XI, _WAVE] = np.eye(3)
    A[_WAVE, _XI] = -np.diag(w0**2)
    A[_WAVE, _WAVE] = -np.diag(2.0 * params.wave_damping * w0)
    A[_BIAS, _BIAS] = -np.diag(1.0 / params.bias_time_s)
    A[_NU, _NU] = -Minv @ params.damping
    B[_NU, 3:] = Minv
    if inject:
        for rows, gain in ((_XI, np.diag(params.K11)), (_WAVE, np.diag(params.K12)), (_ETA, np.diag(params.K2)),
                           (_BIAS, np.diag(params.K3))):
            A[rows, _ETA] -= gain
            A[rows, _WAVE] -= gain
            B[rows, :3] += gain
    A.flags.writeable = False
    B.flags.writeable = False
    return A, B, np.diag(params.K4) if inject else np.zeros((3, 3))


def continuous_system(params: ObserverParams, psi: float, inject: bool) -> tuple[Array, Array]:
    """(A (15, 15), B (15, 6)) of the observer with ψ frozen: ẋ = A x + B [y; τ], x = [ξ̂, η̂_w, η̂, b̂, ν̂].

    ``inject`` False drops every K·ỹ term (dead reckoning).
    """
    A0, B0, K4 = _heading_free_part(params, inject)
    A, B = A0.copy(), B0.copy()
    R = R_tank_from_body(psi)
    MinvRT = params.mass_inv @ R.T
    A[_ETA, _NU] = R
    A[_NU, _BIAS] = MinvRT
    if inject:
        gain = MinvRT @ K4
        A[_NU, _ETA] -= gain
        A[_NU, _WAVE] -= gain
        B[_NU, :3] += gain
    return A, B


#: R(ψ) = R0 + cos ψ·Rc + sin ψ·Rs (the 3-DOF rotation split by its trigonometric factors)
_R0 = np.diag([0.0, 0.0, 1.0])
_RC = np.diag([1.0, 1.0, 0.0])
_RS = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


@dataclass(frozen=True, eq=False)
class _Tustin:
    """The implicit trapezoidal step of :func:`continuous_system`, split where ψ enters.

    With x = [z, ν] (z = [ξ̂, η̂_w, η̂, b̂] in the tank frame), R(ψ) enters only through η̇̂ += R ν̂
    and the body-frame force Rᵀ(F z + K4 y) of the ν̂ equation (F = [0, −K4, −K4, I]). The midpoint
    x̄ = (x + x⁺)/2 solves x̄ = x + a (A x̄ + B u), a = dt/2; eliminating z̄ with the constant
    G = (I − a A_zz)⁻¹ leaves a 3×3 system for ν̄::

        z̄ = p + Q R ν̄,             p = G (z + a B_zy y),  Q = a G E
        S(ψ) ν̄ = ν + a M⁻¹ (Rᵀ q + τ),   q = K4 y + F p,   S(ψ) = I − a A_νν − a M⁻¹ Rᵀ F Q R
        z⁺ = 2 z̄ − z,  ν⁺ = 2 ν̄ − ν

    Exactly the 15×15 solve (I − a A) x̄ = x + a B u, rearranged (tested to round-off), but with
    only constant matrices and a 3×3 solve per step. Per step, one (15, 15) product gives
    [2p − z; q] from [z; y] (``W``); S(ψ) is a constant (9, 6) map of (1, c, s, c², cs, s²),
    c = cos ψ, s = sin ψ (R is linear in c and s, so Rᵀ X R is quadratic); the rest is 3-vector
    arithmetic on floats.
    """

    W: Array          # (15, 15): [z; y] -> [2p - z; q]
    S_map: Array      # (9, 6): (1, c, s, c², cs, s²) -> S(ψ) row by row
    Q2: Array         # (12, 3): 2 Q
    aMinv: list[list[float]]  # a M⁻¹ (3 × 3 floats)

    @classmethod
    def build(cls, params: ObserverParams, dt: float, inject: bool) -> _Tustin:
        a = 0.5 * dt
        A, B = continuous_system(params, 0.0, inject)  # at ψ = 0, R = I: the blocks themselves
        M = params.mass
        Azz, E, F, Ann = A[:12, :12], A[:12, 12:], M @ A[12:, :12], A[12:, 12:]
        K4 = M @ B[12:, :3]
        G: Array = np.asarray(np.linalg.inv(np.eye(12) - a * Azz), dtype=float)
        Gy = a * G @ B[:12, :3]
        Q = a * G @ E
        W = np.block([[2.0 * G - np.eye(12), 2.0 * Gy], [F @ G, K4 + F @ Gy]])
        P, X = a * params.mass_inv, F @ Q
        terms = [(_R0, _R0), (_R0, _RC), (_R0, _RS), (_RC, _RC), (_RC, _RS), (_RS, _RS)]
        T = [Ra.T @ X @ Rb + (Rb.T @ X @ Ra if Ra is not Rb else 0.0) for Ra, Rb in terms]
        S_map = np.stack([-(P @ t).ravel() for t in T], axis=1)
        S_map[:, 0] += (np.eye(3) - a * Ann).ravel()
        t = cls(W, S_map, 2.0 * Q, P.tolist())
        t._check_structure(params, inject, E, F, K4, B)
        return t

    @staticmethod
    def _check_structure(params: ObserverParams, inject: bool, E: Array, F: Array, K4: Array, B: Array) -> None:
        """ψ must enter :func:`continuous_system` exactly as the elimination assumes."""
        psi = 0.7
        R = R_tank_from_body(psi)
        A, Bp = continuous_system(params, psi, inject)
        if not (np.allclose(A[:12, 12:], E @ R, rtol=0, atol=1e-12)
                and np.allclose(A[12:, :12], params.mass_inv @ R.T @ F, rtol=1e-12, atol=1e-12)
                and np.allclose(Bp[12:, :3], params.mass_inv @ R.T @ K4, rtol=1e-12, atol=1e-12)
                and np.array_equal(A[:12, :12], continuous_system(params, 0.0, inject)[0][:12, :12])
                and np.array_equal(Bp[:12], B[:12])):
            raise RuntimeError("observer: the heading no longer enters continuous_system as _Tustin assumes")

    def step(self, x: Array, y: tuple[float, float, float], tau: list[float], psi: float) -> Array:
        """x⁺ (15,) from x (15,), the held measurement y (tank; zeros when not injected) and τ (body)."""
        xl = x.tolist()
        wu = self.W @ np.array(xl[:12] + list(y))
        q0, q1, q2 = wu[12:].tolist()
        c, s = math.cos(psi), math.sin(psi)
        S = (self.S_map @ np.array([1.0, c, s, c * c, c * s, s * s])).tolist()
        f0, f1, f2 = c * q0 + s * q1 + tau[0], c * q1 - s * q0 + tau[1], q2 + tau[2]  # Rᵀ q + τ
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = self.aMinv
        n0, n1, n2 = _solve3(S, xl[12] + p00 * f0 + p01 * f1 + p02 * f2, xl[13] + p10 * f0 + p11 * f1 + p12 * f2,
                             xl[14] + p20 * f0 + p21 * f1 + p22 * f2)
        z_new = wu[:12] + self.Q2 @ np.array([c * n0 - s * n1, s * n0 + c * n1, n2])
        return np.concatenate((z_new, (2.0 * n0 - xl[12], 2.0 * n1 - xl[13], 2.0 * n2 - xl[14])))


def _solve3(S: list[float], r0: float, r1: float, r2: float) -> tuple[float, float, float]:
    """S⁻¹ r for a 3×3 S (row by row, 9 floats) by Cramer's rule (S is I plus small terms here,
    well conditioned): no LAPACK call, whose first use after an idle 100 ms costs ~0.2 ms here."""
    a, b_, c, d, e, f, g, h, i = S
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g  # cofactors of the first row's entries
    det = a * A + b_ * B + c * C
    x0 = (r0 * A + b_ * (f * r2 - r1 * i) + c * (r1 * h - e * r2)) / det
    x1 = (a * (r1 * i - f * r2) + r0 * B + c * (d * r2 - r1 * g)) / det
    x2 = (a * (e * r2 - r1 * h) + b_ * (r1 * g - d * r2) + r0 * C) / det
    return x0, x1, x2


@functools.lru_cache(maxsize=32)
def _tustin(params: ObserverParams, dt: float, inject: bool) -> _Tustin:
    return _Tustin.build(params, dt, inject)


def _check_dt(dt: float) -> None:
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"observer step dt = {dt!r} s must be finite and > 0")


def step(state: ObserverState, measurement: ObserverInput, dt: float,
         params: ObserverParams) -> tuple[ObserverOutput, ObserverState]:
    """Advance the observer by ``dt`` [s] to the time of ``measurement``.

    Returns (estimates, new state); ``state`` is not changed. See the module docstring for the
    equations (dissertation Eqs. 5.1–5.16 in Fossen's 2021 canonical form).
    """
    _check_dt(dt)
    y = np.asarray(measurement.eta_tank, dtype=float).reshape(3)
    tl = np.asarray(measurement.tau_body, dtype=float).reshape(3).tolist()
    tau_ok = all(math.isfinite(v) for v in tl)
    if not tau_ok:
        tl = [0.0, 0.0, 0.0]
    y0, y1, y2 = y.tolist()
    valid = bool(measurement.valid) and math.isfinite(y0) and math.isfinite(y1) and math.isfinite(y2)
    if not params.enabled:
        return _bypass(state, y, valid, tau_ok, dt, params)
    if not state.initialised:
        if not valid:
            return _output(state, False, tau_ok, np.zeros(3)), state
        z = np.zeros(3)
        new = ObserverState(z, z, np.array([y0, y1, wrap_pi_scalar(y2)]), z, z, initialised=True)
        return _output(new, True, tau_ok, z), new
    x = state.vector() if state.packed is None else state.packed
    psi_total = float(x[8] + x[5])  # η̂_ψ + η̂_w,ψ
    if valid:
        # unwrap the measured heading next to the estimate, so ỹ_ψ is the short way round
        psi_y = psi_total + wrap_pi_scalar(y2 - psi_total)
        x_new = _tustin(params, dt, True).step(x, (y0, y1, psi_y), tl, psi_y)
        xl = x.tolist()
        innovation = np.array([y0 - xl[6] - xl[3], y1 - xl[7] - xl[4], psi_y - xl[8] - xl[5]])
    else:
        x_new = _tustin(params, dt, False).step(x, (0.0, 0.0, 0.0), tl, psi_total)
        innovation = np.zeros(3)
    if not np.isfinite(x_new).all():  # cannot happen with finite inputs; never let it into the state
        raise FloatingPointError(f"observer state became non-finite: {x_new.tolist()}")
    x_new[8] = wrap_pi_scalar(float(x_new[8]))
    new = ObserverState.of_vector(x_new, 0.0 if valid else state.time_since_measurement_s + dt)
    return _output(new, valid, tau_ok, innovation), new


def _bypass(state: ObserverState, y: Array, valid: bool, tau_ok: bool, dt: float,
            params: ObserverParams) -> tuple[ObserverOutput, ObserverState]:
    """Observer off: η̂ = measurement, ν̂ = Rᵀ(ψ)·(first-order low-passed finite difference of η).

    Over a dropout η̂ is dead-reckoned with the last velocity; the first difference after it spans
    the whole gap.
    """
    z = np.zeros(3)
    v = z if state.velocity_tank is None else state.velocity_tank
    if not valid:
        if not state.initialised:
            return _output(state, False, tau_ok, z), state
        eta = state.eta + v * dt
        eta[2] = float(wrap_pi(eta[2]))
        new = ObserverState(z, z, eta, z, state.nu, True, state.time_since_measurement_s + dt, state.last_eta, v)
        return _output(new, False, tau_ok, z), new
    eta = np.array([y[0], y[1], float(wrap_pi(y[2]))])
    if state.last_eta is not None:
        gap = state.time_since_measurement_s + dt
        diff = eta - state.last_eta
        diff[2] = float(wrap_pi(diff[2]))
        alpha = 1.0 - math.exp(-dt / params.bypass_velocity_time_s)
        v = v + alpha * (diff / gap - v)
    nu = R_tank_from_body(float(eta[2])).T @ v
    new = ObserverState(z, z, eta, z, nu, True, 0.0, eta, v)
    return _output(new, True, tau_ok, z), new

