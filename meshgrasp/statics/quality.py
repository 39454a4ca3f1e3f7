"""Grasp quality from the wrench matrix: Ferrari–Canny epsilon and hull volume.

Epsilon (Ferrari and Canny, "Planning optimal grasps", ICRA 1992; the L1 metric) is the
radius of the largest origin-centred ball inside conv(columns of W). For a force-closure
grasp it is read at once from the hull's facet equations: qhull gives every facet as
``a . w + b = 0`` with unit outward ``a``, so the distance from the origin to the facet
hyperplane is ``-b`` and epsilon is ``min(-b)`` — never one optimisation per facet.

Closure is decided FIRST, by :mod:`meshgrasp.statics.closure` (cheap certificates, then an LP only
where needed), so a grasp that is not force closure never builds a hull. Degenerate sets
(rank < d) are not force closure: 0.0, silently. A hull that qhull cannot build for a
closure grasp is retried without qhull (it cannot happen: closure implies a
full-dimensional hull); NaN, with a logged warning, would be a bug, never a silent 0.

Hulls come from :func:`meshgrasp.statics.hull.facets`: scipy's defaults (``Qx Qt`` in 6-D),
then ``Q12``, each checked (finite facets, no column outside); then a joggled hull
(``QJ``) whose offsets are recomputed as support values ``max_k a . w_k`` over the real
columns; then, with no qhull at all, the polar's vertices by double description. So the
epsilon of a closure grasp does not depend on qhull's build or the CPU. Facet equations
are in the input coordinates (a test checks the residuals); options that rescale the
input (``QbB``, ``Qbb`` with ``Qt``) change the offsets and are not used.

Growing subsets (``method="subsets"``)
--------------------------------------
A linearized grasp's hull is nearly round: 64 columns of two patch contacts give about
4,000 facets (25-37 ms of qhull) and about 80 of them lie within 1.2 epsilon of the
origin. :func:`closure_and_epsilon` and :func:`epsilon_quality` with ``method="subsets"``
find the same epsilon from hulls of subsets of the columns:

* Any subset ``S`` has ``conv(S)`` inside ``conv(W)``; when the origin is inside
  ``conv(S)``, the ball of radius ``eps(S)`` (its lowest facet offset) is inside both, so
  ``eps(S) <= eps(W)``.
* When that lowest facet of ``conv(S)`` also supports every column of ``W`` (none lies
  more than ``SUBSET_SUPPORT_TOL`` of ``W``'s scale outside it), it is a supporting
  hyperplane of ``conv(W)`` at distance ``eps(S)`` from the origin, so
  ``eps(W) <= eps(S)``: the two are equal, and no other facet of ``conv(W)`` is needed.
* Otherwise the columns farthest outside the lowest facets of ``conv(S)`` (each is not in
  ``S``) join ``S`` and the hull is built again. ``S`` starts as the columns extreme
  along each principal axis of the columns, both ways.

So the answer is the lowest facet offset of a hull qhull built and checked (as for every
facet), certified on all of ``W``; a grasp whose subsets qhull refuses, or that needs more
than ``_SUBSET_ROUNDS`` rounds, takes the full hull. On the closure poses of
``benchmarks/poses_epsilon.py`` (two patches, 64 columns) the certificate holds at 24-26
columns on average after about 5 qhull calls: 6.5-8.7 ms per grasp instead of 24-30 ms,
the same epsilon to 7e-14 relative (``tests/statics/test_subset_epsilon.py``). What is
left is qhull itself (about 5 us per facet in 6-D): a subset hull that contains the
inscribed ball needs about 24 columns, about 550 facets.

Every function works on ``W`` scaled per grasp by a power of two to unit size
(:func:`meshgrasp.statics._certify.unit_scale`, exact) and scales its answer back, so ``c W`` has
``c`` times the epsilon and distance of ``W`` (``c^d`` its volume) for any ``c > 0``,
from 1e-300 to 1e300 (W * 1e100 gave NaN before). One-row ``W`` (``d = 1``) has the
interval ``[min, max]`` as its hull, without qhull.
"""

from __future__ import annotations

import logging

import numpy as np

