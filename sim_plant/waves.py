"""Waves: JONSWAP sea, wave-load tables (RAO and QTF diagonal), and the seeded wave excitation.

Wave loads follow the dissertation §3.4.3, Eqs. (3.12)–(3.14) (Fossen 2021, §10.2): a long-crested
sea is a sum of N harmonic components with amplitudes a_k = √(2 S(ω_k) Δω) and seeded random
phases ε_k; the first-order force is the sum of the components through the force RAO, and the
second-order drift is the QTF diagonal D(ω) (mean drift per amplitude²). The dissertation kept
only the mean drift, Eq. (3.13); the slowly varying part here uses Newman's approximation
T_jk ≈ (D(ω_j) + D(ω_k))/2 of the difference-frequency QTF, which gives, exactly,

    F_d(t) = Re[ w(t) · conj ζ(t) ],  ζ(t) = Σ_k a_k e^{iθ_k(t)},  w(t) = Σ_k a_k D(ω_k) e^{iθ_k(t)}

(θ_k = ω_k t + ε_k − k_k e·p), whose mean is Σ a_k² D(ω_k) — Eq. (3.13) — and whose remainder is
the slowly varying drift (difference frequencies only; no sum-frequency terms).

Conventions: wave-load tables are in the body frame at the body origin, at the vessel's scale,
on directions α = where the waves come **from**, clockwise from the bow (DNV), and phases are
relative to the wave elevation at the body origin: F(t) = Re(H(ω, α)·a·e^{iωt}) for a wave
η(t) = a·cos(ωt) there. Deep water (ω² = g k) throughout.

Speed: :class:`WaveExcitation` precomputes the first-order force and the slowly varying drift
per **tabulated direction** on the simulator's half-step grid, in blocks of samples (each block
and direction computed when first needed); the simulator interpolates linearly in the relative
direction at run time, which equals a linear interpolation of the RAO/QTF in direction because
the sums are linear in them.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.dnv_tables import G_M_S2, RHO_SEA_KG_M3
from static_tool.loads import wave_drift_load_l1
from static_tool.vessel import Vessel

from .environment import WaveSpec

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]
TWO_PI = 2.0 * math.pi


def jonswap_spectrum(omega_rad_s: ArrayLike, hs_m: float, tp_s: float, gamma: float) -> Array:
    """JONSWAP wave spectrum S(ω) [m²·s/rad], DNV-RP-C205 (2021) §3.5.5.

    S(ω) = A_γ · (5/16) Hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω/ω_p)⁻⁴) · γ^exp(−(ω−ω_p)²/(2σ²ω_p²)),
    A_γ = 1 − 0.287 ln γ, σ = 0.07 for ω ≤ ω_p and 0.09 above, ω_p = 2π/Tp. γ = 1 is the
    Pierson–Moskowitz spectrum. Zero at ω ≤ 0.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    wp = TWO_PI / tp_s
    out = np.zeros_like(w)
    pos = w > 0.0
    wq = w[pos]
    sigma = np.where(wq <= wp, 0.07, 0.09)
    pm = 5.0 / 16.0 * hs_m**2 * wp**4 * wq**-5.0 * np.exp(-1.25 * (wq / wp) ** -4.0)
    peak = gamma ** np.exp(-0.5 * ((wq - wp) / (sigma * wp)) ** 2)
    out[pos] = (1.0 - 0.287 * math.log(gamma)) * pm * peak
    return out


# --------------------------------------------------------------------------------------------
# Wave-load tables


