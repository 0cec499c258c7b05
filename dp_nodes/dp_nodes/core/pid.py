"""MIMO PID DP controller (dissertation §5.3.1, Eq. 5.17) with anti-windup and reference smoothing.

Canonical form (Fossen 2021 Ch. 12), one sign convention, all gains positive::

    e   = η̂ − η_ref                    tank frame, heading error wrapped onto (−π, π]
    z   = ∫ e dt                        tank frame
    τ   = −Rᵀ(ψ̂) (Kp e + Ki z) − Kd ν̂   body frame [N, N, N·m]

The dissertation prints Eq. (5.17) with Δη = η_ref − η̂ and "+ K_D ν̂", i.e. the minus signs folded
into the error and into a negative K_D; the law is the same.

Anti-windup: conditional integration against a per-axis force saturation in the body frame (a
configured limit, or per call the allocator's reported capacity). On a saturated body axis the
integrator is not advanced in the direction that drives that axis further into saturation, and
the integral force Rᵀ Ki z is clamped to the saturation on every axis. Reference changes: the
reference in use moves towards the commanded one at most ``reference_rate`` per axis (heading the
short way round); with the default (no limit) a step is taken at once. Kd acts on ν̂, not on ė, so
a reference step gives no derivative kick.

Prototype gains (msv_1to36.md: "PID gains per axis (X, Y, ψ) [80, 70, 0.3], [80, 100, 0.3],
[80, 100, 0.1]"). Our reading: one bracket per axis, ordered [Kp, Kd, Ki]. The literal order
[Kp, Ki, Kd] fails Routh–Hurwitz for the 1:36 model (M s³ + (d + Kd) s² + Kp s + Ki needs
(d + Kd) Kp > M Ki: 1.8·80 = 141 ≪ 252·70 = 17 640 in surge); [Kp, Kd, Ki] gives damping ratios
0.25 / 0.28 / 0.41, undamped periods 11 / 14 / 10 s and integral times 270 / 270 / 800 s, a
plausible model-scale DP tuning. Units: Kp [N/m, N/m, N·m/rad], Kd [N·s/m, N·s/m, N·m·s/rad],
Ki [N/(m·s), N/(m·s), N·m/(rad·s)].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.kinematics import wrap_pi_scalar

from .arrays import frozen

Array = NDArray[np.float64]

PROTOTYPE_KP = (80.0, 80.0, 80.0)
PROTOTYPE_KD = (70.0, 100.0, 100.0)
PROTOTYPE_KI = (0.3, 0.3, 0.1)

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class PidParams:
    """Gains (diagonals, tank axes x, y, ψ for Kp and Ki, body axes for Kd), the body-frame force
    saturation ``tau_max_body`` [N, N, N·m] (inf = none) and the reference rate limit
    ``reference_rate`` [m/s, m/s, rad/s] (inf = none)."""

    Kp: Array
    Ki: Array
    Kd: Array
    tau_max_body: Array = field(default_factory=lambda: np.full(3, math.inf))
    reference_rate: Array = field(default_factory=lambda: np.full(3, math.inf))
    #: the same as floats for :func:`step`: Kp, Ki, Kd, 1/Ki (0 where Ki = 0), saturation, reference rate
    floats: tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki", "Kd", "tau_max_body", "reference_rate"):
            a = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (3,))
            if np.any(np.isnan(a)) or np.any(a < 0.0):
                raise ValueError(f"PID {name} = {a.tolist()} must be >= 0 (one sign convention: see pid.py)")
            object.__setattr__(self, name, frozen(a))
        ki = self.Ki.tolist()
        object.__setattr__(self, "floats", (tuple(self.Kp.tolist()), tuple(ki), tuple(self.Kd.tolist()),
                                            tuple(1.0 / k if k > 0.0 else 0.0 for k in ki),
                                            tuple(self.tau_max_body.tolist()), tuple(self.reference_rate.tolist())))

    @classmethod
    def prototype(cls, **overrides: ArrayLike) -> PidParams:
        """The prototype simulator's gains in our [Kp, Kd, Ki] reading (module docstring)."""
        base: dict[str, ArrayLike] = dict(Kp=PROTOTYPE_KP, Ki=PROTOTYPE_KI, Kd=PROTOTYPE_KD)
        base.update(overrides)
        return cls(**base)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class PidState:
    """Integral of the tank-frame error ``integral`` [m·s, m·s, rad·s] and the reference in use
    (None before the first step: the first commanded reference is taken as it is)."""

    integral: Array
    eta_ref_tank: Array | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "integral", frozen(self.integral))
        if self.eta_ref_tank is not None:
            object.__setattr__(self, "eta_ref_tank", frozen(self.eta_ref_tank))

    @classmethod
    def initial(cls) -> PidState:
        return cls(np.zeros(3))


@dataclass(frozen=True, eq=False)
class PidInput:
    """Estimated pose (tank) and velocity (body), the commanded reference (tank), and optionally
    this tick's body-frame force saturation [N, N, N·m] (e.g. from the allocator); None uses
    :attr:`PidParams.tau_max_body`."""

    eta_hat_tank: Array
    nu_hat_body: Array
    eta_ref_tank: Array
    tau_max_body: Array | None = None