from meshgrasp._checks import check_bool
from meshgrasp.statics._certify import as_wrench_batch, decide, unit_scale
from meshgrasp.statics.hull import facets, qhull
from meshgrasp.tolerances import EPSILON_TOL, RANK_TOL
from meshgrasp.typed import ArrayLike, FloatOrArray

__all__ = ["epsilon_quality", "volume_quality", "hull_distance", "closure_and_epsilon"]

logger = logging.getLogger(__name__)

#: ``method="subsets"``: a column more than this (relative to ``W``'s largest entry)
#: outside the lowest facet of a subset's hull refutes the certificate.
SUBSET_SUPPORT_TOL = 1e-12

#: Lowest facets of a subset's hull whose farthest outside columns join the subset.
_SUBSET_FACETS = 8

#: Rounds of growing subsets before the full hull.
_SUBSET_ROUNDS = 16

#: Sets of at most this many columns per row take the full hull at once.
_SUBSET_MIN_COLUMNS = 4

_METHODS = ("hull", "subsets")


def _hull_epsilon(W: np.ndarray) -> float:
    """Epsilon of one force-closure ``W (d, K)`` at unit scale (:func:`unit_scale`)."""
    if W.shape[0] == 1:  # qhull has no 1-D hulls: conv(W) is the interval [min, max]
        return float(min(W.max(), -W.min()))
    found = facets(W.T)
    if found is None:  # closure implies a full-dimensional hull: should not happen
        logger.warning("no hull of a force-closure wrench set (shape %s), with or without "
                       "qhull; epsilon is NaN", W.shape)
        return float("nan")
    return float(max(0.0, found.offsets.min()))


def _subset_epsilon(W: np.ndarray) -> float:
    """:func:`_hull_epsilon` of one force-closure ``W (d, K)`` from hulls of growing column
    subsets (the module docstring's certificate); the full hull where it does not hold."""
    d, K = W.shape
    if d < 2 or K <= _SUBSET_MIN_COLUMNS * d:
        return _hull_epsilon(W)
    cols = W.T
    tol = SUBSET_SUPPORT_TOL * float(np.abs(W).max())
    chosen = np.zeros(K, dtype=bool)
    # the columns extreme along each principal axis of the set, both ways
    axes = np.linalg.svd(W - W.mean(axis=1, keepdims=True), full_matrices=False)[0]
    along = axes.T @ W
    chosen[np.argmax(along, axis=1)] = True
    chosen[np.argmin(along, axis=1)] = True
    for _ in range(_SUBSET_ROUNDS):
        if chosen.sum() <= d:
            break
        hull = qhull(cols[chosen])
        if hull is None:  # a flat or refused subset: the full hull decides
            break
        eq = hull.equations
        low = np.argsort(eq[:, -1])[::-1][:_SUBSET_FACETS]  # lowest offsets first
        support = eq[low, :-1] @ W  # (f, K)
        excess = support.max(axis=1) + eq[low, -1]
        if excess[0] <= tol:
            return float(max(0.0, -eq[low[0], -1]))
        new = np.argmax(support[excess > tol], axis=1)
        new = new[~chosen[new]]
        if new.size == 0:  # cannot happen: qhull's facets contain S
            break
        chosen[new] = True
    logger.debug("growing subsets did not certify epsilon of a wrench set (shape %s); "
                 "full hull", W.shape)
    return _hull_epsilon(np.unique(W, axis=1))


def _distance(W: np.ndarray) -> float:
    """Distance from the origin to conv(``W (d, K)``) at unit scale (:func:`hull_distance`)."""
    from scipy.optimize import nnls

    d, K = W.shape
    if K == 0:
        return float("inf")  # the distance to the empty set
    A = np.vstack([W, np.ones((1, K))])
    b = np.r_[np.zeros(d), 1.0]
    y = None
    for maxiter in (None, 50 * (K + 1)):  # scipy's default is 3 K iterations
        try:
            y = nnls(A, b, maxiter=maxiter)[0]
            break
        except RuntimeError:
            continue
    if y is None or not y.sum() > 0:
        logger.warning("NNLS found no nearest point of a wrench set (shape %s); the "
                       "distance is NaN", W.shape)
        return float("nan")
    return float(np.linalg.norm(W @ (y / y.sum())))