@dataclass(frozen=True)
class WaveLoadTable:
    """First-order force RAOs and mean-drift coefficients of a vessel (see module conventions).

    Attributes
    ----------
    frequencies_rad_s
        (n_f,) ascending wave frequencies [rad/s].
    directions_rad
        (n_d,) uniformly spaced, ascending from 0, covering the circle: coming from, clockwise
        from the bow [rad].
    rao
        (n_d, n_f, 3) complex first-order force RAO [N/m, N/m, N·m/m], body frame, body origin.
    drift
        (n_d, n_f, 3) mean drift per amplitude² [N/m², N/m², N·m/m²] (the QTF diagonal).
    """

    frequencies_rad_s: Array
    directions_rad: Array
    rao: CArray
    drift: Array
    source: str

    def __post_init__(self) -> None:
        n_d, n_f = len(self.directions_rad), len(self.frequencies_rad_s)
        if self.rao.shape != (n_d, n_f, 3) or self.drift.shape != (n_d, n_f, 3):
            raise ValueError(f"{self.source}: RAO/drift shapes {self.rao.shape}, {self.drift.shape} != {(n_d, n_f, 3)}")
        step = TWO_PI / n_d
        if abs(self.directions_rad[0]) > 1e-9 or not np.allclose(np.diff(self.directions_rad), step, atol=1e-9):
            raise ValueError(f"{self.source}: directions must be uniform from 0 over the full circle "
                             f"(got {np.rad2deg(self.directions_rad).round(3).tolist()} deg)")
        if np.any(np.diff(self.frequencies_rad_s) <= 0):
            raise ValueError(f"{self.source}: frequencies must rise strictly")

    def at_frequencies(self, omega_rad_s: ArrayLike) -> tuple[CArray, Array]:
        """(RAO, drift) at the given frequencies, each (n_d, n_ω, 3).

        Linear in amplitude and in unwrapped phase for the RAO (phases turn fast with ω, and a
        linear complex interpolation would shrink the amplitude between nodes), linear for the
        drift; held at the end values outside the tabulated range.
        """
        w = np.asarray(omega_rad_s, dtype=float)
        f = self.frequencies_rad_s
        amp = np.abs(self.rao)
        phase = np.unwrap(np.angle(self.rao), axis=1)
        n_d = len(self.directions_rad)
        rao = np.empty((n_d, len(w), 3), dtype=complex)
        drift = np.empty((n_d, len(w), 3))
        for d in range(n_d):
            for m in range(3):
                a = np.interp(w, f, amp[d, :, m])
                p = np.interp(w, f, phase[d, :, m])
                rao[d, :, m] = a * np.exp(1j * p)
                drift[d, :, m] = np.interp(w, f, self.drift[d, :, m])
        return rao, drift


def froude_scale(table: WaveLoadTable, length_ratio: float, density_ratio: float) -> WaveLoadTable:
    """The table of a geometrically similar vessel, Froude scaling.

    ``length_ratio`` s = L_new / L_old (1/36 from full scale to the 1:36 model) and
    ``density_ratio`` = ρ_new / ρ_old. Frequency ·s^−½; per-amplitude first-order force ·s²,
    moment ·s³; per-amplitude² drift force ·s, moment ·s²; all loads ·density ratio.
    """
    s, q = float(length_ratio), float(density_ratio)
    f1 = np.array([s**2, s**2, s**3]) * q
    f2 = np.array([s, s, s**2]) * q
    return replace(
        table,
        frequencies_rad_s=table.frequencies_rad_s / math.sqrt(s),
        rao=table.rao * f1,
        drift=table.drift * f2,
    )


def _sinc(u: Array) -> Array:
    return np.sinc(u / math.pi)


def _dsinc(u: Array) -> Array:
    """d/du (sin u / u), with its limit 0 at u = 0."""
    safe = np.where(np.abs(u) < 1e-6, 1.0, u)
    return np.where(np.abs(u) < 1e-6, -u / 3.0, (safe * np.cos(safe) - np.sin(safe)) / safe**2)


def parametric_wave_table(vessel: Vessel, *, n_frequencies: int = 60, n_directions: int = 36) -> WaveLoadTable:
    """A wave-load table from the hull particulars alone, for a vessel without a radiation/diffraction run.

    First order: Froude–Krylov force and moment on a box of Lpp × B × T in deep water (closed
    form: F = iρg(1 − e^{−kT})/k · k·e · I_x I_y with I = ∫e^{−ik·x} over the box's length and
    breadth; no diffraction, so short-wave forces are underestimated). Drift: the DNV-ST-0111
    Level 1 mean drift (§3.7, static_tool.loads) read as a regular-wave coefficient,
    D(ω, α) = 8·F_L1(Hs = 1 m, Tp = 2π/ω, α), so a narrow-band sea of Hs reproduces the Level 1
    value (F = D·Hs²/8). Computed at full scale and Froude-scaled to the vessel. Both are
    crude; prefer an Aqwa (or similar) table.
    """
    fs = vessel.full_scale()
    hull = fs.hull
    omega = np.linspace(0.15, 2.5, n_frequencies)
    alpha = np.arange(n_directions) * TWO_PI / n_directions
    theta = math.pi - alpha                            # travel direction, CCW from +x
    k = omega**2 / G_M_S2
    kx = np.cos(theta)[:, None] * k[None, :]
    ky = np.sin(theta)[:, None] * k[None, :]
    L, B, T = hull.lpp_m, hull.breadth_m, hull.draft_m
    depth = (1.0 - np.exp(-k * T)) / k
    ix = L * _sinc(kx * L / 2.0)
    iy = B * _sinc(ky * B / 2.0)
    jx = 1j * L * L / 2.0 * _dsinc(kx * L / 2.0)     # ∫ x e^{−i kx x} dx
    jy = 1j * B * B / 2.0 * _dsinc(ky * B / 2.0)
    c = 1j * RHO_SEA_KG_M3 * G_M_S2 * depth[None, :]
    rao = np.stack([c * kx * ix * iy, c * ky * ix * iy, c * (ky * jx * iy - kx * ix * jy)], axis=-1)
    drift = np.empty((n_directions, n_frequencies, 3))
    for j, w in enumerate(omega):
        drift[:, j, :] = 8.0 * wave_drift_load_l1(hull, 1.0, TWO_PI / w, alpha)
    full = WaveLoadTable(omega, alpha, rao, drift, f"parametric (box Froude-Krylov + DNV L1 drift) for {vessel.name}")
    return froude_scale(full, 1.0 / vessel.scale, vessel.water_density_kg_m3 / RHO_SEA_KG_M3)


