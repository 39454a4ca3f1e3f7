"""Force-closure tests on wrench matrices (linearized cones).

A grasp with wrench matrix ``W`` (``d`` rows, ``K`` columns) is force closure when the
columns positively span ``R^d`` (chapter 3, section 3.2.3): ``rank(W) = d`` and some
strictly positive ``x`` has ``W x = 0``. Every method here decides the same quantity,

    t* = max t   subject to   W x = 0,   sum(x) = 1,   x >= t,

and calls the grasp force closure when ``rank(W) = d`` and ``t* > CLOSURE_MARGIN``
(``meshgrasp.tolerances``). ``x`` is not required to be nonnegative: when ``t* > 0`` it is
positive anyway, and when the grasp is not closure ``t* <= 0`` either way, so the verdict is
the textbook one and the LP is always feasible when ``null(W)`` is not orthogonal to ``1``.

Semantics of the tolerance. A claim of closure is never taken from a solver's word, nor
from any floating-point number as if it were exact: a candidate ``x`` proves closure only
when ``(min x - delta) / (sum x + sqrt(K) delta) > CLOSURE_MARGIN``, where ``delta``
bounds the distance from ``x`` to an exact null vector of ``W`` (its residual ``|W x|``
plus that product's rounding error, over a lower bound on ``W``'s smallest singular
value). So a closure verdict is a checked certificate; grasps within about the solvers'
feasibility tolerance (1e-7) of the boundary may be called not closure by one method and
(rarely) closure by another; everywhere else the three methods agree. The rank test is
relative (``s_min > RANK_TOL s_max``), and ``W`` is rescaled by a power of two where its
magnitude would under- or overflow, so ``c W`` gets the verdict of ``W`` for any
``c > 0``.

The verdict of a full-rank grasp is: closure exactly when one of a fixed list of
candidates certifies, the all-ones vector projected onto ``null(W)`` and
``_PROJECTION_STEPS - 1`` alternating projections from it, then the solver's optimum.
Each candidate is computed from its own grasp with batch-independent arithmetic (stacked
``matmul``, row-wise reductions), and candidates are skipped only where a rigorous
refutation shows that none can certify: a direction ``c`` with ``c . w_j`` bounded below
(weak duality gives ``t* <= CLOSURE_MARGIN / 2``, checked with its rounding error), from
Gilbert's minimum-norm-point iterates over conv(W) or from the t-LP's duals. So a grasp
gets the same verdict alone and in a batch of any size, whichever candidates were
actually computed. Batches of at least ``_LARGE_BATCH`` grasps try all projections and
refutations vectorised before any LP; smaller ones go to the LP sooner, since numpy's
per-call overhead dominates there (see :func:`decide`). The theorems of
:mod:`meshgrasp.statics.theorems` are NOT used here: they take contact geometry, not ``W``.
"""

from __future__ import annotations

import numpy as np

from meshgrasp.statics._certify import as_wrench_batch, decide, unit_scale
from meshgrasp.statics._lp import _solve, reduced_row_echelon
from meshgrasp.statics._spectrum import _Spectrum
from meshgrasp.tolerances import VERTEX_SUPPORT_TOL
from meshgrasp.typed import ArrayLike, BoolOrArray, FloatOrArray

__all__ = ["is_force_closure", "closure_margin", "reduced_row_echelon", "balancing_support",
           "METHODS"]

#: Accepted values of ``method``.
METHODS = ("lp", "clarabel", "rref")


