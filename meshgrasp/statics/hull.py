"""The one place meshgrasp builds convex hulls with qhull (numpy and scipy only).

Every hull the statics read goes through :func:`facets` (the facet hyperplanes of a point
set: epsilon, the L-infinity bracket, the per-contact sets of the projection) or
:func:`qhull` (scipy's ``ConvexHull`` itself, where its volume or vertices are needed), and
so do :func:`meshgrasp.mesh.sizes.narrowest_width` and the union's hull planes
(``meshgrasp.mesh._union``); trimesh's own ``convex_hull`` (objects, collision) is trimesh's.
No answer depends on one qhull build passing its topology checks:

1. scipy's defaults (``Qx Qt`` in 6-D), then ``Q12`` (finely linearized cones trip the
   QH6271 "wide merge due to dupridge" check on a full-dimensional hull). A hull is
   accepted only when its equations are finite and every input point lies on the inner
   side of every facet to within ``HULL_MISS_TOL`` of the points' scale; any
   :class:`~scipy.spatial.QhullError`, NaN facet or missed point is a refusal.
2. A joggled hull (``QJ``): its facet normals are kept and each offset is recomputed as
   the support value ``max_k a . p_k`` over the real, unjoggled points, so every
   half-space ``a . x <= b`` contains the true hull and ``min b`` is an upper bound on the
   origin's inradius, within the joggle (~1e-11 relative) of it.
3. No qhull at all: the facets of ``conv(P)`` are the vertices of the polar polytope
   ``{y : (p_k - c) . y <= 1}`` (``c`` the centroid, interior for a full-dimensional
   set), enumerated by the double-description method (Motzkin et al. 1953; Fukuda and
   Prodon, "Double description method revisited", 1996) with the combinatorial
   adjacency test. Offsets are again the support values over the real points.

The fallbacks run only on a refusal, so the common path costs one qhull call and a
``(64, d) x (d, K)`` check of its lowest facets (all ``F`` where every facet is read).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from scipy.spatial import ConvexHull

__all__ = ["Facets", "facets", "qhull", "HULL_MISS_TOL"]

logger = logging.getLogger(__name__)

#: A qhull facet that leaves an input point more than this (relative to the points'
#: largest coordinate) outside is a refusal: the hull missed a column.
HULL_MISS_TOL = 1e-9

#: Facets of lowest offset checked against every point when not all are (``every``).
_CHECKED_FACETS = 64

#: Smallest singular value of a full-dimensional point set, relative to its largest.
_FLAT_TOL = 1e-12

#: Facets refitted through the real points after a joggle (the lowest ones: epsilon).
_POLISH_FACETS = 64

#: Distances (relative to the points' scale) within which a point is taken to lie on a
#: joggled facet, tried in turn.
_POLISH_TOLS = (1e-9, 1e-7, 1e-5)

#: Relative tolerance of the double-description method's sign tests (unit-scale points).
_DD_TOL = 1e-10

#: Entries of the double description's largest temporary matrix (float32: 16 MiB).
_DD_BUDGET = 1 << 22

#: Extreme rays the double-description method keeps at most before giving up (memory).
_DD_MAX_RAYS = 200_000


@dataclass(frozen=True)
class Facets:
    """Facet half-spaces ``normals @ x <= offsets`` that contain conv(points).

    Attributes
    ----------
    normals : (F, d) float64
        Unit outward normals.
    offsets : (F,) float64
        Offsets, in the points' units: for a point set holding the origin, each is the
        distance from the origin to its facet hyperplane.
    method : str
        ``"qhull"``, ``"Q12"``, ``"QJ"`` (joggled, offsets re-evaluated) or ``"polar"``
        (no qhull).
    """

    normals: np.ndarray
    offsets: np.ndarray
    method: str


def _misses(eq: np.ndarray, points: np.ndarray, every: bool) -> bool:
    """True when qhull's equations ``eq (F, d + 1)`` are not a hull of ``points (K, d)``.

    Every equation must be finite. The support check (no point outside a facet) covers the
    :data:`_CHECKED_FACETS` facets of lowest offset, or all of them with ``every``: the
    values read from a hull are its lowest offsets (epsilon, widths, the L-infinity lower
    bound), and a hull that missed points lies inside the true one, so once its lowest
    facet supports every point, that offset is the true minimum.
    """
    if eq.size == 0 or not np.all(np.isfinite(eq)):
        return True
    if not every and len(eq) > _CHECKED_FACETS:
        eq = eq[np.argpartition(eq[:, -1], -_CHECKED_FACETS)[-_CHECKED_FACETS:]]
    scale = max(float(np.abs(points).max(initial=0.0)), float(np.finfo(float).tiny))
    worst = float(((eq[:, :-1] @ points.T).max(axis=1) + eq[:, -1]).max())
    return worst > HULL_MISS_TOL * scale


def qhull(points: np.ndarray, *, joggle: bool = False, every: bool = False
          ) -> ConvexHull | None:
    """scipy ConvexHull of ``points (K, d)``, checked; None when every option refuses.

    Options tried: scipy's defaults, then ``Q12``, then (``joggle``) ``QJ``. A hull with
    a non-finite equation or one that leaves a point outside (:data:`HULL_MISS_TOL`) of
    its lowest facets (of every facet with ``every``: :func:`_misses`) counts as a
    refusal. Never raises and never prints.
    """
    from scipy.spatial import ConvexHull

    options: tuple[str | None, ...] = (None, "Q12", "QJ") if joggle else (None, "Q12")
    for option in options:
        try:
            hull = ConvexHull(points, qhull_options=option)
        except Exception as exc:  # QhullError of any code, ValueError, memory
            logger.debug("qhull (%s) refused %s points: %s", option or "defaults",
                         points.shape, str(exc).splitlines()[0] if str(exc) else exc)
            continue
        if option != "QJ" and _misses(hull.equations, points, every):
            logger.debug("qhull (%s) returned a hull that misses a point of %s",
                         option or "defaults", points.shape)
            continue
        return hull
    return None


def facets(points: np.ndarray, *, every: bool = False) -> Facets | None:
    """Facet half-spaces of conv(``points (K, d)``), whatever qhull does.

    Parameters
    ----------
    points : (K, d) float64
        A full-dimensional point set (``d >= 2``), finite.
    every : bool
        Check every qhull facet against every point (where all facets are read as
        inequalities), not only the lowest ones (where the smallest offset is read).

    Returns
    -------
    Facets or None
        None only for a set that is flat (not full-dimensional) within rounding.
    """
    from scipy.spatial import ConvexHull

    hull = qhull(points, every=every)
    if hull is not None:
        eq = hull.equations
        return Facets(eq[:, :-1], -eq[:, -1], "qhull")
    if _flat(points):
        return None  # no facets to find (a joggle would invent a thin hull)
    try:
        eq = ConvexHull(points, qhull_options="QJ").equations
    except Exception as exc:
        logger.debug("joggled qhull refused %s points: %s", points.shape, exc)
    else:
        found = _reevaluated(eq[:, :-1], points, "QJ")
        if found is not None:
            logger.debug("qhull refused %s points; joggled hull, offsets re-evaluated",
                         points.shape)
            return found
    found = _polar_facets(points)
    if found is not None:
        logger.debug("qhull refused %s points; facets by double description (%d)",
                     points.shape, len(found.offsets))
    return found


def _reevaluated(normals: np.ndarray, points: np.ndarray, method: str) -> Facets | None:
    """Unit ``normals`` with offsets recomputed as support values over ``points``."""
    if normals.size == 0 or not np.all(np.isfinite(normals)):
        return None
    length = np.linalg.norm(normals, axis=1)
    keep = length > 0.5  # unit up to rounding; a zero row is no facet
    if not keep.any():
        return None
    a = normals[keep] / length[keep, None]
    b = (a @ points.T).max(axis=1)
    _polish(a, b, points)
    return Facets(a, b, method)


def _polish(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> None:
    """Refit the lowest facets through the real points on them, in place.

    A joggled facet's normal is off by the joggle, and so its support value (an honest
    bound) is high by as much. The hyperplane fitted to the points within a tolerance of
    it (the smallest right singular vector of the centred points) is the true facet's
    when they span ``d - 1`` dimensions; its support value replaces the offset where it is
    lower. Every value is still ``max_k a . p_k`` of a unit ``a``, so still honest.
    """
    K, d = points.shape
    scale = max(float(np.abs(points).max(initial=0.0)), float(np.finfo(float).tiny))
    lowest = np.argsort(b)[:_POLISH_FACETS]
    for f in lowest:
        gap = b[f] - points @ a[f]
        for tol in _POLISH_TOLS:
            on = points[gap <= tol * scale]
            if len(on) < d:
                continue
            _, sv, vt = np.linalg.svd(on - on.mean(axis=0))
            if sv[-1] > 1e3 * np.finfo(float).eps * scale * np.sqrt(len(on)):
                continue  # not one hyperplane within rounding
            n = vt[-1] if vt[-1] @ a[f] > 0 else -vt[-1]
            h = float((points @ n).max())
            if h < b[f]:
                a[f], b[f] = n, h
            break


def _flat(points: np.ndarray) -> bool:
    """True when ``points (K, d)`` span less than ``d`` dimensions (within rounding)."""
    K, d = points.shape
    if d < 2 or K <= d or not np.all(np.isfinite(points)):
        return True
    s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return not s[-1] > _FLAT_TOL * s[0]


def _polar_facets(points: np.ndarray) -> Facets | None:
    """Facets of conv(points) without qhull: the polar's vertices by double description."""
    P = np.asarray(points, dtype=np.float64)
    K, d = P.shape
    if d < 2 or K <= d:
        return None
    c = P.mean(axis=0)
    scale = float(np.abs(P - c).max(initial=0.0))
    if not scale > 0:
        return None
    X = (P - c) / scale
    if _flat(X):
        return None  # the centroid is on the boundary, the polar unbounded
    y = _polar_vertices(X)
    if y is None or len(y) == 0:
        return None
    return _reevaluated(y, P, "polar")


