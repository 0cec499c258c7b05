"""One QP problem builder and one OSQP adapter: the static allocator (static_tool.allocation), the
per-tick allocator (dp_nodes.core.dynamic_allocation) and the MPC (dp_nodes.core.mpc) all set up
their problems here.

A problem is min ½ xᵀPx + qᵀx subject to l ≤ Ax ≤ u (OSQP's form). :class:`QpBuilder` assembles it
from terms: each term declares a block of variables, adds a block of constraint rows over some
variable blocks, or adds cost on a block. The terms the callers use are functions of their own
modules (zone rows, force balance with or without slack, rate window, change penalty, dynamics over
a horizon); the builder only stacks them. :meth:`QpBuilder.build` gives the sparse data and each
block's slice, so that a caller updates only its own rows' bounds or matrix values per solve.

:class:`Osqp` sets OSQP up once and then updates and warm-starts it. osqp is pinned (1.1.3); its
Python wrapper costs ~17 µs per update+solve in argument checks, a tenth of a control tick, so the
extension object is called directly when it has the 1.1 interface, and the public API otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: OSQP's infinity: bounds beyond it are clipped to it.
OSQP_INF = 1e30
#: OSQP status values (osqp 1.x)
SOLVED, SOLVED_INACCURATE, PRIMAL_INFEASIBLE, PRIMAL_INFEASIBLE_INACCURATE = 1, 2, 3, 4


@dataclass
class QpData:
    """A built problem: P (upper triangle, CSC), q, A (CSC, indices sorted), l, u, and the
    variable and row slices of each named block."""

    P: sp.csc_matrix
    q: Array
    A: sp.csc_matrix
    lower: Array
    upper: Array
    variables: dict[str, slice]
    rows: dict[str, slice]

    @property
    def n_variables(self) -> int:
        return int(self.P.shape[0])

    def a_positions(self, rows: NDArray[np.int_], cols: NDArray[np.int_]) -> NDArray[np.int_]:
        """Positions in ``A.data`` of the entries (rows[k], cols[k]) (they must be in A's pattern:
        put a placeholder value there when the rows are added), for :meth:`Osqp.update` ``Ax``."""
        out = np.empty(len(rows), dtype=int)
        for k, (r, c) in enumerate(zip(np.asarray(rows).tolist(), np.asarray(cols).tolist())):
            lo, hi = self.A.indptr[c], self.A.indptr[c + 1]
            j = lo + int(np.searchsorted(self.A.indices[lo:hi], r))
            if j >= hi or self.A.indices[j] != r:
                raise KeyError(f"A has no entry at ({r}, {c})")
            out[k] = j
        return out

    def p_diagonal_positions(self) -> NDArray[np.int_]:
        """Positions in ``P.data`` of the diagonal (every diagonal entry must be in the pattern)."""
        return self._positions(self.P, np.arange(self.n_variables))

    @staticmethod
    def _positions(m: sp.csc_matrix, diag: NDArray[np.int_]) -> NDArray[np.int_]:
        out = np.empty(len(diag), dtype=int)
        for k, c in enumerate(diag.tolist()):
            lo, hi = m.indptr[c], m.indptr[c + 1]
            j = lo + int(np.searchsorted(m.indices[lo:hi], c))
            if j >= hi or m.indices[j] != c:
                raise KeyError(f"P has no diagonal entry at {c}")
            out[k] = j
        return out


@dataclass
class QpBuilder:
    """Stacks variable blocks, constraint-row blocks and cost terms into one QP (see module doc).

    Variables are declared first (:meth:`variables`); rows and cost then name the blocks they
    act on. A cost's diagonal is always put in P's pattern (zeros included) so that it can be
    updated later without a new pattern.
    """

    _vars: dict[str, slice] = field(default_factory=dict)
    _rows: list[tuple[str, dict[str, Array], Array, Array]] = field(default_factory=list)
    _p_diag: list[tuple[str, Array]] = field(default_factory=list)
    _p_dense: list[tuple[str, str, Array]] = field(default_factory=list)
    _q: list[tuple[str, Array]] = field(default_factory=list)

    @property
    def n_variables(self) -> int:
        return max((s.stop for s in self._vars.values()), default=0)

    def variables(self, name: str, count: int) -> slice:
        """Declare ``count`` variables named ``name``; returns their slice of x."""
        if name in self._vars:
            raise ValueError(f"variables {name!r} declared twice")
        if self._rows or self._p_dense:
            raise ValueError("declare every variable block before the rows and cost")
        s = slice(self.n_variables, self.n_variables + count)
        self._vars[name] = s
        return s

    def rows(self, name: str, coefficients: dict[str, Array], lower: Array, upper: Array) -> None:
        """Add the rows ``lower ≤ Σ_b coefficients[b] · x_b ≤ upper`` (each coefficient block
        dense, k × size of block b). Zeros in a block are dropped from the pattern; a value to be
        updated later needs a non-zero placeholder."""
        lo, up = np.asarray(lower, dtype=float).reshape(-1), np.asarray(upper, dtype=float).reshape(-1)
        for b, c in coefficients.items():
            c = np.asarray(c, dtype=float)
            if c.shape != (len(lo), self._vars[b].stop - self._vars[b].start):
                raise ValueError(f"rows {name!r}: block {b!r} is {c.shape}, expected ({len(lo)}, "
                                 f"{self._vars[b].stop - self._vars[b].start})")
        if len(lo) != len(up):
            raise ValueError(f"rows {name!r}: {len(lo)} lower and {len(up)} upper bounds")
        if any(r[0] == name for r in self._rows):
            raise ValueError(f"rows {name!r} added twice")
        self._rows.append((name, {b: np.asarray(c, dtype=float) for b, c in coefficients.items()}, lo, up))

    def diagonal_cost(self, block: str, weights: Array) -> None:
        """Add ½ Σ w_k x_k² over ``block`` (w ≥ 0; added to any cost there already)."""
        self._p_diag.append((block, np.asarray(weights, dtype=float).reshape(-1)))

    def quadratic_cost(self, block_a: str, block_b: str, matrix: Array) -> None:
        """Add ½ x_aᵀ M x_b + ½ x_bᵀ Mᵀ x_a (for a == b: ½ x_aᵀ M x_a with M symmetric)."""
        self._p_dense.append((block_a, block_b, np.asarray(matrix, dtype=float)))

    def linear_cost(self, block: str, q: Array) -> None:
        """Add qᵀ x over ``block``."""
        self._q.append((block, np.asarray(q, dtype=float).reshape(-1)))

    def build(self) -> QpData:
        n = self.n_variables
        p = np.zeros((n, n))
        for b, w in self._p_diag:
            s = self._vars[b]
            p[s, s] += np.diag(w)
        for a, b, m in self._p_dense:
            sa, sb = self._vars[a], self._vars[b]
            if a == b:
                p[sa, sa] += 0.5 * (m + m.T)
            else:
                p[sa, sb] += m
                p[sb, sa] += m.T
        q = np.zeros(n)
        for b, v in self._q:
            q[self._vars[b]] += v
        # OSQP's form: the upper triangle, with the whole diagonal in the pattern (updatable)
        iu, ju = np.nonzero(np.triu(p))
        entries = sorted(set(zip(iu.tolist(), ju.tolist())) | {(k, k) for k in range(n)}, key=lambda rc: (rc[1], rc[0]))
        r = np.array([e[0] for e in entries], dtype=int)
        c = np.array([e[1] for e in entries], dtype=int)
        P = sp.csc_matrix((p[r, c], (r, c)), shape=(n, n))
        P.sort_indices()
        blocks, lower, upper_b, row_slices, row = [], [], [], {}, 0
        for name, coeffs, lo, up in self._rows:
            dense = np.zeros((len(lo), n))
            for b, c in coeffs.items():
                dense[:, self._vars[b]] = c
            blocks.append(dense)
            lower.append(lo)
            upper_b.append(up)
            row_slices[name] = slice(row, row + len(lo))
            row += len(lo)
        A = sp.csc_matrix(np.vstack(blocks) if blocks else np.zeros((0, n)))
        A.sort_indices()
        return QpData(P, q, A, np.concatenate(lower) if lower else np.zeros(0),
                      np.concatenate(upper_b) if upper_b else np.zeros(0), dict(self._vars), row_slices)


@dataclass
class Solution:
    """OSQP's answer: status value, primal x, dual y, primal-infeasibility certificate (None
    unless the status says infeasible)."""

    status: int
    x: Array
    y: Array
    prim_inf_cert: Array | None

    @property
    def solved(self) -> bool:
        return self.status in (SOLVED, SOLVED_INACCURATE)

    @property
    def infeasible(self) -> bool:
        return self.status in (PRIMAL_INFEASIBLE, PRIMAL_INFEASIBLE_INACCURATE)


class Osqp:
    """OSQP behind one adapter: set up once from :class:`QpData`, then update vectors and matrix
    values, warm-start and solve (see module doc)."""

    def __init__(self, data: QpData, **settings: object) -> None:
        self.data = data
        self.settings = dict(settings)
        self.public = osqp.OSQP()
        self.public.setup(data.P, data.q, data.A, np.maximum(data.lower, -OSQP_INF),
                          np.minimum(data.upper, OSQP_INF), **settings)
        ext = getattr(self.public, "_solver", None)
        self.ext = ext if all(hasattr(ext, k) for k in ("update_data_vec", "update_data_mat", "solve", "info",
                                                        "solution", "warm_start")) else None

    def update(self, *, q: Array | None = None, lower: Array | None = None, upper: Array | None = None,
               Px: Array | None = None, Ax: Array | None = None) -> None:
        """New q, bounds (infinite ones clipped to OSQP's), and P/A values in the built patterns'
        data order (None: unchanged; new matrix values cost a refactorisation)."""
        lo = None if lower is None else np.maximum(lower, -OSQP_INF)
        up = None if upper is None else np.minimum(upper, OSQP_INF)
        if self.ext is not None:
            if q is not None or lo is not None or up is not None:
                self.ext.update_data_vec(q=q, l=lo, u=up)
            if Px is not None or Ax is not None:
                self.ext.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)
            return
        data = {k: v for k, v in (("q", q), ("l", lo), ("u", up), ("Px", Px), ("Ax", Ax)) if v is not None}
        if data:
            self.public.update(**data)

    def update_settings(self, **settings: object) -> None:
        self.public.update_settings(**settings)

    def warm_start(self, x: Array | None = None, y: Array | None = None) -> None:
        if self.ext is not None:
            self.ext.warm_start(x, y)
        else:
            self.public.warm_start(x=x, y=y)

    def solve(self) -> Solution:
        if self.ext is not None:
            self.ext.solve()
            status, sol = int(self.ext.info.status_val), self.ext.solution
        else:
            res = self.public.solve(raise_error=False)
            status, sol = int(res.info.status_val), res
        cert = np.asarray(sol.prim_inf_cert, dtype=float) if status in (PRIMAL_INFEASIBLE,
                                                                          PRIMAL_INFEASIBLE_INACCURATE) else None
        return Solution(status, np.asarray(sol.x, dtype=float), np.asarray(sol.y, dtype=float), cert)

    def solve_polished(self) -> Solution:
        """One solve with OSQP's own polishing (warm-started), then back to the set-up setting."""
        self.public.update_settings(polishing=True)
        try:
            return self.solve()
        finally:
            self.public.update_settings(polishing=bool(self.settings.get("polishing", False)))