@dataclass(frozen=True, eq=False)
class PidOutput:
    """Saturated body force ``tau_body`` [N, N, N·m], the law's value before saturation, the error
    e (tank), the reference used (after rate limiting), the per-axis saturation flags and the
    integral force −Rᵀ Ki z (body)."""

    tau_body: Array
    tau_unsaturated_body: Array
    error_tank: Array
    eta_ref_tank: Array
    saturated: tuple[bool, bool, bool]
    integral_force_body: Array


def _three(a: ArrayLike) -> Vec3:
    x, y, z = np.asarray(a, dtype=float).reshape(3).tolist()
    return x, y, z


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x  # NaN passes, as with np.clip


def _sign(x: float) -> int:
    return (x > 0.0) - (x < 0.0)


def _smoothed_reference(previous: Vec3 | None, target: Vec3, rate: Vec3, dt: float) -> Vec3:
    if previous is None:
        out = target
    else:
        delta = (target[0] - previous[0], target[1] - previous[1], wrap_pi_scalar(target[2] - previous[2]))
        out = tuple(p + _clip(d, -r * dt, r * dt) for p, d, r in zip(previous, delta, rate))  # type: ignore[assignment]
    return out[0], out[1], wrap_pi_scalar(out[2])


def _minus_rt(c: float, s: float, v0: float, v1: float, v2: float) -> Vec3:
    """−Rᵀ(ψ) v: tank → body."""
    return -(c * v0 + s * v1), -(-s * v0 + c * v1), -v2


def _minus_r(c: float, s: float, v0: float, v1: float, v2: float) -> Vec3:
    """−R(ψ) v: body → tank."""
    return -(c * v0 - s * v1), -(s * v0 + c * v1), -v2


def step(state: PidState, measurement: PidInput, dt: float, params: PidParams) -> tuple[PidOutput, PidState]:
    """One controller tick of ``dt`` [s]: Eq. (5.17) in canonical form (module docstring).

    Returns (output, new state); ``state`` is not changed. The 3-vectors are handled as Python
    floats, written out per axis: a tick is a few dozen flops, which numpy's (or even a list
    comprehension's) per-call cost would multiply by ten.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"PID step dt = {dt!r} s must be finite and > 0")
    eta, nu = _three(measurement.eta_hat_tank), _three(measurement.nu_hat_body)
    (kp0, kp1, kp2), (ki0, ki1, ki2), (kd0, kd1, kd2), (iv0, iv1, iv2), limit, rate = params.floats
    if measurement.tau_max_body is not None:
        limit = tuple(abs(v) for v in _three(measurement.tau_max_body))  # type: ignore[assignment]
    l0, l1, l2 = limit
    previous = None if state.eta_ref_tank is None else _three(state.eta_ref_tank)
    ref = _smoothed_reference(previous, _three(measurement.eta_ref_tank), rate, dt)
    e0, e1, e2 = eta[0] - ref[0], eta[1] - ref[1], wrap_pi_scalar(eta[2] - ref[2])
    c, s = math.cos(eta[2]), math.sin(eta[2])
    n0, n1, n2 = nu
    p0, p1, p2 = _minus_rt(c, s, kp0 * e0, kp1 * e1, kp2 * e2)
    z0, z1, z2 = state.integral.tolist()
    # the law with the trial integral z + e dt
    f0, f1, f2 = _minus_rt(c, s, ki0 * (z0 + e0 * dt), ki1 * (z1 + e1 * dt), ki2 * (z2 + e2 * dt))
    t0, t1, t2 = p0 + f0 - kd0 * n0, p1 + f1 - kd1 * n1, p2 + f2 - kd2 * n2
    # conditional integration: drop the body-frame part of this step's integral increment that
    # pushes an already saturated axis further out
    d0, d1, d2 = _minus_rt(c, s, ki0 * e0 * dt, ki1 * e1 * dt, ki2 * e2 * dt)
    if abs(t0) > l0 and _sign(d0) == _sign(t0):
        d0 = 0.0
    if abs(t1) > l1 and _sign(d1) == _sign(t1):
        d1 = 0.0
    if abs(t2) > l2 and _sign(d2) == _sign(t2):
        d2 = 0.0
    b0, b1, b2 = _minus_r(c, s, d0, d1, d2)
    z0, z1, z2 = z0 + iv0 * b0, z1 + iv1 * b1, z2 + iv2 * b2
    # and never more integral force than the saturation on any body axis
    f0, f1, f2 = _minus_rt(c, s, ki0 * z0, ki1 * z1, ki2 * z2)
    b0, b1, b2 = _minus_r(c, s, _clip(f0, -l0, l0), _clip(f1, -l1, l1), _clip(f2, -l2, l2))
    z0 = iv0 * b0 if ki0 > 0.0 else 0.0
    z1 = iv1 * b1 if ki1 > 0.0 else 0.0
    z2 = iv2 * b2 if ki2 > 0.0 else 0.0
    f0, f1, f2 = _minus_rt(c, s, ki0 * z0, ki1 * z1, ki2 * z2)
    t0, t1, t2 = p0 + f0 - kd0 * n0, p1 + f1 - kd1 * n1, p2 + f2 - kd2 * n2
    out = PidOutput(np.array((_clip(t0, -l0, l0), _clip(t1, -l1, l1), _clip(t2, -l2, l2))), np.array((t0, t1, t2)),
                    np.array((e0, e1, e2)), np.array(ref), (abs(t0) > l0, abs(t1) > l1, abs(t2) > l2),
                    np.array((f0, f1, f2)))
    return out, PidState(np.array((z0, z1, z2)), np.array(ref))