def hull_distance(W: ArrayLike) -> float:
    """Euclidean distance from the origin to conv(columns of ``W (d, K)``).

    One exact method: the nearest point of the cone of lifted columns ``(w_j, 1)`` to
    ``(0, 1)`` is ``s (h, 1)`` with ``h`` the nearest point of conv(W) (for fixed ``h``
    the best ``s`` is ``1 / (1 + |h|^2)``, leaving ``|h|^2 / (1 + |h|^2)``, increasing in
    ``|h|``), so scipy's active-set NNLS (Lawson and Hanson) on ``[W; 1] x ~ (0, 1)``
    finds ``h = W x / sum(x)`` exactly, up to rounding, on ``W`` scaled to unit size. It
    replaced a Clarabel QP polished on its support and cross-checked by this same NNLS:
    the QP's absolute gap tolerance made small distances up to 1e-3 relative too large,
    the polish failed on wide supports, and NNLS alone agreed with the best of the three
    to 5e-14 on random sets, 18x faster. The distance is ``||W x||`` of the weights found,
    never the square root of an objective.

    Parameters
    ----------
    W : (d, K) float64
        One wrench matrix (dimensionless columns).

    Returns
    -------
    float
        The distance, in the units of ``W``; within rounding of 0 when the origin is in
        the (closed) hull; ``inf`` for ``K = 0`` (no columns, an empty hull).

    Raises
    ------
    ValueError
        ``W`` not 2-dimensional or not finite.

    Examples
    --------
    The columns ``(1, 1)`` and ``(1, 2)``: the hull's nearest point to the origin is ``(1, 1)``:

    >>> import numpy as np
    >>> from meshgrasp.statics import hull_distance
    >>> round(hull_distance(np.array([[1.0, 1.0], [1.0, 2.0]])), 4)
    1.4142
    """
    Wb, batched = as_wrench_batch(W)
    if batched:
        raise ValueError(f"W must be one (d, K) wrench matrix, got shape {Wb.shape}")
    Ws, exponent = unit_scale(Wb)
    return float(np.ldexp(_distance(Ws[0]), exponent[0]))


