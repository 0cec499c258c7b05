"""Exact bounded least squares by active-set enumeration, against scipy's BVLS."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from dp_nodes.core.box_lsq import BoxLeastSquares


def _objective(a: np.ndarray, k: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a @ k - b))


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_matches_bvls_on_random_boxes(m: int) -> None:
    """Random 3×m systems with finite, half-infinite and sign bounds, demands inside and far
    outside the box: the solution is within its bounds and its residual equals BVLS's."""
    rng = np.random.default_rng(m)
    for trial in range(150):
        a = rng.normal(size=(3, m)) * rng.uniform(0.1, 10.0, size=(3, 1))
        lo = np.where(rng.random(m) < 0.3, -np.inf, np.where(rng.random(m) < 0.5, 0.0, -rng.uniform(0.5, 5, m)))
        hi = np.where(rng.random(m) < 0.3, np.inf, rng.uniform(0.5, 5, m))
        box = BoxLeastSquares(a, lo, hi)
        b = a @ rng.normal(size=m) * rng.uniform(0.5, 20.0)
        k = box.solve(b)
        assert k is not None
        assert np.all(k >= lo) and np.all(k <= hi)
        ref = lsq_linear(a, b, bounds=(lo, hi), method="bvls", tol=1e-12).x
        assert _objective(a, k, b) <= _objective(a, ref, b) * (1 + 1e-9) + 1e-12, (trial, k, ref)


def test_inside_the_box_is_the_plain_least_squares_answer() -> None:
    a = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 1.0], [0.2, -0.3, 1.0]])
    box = BoxLeastSquares(a, np.full(3, -10.0), np.full(3, 10.0))
    k_true = np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(box.solve(a @ k_true), k_true, rtol=1e-12)


def test_too_many_unknowns_are_refused() -> None:
    with pytest.raises(ValueError, match="5 unknowns"):
        BoxLeastSquares(np.ones((3, 5)), np.zeros(5), np.ones(5))
