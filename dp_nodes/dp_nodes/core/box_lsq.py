"""Bounded least squares min ‖A k − b‖₂, lo ≤ k ≤ hi, for a handful of unknowns, exactly.

The stand's fixed-angle allocation has three or four unknowns (two azimuths, a tunnel group or
two tunnels) and needs this every 0.1 s tick once a thruster saturates. scipy's ``lsq_linear``
(BVLS) solves it in ~0.2 ms, mostly Python set-up; here every active set is enumerated at
construction instead: each unknown is free, at its lower or at its upper bound (3^m sets, those
with an infinite bound left out), and for each set the free unknowns' least-squares solution is
an affine map k = M b + c, precomputed. A solve evaluates all of them at once and keeps those
that satisfy the KKT conditions (free unknowns within their bounds, the gradient Aᵀ(A k − b)
pointing out of the box at bounded ones); the problem is convex, so any of them is optimal and
the one with the least residual is returned.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Largest number of unknowns enumerated (3^4 = 81 active sets).
MAX_UNKNOWNS = 4


class BoxLeastSquares:
    """min ‖A k − b‖₂ subject to lo ≤ k ≤ hi for a fixed A (n×m, m ≤ MAX_UNKNOWNS) and bounds."""

    def __init__(self, a: Array, lo: Array, hi: Array) -> None:
        a = np.asarray(a, dtype=float)
        n, m = a.shape
        if m > MAX_UNKNOWNS:
            raise ValueError(f"BoxLeastSquares: {m} unknowns, at most {MAX_UNKNOWNS} are enumerated")
        self.a, self.lo, self.hi = a, np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        maps, offsets, states = [], [], []
        for state in itertools.product((0, -1, 1), repeat=m):  # 0 free, −1 at lo, +1 at hi
            st = np.array(state)
            if np.any(np.isinf(np.where(st < 0, self.lo, np.where(st > 0, self.hi, 0.0)))):
                continue
            fixed = np.where(st < 0, self.lo, np.where(st > 0, self.hi, 0.0))
            free = st == 0
            pinv = np.linalg.pinv(a[:, free]) if free.any() else np.zeros((0, n))
            mapping = np.zeros((m, n))
            mapping[free] = pinv
            offset = fixed.copy()
            offset[free] = -pinv @ (a @ fixed)
            maps.append(mapping)
            offsets.append(offset)
            states.append(st)
        self._maps = np.stack(maps)  # (S, m, n)
        self._offsets = np.stack(offsets)  # (S, m)
        self._states = np.stack(states)  # (S, m)
        scale = np.abs(np.where(np.isfinite(self.lo), self.lo, 0.0)) + np.abs(np.where(np.isfinite(self.hi), self.hi, 0.0))
        self._tol = 1e-9 * np.maximum(scale, 1.0)
        self._lo_tol, self._hi_tol = self.lo - self._tol, self.hi + self._tol
        self._ata = a.T @ a
        self._a_max = float(np.abs(a).max())
        # every KKT condition of every set as one affine map of b, "value ≤ threshold":
        # −k ≤ −lo, k ≤ hi, state·∇ ≤ gtol (∇ = AᵀA k − Aᵀb; zero rows for the free unknowns)
        grad_maps = np.einsum("ij,sjn->sin", self._ata, self._maps) - a.T
        grad_offsets = self._offsets @ self._ata.T
        st = self._states[:, :, None]
        self._kkt_maps = np.concatenate([-self._maps, self._maps, st * grad_maps], axis=1)  # (S, 3m, n)
        self._kkt_offsets = np.concatenate([-self._offsets, self._offsets, self._states * grad_offsets], axis=1)
        self._kkt_limits = np.concatenate([np.broadcast_to(-self._lo_tol, (len(states), m)),
                                           np.broadcast_to(self._hi_tol, (len(states), m)),
                                           np.zeros((len(states), m))], axis=1)
        self._m = m

    def solve(self, b: Array) -> Array | None:
        """The optimal k, or None when round-off leaves no active set satisfying the KKT
        conditions (the caller then falls back to a general solver)."""
        b = np.asarray(b, dtype=float)
        v = self._kkt_maps @ b
        v += self._kkt_offsets  # (S, 3m): [−k, k, state·∇]
        m = self._m
        # free unknowns inside the box; at lo the gradient must not point down into it (≥ 0), at hi not up (≤ 0)
        v[:, 2 * m:] -= 1e-9 * (max(abs(x) for x in b.tolist()) + 1.0) * self._a_max
        k = v[(v <= self._kkt_limits).all(axis=1), m:2 * m]
        if len(k) == 0:
            return None
        if len(k) > 1:
            r = k @ self.a.T - b
            k = k[(r * r).sum(axis=1).argmin()]
        else:
            k = k[0]
        return np.minimum(np.maximum(k, self.lo), self.hi)