def _closure_and_epsilon(Ws: np.ndarray, exponent: np.ndarray, method: str = "hull"
                         ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`closure_and_epsilon` of a unit-scaled batch (``ldexp(Ws, exponent)`` is W)."""
    closure = decide(Ws)
    out = np.zeros(Ws.shape[0])
    one = _subset_epsilon if method == "subsets" else _hull_epsilon
    for i in np.flatnonzero(closure):
        out[i] = np.ldexp(one(Ws[i]), exponent[i])
    return closure, out


def _check_method(method: object) -> str:
    if method not in _METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, _METHODS))}, got "
                         f"{method!r}")
    return str(method)


def closure_and_epsilon(W: ArrayLike, *, method: str = "hull") -> tuple[np.ndarray, np.ndarray]:
    """Force-closure verdicts and epsilon of a batch, deciding closure once.

    Scorers that need both call this instead of :func:`meshgrasp.is_force_closure` then
    :func:`epsilon_quality`, which would decide closure twice.

    Parameters
    ----------
    W : (b, d, K) float64
        A batch of wrench matrices.
    method : {"hull", "subsets"}
        How epsilon is read: from every facet of the hull, or from hulls of growing
        column subsets, certified on every column (the module docstring; the same
        number, faster for many columns).

    Returns
    -------
    force_closure : (b,) bool
    epsilon : (b,) float64
        As :func:`epsilon_quality` (unsigned).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import closure_and_epsilon, wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, num_edges=8,
    ...                   center=np.zeros(3), characteristic_length=0.0866)
    >>> closure, epsilon = closure_and_epsilon(np.stack([W, 2.0 * W]))
    >>> closure, epsilon.round(4)
    (array([ True,  True]), array([0.0574, 0.1148]))
    """
    method = _check_method(method)
    Wb, _ = as_wrench_batch(W)
    return _closure_and_epsilon(*unit_scale(Wb), method)


def epsilon_quality(W: ArrayLike, *, signed: bool = False, method: str = "hull"
                    ) -> FloatOrArray:
    """Ferrari–Canny epsilon (L1) of a grasp or a batch.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        Wrench matrix (dimensionless columns, see :func:`meshgrasp.wrench_matrix`).
    signed : bool
        When True, a grasp that is not force closure scores minus the Euclidean distance
        from the origin to conv(W) (:func:`hull_distance`; a continuous score for near
        misses; 0 exactly when the origin is on the hull, within ``EPSILON_TOL`` of W's
        scale; ``-inf`` for a W with no columns).
    method : {"hull", "subsets"}
        As :func:`closure_and_epsilon`: every facet, or growing subsets certified on
        every column (the same number).

    Returns
    -------
    float or (b,) float64
        The radius of the largest origin-centred ball inside the hull for force-closure
        grasps, else 0.0 (or the signed distance). Scales with ``W``. Never NaN for a
        closure grasp: where qhull refuses the hull, a joggled hull re-evaluated on the
        real columns or the qhull-free polar method answers
        (:mod:`meshgrasp.statics.hull`).

    Raises
    ------
    ValueError
        ``W`` not 2- or 3-dimensional, complex or not finite; ``signed`` not a bool;
        ``method`` not one of the two.

    Examples
    --------
    Three fingertips on a 10 cm cube (friction 0.5, eight cone edges); ``signed=True`` gives
    minus the distance to the hull for a grasp that is not closure:

    >>> import numpy as np
    >>> from meshgrasp.statics import epsilon_quality, wrench_matrix
    >>> points = np.array([[-0.05, 0, 0], [0.05, 0.02, 0], [0.05, -0.02, 0]])
    >>> normals = np.array([[1.0, 0, 0], [-1, 0, 0], [-1, 0, 0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, num_edges=8,
    ...                   center=np.zeros(3), characteristic_length=0.0866)
    >>> round(epsilon_quality(W), 4)
    0.0574
    >>> round(epsilon_quality(np.array([[1.0, 1.0], [1.0, 2.0]]), signed=True), 4)
    -1.4142
    """
    signed = check_bool("signed", signed)
    method = _check_method(method)
    Wb, batched = as_wrench_batch(W)
    Ws, exponent = unit_scale(Wb)
    closure, out = _closure_and_epsilon(Ws, exponent, method)
    if signed:
        for i in np.flatnonzero(~closure):
            dist = _distance(Ws[i])
            out[i] = -np.ldexp(dist, exponent[i]) if dist > EPSILON_TOL else 0.0
    return out if batched else float(out[0])


def volume_quality(W: ArrayLike) -> FloatOrArray:
    """Volume of conv(columns of W), in (dimensionless wrench units)^d.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64

    Returns
    -------
    float or (b,) float64
        0.0 for a flat (rank-deficient) set, whether or not it is force closure; NaN
        (logged) only if qhull refuses a full-dimensional set with its defaults, ``Q12``
        and ``QJ`` (the joggled volume is within ~1e-11 relative). For ``d = 1`` the length
        of the interval. Scales with ``W``: as ``c^d``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import volume_quality
    >>> round(volume_quality(np.array([[1.0, -1.0, 0.0], [0.0, 0.0, 1.0]])), 4)  # a triangle
    1.0
    """
    Wb, batched = as_wrench_batch(W)
    Ws, exponent = unit_scale(Wb)
    out = np.zeros(Wb.shape[0])
    d, K = Wb.shape[1:]
    if K > d:
        s = np.linalg.svd(Ws - Ws.mean(axis=-1, keepdims=True), compute_uv=False)
        full = s[:, -1] > RANK_TOL * s[:, 0]  # relative: W's scale does not matter
        for i in np.flatnonzero(full):
            if d == 1:
                out[i] = np.ldexp(Ws[i].max() - Ws[i].min(), exponent[i])
                continue
            hull = qhull(Ws[i].T, joggle=True)
            if hull is None:
                # a full-dimensional set whose hull qhull refuses: say so, never a silent 0
                logger.warning("qhull could not build the hull of a full-rank wrench set "
                               "(shape %s); volume is NaN", Wb[i].shape)
                out[i] = np.nan
                continue
            with np.errstate(over="ignore"):  # (1e100)^6 is not a float: inf
                out[i] = np.ldexp(hull.volume, d * int(exponent[i]))
    return out if batched else float(out[0])
