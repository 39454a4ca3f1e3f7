"""The t-problem's solvers, private to :mod:`meshgrasp.statics`.

Each solver takes a wrench matrix ``W (d, K)`` (or, for :func:`_solve`, the orthonormal
rows ``Vt`` of its row space) and returns a candidate ``x`` for

    t* = max t   subject to   W x = 0,   sum(x) = 1,   x >= t

(see :mod:`meshgrasp.statics.closure`), or None when it finds none. HiGHS (dual simplex,
one silent instance per thread) is ``method="lp"``, Clarabel is ``"clarabel"``, and the
chapter's reduced row echelon form with a small LP over its free variables is ``"rref"``.
A candidate proves nothing by itself: :mod:`meshgrasp.statics._certify` checks it.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from meshgrasp.tolerances import RREF_PIVOT_TOL

_local = threading.local()


def _highs() -> Any:
    """One silent HiGHS instance per thread, reused for every LP."""
    h = getattr(_local, "highs", None)
    if h is None:
        # highspy.Highs() enables callbacks, which prints the HiGHS banner before any
        # option can be set; the core class (private in highspy 1.7 to 1.16) is silent once
        # output_flag is off. A highspy without it gets the public class and one banner.
        try:
            from highspy._core import _Highs as HighsClass
        except ImportError:  # pragma: no cover - depends on the highspy version
            from highspy import Highs as HighsClass

        h = HighsClass()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")  # tiny dense LPs: presolve costs more than it saves
        h.setOptionValue("solver", "simplex")
        h.setOptionValue("simplex_strategy", 1)  # serial dual simplex
        h.setOptionValue("threads", 1)
        _local.highs = h
    return h


_structure_cache: dict[tuple, tuple] = {}


def _lp_structure(d: int, K: int) -> tuple:
    """Constant arrays of the t-LP in variables (s (K) >= 0, t free), x = s + t."""
    key = ("t", d, K)
    if key not in _structure_cache:
        nc, nr = K + 1, d + 1
        cost = np.zeros(nc)
        cost[K] = 1.0
        lo = np.zeros(nc)
        lo[K] = -np.inf
        up = np.full(nc, np.inf)
        rhs = np.zeros(nr)
        rhs[d] = 1.0
        start = np.arange(0, nr * nc + 1, nr, dtype=np.int32)
        index = np.tile(np.arange(nr, dtype=np.int32), nc)
        integrality = np.zeros(nc, dtype=np.int32)
        _structure_cache[key] = (nc, nr, cost, lo, up, rhs, start, index, integrality)
    return _structure_cache[key]


def _t_lp_matrix(W: np.ndarray) -> np.ndarray:
    """Dense ``(d + 1, K + 1)`` constraint matrix: ``[W, W 1; 1, K] (s, t) = (0, 1)``."""
    d, K = W.shape
    A = np.empty((d + 1, K + 1))
    A[:d, :K] = W
    A[:d, K] = W.sum(axis=1)
    A[d, :K] = 1.0
    A[d, K] = K
    return A


def _solve_highs_t(W: np.ndarray) -> np.ndarray | None:
    """``x`` maximizing ``t`` (HiGHS), or ``None`` when the LP has no optimum."""
    return _solve_highs_t_dual(W)[0]


def _solve_highs_t_dual(W: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The t-LP's ``x`` and the duals ``c (d,)`` of its ``W x = 0`` rows, or ``None``s.

    At the optimum ``c . w_j >= -t*`` for every column (dual feasibility), so when
    ``t* < 0``, ``c`` is a separating direction, and it refutes closure near the
    boundary too (:func:`_refutes`).
    """
    d, K = W.shape
    nc, nr, cost, lo, up, rhs, start, index, integ = _lp_structure(d, K)
    A = _t_lp_matrix(W)
    h = _highs()
    h.passModel(nc, nr, nr * nc, 1, -1, 0.0, cost, lo, up, rhs, rhs, start, index,
                A.T.ravel(), integ)
    h.run()
    if h.getModelStatus().name != "kOptimal":
        return None, None
    sol = h.getSolution()
    x = np.asarray(sol.col_value)
    c = np.asarray(sol.row_dual)[:d] if sol.dual_valid else None
    return x[:K] + x[K], c