# --------------------------------------------------------------------------------------------
# Sea state realisation


@dataclass(frozen=True)
class WaveComponents:
    """A seeded long-crested realisation: η(p, t) = Σ a_k cos(ω_k t − k_k e·p + ε_k).

    ``p`` is a tank position [m]; ``e`` = (cos χ, sin χ) with χ the direction the waves travel
    **to**, counter-clockwise from tank +x [rad]; t is absolute simulation time [s].
    """

    omega_rad_s: Array
    amplitude_m: Array
    phase_rad: Array
    wavenumber_rad_m: Array
    going_to_rad: float

    @property
    def variance_m2(self) -> float:
        """Σ a_k²/2, the realisation's elevation variance (its m0) [m²]."""
        return float(0.5 * np.sum(self.amplitude_m**2))


def wave_components(spec: WaveSpec) -> WaveComponents:
    """Components of the sea state ``spec``, deterministic to the bit for a seed.

    JONSWAP: N bins of equal width Δω over [ω_min, ω_max]; one frequency drawn uniformly in
    each bin (so the record does not repeat with period 2π/Δω), a_k = √(2 S(ω_k) Δω), phases
    uniform in [−π, π). Regular: one component of amplitude Hs/2 (H = ``hs_m``) at 2π/Tp.
    The random numbers come from ``numpy.random.default_rng(seed)`` (PCG64): bin offsets
    first, then phases.
    """
    rng = np.random.default_rng(spec.seed)
    going_to = spec.going_to_rad
    if spec.spectrum == "regular":
        w = np.array([TWO_PI / spec.tp_s])
        a = np.array([0.5 * spec.hs_m])
        eps = rng.uniform(-math.pi, math.pi, 1)
    else:
        n = spec.n_components
        w_min, w_max = spec.omega_range_rad_s
        dw = (w_max - w_min) / n
        w = w_min + (np.arange(n) + rng.random(n)) * dw
        a = np.sqrt(2.0 * jonswap_spectrum(w, spec.hs_m, spec.tp_s, spec.gamma) * dw)
        eps = rng.uniform(-math.pi, math.pi, n)
    return WaveComponents(w, a, eps, w**2 / G_M_S2, going_to)


def wave_elevation(components: WaveComponents, position_m: ArrayLike, t_s: ArrayLike) -> Array:
    """Elevation η at a tank position for times ``t_s`` [m] (direct sum; for checks and plots)."""
    p = np.asarray(position_m, dtype=float)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    c = components
    proj = math.cos(c.going_to_rad) * p[0] + math.sin(c.going_to_rad) * p[1]
    arg = np.outer(t, c.omega_rad_s) + (c.phase_rad - c.wavenumber_rad_m * proj)
    return np.asarray(np.cos(arg) @ c.amplitude_m, dtype=float)


class _Block:
    """One block of samples: loads per direction (filled per direction and chunk on demand) and the probe."""

    __slots__ = ("data", "done", "z", "zeta_re", "zeta_im", "probe", "pairs")

    def __init__(self, n: int, n_d: int, n_chunks: int) -> None:
        self.data = np.zeros((n, n_d + 1, 9))
        self.done = [[False] * n_chunks for _ in range(n_d + 1)]  # [direction][chunk]
        self.pairs: dict[tuple[int, int], list[list[float]]] = {}  # (d, chunk) -> per sample the totals at d, d + 1
        self.z = np.empty((n, 0))
        self.zeta_re = np.empty(0)
        self.zeta_im = np.empty(0)
        self.probe = np.empty(0)


