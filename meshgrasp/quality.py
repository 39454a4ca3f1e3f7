"""Grasp quality from the wrench matrix: Ferrari–Canny epsilon and hull volume.

Epsilon (Ferrari and Canny, "Planning optimal grasps", ICRA 1992; the L1 metric) is the
radius of the largest origin-centred ball inside conv(columns of W). For a force-closure
grasp it is read at once from the hull's facet equations: qhull gives every facet as
``a . w + b = 0`` with unit outward ``a``, so the distance from the origin to the facet
hyperplane is ``-b`` and epsilon is ``min(-b)`` — never one optimisation per facet.

Closure is decided FIRST, by :mod:`meshgrasp.closure` (cheap certificates, then an LP only
where needed), so a grasp that is not force closure never builds a hull. Degenerate sets
(rank < d) are not force closure: 0.0, silently. A hull that qhull cannot build for a
closure grasp (it should not happen: closure implies a full-dimensional hull) is NaN with
a logged warning, never a silent 0.

Qhull options: scipy's defaults (``Qx Qt`` in 6-D), retried once with ``Q12`` when qhull
refuses (see :func:`_hull`). Their facet equations are in the input coordinates (a
test checks the residuals); options that rescale the input (``QbB``, ``Qbb`` with ``Qt``)
change the offsets and are not used.
"""

from __future__ import annotations

import logging

import numpy as np

from meshgrasp.closure import _solve_highs_t, as_wrench_batch, decide
from meshgrasp.tolerances import EPSILON_TOL, POLISH_SUM_TOL, QP_SUPPORT_TOL, RANK_TOL

__all__ = ["epsilon_quality", "volume_quality", "hull_distance", "closure_and_epsilon"]

logger = logging.getLogger(__name__)


def _hull(points: np.ndarray):
    """scipy ConvexHull of ``points (K, d)``, or None when qhull refuses (never prints).

    A refusal is retried once with ``Q12``: finely linearized cones (two soft fingers at
    64 edges, 256 points in 6-D) can trip qhull's QH6271 "wide merge due to dupridge"
    topology check on a full-dimensional closure hull; ``Q12`` allows the merge and the
    offsets agree with a joggled (``QJ``) hull to 1e-7. Flat input still fails (QH6154).
    """
    from scipy.spatial import ConvexHull, QhullError

    for options in (None, "Q12"):
        try:
            return ConvexHull(points, qhull_options=options)
        except (QhullError, ValueError):
            continue
    return None


def _hull_epsilon(W: np.ndarray) -> float:
    hull = _hull(W.T)
    if hull is None:
        logger.warning("qhull could not build the hull of a force-closure wrench set "
                       "(shape %s); epsilon is NaN", W.shape)
        return float("nan")
    return float(max(0.0, -hull.equations[:, -1].max()))


def hull_distance(W: np.ndarray) -> float:
    """Euclidean distance from the origin to conv(columns of ``W (d, K)``).

    0.0 when the origin is in the (closed) hull, decided by the closure LP (``t* >= 0``
    means some convex combination of the columns is zero); otherwise the QP
    ``min ||W x||^2, x >= 0, sum x = 1`` by Clarabel, polished on the face it finds (the
    equality-constrained least squares on the support of ``x``) and cross-checked by an
    exact active-set NNLS on the lifted columns ``(w_j, 1)``. The distance is ``||W x||``
    of the best feasible ``x``, never the square root of an objective.

    Parameters
    ----------
    W : (d, K) float64
        One wrench matrix (dimensionless columns), validated by the caller.

    Returns
    -------
    float
        The distance, in the dimensionless wrench units of ``W``; >= 0.
    """
    import clarabel
    from scipy import sparse
    from scipy.optimize import nnls

    x_lp = _solve_highs_t(W)
    if x_lp is not None and x_lp.min() / x_lp.sum() >= -EPSILON_TOL:
        return 0.0
    d, K = W.shape
    P = sparse.csc_matrix(np.triu(2.0 * W.T @ W))
    A = sparse.csc_matrix(np.vstack([np.ones((1, K)), -np.eye(K)]))
    b = np.zeros(K + 1)
    b[0] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(P, np.zeros(K), A, b,
                                    [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(K)],
                                    settings)
    x = np.clip(np.nan_to_num(np.asarray(solver.solve().x)), 0.0, None)
    x = x / x.sum() if x.sum() > 0 else np.full(K, 1.0 / K)
    best = float(np.linalg.norm(W @ x))
    support = np.flatnonzero(x > QP_SUPPORT_TOL * x.max())
    Ws = W[:, support]
    kkt = np.zeros((support.size + 1, support.size + 1))
    kkt[:-1, :-1] = 2.0 * Ws.T @ Ws
    kkt[:-1, -1] = kkt[-1, :-1] = 1.0
    rhs = np.zeros(support.size + 1)
    rhs[-1] = 1.0
    z = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:-1]
    if np.all(z >= 0) and abs(z.sum() - 1.0) < POLISH_SUM_TOL:
        best = min(best, float(np.linalg.norm(Ws @ z)))
    # Clarabel's gap tolerance is absolute on ||W x||^2, so small distances came out up to
    # 1e-3 relative too large (and the polish fails when the support is too wide). Active
    # set, exact: the nearest point of the cone of lifted columns (w_j, 1) to (0, 1) is
    # s (h, 1) with h the nearest point of conv(W), so NNLS on [W; 1] x ~ (0, 1) gives it.
    try:
        y = nnls(np.vstack([W, np.ones((1, K))]), np.r_[np.zeros(d), 1.0])[0]
    except RuntimeError:  # iteration limit: keep the QP's answer
        y = np.zeros(K)
    if y.sum() > 0:
        best = min(best, float(np.linalg.norm(W @ (y / y.sum()))))
    return best