def _solve_clarabel_t(W: np.ndarray) -> np.ndarray | None:
    """The same LP through Clarabel's interior-point method."""
    import clarabel
    from scipy import sparse

    d, K = W.shape
    A = _t_lp_matrix(W)
    # Columns of [A; -I 0]: s_j has d + 2 entries (A column, then -1 in its nonneg row).
    data = np.empty((d + 2) * K + d + 1)
    rows = np.empty_like(data, dtype=np.int64)
    body = np.concatenate([A[:, :K], -np.ones((1, K))], axis=0)  # (d + 2, K)
    data[: (d + 2) * K] = body.T.ravel()
    base = np.tile(np.arange(d + 2), (K, 1))
    base[:, d + 1] = d + 1 + np.arange(K)
    rows[: (d + 2) * K] = base.ravel()
    data[(d + 2) * K:] = A[:, K]
    rows[(d + 2) * K:] = np.arange(d + 1)
    indptr = np.concatenate([np.arange(0, (d + 2) * K + 1, d + 2), [data.size]])
    Am = sparse.csc_matrix((data, rows, indptr), shape=(d + 1 + K, K + 1))
    P = sparse.csc_matrix((K + 1, K + 1))
    q = np.zeros(K + 1)
    q[K] = -1.0
    b = np.zeros(d + 1 + K)
    b[d] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(P, q, Am, b,
                                    [clarabel.ZeroConeT(d + 1), clarabel.NonnegativeConeT(K)],
                                    settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    z = np.asarray(sol.x)
    return z[:K] + z[K]


def reduced_row_echelon(A: np.ndarray, *, tol: float = RREF_PIVOT_TOL,
                        column_pivoting: bool = False) -> tuple[np.ndarray, list[int]]:
    """Gauss–Jordan reduced row echelon form with partial (row) or complete pivoting.

    Default (the textbook form): columns are scanned left to right; a column whose largest
    remaining entry is below ``tol * max(1, max|A|)`` gets no pivot (it joins ``S``).
    With ``column_pivoting``, each step takes the largest remaining entry of any column
    not yet pivoted, so nearly parallel columns (the edges of a cone with tiny friction)
    are not chosen as a basis, which made ``S`` blow up to ~1e6. Either way, permuting the
    pivot columns to the front gives the chapter's ``[I S]`` (eq. 3.23).

    Parameters
    ----------
    A : (m, n) float64
    tol : float
        Relative pivot threshold.
    column_pivoting : bool
        Choose the pivot column by magnitude instead of left to right.

    Returns
    -------
    R : (m, n) float64
        The reduced row echelon form (zero rows last); row ``i`` has a 1 in column
        ``pivots[i]``.
    pivots : list of int
        Pivot column of each nonzero row, in order (increasing unless
        ``column_pivoting``).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import reduced_row_echelon
    >>> R, pivots = reduced_row_echelon(np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 7.0]]))
    >>> R + 0.0, pivots
    (array([[1., 2., 0.],
           [0., 0., 1.]]), [0, 2])
    """
    R = np.array(A, dtype=np.float64, copy=True)
    m, n = R.shape
    thresh = tol * max(1.0, float(np.abs(R).max(initial=0.0)))
    pivots: list[int] = []
    row = 0
    for step in range(n):
        if row == m:
            break
        if column_pivoting:
            sub = np.abs(R[row:])
            sub[:, pivots] = -1.0
            flat = int(np.argmax(sub))
            p, col = row + flat // n, flat % n
            if abs(R[p, col]) <= thresh:
                break
        else:
            col = step
            p = row + int(np.argmax(np.abs(R[row:, col])))
            if abs(R[p, col]) <= thresh:
                R[row:, col] = 0.0
                continue
        if p != row:
            R[[row, p]] = R[[p, row]]
        R[row] /= R[row, col]
        others = np.arange(m) != row
        R[others] -= np.outer(R[others, col], R[row])
        R[others, col] = 0.0
        pivots.append(col)
        row += 1
    return R, pivots


def _solve_rref(W: np.ndarray) -> np.ndarray | None:
    """The chapter's test: ``W -> [I S]``, then the LP of eq. 3.27.

    ``min mu`` subject to ``S w <= mu 1``, ``w >= 0``, ``mu >= mu_min = -1``; closure when
    ``mu* < 0``. The optimal ``w`` is then nudged strictly positive and mapped back to a
    null vector ``x`` of ``W`` (``x_B = -S w``, ``x_N = w``) for the common certificate.
    """
    d, K = W.shape
    R, piv = reduced_row_echelon(W, column_pivoting=True)
    if len(piv) < d:
        return None
    free = [j for j in range(K) if j not in set(piv)]
    S = R[:d, free]
    q = len(free)
    nc, nr = q + 1, d
    cost = np.zeros(nc)
    cost[q] = 1.0
    lo = np.zeros(nc)
    lo[q] = -1.0
    up = np.full(nc, np.inf)
    A = np.concatenate([S, -np.ones((d, 1))], axis=1)  # S w - mu <= 0
    h = _highs()
    h.passModel(nc, nr, nr * nc, 1, 1, 0.0, cost, lo, up, np.full(nr, -np.inf),
                np.zeros(nr), np.arange(0, nr * nc + 1, nr, dtype=np.int32),
                np.tile(np.arange(nr, dtype=np.int32), nc), A.T.ravel(),
                np.zeros(nc, dtype=np.int32))
    h.run()
    if h.getModelStatus().name != "kOptimal":
        return None
    sol = np.asarray(h.getSolution().col_value)
    w, mu = sol[:q], sol[q]
    if not mu < 0:
        return None
    # Sw <= mu < 0; adding eps keeps S(w + eps) <= mu / 2 and makes every weight > 0.
    eps = -mu / (2.0 * (np.abs(S).sum(axis=1).max() + 1.0))
    w = w + eps
    x = np.empty(K)
    x[piv] = -S @ w
    x[free] = w
    return x


_SOLVERS = {"lp": _solve_highs_t, "clarabel": _solve_clarabel_t, "rref": _solve_rref}


def _solve(method: str, Vt: np.ndarray) -> np.ndarray | None:
    """Run a solver on the orthonormal rows ``Vt (d, K)`` of ``W``'s thin SVD.

    ``Vt = S^-1 U^T W`` is row-equivalent to a full-rank ``W``: the same null space, the
    same LP and the same reduced row echelon form, but with every singular value 1. The
    solvers' tolerances are absolute, so on ``W`` itself they failed both ways: Clarabel
    gave up on a closure grasp with ``W`` scaled by 1e9, and HiGHS on ``W / max|W|`` (a
    near-collinear grasp, s_min / s_max ~ 2e-7) returned an ``x`` off the null space by
    more than the certificate tolerates. The certificate is still checked against ``W``.
    """
    return _SOLVERS[method](Vt)
