"""L-infinity epsilon: the largest ball in the Minkowski sum of per-contact wrench sets.

The set. Contact ``i`` with linearized-cone generators ``w_i1 .. w_ig`` (the columns of a
wrench matrix that belong to it, unit normal force each, see :mod:`meshgrasp.statics.wrench`) can
apply any wrench of ``A_i = conv({0} U {w_i1 .. w_ig})``: a force in its (linearized)
cone with normal component at most 1, each contact bounded on its own. The grasp wrench
set is the Minkowski sum ``S = A_1 + ... + A_n``, and the L-infinity epsilon is the radius
of the largest origin-centred ball inside ``S``. This is the set of Ferrari and Canny
("Planning optimal grasps", ICRA 1992, the ``L_inf`` metric) as GraspIt! builds it
(Miller and Allen, "GraspIt! A versatile simulator for robotic grasping", IEEE RAM 2004):
the direct construction sums one point of each ``{0} U W_i``, ``(g + 1)^n`` points, and
takes their hull (:func:`linf_epsilon_direct`, the reference).

The method for two soft fingers or three point contacts: projection. ``S`` is the image of
the product of the contacts' sets (each written as inequalities in its own coordinates by
one small qhull call) under the grasp map, and Fourier–Motzkin elimination of the
internal forces writes ``S`` itself as inequalities ``a . w <= b``; the ball's radius is
``min b / |a|``, exact (:mod:`meshgrasp.statics._minkowski`). ``rounds`` is 0 for these.

The method otherwise (no Minkowski hull). ``S`` is never built. Its support function is cheap,

    h(u) = max_{s in S} u . s = sum_i max(0, max_j u . w_ij),

and its maximiser ``s(u)`` (a vertex of ``S`` for generic ``u``) is the sum of each
contact's best generator (or 0). We keep an inner polytope ``P = conv(V)`` with ``V`` a set
of points of ``S`` (first the support points at the ``2 d`` axis directions, then those at
its facet normals, the hull rebuilt each round), and

* lower bound: ``P`` lies inside ``S``, so the ball of ``P``, ``min_f b_f`` over its facets
  ``a_f . x <= b_f`` (``|a_f| = 1``, from :func:`meshgrasp.statics.hull.facets`: qhull's
  equations, or where qhull refuses a joggled hull's normals with support-value offsets,
  or the qhull-free polar method), lies in ``S``;
* upper bound: for any unit ``u``, the ball of ``S`` lies in ``{x : u . x <= h(u)}``, so
  ``eps <= h(u)``; we take the minimum of ``h`` over every facet normal evaluated.

Each round evaluates ``h`` at the normals of the facets of ``P`` whose offset is below the
current upper bound and adds the support points of those that ``S`` pokes out of
(``h(a_f) > b_f``). A facet with ``h(a_f) = b_f`` is a facet of ``S``; when the lowest facet
of ``P`` is one, the bounds meet and the value is exact. Rounds stop when
``upper - lower <= rtol * upper`` (``rtol`` small: exact up to round-off; ``rtol = 0.01``:
a certified 1 % bracket) or after ``max_rounds`` (the bracket says how far it got).

Bounds relied on (tested). With ``L = conv({0} U W)`` the L1 set (Ferrari–Canny's
epsilon for a closure grasp, whose hull holds the origin, is the ball of ``L``):

* ``L`` lies in ``S``: each ``A_k`` lies in ``S`` (take 0 from the other contacts, as
  every ``A_i`` holds 0) and ``S`` is convex, so ``conv(U A_k) = L`` does. Hence
  ``eps_L1 <= eps_inf``.
* ``S`` lies in ``n L``: ``a_1 + ... + a_n = n * (a_1 + ... + a_n) / n`` and the mean of
  points of the ``A_k`` lies in ``conv(U A_k) = L``. Hence ``eps_inf <= n eps_L1``.
* The origin is interior to ``S`` exactly when it is interior to ``conv(W)`` (force
  closure): the cone spanned by ``S`` is the cone spanned by ``W``. So a grasp that is not
  force closure scores 0, like the L1 epsilon, and is decided by
  :func:`meshgrasp.statics._certify.decide` before any hull.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp.statics import _minkowski
from meshgrasp.statics._certify import as_wrench_batch, decide
from meshgrasp.statics.hull import facets, qhull
from meshgrasp.tolerances import LINF_EXACT_RTOL
from meshgrasp.typed import ArrayLike

__all__ = ["LinfEpsilon", "linf_epsilon", "linf_epsilon_direct", "support_function"]

logger = logging.getLogger(__name__)

#: Largest number of points the direct reference builds before refusing (memory, time).
_DIRECT_MAX_POINTS = 2_000_000


@dataclass(frozen=True)
class LinfEpsilon:
    """Certified bracket of the L-infinity epsilon of a batch.

    Attributes
    ----------
    lower : (b,) float64
        The ball radius of an inner polytope of ``S`` (a proven lower bound; 0 for grasps
        that are not force closure). Dimensionless wrench units.
    upper : (b,) float64
        The smallest support value ``h(u)`` met (a proven upper bound).
    rounds : (b,) int64
        Refinement rounds used (0 for grasps that are not force closure and for those
        answered exactly by projection, where ``lower == upper``).
    """

    lower: np.ndarray
    upper: np.ndarray
    rounds: np.ndarray

    @property
    def value(self) -> np.ndarray:
        """The certified value: ``lower`` (never above the true epsilon)."""
        return self.lower

    @property
    def gap(self) -> np.ndarray:
        """Relative width ``(upper - lower) / upper`` (0 where both are 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (self.upper - self.lower) / self.upper
        return np.where(self.upper > 0, g, 0.0)


def _split(W: np.ndarray, contacts: int) -> int:
    K = W.shape[-1]
    if K % contacts:
        raise ValueError(f"W has {K} columns, not a multiple of contacts={contacts}: "
                         "the columns must be contact-major, g per contact "
                         "(meshgrasp.wrench_matrix)")
    return K // contacts


def _support(U: np.ndarray, W: np.ndarray, contacts: int) -> tuple[np.ndarray, np.ndarray]:
    """``h(u)`` and the support point ``s(u)`` for directions ``U (m, d)``."""
    m = U.shape[0]
    g = W.shape[1] // contacts
    proj = (U @ W).reshape(m, contacts, g)
    best = proj.argmax(axis=-1)  # (m, n)
    top = np.take_along_axis(proj, best[..., None], axis=-1)[..., 0]
    push = top > 0.0  # a contact whose best generator points away from u contributes 0
    h = np.where(push, top, 0.0).sum(axis=-1)
    cols = best + g * np.arange(contacts)
    points = np.einsum("mnd,mn->md", W.T[cols], push.astype(float))
    return h, points


def support_function(W: ArrayLike, contacts: int, directions: ArrayLike) -> np.ndarray:
    """Support function ``h_S(u)`` of the Minkowski sum of per-contact wrench sets.

    Parameters
    ----------
    W : (d, K) float64
        One wrench matrix, contact-major (``K = contacts * g``).
    contacts : int
        Number of contacts ``n``.
    directions : (m, d) float64
        Directions ``u`` (any length: ``h`` is positively homogeneous).

    Returns
    -------
    (m,) float64
        ``sum_i max(0, max_j u . w_ij)``.
    """
    Wb, batched = as_wrench_batch(W)
    if batched:
        raise ValueError(f"W must be one (d, K) wrench matrix here, got shape {Wb.shape}")
    n = check_int("contacts", contacts, minimum=1)
    _split(Wb, n)  # (b, d, K): an empty batch has columns too
    U = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    if U.shape[-1] != Wb.shape[1] or U.ndim != 2:
        raise ValueError(f"directions must have shape (m, {Wb.shape[1]}), got {U.shape}")
    return _support(U, Wb[0], n)[0]


def _bracket_one(W: np.ndarray, contacts: int, rtol: float, max_rounds: int,
                 per_round: int) -> tuple[float, float, int]:
    d = W.shape[0]
    # start small: S's support points at the 2d axis directions (a full-dimensional inner
    # polytope about the origin for a closure grasp); the L1 set's 2-4x larger hull is
    # slower to refine. Flat or refused: the L1 set {0} U W.
    _, pts = _support(np.vstack([np.eye(d), -np.eye(d)]), W, contacts)
    pts = np.unique(pts, axis=0)
    hull = facets(pts) if len(pts) > d else None
    if hull is None:
        pts = np.vstack([np.zeros((1, d)), W.T, pts])
        hull = facets(pts)
    if hull is None:
        logger.warning("no hull of the L1 set of a force-closure wrench set (shape %s), "
                       "with or without qhull; L-infinity epsilon is NaN", W.shape)
        return float("nan"), float("nan"), 0
    upper = np.inf
    lower = 0.0
    rounds = 0
    while True:
        normals, offsets = hull.normals, hull.offsets
        lower = float(offsets.min())
        live = np.flatnonzero(offsets < upper)
        if live.size == 0:  # the lowest facet sits at the upper bound: exact
            lower = min(lower, upper)
            break
        h, s = _support(normals[live], W, contacts)
        upper = min(upper, float(h.min()))
        if upper - lower <= rtol * upper or rounds >= max_rounds:
            break
        poke = h > offsets[live] + rtol * upper
        if not poke.any():  # every facet under the bound is a facet of S: exact
            break
        # the lowest facets first: they decide the lower bound
        order = np.argsort(offsets[live][poke])[:per_round]
        new = np.unique(s[poke][order], axis=0)
        pts = np.vstack([pts, new])
        # rebuilt, not ConvexHull.add_points: on some inputs incremental qhull ends the
        # whole process with its topology error (exit status 7) instead of raising
        grown = facets(pts)
        if grown is None:
            logger.warning("no hull of the refined inner polytope (%d points); keeping "
                           "the last certified bracket", len(pts))
            break
        hull = grown
        rounds += 1
    # lower above upper is qhull's round-off (~1e-16) on an exact answer
    return max(0.0, min(lower, upper)), max(0.0, upper), rounds


def linf_epsilon(W: ArrayLike, contacts: int, *, rtol: float = LINF_EXACT_RTOL,
                 max_rounds: int = 200, per_round: int = 8) -> LinfEpsilon:
    """L-infinity epsilon (each contact's normal force at most 1) of a grasp or a batch.

    See the module docstring for the set, the method and the bounds it relies on.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        Wrench matrices, contact-major: contact ``i`` owns columns ``i*g .. (i+1)*g - 1``
        with ``g = K / contacts`` (as :func:`meshgrasp.wrench_matrix` builds them).
    contacts : int
        Number of contacts ``n`` (the same for the whole batch).
    rtol : float
        Stop when ``upper - lower <= rtol * upper``. The default (``LINF_EXACT_RTOL``)
        gives the exact value up to round-off; ``0.01`` a certified 1 % bracket, much
        sooner for 4 or more contacts. Grasps with at most three internal forces (two
        soft fingers, three point contacts) are exact by projection whatever ``rtol``.
    max_rounds : int
        Refinement rounds at most per grasp; the returned bracket is certified whatever
        the number of rounds.
    per_round : int
        Support points added per round at most (the lowest facets first).

    Returns
    -------
    LinfEpsilon
        ``lower``, ``upper`` (``(b,)``, or ``(1,)`` for one grasp) and ``rounds``;
        ``.value`` is the certified ``lower``. Grasps that are not force closure (rank
        deficient, flat, duplicate contacts) get 0 and 0. Never NaN for a closure grasp
        whatever qhull does (:mod:`meshgrasp.statics.hull`'s fallbacks).

    Raises
    ------
    ValueError
        ``W`` mis-shaped or not finite, ``contacts`` not a positive integer dividing the
        column count, ``rtol`` negative, ``max_rounds`` or ``per_round`` below 0 / 1.
    """
    Wb, _ = as_wrench_batch(W)
    n = check_int("contacts", contacts, minimum=1)
    _split(Wb, n)  # (b, d, K): an empty batch has columns too
    tol = check_positive("rtol", rtol, allow_zero=True)
    rounds_max = check_int("max_rounds", max_rounds, minimum=0)
    per = check_int("per_round", per_round, minimum=1)
    b = Wb.shape[0]
    lower, upper = np.zeros(b), np.zeros(b)
    rounds = np.zeros(b, dtype=np.int64)
    closure = np.flatnonzero(decide(Wb))
    exact = _projected(Wb, n, closure)
    for i in closure.tolist():
        if i in exact:
            lower[i] = upper[i] = exact[i]
        else:
            lower[i], upper[i], rounds[i] = _bracket_one(Wb[i], n, tol, rounds_max, per)
    return LinfEpsilon(lower=lower, upper=upper, rounds=rounds)


def _projected(Wb: np.ndarray, contacts: int, index: np.ndarray) -> dict[int, float]:
    """Exact epsilon by projection for the grasps it handles (few internal forces).

    Wrench matrices built by :func:`meshgrasp.wrench_matrix` are recognised (checked to
    round-off) and need no hull; others get each contact's set from one small qhull call.
    """
    dim, K = Wb.shape[1:]
    g = K // contacts
    out: dict[int, float] = {}
    if index.size == 0:
        return out
    fitted = _minkowski.fit_standard(Wb[index], contacts)
    rest = index
    if fitted is not None:
        G, C, d, fits = fitted
        k = G.shape[2] - dim
        if 0 <= k <= _minkowski.MAX_INTERNAL and (k < _minkowski.MAX_INTERNAL
                                                 or C.shape[1] <= _minkowski.MAX_ROWS_THREE):
            A, rhs, live, full = _minkowski.project(G[fits], C[fits], d[fits])
            eps = _minkowski.inradius(A, rhs, live)
            for i, e, f in zip(index[fits].tolist(), eps, full, strict=True):
                if f and np.isfinite(e):  # otherwise the hull method decides
                    out[i] = max(0.0, float(e))
            rest = index[~fits]
    groups: dict[tuple[int, int], list[tuple[int, tuple[np.ndarray, np.ndarray, np.ndarray]]]]
    groups = {}
    for i in rest.tolist():
        parts = [_minkowski.local_rows(Wb[i][:, c * g:(c + 1) * g]) for c in range(contacts)]
        if any(p is None for p in parts):
            continue
        G, C, d = _minkowski.product_rows(parts)  # type: ignore[arg-type]
        k = G.shape[1] - dim
        if k < 0 or k > _minkowski.MAX_INTERNAL or (
                k == _minkowski.MAX_INTERNAL and len(d) > _minkowski.MAX_ROWS_THREE):
            continue
        groups.setdefault((G.shape[1], len(d)), []).append((i, (G, C, d)))
    for items in groups.values():
        G = np.stack([it[1][0] for it in items])
        C = np.stack([it[1][1] for it in items])
        d = np.stack([it[1][2] for it in items])
        A, rhs, live, full = _minkowski.project(G, C, d)
        eps = _minkowski.inradius(A, rhs, live)
        for (i, _), e, f in zip(items, eps, full, strict=True):
            if f and np.isfinite(e):
                out[i] = max(0.0, float(e))
    return out


def linf_epsilon_direct(W: ArrayLike, contacts: int) -> np.ndarray:
    """The reference: the ball of the explicit Minkowski hull (GraspIt!'s construction).

    All ``(g + 1)^n`` sums of one point of each ``{0} U W_i``, reduced to the hull's
    vertices after each contact is added (vertices of a Minkowski sum are sums of
    vertices), then qhull. Exponential in ``n``: for tests and benchmarks.

    Parameters
    ----------
    W : (d, K) or (b, d, K) float64
        As :func:`linf_epsilon`.
    contacts : int

    Returns
    -------
    (b,) float64
        The radius (0 for grasps that are not force closure), through
        :func:`meshgrasp.statics.hull.facets` like every hull of the statics.

    Raises
    ------
    ValueError
        As :func:`linf_epsilon`, or when the sum would exceed two million points.
    """
    Wb, _ = as_wrench_batch(W)
    n = check_int("contacts", contacts, minimum=1)
    g = _split(Wb, n)
    d = Wb.shape[1]
    closure = decide(Wb)
    out = np.zeros(Wb.shape[0])
    for i in np.flatnonzero(closure):
        sets = [np.vstack([np.zeros((1, d)), Wb[i][:, k * g:(k + 1) * g].T]) for k in range(n)]
        pts = sets[0]
        for extra in itertools.islice(sets, 1, None):
            if len(pts) * len(extra) > _DIRECT_MAX_POINTS:
                raise ValueError(f"the direct Minkowski sum would hold more than "
                                 f"{_DIRECT_MAX_POINTS} points; use linf_epsilon")
            pts = (pts[:, None, :] + extra[None, :, :]).reshape(-1, d)
            partial = qhull(pts)
            if partial is not None:  # keep the vertices only (flat partial sums keep all)
                pts = pts[partial.vertices]
        found = facets(pts)
        out[i] = np.nan if found is None else max(0.0, float(found.offsets.min()))
    return out