def is_force_closure(W: ArrayLike, *, method: str = "lp") -> BoolOrArray:
    """Decide force closure of a grasp from its wrench matrix.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        Wrench matrix (columns are contact wrench generators, e.g. from
        :func:`meshgrasp.wrench_matrix`); ``d`` is 6 spatial, 3 planar (any ``d >= 1``
        works).
    method : {"lp", "clarabel", "rref"}
        ``"lp"``: HiGHS (simplex) on the LP in the module docstring; ``"clarabel"``: the
        same LP by Clarabel's interior-point method; ``"rref"``: the chapter's test, the
        reduced row echelon form ``[I S]`` then the LP of eq. 3.27. All three share the
        rank test, the cheap certificates and the final check (module docstring).

    Returns
    -------
    bool or (b,) bool
        True where the columns positively span ``R^d``. Degenerate sets (rank < d,
        ``K <= d``, duplicate or collinear contacts) are False, silently.

    Raises
    ------
    ValueError
        ``W`` not 2- or 3-dimensional, complex or not finite; unknown ``method``.

    Examples
    --------
    Three fingertips on a 10 cm cube, friction 0.5: closure; without friction, three
    contacts cannot close a 3-D object:

    >>> import numpy as np
    >>> from meshgrasp.statics import is_force_closure, wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> is_force_closure(wrench_matrix(points, normals, friction=0.5))
    True
    >>> is_force_closure(wrench_matrix(points, normals, friction=0.0))
    False
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    Wb, batched = as_wrench_batch(W)
    verdict = decide(Wb, method)
    return verdict if batched else bool(verdict[0])


def closure_margin(W: ArrayLike) -> FloatOrArray:
    """The LP optimum ``t*`` (module docstring): > 0 inside, <= 0 outside closure.

    A measure of how far the grasp is from the closure boundary in the LP's own scale
    (weights normalized to sum to one); ``-inf`` when ``rank(W) < d`` or the LP has no
    optimum. Always solves the LP (HiGHS), no certificates.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64

    Returns
    -------
    float or (b,) float64

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import closure_margin, wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, num_edges=8,
    ...                   center=np.zeros(3), characteristic_length=0.0866)
    >>> round(closure_margin(W), 5)  # t* of the module docstring: > 0 is closure
    0.03125
    """
    Wb, batched = as_wrench_batch(W)
    spec = _Spectrum(unit_scale(Wb)[0])
    out = np.full(Wb.shape[0], -np.inf)
    for i in np.flatnonzero(spec.full):
        x = _solve("lp", spec.Vt[i])  # same LP, well conditioned (see _solve)
        if x is not None:
            out[i] = x.min() / x.sum()
    return out if batched else float(out[0])


def balancing_support(W: np.ndarray, rng: np.random.Generator, *, max_size: int,
                      tries: int = 8) -> np.ndarray | None:
    """Columns of ``W`` that balance with strictly positive weights and span ``R^d``.

    A vertex of the balance polytope ``{x >= 0 : W x = 0, sum(x) = 1}`` has at most
    ``d + 1`` nonzero weights (Caratheodory): those columns balance with positive weights,
    so when they also have rank ``d`` they are force closure on their own. A random cost
    picks a random vertex (dual simplex returns vertices); up to ``tries`` vertices are
    drawn until one has rank ``d`` and at most ``max_size`` columns.

    Parameters
    ----------
    W : (d, K) float64
        Wrench matrix (validated by the caller).
    rng : numpy.random.Generator
        Source of the random costs.
    max_size : int
        Largest support accepted.
    tries : int
        Vertices drawn at most.

    Returns
    -------
    (s,) int or None
        Column indices of the support, or None when the polytope is empty (no subset
        balances) or no drawn vertex qualified.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import balancing_support, is_force_closure, wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> W = wrench_matrix(points, normals, friction=0.5)
    >>> support = balancing_support(W, np.random.default_rng(0), max_size=7)
    >>> len(support) <= 7, is_force_closure(W[:, support])
    (True, True)
    """
    from scipy.optimize import linprog

    d, K = W.shape
    a_eq = np.vstack([W, np.ones((1, K))])
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    for _ in range(tries):
        res = linprog(rng.random(K), A_eq=a_eq, b_eq=b_eq, bounds=(0, None),
                      method="highs-ds")
        if res.status != 0:
            return None
        support = np.flatnonzero(res.x > VERTEX_SUPPORT_TOL * res.x.max())
        if len(support) <= max_size and np.linalg.matrix_rank(W[:, support]) == d:
            return support
    return None
