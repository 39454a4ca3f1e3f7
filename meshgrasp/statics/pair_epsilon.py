"""Exact Ferrari–Canny epsilon of two soft-finger contacts, read from the wrench set's structure.

The general path (:func:`meshgrasp.statics.quality.closure_and_epsilon`) builds the 6-D convex hull
of the ``4 m`` wrench columns with qhull, about 2-5 ms per grasp at ``m = 8``. Two soft
fingers are not a general point cloud, and their hull's facets can be listed directly.

Structure
---------
Contact ``i``'s ``2 m`` columns are ``a_ij +/- t_i`` with ``a_ij = [d_j ; r_i x d_j / rho]``
and ``t_i = [0 ; gamma n_i / rho]`` (:mod:`meshgrasp.statics.wrench`). The ``d_j`` are the vertices
of a regular m-gon and ``d -> [d ; r_i x d / rho]`` is linear, so contact ``i``'s set
``P_i`` is a prism (m-gon x segment) spanning a 3-D affine subspace of ``R^6``. A facet
``F`` of ``conv(P_1 u P_2)`` meets each prism in a face, and ``dim F = 5`` needs
``dim(F n P_1) + dim(F n P_2) >= 4``. The families with a new facet are

* ``(3, 1)``: all of ``P_1`` and an edge of ``P_2`` (``3 m`` candidates), and ``(1, 3)``;
* ``(2, 2)``: a 2-face of each prism (``(m + 2)^2`` candidates).

(``(3, 2)``, ``(2, 3)`` and ``(3, 3)`` add none: when all of ``P_1`` lies on a facet, the
quotient by ``P_1``'s directions maps the 2-face to a polygon or segment in a plane with
``P_1``'s image point, and one of its edges already spans the facet with ``P_1``; a
``(3, 3)`` facet would make the whole set flat. For ``m = 8`` that is 148 of the 169
candidates; ``tests/statics/test_pair_epsilon.py`` checks the facet sets against qhull.) A
candidate is a facet exactly when its face pair spans 5-D and every column lies on one
side. Epsilon is the smallest facet offset when the origin is strictly inside.

Each family is a 3-D or 4-D cross product in a quotient space: with ``Q_i`` an orthonormal
basis of ``R^6`` whose first three columns span ``P_i``'s directions, a ``(3, 1)``
candidate's normal is ``q_k x q_l`` for the edge's end points projected on the last three
columns (``P_1`` projects to a point), and a ``(2, 2)`` candidate's is the 4-D cross
product of three vertices of the second face in the coordinates ``(perp, g_A . par - h_A)``
of the first face ``A`` (its in-prism normal ``g_A`` and offset ``h_A``). All of it is
dense, batched, small linear algebra; no hull is built.

Numerics and fallback
---------------------
Each cross product takes one factor from local coordinates and the others as projected
differences of columns, so short cone edges and thin torsion segments keep their relative
accuracy. A candidate's conditioning ``kappa`` is the cross product's norm over the
product of its factors' lengths (a product of sines), and its offset and support values
carry the error bound ``err = FACET_ERROR_FACTOR * eps_machine * scale / kappa`` (``scale``:
the largest local coordinate; the factor is about 4x the worst error measured against
exact rational arithmetic). A candidate with ``kappa < FACET_RANK_TOL`` spans only 4-D
within rounding (parallel torsion axes make ``m^2`` side-side pairs so on every antipodal
grasp between parallel faces): it is no facet and is dropped. A candidate supports the set
when every column is on one side to within ``err``; epsilon is the smallest offset among
the supporting candidates with ``err <= FACET_RELIABLE_TOL * scale`` (trusted ones). Then

* a trusted facet with the origin more than ``EPSILON_TOL`` outside proves non-closure
  (epsilon 0);
* otherwise, when a supporting untrusted candidate might undercut the answer (its offset
  minus its error bound is not above it), no trusted facet is found, or every column lies
  on one candidate hyperplane (a flat set), the grasp goes to qhull
  (``quality.closure_and_epsilon``);
* otherwise the inscribed ball of radius epsilon proves an LP margin
  ``t* >= lam / (K (1 + lam))``, ``lam = epsilon / |mean column|``: at or above
  ``FACET_LP_SAFE_MARGIN`` the grasp is closure; below it :func:`meshgrasp.statics._certify.decide`
  gives the verdict, as on the general path, and epsilon is the facet answer where it
  says closure.

Inputs outside the model (``torsion = 0``, a frictionless contact, coincident contacts)
go to qhull too. Every grasp that leaves the fast path is counted
(:class:`~meshgrasp.statics._facets.FacetReport`) and logged at debug level, by reason;
:mod:`meshgrasp.statics._facets` holds these decisions.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np

from meshgrasp.statics import _facets as fe
from meshgrasp.statics._facets import polygon_extremes
from meshgrasp.typed import ArrayLike

__all__ = ["pair_closure_and_epsilon", "pair_facets"]

# Grasps x candidates per chunk: keeps the working arrays in cache.
_CHUNK_ENTRIES = 1 << 17



# ------------------------------------------------------------------ small helpers

def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of 3-vectors in the last axis, the same floats (each component
    ``a_i b_j - a_j b_i``, two rounded products and one rounded difference, as numpy
    computes it; tested) without its per-call overhead (its copies and axis moves)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _norm(x: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """``np.linalg.norm(x, axis=-1)`` of a real array, the same floats (numpy's own
    ``sqrt(add.reduce(x * x))``, which ``np.sum`` calls; tested) without its argument handling."""
    return np.sqrt(np.sum(x * x, axis=-1, keepdims=keepdims))


# --------------------------------------------------------------------- combinatorics

@functools.lru_cache(maxsize=16)
def _prism_faces(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Edges ``(3m, 2)`` and 2-faces ``(m + 2, 3)`` (three spread vertices each) of a prism.

    Vertex ``j`` is the m-gon's vertex ``j`` on the ``+gamma`` side, ``m + j`` on the
    ``-gamma`` side (the column order of :func:`meshgrasp.wrench_matrix` within a contact).
    """
    j = np.arange(m)
    k = (j + 1) % m
    edges = np.concatenate([np.stack([j, k], 1), np.stack([m + j, m + k], 1),
                            np.stack([j, m + j], 1)])
    cap = np.array([0, m // 3, (2 * m) // 3])
    faces = np.concatenate([cap[None], m + cap[None], np.stack([j, k, m + j], 1)])
    edges.flags.writeable = faces.flags.writeable = False  # cached: shared by every call
    return edges, faces


# ------------------------------------------------------------------------- geometry

def _frames(W: np.ndarray, m: int) -> tuple[Any, ...]:
    """Per-contact orthonormal frames and the local coordinates of every column.

    Returns
    -------
    cols : (b, 4m, 6) float64
        The columns.
    X : (b, 2, 4m, 6) float64
        ``(w - c_i) @ Q_i``: coordinates 0-2 along contact ``i``'s prism directions, 3-5
        across them (``P_i``'s own columns have zeros there, up to rounding).
    Xo : (b, 2, 6) float64
        The same for the origin.
    Q : (b, 2, 6, 6) float64
        Orthonormal bases, the first three columns spanning the prism's directions.
    frame : (b, 2, 4, 6) float64
        ``(c_i - c_other, e1, e2, e3)`` of contact ``i``: its columns are
        ``c_i + cos(phi_j) e1 + sin(phi_j) e2 +/- e3``.
    scale : (b,) float64
        The largest coordinate norm: the error bounds' unit.
    """
    b = W.shape[0]
    cols = np.swapaxes(W, 1, 2)  # (b, 4m, 6)
    V = cols.reshape(b, 2, 2, m, 6)  # contact, +/- gamma, edge j
    c = V.mean(axis=(2, 3))  # (b, 2, 6) the prism centres
    phi = 2.0 * np.pi * np.arange(m) / m
    top = V[:, :, 0] - c[:, :, None, :]
    e1 = (2.0 / m) * np.einsum("j,bijd->bid", np.cos(phi), top)  # mu L t1
    e2 = (2.0 / m) * np.einsum("j,bijd->bid", np.sin(phi), top)  # mu L t2
    e3 = 0.5 * (V[:, :, 0] - V[:, :, 1]).mean(axis=2)  # t_i
    Q, _ = np.linalg.qr(np.stack([e1, e2, e3], axis=-1), mode="complete")  # (b, 2, 6, 6)
    # (c_other - c_i, e1, e2, e3) of each contact, for the other's coordinates
    frame = np.stack([c - c[:, ::-1], e1, e2, e3], axis=2)  # (b, 2, 4, 6)
    X = np.matmul(cols[:, None] - c[:, :, None], Q)
    Xo = -np.einsum("bid,bide->bie", c, Q)
    scale = np.maximum(_norm(X).max(axis=(1, 2)),
                       _norm(Xo).max(axis=1))
    return cols, X, Xo, Q, frame, scale


@dataclasses.dataclass
class _Candidates:
    """Every candidate hyperplane of a batch, as unit normals in local coordinates.

    ``s_max`` / ``s_min``: the largest / smallest signed distance of a column from the
    hyperplane, ``offset``: the origin's distance with the normal as computed (positive
    on the side ``s <= 0``), ``kappa``: conditioning (the cross product's norm over the
    product of its factors' lengths before projection). Shapes ``(b, C)`` with
    ``C = 3m + 3m + (m + 2)^2``, families in that order.
    """

    s_max: np.ndarray
    s_min: np.ndarray
    offset: np.ndarray
    kappa: np.ndarray
    normals: list  # per family, the local-coordinate unit normals (for pair_facets)
    face_normals: np.ndarray | None  # (b, m + 2, 3) g_A, in P_1's prism coordinates


def _candidates(cols: np.ndarray, X: np.ndarray, Xo: np.ndarray, Q: np.ndarray,
                frame: np.ndarray, m: int, keep_normals: bool) -> _Candidates:
    b = X.shape[0]
    edges, faces = _prism_faces(m)
    tiny = np.finfo(np.float64).tiny
    s_max, s_min, offset, kappa, normals = [], [], [], [], []

    def finish(length: np.ndarray, lengths: np.ndarray, affine: np.ndarray,
               own_max: np.ndarray | float, own_min: np.ndarray | float, off_raw: np.ndarray,
               unit: np.ndarray | None = None) -> None:
        """Support values from the other prism's affine parameters ``(..., 4)``
        (centre, the polygon's two axes, the torsion half-segment) and the own prism's
        extremes; everything divided by the cross product's norm."""
        inv = 1.0 / np.maximum(length, tiny)
        hi, lo = polygon_extremes(affine[..., 1], affine[..., 2], m)
        twist = np.abs(affine[..., 3])
        kappa.append((length / np.maximum(lengths, tiny)).reshape(b, -1))
        s_max.append((np.maximum(affine[..., 0] + hi + twist, own_max) * inv).reshape(b, -1))
        s_min.append((np.minimum(affine[..., 0] + lo - twist, own_min) * inv).reshape(b, -1))
        offset.append((-off_raw * inv).reshape(b, -1))
        normals.append(None if unit is None else unit * inv[..., None])

    # Cross products take one factor from the local coordinates (error ~ eps * |w - c|)
    # and the others as projected differences of columns (error ~ eps * their length),
    # so short edges and thin torsion segments keep their relative accuracy. The other
    # prism's columns are c + cos(phi_j) e1 + sin(phi_j) e2 +/- e3: a linear function's
    # extremes over them come from its values on (c - c_i, e1, e2, e3), ``frame``.
    radius = _norm(X)  # (b, 2, 4m): |w - c_i|
    halves = (slice(0, 2 * m), slice(2 * m, 4 * m))
    # the other prism's frame in contact i's coordinates, (b, 2, 4, 6)
    other_frame = np.matmul(frame[:, ::-1], Q)
    # (3, 1) and (1, 3): all of P_i (on the hyperplane: s = 0 there), an edge of the
    # other prism, in P_i's 3-D quotient.
    for i in (0, 1):
        other = halves[1 - i]
        q = X[:, i, other, 3:]  # (b, 2m, 3)
        diff = cols[:, other][:, edges[:, 1]] - cols[:, other][:, edges[:, 0]]  # (b, 3m, 6)
        z = _cross(q[:, edges[:, 0]], np.matmul(diff, Q[:, i, :, 3:]))
        finish(_norm(z),
               radius[:, i, other][:, edges[:, 0]] * _norm(diff),
               np.matmul(z, np.swapaxes(other_frame[:, i, :, 3:], 1, 2)), 0.0, 0.0,
               np.matmul(z, Xo[:, i, 3:, None])[..., 0], z if keep_normals else None)

    # (2, 2): a 2-face A of P_1 and a 2-face B of P_2, in A's 4-D quotient with
    # coordinates (across P_1 ; along A's in-prism outward normal g_A, from A). The 4-D
    # cross product of (x, y, z) = (B's first vertex, B's two edges) splits into parts
    # that do not depend on A: zeta = (x_a C1 + y_a C2 + z_a C3 ; -det(x_p, y_p, z_p))
    # with C1 = y_p x z_p, C2 = z_p x x_p, C3 = x_p x y_p.
    # (b, 2m, 6) -> the two spanning differences of each 2-face
    def face_steps(v: np.ndarray) -> np.ndarray:
        return np.stack([v[:, faces[:, 1]] - v[:, faces[:, 0]],
                         v[:, faces[:, 2]] - v[:, faces[:, 0]]], axis=2)  # (b, F, 2, 6)

    steps1 = np.matmul(face_steps(cols[:, halves[0]]), Q[:, None, 0, :, :3])  # (b, A, 2, 3)
    g = _cross(steps1[:, :, 0], steps1[:, :, 1])  # (b, A, 3)
    g /= _norm(g, keepdims=True)
    ra = X[:, 0, faces[:, 0], :3]  # a vertex of each face, prism coordinates
    g *= np.where(np.einsum("bfd,bfd->bf", g, ra) < 0, -1.0, 1.0)[..., None]  # outward
    h = np.einsum("bfd,bfd->bf", g, ra)
    along = np.matmul(g, np.swapaxes(X[:, 0, :, :3], 1, 2)) - h[..., None]  # (b, A, 4m)
    diff2 = face_steps(cols[:, halves[1]])  # (b, B, 2, 6)
    local2 = np.matmul(diff2, Q[:, None, 0])  # (b, B, 2, 6)
    xp = X[:, 0, 2 * m + faces[:, 0], 3:]  # (b, B, 3)
    yp, zp = local2[:, :, 0, 3:], local2[:, :, 1, 3:]
    c1, c2, c3 = _cross(yp, zp), _cross(zp, xp), _cross(xp, yp)  # (b, B, 3)
    zeta_a = -np.einsum("bfd,bfd->bf", xp, c1)[:, None, :]  # (b, 1, B)
    xa = along[:, :, 2 * m + faces[:, 0]]  # (b, A, B)
    ya_za = np.matmul(g[:, None], np.swapaxes(local2[..., :3], 2, 3))  # (b, B, A, 2)
    ya, za = np.swapaxes(ya_za[..., 0], 1, 2), np.swapaxes(ya_za[..., 1], 1, 2)
    zeta_p = (xa[..., None] * c1[:, None] + ya[..., None] * c2[:, None]
              + za[..., None] * c3[:, None])  # (b, A, B, 3)
    length = np.sqrt(np.einsum("...d,...d->...", zeta_p, zeta_p) + zeta_a * zeta_a)
    # P_2's frame across P_1 and along each A: (b, 4, 3) and (b, A, 4)
    f_perp = other_frame[:, 0, :, 3:]
    f_along = np.matmul(g, np.swapaxes(other_frame[:, 0, :, :3], 1, 2))
    f_along[..., 0] -= h
    affine = (np.matmul(zeta_p.reshape(b, -1, 3), np.swapaxes(f_perp, 1, 2)).reshape(
        zeta_p.shape[:-1] + (4,)) + zeta_a[..., None] * f_along[:, :, None, :])  # (b, A, B, 4)
    # P_1's columns lie across A at zero and along it at along <= 0 (0 on A).
    own = zeta_a * along[:, :, : 2 * m].min(axis=-1)[..., None]  # (b, A, B)
    along_o = np.einsum("bfd,bd->bf", g, Xo[:, 0, :3]) - h  # (b, A)
    off_raw = (np.matmul(zeta_p, Xo[:, None, 0, 3:, None])[..., 0]
               + zeta_a * along_o[..., None])
    lengths = (radius[:, 0, 2 * m + faces[:, 0]]
               * np.prod(_norm(diff2), axis=-1))[:, None, :]
    unit = (np.concatenate([zeta_p, np.broadcast_to(zeta_a[..., None], zeta_p.shape[:-1]
                                                    + (1,))], axis=-1).reshape(b, -1, 4)
            if keep_normals else None)
    finish(length, lengths, affine, np.maximum(own, 0.0), np.minimum(own, 0.0), off_raw)
    if keep_normals:
        normals[-1] = unit / np.maximum(length.reshape(b, -1), tiny)[..., None]
    return _Candidates(np.concatenate(s_max, 1), np.concatenate(s_min, 1),
                       np.concatenate(offset, 1), np.concatenate(kappa, 1), normals,
                       g if keep_normals else None)


# ------------------------------------------------------------------------ decisions

def _classify(W: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Facet answer ``(b,)`` and outcome code ``(b,)``
    (:func:`meshgrasp.statics._facets.answer`) for a batch ``(b, 6, 4m)`` of two-soft-contact
    sets, in chunks."""
    def chunk(Wc: np.ndarray) -> tuple[Any, ...]:
        cols, X, Xo, Q, frame, scale = _frames(Wc, m)
        cand = _candidates(cols, X, Xo, Q, frame, m, keep_normals=False)
        return cand.s_max, cand.s_min, cand.offset, cand.kappa, scale, None

    return fe.classify_in_chunks(W, max(1, _CHUNK_ENTRIES // (6 * m + (m + 2) ** 2)), chunk)


def pair_facets(W: np.ndarray, num_edges: int
                ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The facets of two soft-finger wrench sets, from their structure (for checking).

    Parameters
    ----------
    W : (b, 6, 4 m) float64
        Wrench matrices of two soft-finger contacts as :func:`meshgrasp.wrench_matrix`
        builds them (``m = num_edges``, ``torsion > 0``, friction > 0); not validated.
    num_edges : int
        ``m``.

    Returns
    -------
    list of (normals (f, 6), offsets (f,), errors (f,)) per grasp
        Every candidate that spans 5-D (``kappa >= FACET_RANK_TOL``) and supports the set:
        unit outward normals ``a``, offsets ``beta`` with ``a . w <= beta`` for every
        column, and the error bound of both. A facet found by several face pairs appears
        once per pair; epsilon trusts only those with ``error <= FACET_RELIABLE_TOL *
        scale`` (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import pair_facets, wrench_matrix
    >>> points = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])
    >>> normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, torsion=0.002, characteristic_length=0.03)
    >>> (unit_normals, offsets, errors), = pair_facets(W[None], 8)
    >>> round(float(offsets.min()), 6)  # the nearest facet: epsilon
    0.066667
    """
    m = int(num_edges)
    cols, X, Xo, Q, frame, scale = _frames(W, m)
    cand = _candidates(cols, X, Xo, Q, frame, m, keep_normals=True)
    below, above, offset, err, _ = fe.supporting(cand.s_max, cand.s_min, cand.offset,
                                                 cand.kappa, scale)
    n31, n13, n22 = cand.normals
    A = m + 2
    assert cand.face_normals is not None  # keep_normals=True
    gA = np.einsum("bde,bfe->bfd", Q[:, 0, :, :3], cand.face_normals)  # (b, A, 6)
    lifted22 = (np.einsum("bde,bce->bcd", Q[:, 0, :, 3:], n22[..., :3])
                + np.repeat(gA, A, axis=1) * n22[..., 3:])
    normals = np.concatenate([np.einsum("bde,bce->bcd", Q[:, 0, :, 3:], n31),
                              np.einsum("bde,bce->bcd", Q[:, 1, :, 3:], n13), lifted22], 1)
    return fe.facet_lists(normals, below, above, offset, err)


def pair_closure_and_epsilon(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                             torsion: float, num_edges: int = 8,
                             center: ArrayLike | None = None,
                             characteristic_length: ArrayLike = 1.0,
                             return_report: bool = False) -> tuple[Any, ...]:
    """Force closure and Ferrari–Canny epsilon of two soft-finger contacts, without qhull.

    The same verdicts and values as ``closure_and_epsilon(wrench_matrix(...))`` (the
    general path, :mod:`meshgrasp.statics.quality`), from the facets of the wrench set's
    structure (module docstring); grasps it cannot settle go to the general path.

    Parameters
    ----------
    points : (2, 3) or (b, 2, 3) float64, metres
        The two contacts of each grasp.
    normals : same shape
        Inward contact normals; normalized here.
    friction : float or (2,) or (b, 2) float64
        Coulomb coefficients ``mu >= 0`` (a grasp with a frictionless contact takes the
        general path).
    torsion : float, metres
        Soft-finger coefficient ``gamma >= 0`` (0 takes the general path).
    num_edges : int
        Edges ``m >= 3`` of each linearized cone.
    center : (3,) or (b, 3) float64, metres, optional
        Torque reference point; the origin when None.
    characteristic_length : float or (b,) float64, metres
        Torques are divided by it.
    return_report : bool
        Also return a :class:`~meshgrasp.statics._facets.FacetReport` (where each grasp
        was decided).

    Returns
    -------
    force_closure : bool or (b,) bool
    epsilon : float or (b,) float64
        Unsigned, dimensionless (0.0 where not force closure), as
        :func:`meshgrasp.statics.quality.closure_and_epsilon`.
    report : FacetReport
        Only with ``return_report=True``.

    Raises
    ------
    ValueError
        As :func:`meshgrasp.wrench_matrix`, or when the contacts are not two spatial ones.

    Examples
    --------
    Two soft fingers facing each other across a 6 cm object: the same verdict and epsilon as
    the hull of the full wrench set, without qhull:

    >>> import numpy as np
    >>> from meshgrasp.statics import epsilon_quality, pair_closure_and_epsilon, wrench_matrix
    >>> points = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])
    >>> normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> closure, eps = pair_closure_and_epsilon(points, normals, friction=0.5, torsion=0.002,
    ...                                         characteristic_length=0.03)
    >>> W = wrench_matrix(points, normals, friction=0.5, torsion=0.002, characteristic_length=0.03)
    >>> closure, round(eps, 6), round(epsilon_quality(W), 6)
    (True, 0.066667, 0.066667)
    """
    return fe.structure_path(points, normals, contacts=2, what="two soft fingers",
                             friction=friction, num_edges=num_edges,
                             characteristic_length=characteristic_length, center=center,
                             torsion=torsion, return_report=return_report, classify=_classify)
