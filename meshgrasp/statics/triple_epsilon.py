"""Exact Ferrari–Canny epsilon of three point contacts with friction, from their structure.

The three-contact counterpart of :mod:`meshgrasp.statics.pair_epsilon`: no 6-D hull, the facets
are listed from the wrench set's structure and the decisions are
:mod:`meshgrasp.statics._facets`'s.

Structure
---------
Contact ``k``'s ``m`` columns are ``c_k + cos(phi_j) E1_k + sin(phi_j) E2_k``
(:mod:`meshgrasp.statics.wrench`; ``c_k = [n_k ; r_k x n_k / rho]``, ``E1_k, E2_k`` the images of
``mu t1, mu t2``): a regular m-gon ``P_k`` in a 2-D affine plane of ``R^6``. When the three
planes' directions span ``R^6`` (the matrix ``B = [E1_1 E2_1 E1_2 E2_2 E1_3 E2_3]`` is
invertible), a hyperplane is a covector ``nu`` with one 2-D block ``nu_k`` per contact in
``B``'s coordinates, and it touches ``P_k`` in the face of the m-gon that ``nu_k``
selects: the whole polygon (``nu_k = 0``), an edge ``j`` (``nu_k = lam o_j``, ``o_j`` the
edge's outward normal) or a vertex (``nu_k`` in the vertex's normal cone). A facet needs
``sum(dim(F n P_k) + 1) >= 6``, so the families are

* ``(1, 1, 1)``: an edge of each polygon (``m^3`` candidates): ``(lam, beta)`` is the 4-D
  cross product of the three edge equations ``sum_l lam_l o_{j_l} . C_k[l] + lam_k
  cos(pi/m) = beta`` (``C_k`` the B-coordinates of ``c_k``);
* ``(2, 1, 0)`` in the six orders: one whole polygon, an edge, a vertex (``6 m^2``): again
  a 4-D cross product, of ``(lam, q, beta)``;
* ``(2, 2, -1)``: two whole polygons, the third contact free (3): a 3-D cross product.

(Larger face sets span the same hyperplanes, as for two contacts.) For ``m = 8`` that is
899 candidates; each one's support over the ``3 m`` columns is read from its blocks (a
polygon's extremes under a linear function, O(1)), and epsilon, the verdicts and every
fallback follow :mod:`meshgrasp.statics.pair_epsilon`'s rules. A candidate's conditioning is its
cross product's norm over the product of its rows' norms, divided by ``B``'s condition
number (every quantity is computed in ``B``'s coordinates).

Inputs outside the model go to qhull, counted by reason: a frictionless contact or
torsion (``model``), two coincident contacts (``coincident``), and planes that do not
span ``R^6`` (``planes``; three parallel normals, as on parallel faces of a box).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshgrasp.statics import _facets as fe
from meshgrasp.statics._facets import cross4, polygon_extremes
from meshgrasp.tolerances import RANK_TOL
from meshgrasp.typed import ArrayLike

__all__ = ["triple_closure_and_epsilon", "triple_facets"]

# Grasps x candidates per chunk: keeps the working arrays in cache.
_CHUNK_ENTRIES = 1 << 16
_ORDERS = ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0))
_PAIRS = ((0, 1, 2), (0, 2, 1), (1, 2, 0))  # two whole polygons, then the free one


def _count(m: int) -> int:
    return m ** 3 + 6 * m * m + 3


def _basis(W: np.ndarray, m: int) -> tuple[Any, ...]:
    """Polygon frames of a batch ``(b, 6, 3m)``.

    Returns
    -------
    Binv : (b, 6, 6) float64
        Inverse of ``B`` (identity where ``B`` is singular).
    C : (b, 3, 3, 2) float64
        ``C[k, l]``: block ``l`` of the B-coordinates of ``c_k``.
    cond : (b,) float64
        ``B``'s condition number (inf where singular).
    scale : (b,) float64
        The largest column norm.
    """
    b = W.shape[0]
    cols = np.swapaxes(W, 1, 2).reshape(b, 3, m, 6)
    c = cols.mean(axis=2)  # (b, 3, 6)
    phi = 2.0 * np.pi * np.arange(m) / m
    rel = cols - c[:, :, None]
    e1 = (2.0 / m) * np.einsum("j,bkjd->bkd", np.cos(phi), rel)
    e2 = (2.0 / m) * np.einsum("j,bkjd->bkd", np.sin(phi), rel)
    B = np.swapaxes(np.stack([e1, e2], axis=2).reshape(b, 6, 6), 1, 2)
    s = np.linalg.svd(B, compute_uv=False)
    ok = s[:, -1] > RANK_TOL * s[:, 0]
    with np.errstate(divide="ignore"):
        cond = np.where(ok, s[:, 0] / np.where(ok, s[:, -1], 1.0), np.inf)
    Binv = np.linalg.inv(np.where(ok[:, None, None], B, np.eye(6)))
    C = np.matmul(c, np.swapaxes(Binv, 1, 2)).reshape(b, 3, 3, 2)
    scale = np.linalg.norm(W, axis=1).max(axis=1)
    return Binv, C, cond, scale


def _candidates(Binv: np.ndarray, C: np.ndarray, cond: np.ndarray, m: int,
                keep_normals: bool = False) -> tuple[Any, ...]:
    """Every candidate's support values, offset and conditioning, ``(b, C)`` each, and its
    Euclidean normal ``(b, C, 6)`` when ``keep_normals`` (else None).

    A candidate's equations put its faces on the hyperplane, so each polygon's values
    ``nu . u - beta`` are known in closed form: 0 on a whole polygon; between 0 and
    ``lam (low - h)`` on an edge's polygon (``h = cos(pi / m)`` on the edge, ``low`` the
    smallest ``o_j . v_i``); ``q . (v_i - v_j)`` on a vertex's polygon, whose extremes
    come from :func:`polygon_extremes`.
    """
    b = len(C)
    phi = 2.0 * np.pi * np.arange(m) / m
    o = np.stack([np.cos(phi + np.pi / m), np.sin(phi + np.pi / m)], axis=-1)  # (m, 2)
    v = np.stack([np.cos(phi), np.sin(phi)], axis=-1)  # (m, 2) the vertices
    h = np.cos(np.pi / m)  # o_j . v_j = o_j . v_{j+1}
    low = -1.0 if m % 2 else -h  # min_i o_j . v_i
    G = np.matmul(C, o.T)  # (b, 3, 3, m): G[k, l, j] = o_j . C_k[l]
    ones = np.ones((b, 1))
    out: dict[str, list[np.ndarray]] = {key: [] for key in ("nu", "beta", "kappa", "hi", "lo",
                                                           "size")}

    def edge_range(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Largest and smallest ``nu . u - beta`` over an edge's polygon."""
        span = lam * (low - h)
        return np.maximum(span, 0.0), np.minimum(span, 0.0)

    def add(rows: list[np.ndarray], null: np.ndarray, nu: np.ndarray, hi: np.ndarray,
            lo: np.ndarray, nu_size: np.ndarray) -> None:
        norms = np.prod([np.linalg.norm(r, axis=-1) for r in rows], axis=0)
        out["kappa"].append(np.linalg.norm(null, axis=-1) / np.maximum(norms, fe.TINY))
        out["beta"].append(null[..., -1])
        out["nu"].append(nu.reshape(b, -1, 6))
        out["hi"].append(hi)
        out["lo"].append(lo)
        out["size"].append(nu_size)

    # (1, 1, 1): edges j_0, j_1, j_2; unknowns (lam_0, lam_1, lam_2, beta).
    j = np.stack(np.meshgrid(*([np.arange(m)] * 3), indexing="ij"), -1).reshape(-1, 3)
    n = len(j)
    rows = []
    for k in range(3):
        coef = [G[:, k, q][:, j[:, q]] + (h if k == q else 0.0) for q in range(3)]
        rows.append(np.stack(coef + [-np.broadcast_to(ones, (b, n))], axis=-1))
    null = cross4(*rows)
    lam = null[..., :3]
    top, bottom = edge_range(lam)
    add(rows, null, lam[..., None] * o[j][None], top.max(axis=-1), bottom.min(axis=-1),
        np.linalg.norm(lam, axis=-1))

    # (2, 1, 0): polygon a whole, edge j_b of b, vertex j_c of c; unknowns (lam, q, beta).
    jb, jc = (x.ravel() for x in np.meshgrid(np.arange(m), np.arange(m), indexing="ij"))
    n = len(jb)
    minus = -np.broadcast_to(ones, (b, n))
    for pa, pb, pc in _ORDERS:
        rows = [np.stack([G[:, pa, pb][:, jb], *np.broadcast_to(
                    C[:, pa, pc, None, :], (b, n, 2)).transpose(2, 0, 1), minus], -1),
                np.stack([G[:, pb, pb][:, jb] + h, *np.broadcast_to(
                    C[:, pb, pc, None, :], (b, n, 2)).transpose(2, 0, 1), minus], -1),
                np.stack([G[:, pc, pb][:, jb], *(C[:, pc, pc, None, :] + v[jc]).transpose(
                    2, 0, 1), minus], -1)]
        null = cross4(*rows)
        q = null[..., 1:3]
        nu = np.zeros((b, n, 3, 2))
        nu[:, :, pb] = null[..., :1] * o[jb]
        nu[:, :, pc] = q
        top, bottom = edge_range(null[..., 0])
        q_hi, q_lo = polygon_extremes(q[..., 0], q[..., 1], m)
        at = np.einsum("bnd,nd->bn", q, v[jc])
        add(rows, null, nu, np.maximum(top, q_hi - at), np.minimum(bottom, q_lo - at),
            np.linalg.norm(null[..., :3], axis=-1))

    # (2, 2, -1): polygons a and b whole, c free; unknowns (q, beta).
    for pa, pb, pc in _PAIRS:
        rows = [np.concatenate([C[:, pa, pc], -ones], -1)[:, None],
                np.concatenate([C[:, pb, pc], -ones], -1)[:, None]]
        null = np.cross(rows[0], rows[1])
        q = null[..., :2]
        nu = np.zeros((b, 1, 3, 2))
        nu[:, :, pc] = q
        centre = np.einsum("bnd,bd->bn", q, C[:, pc, pc]) - null[..., 2]
        q_hi, q_lo = polygon_extremes(q[..., 0], q[..., 1], m)
        add(rows, null, nu, np.maximum(centre + q_hi, 0.0), np.minimum(centre + q_lo, 0.0),
            np.linalg.norm(q, axis=-1))

    cat = {key: np.concatenate(val, axis=1) for key, val in out.items()}
    a = np.matmul(cat["nu"], Binv)  # Euclidean normals (b, C, 6)
    length = np.maximum(np.linalg.norm(a, axis=-1), fe.TINY)
    # Errors are relative to the B-coordinates' sizes, mapped to distances by |nu| / |a|.
    size = np.maximum(1.0, np.abs(C).max(axis=(1, 2, 3)))[:, None]
    kappa = (cat["kappa"] / cond[:, None]) * length / (size * np.maximum(cat["size"], fe.TINY))
    return (cat["hi"] / length, cat["lo"] / length, cat["beta"] / length, kappa,
            a / length[..., None] if keep_normals else None)


