"""A linear program re-solved many times with small changes, warm-started from its last basis.

The jerk-limited planner solves a sequence of linear programs that differ only in some row
bounds, a few rows' coefficients, the objective and the end columns' bounds. ``scipy.optimize.linprog``
starts every one from scratch (hundreds of simplex iterations on thousands of rows); HiGHS
itself (through its own Python interface, ``highspy``) keeps the model and the optimal basis and
re-solves from it, which after a small change takes a few iterations.
"""

from __future__ import annotations

import highspy
import numpy as np
from scipy import sparse

__all__ = ["WarmLP"]

#: HiGHS's ``simplex_strategy`` values: its default (the dual simplex) and the primal simplex.
DEFAULT_SIMPLEX = 1
PRIMAL_SIMPLEX = 4


class WarmLP:
    """``min c . z`` subject to ``lo <= A z <= hi`` and column bounds, kept between solves.

    Parameters
    ----------
    lower, upper : ndarray
        Column bounds (``-inf``/``inf`` for none).
    tolerance : float
        HiGHS's primal and dual feasibility tolerances.
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray, tolerance: float):
        self.h = h = highspy.Highs()
        for name, value in (
            ("output_flag", False),
            ("threads", 1),
            ("presolve", "on"),
            ("simplex_dual_edge_weight_strategy", 1),
            ("primal_feasibility_tolerance", tolerance),
            ("dual_feasibility_tolerance", tolerance),
        ):
            h.setOptionValue(name, value)
        self.ncol = len(lower)
        lower, upper = _finite(lower), _finite(upper)
        h.addVars(self.ncol, lower, upper)
        self.nrow = 0

    def add_rows(self, matrix: sparse.spmatrix, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Append rows ``lo <= matrix z <= hi``; returns their indices."""
        m = sparse.csr_matrix(matrix)
        m.sort_indices()
        count = m.shape[0]
        self.h.addRows(
            count,
            _finite(lo),
            _finite(hi),
            m.nnz,
            m.indptr[:-1].astype(np.int32),
            m.indices.astype(np.int32),
            m.data.astype(float),
        )
        index = np.arange(self.nrow, self.nrow + count, dtype=np.int32)
        self.nrow += count
        return index

    def row_bounds(self, index: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Change the bounds of rows ``index``."""
        if len(index):
            self.h.changeRowsBounds(len(index), index.astype(np.int32), _finite(lo), _finite(hi))

    def coefficients(self, rows: np.ndarray, cols: np.ndarray, values: np.ndarray) -> None:
        """Change single matrix entries ``A[rows, cols] = values``."""
        change = self.h.changeCoeff
        for r, c, v in zip(rows.tolist(), cols.tolist(), values.tolist()):
            change(r, c, v)

    def col_bounds(self, index: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Change the bounds of columns ``index``."""
        self.h.changeColsBounds(len(index), np.asarray(index, dtype=np.int32), _finite(lo), _finite(hi))

    def solve(self, cost: np.ndarray) -> np.ndarray | None:
        """Minimise ``cost . z`` from the last basis; the solution, or None when infeasible."""
        h = self.h
        h.changeColsCost(self.ncol, np.arange(self.ncol, dtype=np.int32), np.asarray(cost, dtype=float))
        h.run()
        status = h.getModelStatus()
        if status not in (highspy.HighsModelStatus.kOptimal, highspy.HighsModelStatus.kInfeasible):
            # Undecided (the dual simplex near a feasibility threshold): this one from scratch with
            # the primal simplex, which decides there.
            h.clearSolver()
            h.setOptionValue("simplex_strategy", PRIMAL_SIMPLEX)
            h.run()
            h.setOptionValue("simplex_strategy", DEFAULT_SIMPLEX)
            status = h.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            return None
        return np.asarray(h.getSolution().col_value, dtype=float)

    @property
    def iterations(self) -> int:
        """Simplex iterations of the last solve."""
        return int(self.h.getInfo().simplex_iteration_count)


def _finite(v) -> np.ndarray:
    """Bounds as float64 with HiGHS's infinity for the missing ones."""
    out = np.asarray(v, dtype=float).copy()
    out[out == np.inf] = highspy.kHighsInf
    out[out == -np.inf] = -highspy.kHighsInf
    return out