def _polar_vertices(X: np.ndarray) -> np.ndarray | None:
    """Vertices ``y`` of ``{y : X y <= 1}`` (bounded: the origin interior to conv(X)).

    The double-description method on the cone ``{z = (t, y) : t - x_k . y >= 0}``: start
    from the simplicial cone of ``d + 1`` independent rows, add the others one at a time,
    keep the rays on the inner side and join each adjacent pair across the new
    hyperplane (adjacent: their common tight rows lie in no third ray's tight set).
    """
    from scipy.linalg import qr

    K, d = X.shape
    B = np.hstack([np.ones((K, 1)), -X])  # row k: t - x_k . y >= 0
    D = d + 1
    _, _, piv = qr(B.T, pivoting=True, mode="economic")
    first = piv[:D]
    try:
        R = np.linalg.inv(B[first]).T  # rays: columns of the inverse, one per row
    except np.linalg.LinAlgError:
        return None
    R /= np.linalg.norm(R, axis=1, keepdims=True)
    # tight[i, k]: ray i on the hyperplane of row k (only rows added so far are set)
    tight = np.zeros((D, K), dtype=bool)
    tight[:, first] = ~np.eye(D, dtype=bool)
    done = np.zeros(K, dtype=bool)
    done[first] = True
    rest = [int(k) for k in np.argsort(-np.linalg.norm(X, axis=1)) if not done[k]]
    for k in rest:
        v = R @ B[k]
        plus, zero, minus = v > _DD_TOL, np.abs(v) <= _DD_TOL, v < -_DD_TOL
        tight[zero, k] = True
        if not minus.any():
            done[k] = True
            continue
        ip, im = np.flatnonzero(plus), np.flatnonzero(minus)
        Td = tight[:, done].astype(np.float32)  # counts below 2^24 are exact in float32
        new_rays: list[np.ndarray] = []
        new_tight: list[np.ndarray] = []
        step = max(1, _DD_BUDGET // im.size)
        pairs = max(1, _DD_BUDGET // len(R))
        for lo in range(0, ip.size, step):  # (step, |minus|) counts at a time
            count = Td[ip[lo:lo + step]] @ Td[im].T  # rows tight at both rays
            pi, mi = np.nonzero(count >= D - 2)
            for at in range(0, pi.size, pairs):  # (pairs, rays) subset tests at a time
                a = ip[lo + pi[at:at + pairs]]
                b = im[mi[at:at + pairs]]
                r, t = _joined(R, Td, v, a, b, K, done, k)
                new_rays.append(r)
                new_tight.append(t)
        keep = ~minus
        R = np.vstack([R[keep], *new_rays])
        tight = np.vstack([tight[keep], *new_tight])
        done[k] = True
        if len(R) > _DD_MAX_RAYS:
            logger.debug("double description stopped at %d rays", len(R))
            return None
    t = R[:, 0]
    if not np.all(t > _DD_TOL):
        return None  # an unbounded polar: the origin was not interior
    return R[:, 1:] / t[:, None]


def _joined(R: np.ndarray, Td: np.ndarray, v: np.ndarray, a: np.ndarray, b: np.ndarray,
            K: int, done: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """New rays (unit) and tight sets from the adjacent pairs among ``(a, b)``.

    ``a`` on the inner side of the new row ``k`` (``v > 0``), ``b`` outside; adjacent when
    no third ray is tight on every row that both are tight on.
    """
    common = Td[a] * Td[b]  # (c, rows added)
    held = (common @ Td.T) >= common.sum(axis=1, keepdims=True)
    held[np.arange(a.size), a] = False
    held[np.arange(a.size), b] = False
    adj = ~held.any(axis=1)
    a, b, common = a[adj], b[adj], common[adj]
    r = v[a, None] * R[b] - v[b, None] * R[a]
    norm = np.linalg.norm(r, axis=1)
    ok = norm > 0
    t = np.zeros((int(ok.sum()), K), dtype=bool)
    t[:, done] = common[ok] > 0
    t[:, k] = True
    return r[ok] / norm[ok, None], t