def _classify(W: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Facet answer and outcome code per grasp of ``W (b, 6, 3m)``, in chunks; rows whose
    planes do not span ``R^6`` get ``PLANES``."""
    def chunk(Wc: np.ndarray) -> tuple[Any, ...]:
        Binv, C, cond, scale = _basis(Wc, m)
        s_max, s_min, offset, kappa, _ = _candidates(Binv, C, cond, m)
        return s_max, s_min, offset, kappa, np.ones_like(scale), ~np.isfinite(cond)

    return fe.classify_in_chunks(W, max(1, _CHUNK_ENTRIES // _count(m)), chunk)


def triple_facets(W: np.ndarray, num_edges: int
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The facets of three point-contact wrench sets, from their structure (for checking).

    Parameters
    ----------
    W : (b, 6, 3 m) float64
        Wrench matrices of three point contacts with friction as
        :func:`meshgrasp.wrench_matrix` builds them (``m = num_edges``, no torsion);
        not validated. Their planes must span ``R^6``.
    num_edges : int
        ``m``.

    Returns
    -------
    list of (normals (f, 6), offsets (f,), errors (f,)) per grasp
        As :func:`meshgrasp.statics.pair_epsilon.pair_facets`.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import triple_facets, wrench_matrix
    >>> points = np.array([[-0.05, 0.01, 0.0], [0.05, 0.02, 0.01], [0.0, -0.05, 0.02]])
    >>> normals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    >>> W = wrench_matrix(points, normals, friction=0.5, center=np.zeros(3),
    ...                   characteristic_length=0.0866)
    >>> (unit_normals, offsets, errors), = triple_facets(W[None], 8)
    >>> round(float(offsets.min()), 4)  # the nearest facet: epsilon
    0.0532
    """
    m = int(num_edges)
    Binv, C, cond, scale = _basis(W, m)
    s_max, s_min, offset, kappa, normals = _candidates(Binv, C, cond, m, keep_normals=True)
    below, above, offset, err, _ = fe.supporting(s_max, s_min, offset, kappa,
                                                 np.ones_like(scale))
    return fe.facet_lists(normals, below, above, offset, err)


def triple_closure_and_epsilon(points: ArrayLike, normals: ArrayLike, *, friction: ArrayLike,
                               num_edges: int = 8, center: ArrayLike | None = None,
                               characteristic_length: ArrayLike = 1.0,
                               return_report: bool = False) -> tuple[Any, ...]:
    """Force closure and Ferrari–Canny epsilon of three point contacts, without qhull.

    The same verdicts and values as ``closure_and_epsilon(wrench_matrix(...))`` (torsion
    0), from the facets of the wrench set's structure (module docstring); grasps it
    cannot settle go to the general path.

    Parameters
    ----------
    points : (3, 3) or (b, 3, 3) float64, metres
        The three contacts of each grasp.
    normals : same shape
        Inward contact normals; normalized here.
    friction : float or (3,) or (b, 3) float64
        Coulomb coefficients ``mu >= 0`` (a grasp with a frictionless contact takes the
        general path).
    num_edges : int
        Edges ``m >= 3`` of each linearized cone.
    center : (3,) or (b, 3) float64, metres, optional
        Torque reference point; the origin when None.
    characteristic_length : float or (b,) float64, metres
        Torques are divided by it.
    return_report : bool
        Also return a :class:`~meshgrasp.statics._facets.FacetReport`.

    Returns
    -------
    force_closure : bool or (b,) bool
    epsilon : float or (b,) float64
        Unsigned, dimensionless (0.0 where not force closure).
    report : FacetReport
        Only with ``return_report=True``.

    Raises
    ------
    ValueError
        As :func:`meshgrasp.wrench_matrix`, or when the contacts are not three spatial ones.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.statics import epsilon_quality, triple_closure_and_epsilon, wrench_matrix
    >>> points = np.array([[-0.05, 0.01, 0.0], [0.05, 0.02, 0.01], [0.0, -0.05, 0.02]])
    >>> normals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    >>> kw = dict(center=np.zeros(3), characteristic_length=0.0866)
    >>> closure, eps = triple_closure_and_epsilon(points, normals, friction=0.5, **kw)
    >>> W = wrench_matrix(points, normals, friction=0.5, **kw)
    >>> closure, round(eps, 4), round(epsilon_quality(W), 4)
    (True, 0.0532, 0.0532)
    """
    return fe.structure_path(points, normals, contacts=3, what="three point contacts",
                             friction=friction, num_edges=num_edges,
                             characteristic_length=characteristic_length, center=center,
                             torsion=0.0, return_report=return_report, classify=_classify)