class WaveExcitation:
    """Seeded wave loads for every tabulated direction on the half-step grid t0 + j·h.

    Sample ``j`` holds, per tabulated direction d (plus a copy of direction 0 at index n_d, so
    that d and d + 1 are always adjacent), the first-order force F1 = Re(Σ z_k H_d(ω_k)), the
    slowly varying drift F2 = Re(w_d conj ζ) − mean_d, with z_k = a_k e^{i(ω_k t − k_k e·p_ref + ε_k)},
    and their weighted total k_1·F1 + k_m·mean_d + k_s·F2 (``weights``: which effects are on);
    plus the elevation at the wave probe. ``p_ref`` is the fixed tank point where the vessel's loads
    are evaluated (its initial position): excursions of the vessel do not shift the wave phase
    it sees — usual for precomputed excitation and immaterial to the loads' statistics.

    The components z of a block of :attr:`BLOCK` samples are computed on first use; the loads of
    one direction in chunks of :attr:`CHUNK` samples, when the vessel's heading needs them (a
    vessel holding its heading needs two directions; one that turns sweeps through several
    within a block, each for a short while). The last :attr:`KEEP` blocks are memoised. Every
    value is a function of its block, chunk and direction alone, computed with the same array
    shapes whatever was asked before, so results do not depend on the order of requests
    (bit-reproducible lockstep, restarts and state restores).
    """

    BLOCK = 1024
    CHUNK = 128
    KEEP = 4

    def __init__(
        self,
        components: WaveComponents,
        table: WaveLoadTable,
        *,
        reference_m: tuple[float, float],
        probe_m: tuple[float, float],
        t0_s: float,
        half_step_s: float,
        weights: tuple[float, float, float] = (1.0, 1.0, 1.0),
    ) -> None:
        c = components
        self.weights = weights
        self.components = c
        self.n_directions = n_d = len(table.directions_rad)
        self.direction_step_rad = TWO_PI / n_d
        self.t0_s = float(t0_s)
        self.h_s = float(half_step_s)
        if self.BLOCK % self.CHUNK:
            raise ValueError(f"WaveExcitation.BLOCK ({self.BLOCK}) must be a multiple of CHUNK ({self.CHUNK})")
        self.n_chunks = self.BLOCK // self.CHUNK
        e = (math.cos(c.going_to_rad), math.sin(c.going_to_rad))
        proj_ref = e[0] * reference_m[0] + e[1] * reference_m[1]
        proj_probe = e[0] * probe_m[0] + e[1] * probe_m[1]
        self._phase0 = c.phase_rad - c.wavenumber_rad_m * proj_ref
        probe = np.exp(-1j * c.wavenumber_rad_m * (proj_probe - proj_ref))
        n = len(c.omega_rad_s)
        # z is kept as its complex values viewed as floats, [Re z_0, Im z_0, Re z_1, …] per sample:
        # even rows of these matrices weight Re z_k, odd rows Im z_k.
        # z @ columns = [Re(z g) at the probe, Re ζ, Im ζ]
        self._sums = np.zeros((2 * n, 3))
        self._sums[0::2, 0], self._sums[1::2, 0] = probe.real, -probe.imag
        self._sums[0::2, 1] = 1.0
        self._sums[1::2, 2] = 1.0
        rao, drift = table.at_frequencies(c.omega_rad_s)
        # per direction, z @ W_d = [Re(z H_d) (3), Re(z D_d) (3), Im(z D_d) (3)]
        self._weights = []
        for d in range(n_d):
            w = np.zeros((2 * n, 9))
            w[0::2, 0:3] = rao[d].real
            w[1::2, 0:3] = -rao[d].imag
            w[0::2, 3:6] = drift[d]
            w[1::2, 6:9] = drift[d]
            self._weights.append(w)
        mean = np.einsum("k,dkm->dm", c.amplitude_m**2, drift)
        self.mean_drift = np.vstack([mean, mean[:1]])                  # (n_d + 1, 3)
        self._mean_rows = [row.tolist() for row in self.mean_drift]
        j = np.arange(self.BLOCK)
        self._rot = np.exp(1j * np.outer(j * self.h_s, c.omega_rad_s))  # e^{iω_k j h}
        self._blocks: OrderedDict[int, _Block] = OrderedDict()

    def _new_block(self, b: int) -> _Block:
        c = self.components
        t_start = self.t0_s + b * self.BLOCK * self.h_s
        z = self._rot * (c.amplitude_m * np.exp(1j * (c.omega_rad_s * t_start + self._phase0)))
        blk = _Block(self.BLOCK, self.n_directions, self.n_chunks)
        blk.z = z.view(np.float64)  # (BLOCK, 2n): Re, Im interleaved, no copy
        sums = blk.z @ self._sums
        blk.probe, blk.zeta_re, blk.zeta_im = (np.ascontiguousarray(col) for col in sums.T)
        self._blocks[b] = blk
        if len(self._blocks) > self.KEEP:
            self._blocks.popitem(last=False)
        return blk

    def _fill(self, blk: _Block, d: int, chunk: int) -> None:
        n_d = self.n_directions
        dd = 0 if d == n_d else d
        rows = slice(chunk * self.CHUNK, (chunk + 1) * self.CHUNK)
        out = blk.z[rows] @ self._weights[dd]
        slow = (out[:, 3:6] * blk.zeta_re[rows, None] + out[:, 6:9] * blk.zeta_im[rows, None]
                - self.mean_drift[dd])
        k1, km, ks = self.weights
        total = k1 * out[:, 0:3] + ks * slow + km * self.mean_drift[dd]
        for row in ((dd, n_d) if dd == 0 else (dd,)):
            blk.data[rows, row, 0:3] = total
            blk.data[rows, row, 3:6] = out[:, 0:3]
            blk.data[rows, row, 6:9] = slow
            blk.done[row][chunk] = True

    def _get(self, b: int) -> _Block:
        blk = self._blocks.get(b)
        if blk is None:
            return self._new_block(b)
        self._blocks.move_to_end(b)
        return blk

    def _ready(self, j: int, d: int) -> tuple[_Block, int]:
        b, i = divmod(j, self.BLOCK)
        chunk = i // self.CHUNK
        blk = self._get(b)
        for dd in (d, d + 1):
            if not blk.done[dd][chunk]:
                self._fill(blk, dd, chunk)
        return blk, i

    def pair(self, j: int, d: int) -> list[float]:
        """Sample ``j``: the weighted total load at directions d and d + 1 (6 floats)."""
        b, i = divmod(j, self.BLOCK)
        chunk, k = divmod(i, self.CHUNK)
        blk = self._blocks.get(b)
        rows = None if blk is None else blk.pairs.get((d, chunk))
        if rows is None:  # the heading stays near one direction pair: one conversion per chunk, not per sample
            blk, _ = self._ready(j, d)
            start = chunk * self.CHUNK
            rows = blk.pairs[d, chunk] = blk.data[start:start + self.CHUNK, d:d + 2, 0:3].reshape(self.CHUNK, 6).tolist()
        return rows[k]

    def parts_pair(self, j: int, d: int) -> list[float]:
        """Sample ``j`` at directions d and d + 1: [total, first order, slow drift] (2 × 9 floats)."""
        blk, i = self._ready(j, d)
        return blk.data[i, d:d + 2].ravel().tolist()

    def mean_pair(self, d: int) -> tuple[list[float], list[float]]:
        """Mean drift at directions d and d + 1."""
        return self._mean_rows[d], self._mean_rows[d + 1]

    def probe_elevation(self, j: int) -> float:
        """Wave elevation at the probe at sample ``j`` [m]."""
        b, i = divmod(j, self.BLOCK)
        return float(self._get(b).probe[i])

    def series(self, j0: int, j1: int) -> tuple[Array, Array]:
        """Samples j0 ≤ j < j1 of every direction (for checks): ((n, n_d + 1, 9) [total, first
        order, slow drift], (n,) probe elevation)."""
        datas, probes = [], []
        for b in range(j0 // self.BLOCK, (j1 - 1) // self.BLOCK + 1):
            blk = self._get(b)
            for d in range(self.n_directions + 1):
                for chunk in range(self.n_chunks):
                    if not blk.done[d][chunk]:
                        self._fill(blk, d, chunk)
            datas.append(blk.data.copy())
            probes.append(blk.probe.copy())
        off = (j0 // self.BLOCK) * self.BLOCK
        return np.concatenate(datas)[j0 - off:j1 - off], np.concatenate(probes)[j0 - off:j1 - off]
