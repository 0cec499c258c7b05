"""The refinement's active-set QP solver against an exact reference: every active set enumerated,
the one whose equality-constrained optimum is feasible with non-negative multipliers (the KKT
point, unique for H > 0)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from static_tool.active_set import solve_qp


def _enumerated(h, g, a_eq, a_in, b):
    """The KKT point by brute force over the 2^m working sets (m ≤ 10 here)."""
    n, m = len(g), len(b)
    for size in range(m + 1):
        for work in itertools.combinations(range(m), size):
            a = np.vstack([a_eq, a_in[list(work)]])
            if np.linalg.matrix_rank(a) < len(a):
                continue
            k = len(a)
            kkt = np.block([[h, a.T], [a, np.zeros((k, k))]])
            rhs = np.concatenate([-g, np.zeros(len(a_eq)), b[list(work)]])
            sol = np.linalg.solve(kkt, rhs)
            p, lam = sol[:n], sol[n + len(a_eq):]
            if np.all(a_in @ p <= b + 1e-9) and np.all(lam >= -1e-9):
                return p
    raise AssertionError("no KKT point: the reference QP is infeasible")


def _random_qp(rng, n, m_eq, m_in):
    q = rng.normal(size=(n, n))
    h = q @ q.T + 0.1 * np.eye(n)
    g = rng.normal(size=n) * 3.0
    a_eq = rng.normal(size=(m_eq, n))
    a_in = rng.normal(size=(m_in, n))
    b = np.abs(rng.normal(size=m_in)) * rng.choice([0.0, 0.3, 1.0], size=m_in)  # some rows active at 0
    return h, g, a_eq, a_in, b


@pytest.mark.parametrize("seed", range(40))
def test_the_answer_is_the_enumerated_kkt_point(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 9))
    h, g, a_eq, a_in, b = _random_qp(rng, n, int(rng.integers(0, 4)), int(rng.integers(3, 11)))
    res = solve_qp(h, g, a_eq, a_in, b)
    ref = _enumerated(h, g, a_eq, a_in, b)
    assert res.converged
    assert np.allclose(res.p, ref, atol=1e-9 * max(1.0, float(np.max(np.abs(ref)))))
    # from any working set of rows active at 0 (as the refinement keeps one between steps): the same
    start = tuple(int(i) for i in np.flatnonzero(b == 0.0)[:2])
    again = solve_qp(h, g, a_eq, a_in, b, start)
    assert again.converged and np.allclose(again.p, ref, atol=1e-9 * max(1.0, float(np.max(np.abs(ref)))))


def test_degenerate_rows_are_solved_by_least_squares():
    """A row given twice and a row that is a sum of two others (a zone vertex on a tunnel's axis):
    the KKT matrix is singular on such a working set; the answer is still the minimiser."""
    rng = np.random.default_rng(7)
    h, g, a_eq, a_in, b = _random_qp(rng, 6, 2, 4)
    b[:] = 0.0
    a_in = np.vstack([a_in, a_in[0], a_in[1] + a_in[2]])
    b = np.concatenate([b, [0.0, 0.0]])
    res = solve_qp(h, g, a_eq, a_in, b, working=(0, 4))
    assert res.converged
    p = res.p
    assert np.all(a_in @ p <= 1e-9) and np.allclose(a_eq @ p, 0.0, atol=1e-9)
    # no feasible direction lowers the cost: compare with the enumeration over the distinct rows
    ref = _enumerated(h, g, a_eq, a_in[:4], b[:4])
    assert np.all(a_in @ ref <= 1e-9)
    assert 0.5 * p @ h @ p + g @ p <= 0.5 * ref @ h @ ref + g @ ref + 1e-9


def test_a_working_set_row_not_active_at_zero_is_dropped():
    """Only rows with b = 0 may start in the working set: p = 0 must satisfy them as equalities."""
    h = np.eye(2)
    g = np.array([-1.0, 0.0])
    a_in = np.array([[1.0, 0.0]])
    res = solve_qp(h, g, np.zeros((0, 2)), a_in, np.array([0.5]), working=(0,))
    assert res.converged and np.allclose(res.p, [0.5, 0.0]) and res.working == (0,)
