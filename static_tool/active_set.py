"""An exact primal active-set solver for the small dense QPs of the allocation's refinement and
of its exact settlement of a zone combination (QpAllocator._settle_exact).

    min ½ pᵀHp + gᵀp   subject to   A_eq p = 0,   A_in p ≤ b   (b ≥ 0: p = 0 is feasible)

with H symmetric positive definite (a few thrusters: 2N ≤ 16 unknowns, a few dozen rows). This is
Nocedal & Wright, *Numerical Optimization* (2nd ed.), Algorithm 16.3: a working set W of
inequality rows held as equalities; each iteration solves the equality-constrained QP on W
(its KKT system, Eq. 16.39), then either moves to its solution, or stops at the first row that
blocks the way (Eq. 16.41) and adds it, or, at the working set's own optimum, drops the row of
the most negative multiplier (Eq. 16.42). At a point where no multiplier is negative the KKT
conditions of the whole QP hold, so the answer is its exact minimiser (H > 0: the only one).

Why not OSQP here: each refinement step changes H, so OSQP must refactorise for every new P, and
it ends at its ADMM tolerance; the refinement needs several steps, each an exact answer. The
working set of one step is a good start for the next, so most steps take one to three KKT solves
of a (2N + 3 + |E| + |W|)-square system.

Degenerate working sets (linearly dependent rows, e.g. a zone vertex and a tunnel's axis rows)
make the KKT matrix singular; it is solved by least squares, which gives the minimum-norm
multipliers. Cycling is bounded by ``max_iter``; the caller treats ``converged = False`` as "no
exact answer" and keeps its previous point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Step length below which p is at the working set's optimum (the unknowns are O(1): scaled).
STEP_TOL = 1e-12
#: Multiplier accepted as non-negative (relative to the largest one).
MULTIPLIER_TOL = 1e-10
#: Row movement a^T s treated as zero in the ratio test.
RATIO_TOL = 1e-14
#: Slack b_i up to which a row of the given working set counts as active at p = 0.
ACTIVE_TOL = 1e-12


@dataclass(frozen=True)
class ActiveSetResult:
    """``p`` the step, ``working`` the inequality rows held as equalities at the end (row indices
    into A_in), ``converged`` whether the KKT conditions hold, ``iterations`` KKT solves."""

    p: Array
    working: tuple[int, ...]
    converged: bool
    iterations: int


def solve_qp(h: Array, g: Array, a_eq: Array, a_in: Array, b: Array, working: Sequence[int] = (),
             max_iter: int = 60) -> ActiveSetResult:
    """The exact minimiser of the QP in the module doc, from p = 0 and the working set ``working``
    (only its rows with b ≤ ACTIVE_TOL are kept: they must hold as equalities at p = 0)."""
    n = len(g)
    p = np.zeros(n)
    work = [int(i) for i in working if b[int(i)] <= ACTIVE_TOL]
    m_eq = len(a_eq)
    for it in range(1, max_iter + 1):
        a = np.vstack([a_eq, a_in[work]]) if work else a_eq
        m = len(a)
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n] = h
        kkt[:n, n:] = a.T
        kkt[n:, :n] = a
        rhs = np.zeros(n + m)
        rhs[:n] = -(h @ p + g)
        sol = _kkt_solve(kkt, rhs)
        s, lam = sol[:n], sol[n + m_eq:]
        block = -1
        if float(np.max(np.abs(s), initial=0.0)) > STEP_TOL:
            moves = a_in @ s
            slack = b - a_in @ p
            alpha = 1.0
            for i in np.flatnonzero(moves > RATIO_TOL).tolist():
                if i in work:
                    continue
                step = max(float(slack[i]), 0.0) / float(moves[i])
                if step < alpha:
                    alpha, block = step, i
            p = p + alpha * s
            if block >= 0:
                work.append(block)
                continue
        # at the working set's optimum (a full step lands there): its multipliers decide, Eq. 16.42
        if not work:
            return ActiveSetResult(p, (), True, it)
        j = int(np.argmin(lam))
        if lam[j] >= -MULTIPLIER_TOL * max(1.0, float(np.max(np.abs(lam)))):
            return ActiveSetResult(p, tuple(work), True, it)
        del work[j]
    return ActiveSetResult(p, tuple(work), False, max_iter)


def _kkt_solve(kkt: Array, rhs: Array) -> Array:
    """LU when the KKT matrix is regular (the usual case, ~8 times faster here), least squares
    when it is singular or nearly so (a degenerate working set)."""
    try:
        sol = np.linalg.solve(kkt, rhs)
    except np.linalg.LinAlgError:
        sol = None
    if sol is None or not np.all(np.isfinite(sol)) or float(np.max(np.abs(sol))) > 1e12 or \
            float(np.max(np.abs(kkt @ sol - rhs))) > 1e-9 * max(1.0, float(np.max(np.abs(rhs)))):
        sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    return np.asarray(sol, dtype=float)