def closure_and_epsilon(W) -> tuple[np.ndarray, np.ndarray]:
    """Force-closure verdicts and epsilon of a batch, deciding closure once.

    Scorers that need both call this instead of :func:`meshgrasp.is_force_closure` then
    :func:`epsilon_quality`, which would decide closure twice.

    Parameters
    ----------
    W : (b, d, K) float64
        A batch of wrench matrices.

    Returns
    -------
    force_closure : (b,) bool
    epsilon : (b,) float64
        As :func:`epsilon_quality` (unsigned).
    """
    Wb, _ = as_wrench_batch(W)
    closure = decide(Wb)
    out = np.zeros(Wb.shape[0])
    for i in np.flatnonzero(closure):
        out[i] = _hull_epsilon(Wb[i])
    return closure, out


def epsilon_quality(W, *, signed: bool = False):
    """Ferrari–Canny epsilon (L1) of a grasp or a batch.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        Wrench matrix (dimensionless columns, see :func:`meshgrasp.wrench_matrix`).
    signed : bool
        When True, a grasp that is not force closure scores minus the Euclidean distance
        from the origin to conv(W) (a continuous score for near misses; 0 exactly when
        the origin is on the hull, within ``EPSILON_TOL``).

    Returns
    -------
    float or (b,) float64
        The radius of the largest origin-centred ball inside the hull for force-closure
        grasps, else 0.0 (or the signed distance). NaN only if qhull fails on a closure
        grasp (logged).

    Raises
    ------
    ValueError
        ``W`` not 2- or 3-dimensional or not finite.
    """
    Wb, batched = as_wrench_batch(W)
    closure, out = closure_and_epsilon(Wb)
    if signed:
        for i in np.flatnonzero(~closure):
            dist = hull_distance(Wb[i])
            out[i] = -dist if dist > EPSILON_TOL else 0.0
    return out if batched else float(out[0])


def volume_quality(W):
    """Volume of conv(columns of W), in (dimensionless wrench units)^d.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64

    Returns
    -------
    float or (b,) float64
        0.0 for a flat (rank-deficient) set, whether or not it is force closure; NaN
        (logged) only if qhull fails on a full-dimensional set.
    """
    Wb, batched = as_wrench_batch(W)
    out = np.zeros(Wb.shape[0])
    d, K = Wb.shape[1:]
    if K > d:
        s = np.linalg.svd(Wb - Wb.mean(axis=-1, keepdims=True), compute_uv=False)
        full = s[:, -1] > RANK_TOL * np.maximum(1.0, s[:, 0])
        for i in np.flatnonzero(full):
            hull = _hull(Wb[i].T)
            if hull is None:
                # a full-dimensional set whose hull qhull refuses: say so, never a silent 0
                logger.warning("qhull could not build the hull of a full-rank wrench set "
                               "(shape %s); volume is NaN", Wb[i].shape)
            out[i] = hull.volume if hull is not None else np.nan
    return out if batched else float(out[0])
