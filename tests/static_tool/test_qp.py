"""The shared QP builder and OSQP adapter (static_tool.qp) against problems solved by hand."""

from __future__ import annotations

import numpy as np
import pytest

from static_tool.qp import Osqp, QpBuilder

TIGHT = dict(verbose=False, eps_abs=1e-10, eps_rel=1e-10, polishing=True, max_iter=20000)


def _equality_qp(w: np.ndarray, a: np.ndarray, b: float) -> np.ndarray:
    """min ½ Σ w x² s.t. aᵀx = b by hand: x = b W⁻¹a / (aᵀW⁻¹a)."""
    return b * (a / w) / float(a @ (a / w))


def test_blocks_rows_and_cost_stack_in_order_and_solve_as_by_hand():
    qp = QpBuilder()
    sx, ss = qp.variables("x", 3), qp.variables("s", 1)
    assert (sx, ss) == (slice(0, 3), slice(3, 4))
    qp.rows("sum", {"x": np.array([[1.0, 2.0, 3.0]])}, [0.0], [0.0])
    qp.rows("box", {"x": np.eye(3)}, -np.full(3, np.inf), np.full(3, np.inf))
    qp.diagonal_cost("x", [1.0, 2.0, 4.0])
    qp.diagonal_cost("s", [0.0])  # in the pattern, zero
    data = qp.build()
    assert data.rows == {"sum": slice(0, 1), "box": slice(1, 4)} and data.n_variables == 4
    assert data.P.nnz == 4 and data.P.diagonal().tolist() == [1.0, 2.0, 4.0, 0.0]
    solver = Osqp(data, **TIGHT)
    lo, up = data.lower.copy(), data.upper.copy()
    lo[0] = up[0] = 6.0
    solver.update(lower=lo, upper=up)
    sol = solver.solve()
    assert sol.solved
    np.testing.assert_allclose(sol.x[:3], _equality_qp(np.array([1.0, 2.0, 4.0]), np.array([1.0, 2.0, 3.0]), 6.0),
                               atol=1e-8)
    # new cost values in P's data order (the diagonal), and a bound that binds
    solver.update(Px=np.array([4.0, 2.0, 1.0, 0.0]))
    up[1:4] = [np.inf, np.inf, 1.0]
    solver.update(upper=up)
    sol = solver.solve()
    x3 = 1.0  # x3 at its bound; the rest share 6 − 3 = 3 as by hand with w (4, 2)
    np.testing.assert_allclose(sol.x[:3], [*_equality_qp(np.array([4.0, 2.0]), np.array([1.0, 2.0]), 3.0), x3],
                               atol=1e-7)


def test_matrix_values_update_in_place_and_infeasibility_is_certified():
    qp = QpBuilder()
    qp.variables("u", 2)
    qp.rows("a", {"u": np.array([[1.0, 1.0]])}, [1.0], [1.0])   # placeholders to be changed
    qp.rows("lim", {"u": np.eye(2)}, [0.0, 0.0], [10.0, 10.0])
    qp.diagonal_cost("u", [1.0, 1.0])
    data = qp.build()
    pos = data.a_positions(np.array([0, 0]), np.array([0, 1]))
    ax = data.A.data.copy()
    ax[pos] = [1.0, 3.0]
    solver = Osqp(data, **TIGHT)
    solver.update(Ax=ax)
    np.testing.assert_allclose(solver.solve().x, _equality_qp(np.ones(2), np.array([1.0, 3.0]), 1.0), atol=1e-8)
    with pytest.raises(KeyError):
        data.a_positions(np.array([1]), np.array([1]))  # row 1 (u0 ≤ 10) has no entry in column 1
    lo = data.lower.copy()
    up = data.upper.copy()
    lo[0] = up[0] = -1.0  # u ≥ 0 with u1 + 3 u2 = −1: infeasible
    solver.update(lower=lo, upper=up)
    sol = solver.solve()
    assert sol.infeasible and not sol.solved and sol.prim_inf_cert is not None


def test_a_dense_cost_between_blocks_is_symmetric_and_upper_triangular():
    qp = QpBuilder()
    qp.variables("a", 2)
    qp.variables("b", 1)
    qp.quadratic_cost("a", "a", np.array([[2.0, 1.0], [1.0, 2.0]]))
    qp.quadratic_cost("a", "b", np.array([[0.5], [0.0]]))
    qp.diagonal_cost("b", [1.0])
    qp.linear_cost("b", [-1.0])
    data = qp.build()
    full = data.P.toarray()
    assert np.all(np.tril(full, -1) == 0.0)
    sym = full + np.triu(full, 1).T
    np.testing.assert_allclose(sym, [[2.0, 1.0, 0.5], [1.0, 2.0, 0.0], [0.5, 0.0, 1.0]])
    # unconstrained minimum of ½xᵀPx + qᵀx: P x = −q
    solver = Osqp(data, **TIGHT)
    np.testing.assert_allclose(solver.solve().x, np.linalg.solve(sym, -data.q), atol=1e-7)


def test_blocks_are_declared_before_rows_and_rows_must_match_them():
    qp = QpBuilder()
    qp.variables("x", 2)
    with pytest.raises(ValueError, match="expected"):
        qp.rows("r", {"x": np.ones((1, 3))}, [0.0], [0.0])
    qp.rows("r", {"x": np.ones((1, 2))}, [0.0], [0.0])
    with pytest.raises(ValueError, match="twice"):
        qp.rows("r", {"x": np.ones((1, 2))}, [0.0], [0.0])
    with pytest.raises(ValueError, match="before"):
        qp.variables("y", 1)
