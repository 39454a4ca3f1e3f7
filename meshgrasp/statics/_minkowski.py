"""Inequalities of a grasp wrench set with bounded contact forces, by projection (no hull).

Contact ``i`` applies any wrench ``G_i x_i`` with ``x_i`` in a polytope
``X_i = {x : C_i x <= d_i}`` of its own coordinates (for a soft finger
``x = (f_n, f_t1, f_t2, tau)``, see :func:`pyramid_rows`). The grasp wrench set

    S = G_1 X_1 + ... + G_n X_n = G X,     X = X_1 x ... x X_n  (in R^D),

is the image of one polytope under one linear map ``G`` (``d x D``). When ``G`` has rank
``d``, write ``x = G^+ w + N z`` with ``N`` an orthonormal basis of its null space (the
internal forces, ``k = D - d`` of them): ``S = {w : exists z with C G^+ w + C N z <= d}``,
and Fourier–Motzkin elimination of ``z`` (Fourier 1827; Motzkin 1936; Ziegler, "Lectures on
Polytopes", 1.2) gives inequalities ``a . w <= b`` whose intersection is exactly ``S``.
Redundant rows are valid inequalities too, so

* the largest origin-centred ball in ``S`` has radius ``min_r b_r / |a_r|`` (a ball lies
  in a half-space exactly when its radius is at most the offset), and
* the ray ``t v`` leaves ``S`` at ``t = min {b_r / (a_r . v) : a_r . v > 0}``
  (:func:`first_exit`),

exactly, with no hull and no LP. Each elimination multiplies the row count by about a
quarter of itself (less with Chernikov's rule, below), so this is for ``k <= 3``: two soft
fingers (``D = 8``, ``d = 6``, ``k = 2``) give a few hundred rows, three point contacts
(``D = 9``, ``k = 3``) about a thousand. More internal forces go to the hull and LP
methods.

Every derived row is a convex combination of unit-norm input rows, and every ``d >= 0``
(``0`` lies in ``X``). A derived row of norm near 0 is a cancellation of two nearly
opposite rows (an equality such as ``tau = 0`` written as two inequalities): it says
``0 <= b``, is implied, and is dropped.
"""

from __future__ import annotations

import numpy as np

from meshgrasp.statics.hull import facets
from meshgrasp.statics.wrench import tangent_basis

__all__: list[str] = []

#: A row's coefficient along an internal force is 0 below this (rows have unit norm).
_ZERO_COEFF = 1e-12
#: A derived row shorter than this is a cancellation (its inputs have unit norm).
_CANCELLED = 1e-10
#: Relative size of G's smallest singular value below which G has rank < d.
_RANK_TOL = 1e-10
#: Grasps per block by the number of internal forces: the pair arrays are padded to the
#: block's widest grasp, and with three eliminations row counts vary widely between grasps.
_BLOCK = {0: 128, 1: 128, 2: 128, 3: 4}
#: Largest number of internal forces eliminated.
MAX_INTERNAL = 3
#: Chernikov's rule tracks input rows in one 64-bit mask; without it three eliminations
#: blow up, so they need at most this many input rows.
MAX_ROWS_THREE = 64


def pyramid_rows(friction: np.ndarray, num_edges: int, torsion: float, cap: float = 1.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities of one contact's set in its coordinates ``(f_n, f_t1, f_t2, tau)``.

    The set is the linearized cone of :func:`meshgrasp.statics.wrench.cone_edges` (edge
    ``j`` at angle ``2 pi j / m`` in the frame of :func:`tangent_basis`) with normal force
    at most ``cap``, times ``|tau| <= torsion * f_n``: the convex hull of 0 and the soft
    finger's generators of :func:`meshgrasp.wrench_matrix` (scaled by ``cap``).

    Parameters
    ----------
    friction : (...) float64
        Coulomb coefficient per contact, >= 0 (0 pins the tangential force to 0).
    num_edges : int
        Pyramid edges ``m`` >= 3.
    torsion : float, metres
        ``gamma`` (0 pins ``tau`` to 0).
    cap : float
        Largest normal force.

    Returns
    -------
    C : (..., m + 4, 4) float64
        Unit rows: the ``m`` sides of the pyramid, ``f_n <= cap``, ``f_n >= 0`` and the two
        torsion bounds.
    d : (..., m + 4) float64
        Right-hand sides (``cap`` for the cap row, else 0).
    """
    mu = np.asarray(friction, dtype=np.float64)
    m = num_edges
    # side j joins edges j and j+1: its outward normal in the tangent plane is at the
    # mid-angle, and the m-gon of edge tips lies at distance mu cos(pi/m) f_n from the axis
    psi = 2.0 * np.pi * (np.arange(m) + 0.5) / m
    rows = np.zeros(mu.shape + (m + 4, 4))
    rows[..., :m, 0] = -(mu * np.cos(np.pi / m))[..., None]
    rows[..., :m, 1] = np.cos(psi)
    rows[..., :m, 2] = np.sin(psi)
    rows[..., m, 0] = 1.0
    rows[..., m + 1, 0] = -1.0
    rows[..., m + 2, :] = (-torsion, 0.0, 0.0, 1.0)
    rows[..., m + 3, :] = (-torsion, 0.0, 0.0, -1.0)
    d = np.zeros(mu.shape + (m + 4,))
    d[..., m] = cap
    norms = np.linalg.norm(rows, axis=-1)
    return rows / norms[..., None], d / norms


def contact_maps(points: np.ndarray, normals: np.ndarray, center: np.ndarray,
                 characteristic_length: np.ndarray | float = 1.0) -> np.ndarray:
    """Grasp map of the coordinates ``(f_n, f_t1, f_t2, tau)`` of every contact.

    Parameters
    ----------
    points, normals : (b, n, 3) float64
        Contacts (metres) and unit inward normals.
    center : (b, 3) float64, metres
        Reference point of the torques.
    characteristic_length : float or (b,) float64, metres
        Torques are divided by it (1: SI wrenches).

    Returns
    -------
    (b, 6, 4 n) float64
        Column ``4 i + c`` is the wrench of a unit coordinate ``c`` of contact ``i``.
    """
    t1, t2 = tangent_basis(normals)
    frame = np.stack([normals, t1, t2], axis=2)  # (b, n, 3, 3): rows n, t1, t2
    r = points - center[:, None, :]
    rho = np.broadcast_to(np.asarray(characteristic_length, dtype=np.float64),
                          (points.shape[0],))
    b, n = points.shape[:2]
    G = np.zeros((b, n, 4, 6))
    G[:, :, :3, :3] = frame
    G[:, :, :3, 3:] = np.cross(r[:, :, None, :], frame) / rho[:, None, None, None]
    G[:, :, 3, 3:] = normals / rho[:, None, None]
    return G.reshape(b, 4 * n, 6).transpose(0, 2, 1)


def block_rows(C: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-contact rows ``(b, n, J, c)`` as rows of the product set ``(b, n J, n c)``."""
    b, n, J, c = C.shape
    out = np.zeros((b, n, J, n, c))
    idx = np.arange(n)
    out[:, idx, :, idx, :] = C.transpose(1, 0, 2, 3)
    return out.reshape(b, n * J, n * c), d.reshape(b, n * J)


def _gather(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``a[g, idx[g]]`` for every grasp ``g`` (rows along axis 1)."""
    b, M = a.shape[:2]
    flat = idx + (np.arange(b) * M)[:, None]
    return a.reshape((b * M,) + a.shape[2:])[flat]


def _eliminate(Z: np.ndarray, live: np.ndarray, seen: np.ndarray | None, D: int, col: int,
               step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """One Fourier–Motzkin step: remove the internal force ``col`` from every row.

    A row of ``Z`` is ``(r, b, q)``: ``r . x <= b`` with ``q`` its coefficients along the
    internal forces (``r`` in the first ``D`` columns, ``q`` from ``D + 1``). ``seen`` holds
    each row's input rows as a bit mask: by Chernikov's rule ("The convolution of finite
    systems of linear inequalities", 1965) a row built from more than ``step + 1`` input
    rows after ``step`` eliminations is redundant, and is not formed.
    """
    b = Z.shape[0]
    c = Z[..., D + 1 + col]
    # z -> -z where that leaves fewer rows with a positive coefficient: the pair arrays are
    # padded to the widest grasp on each side
    flip = (live & (c > _ZERO_COEFF)).sum(1) > (live & (c < -_ZERO_COEFF)).sum(1)
    c = np.where(flip[:, None], -c, c)
    pos = live & (c > _ZERO_COEFF)
    neg = live & (c < -_ZERO_COEFF)
    zero = live & ~pos & ~neg
    parts = []
    for mask in (pos, neg, zero):
        width = int(mask.sum(axis=1).max(initial=0))
        order = np.argsort(~mask, axis=1, kind="stable")[:, :width]
        parts.append((order, np.take_along_axis(mask, order, axis=1)))
    (ip, lp), (in_, ln), (iz, lz) = parts
    ok = lp[:, :, None] & ln[:, None, :]
    if seen is not None:
        union = _gather(seen, ip)[:, :, None] | _gather(seen, in_)[:, None, :]
        ok &= np.bitwise_count(union) <= step + 1
    # form only the pairs that count: their indices, packed to the widest grasp
    flat = ok.reshape(b, -1)
    width = int(flat.sum(axis=1).max(initial=0))
    pick = np.argsort(~flat, axis=1, kind="stable")[:, :width]
    ok = np.take_along_axis(flat, pick, axis=1)
    nn = max(in_.shape[1], 1)
    a_idx = np.take_along_axis(ip, pick // nn, axis=1)
    b_idx = np.take_along_axis(in_, pick % nn, axis=1)
    cp, cn = np.take_along_axis(c, a_idx, axis=1), np.take_along_axis(c, b_idx, axis=1)
    # weights -c_n on the positive row and c_p on the negative one cancel the coefficient;
    # dividing by their sum keeps the row a convex combination of unit rows
    wp = np.where(ok, -cn, 0.5)
    wn = np.where(ok, cp, 0.5)
    total = wp + wn
    Z2 = ((wp / total)[..., None] * _gather(Z, a_idx)
          + (wn / total)[..., None] * _gather(Z, b_idx))
    ok &= np.linalg.norm(Z2[..., :D], axis=-1) > _CANCELLED
    seen2 = None
    if seen is not None:
        seen2 = np.concatenate([np.take_along_axis(union.reshape(b, -1), pick, axis=1),
                                _gather(seen, iz)], axis=1)
    return (np.concatenate([Z2, _gather(Z, iz)], axis=1), np.concatenate([ok, lz], axis=1),
            seen2)


def _best_turn(q: np.ndarray, live: np.ndarray, turns: int = 16) -> np.ndarray:
    """Rotation of a 2-d internal-force basis that makes the first elimination smallest."""
    theta = np.pi * np.arange(turns) / turns
    c = np.einsum("bjk,tk->btj", q, np.stack([np.cos(theta), np.sin(theta)], axis=1))
    pos = ((c > _ZERO_COEFF) & live[:, None, :]).sum(-1)
    neg = ((c < -_ZERO_COEFF) & live[:, None, :]).sum(-1)
    best = np.argmin(pos * neg, axis=1)
    return theta[best]


def _project_block(G: np.ndarray, C: np.ndarray, d: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    b, dim, D = G.shape
    U, s, Vt = np.linalg.svd(G)
    full = s[:, -1] > _RANK_TOL * s[:, 0]
    # G^+ = V diag(1/s) U^T; with rank < d the rows are meaningless and the grasp flagged
    s_safe = np.where(full[:, None], s, 1.0)
    pinv = (Vt[:, :dim, :].transpose(0, 2, 1) / s_safe[:, None, :]) @ U.transpose(0, 2, 1)
    N = Vt[:, dim:, :]  # (b, k, D)
    live = np.ones(C.shape[:2], dtype=bool)
    q = C @ N.transpose(0, 2, 1)
    k = N.shape[1]
    if k == 2:
        th = _best_turn(q, live)
        rot = np.stack([np.stack([np.cos(th), np.sin(th)], -1),
                        np.stack([-np.sin(th), np.cos(th)], -1)], axis=1)  # (b, 2, 2)
        q = np.einsum("bjk,blk->bjl", q, rot)
    J = C.shape[1]
    seen = (np.uint64(1) << np.arange(J, dtype=np.uint64))[None, :].repeat(b, 0) \
        if J <= 64 else None
    Z = np.concatenate([C, d[..., None], q], axis=-1)
    for col in range(k):
        Z, live, seen = _eliminate(Z, live, seen, D, col, col + 1)
    return Z[..., :D] @ pinv, Z[..., D], live, full


def project(G: np.ndarray, C: np.ndarray, d: np.ndarray
            ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Inequalities ``a . w <= b`` describing ``S = {G x : C x <= d}`` exactly.

    Parameters
    ----------
    G : (b, dim, D) float64
        The map from the product coordinates to wrenches.
    C : (b, J, D) float64
        Unit rows of the product set (each contact's rows, :func:`block_rows`).
    d : (b, J) float64
        Right-hand sides, >= 0.

    Returns
    -------
    A : list of (b_i, M_i, dim) float64
        Rows, per block of grasps (row counts differ between blocks).
    b : list of (b_i, M_i) float64
    live : list of (b_i, M_i) bool
        Rows that count (the others are padding or cancellations).
    full : (b,) bool
        ``G`` has rank ``dim``; the rows of the other grasps mean nothing.

    Raises
    ------
    ValueError
        If ``D - dim`` exceeds ``MAX_INTERNAL``, or equals it with more than
        ``MAX_ROWS_THREE`` rows (use the hull or LP methods).
    """
    b, dim, D = G.shape
    k = D - dim
    if k < 0:  # fewer coordinates than wrench dimensions: G cannot have full rank
        return ([np.zeros((b, 0, dim))], [np.zeros((b, 0))], [np.zeros((b, 0), dtype=bool)],
                np.zeros(b, dtype=bool))
    if k > MAX_INTERNAL or (k == MAX_INTERNAL and C.shape[1] > MAX_ROWS_THREE):
        raise ValueError(f"{k} internal forces and {C.shape[1]} rows: projection handles "
                         f"at most {MAX_INTERNAL} internal forces ({MAX_ROWS_THREE} rows "
                         "for three)")
    As, bs, lives, fulls = [], [], [], []
    step = _BLOCK[k]
    for s in range(0, b, step):
        A, r, live, full = _project_block(G[s:s + step], C[s:s + step], d[s:s + step])
        As.append(A)
        bs.append(r)
        lives.append(live)
        fulls.append(full)
    return As, bs, lives, np.concatenate(fulls) if fulls else np.zeros(0, dtype=bool)


def inradius(A: list[np.ndarray], b: list[np.ndarray], live: list[np.ndarray]) -> np.ndarray:
    """Radius of the largest origin-centred ball inside each set, ``min_r b_r / |a_r|``.

    Returns
    -------
    (b,) float64
        ``inf`` where no row bounds the set (it is then not bounded).
    """
    out = []
    for Ab, bb, lb in zip(A, b, live, strict=True):
        norm = np.linalg.norm(Ab, axis=-1)
        use = lb & (norm > 0.0)
        ratio = np.where(use, bb / np.where(use, norm, 1.0), np.inf)
        out.append(ratio.min(axis=1, initial=np.inf))
    return np.concatenate(out) if out else np.zeros(0)


def first_exit(A: list[np.ndarray], b: list[np.ndarray], live: list[np.ndarray],
               V: np.ndarray) -> np.ndarray:
    """Where the first of the rays ``t v_k`` (``t >= 0``) leaves each set.

    A ray leaves at ``min {b_r / (a_r . v_k) : a_r . v_k > 0}``, and
    ``min_k min_r b_r / (a_r . v_k) = min_r b_r / max_k a_r . v_k``, so each row needs only
    its largest projection (over rows with ``max_k a_r . v_k > 0``; a projection below
    round-off of a unit row never bounds a ray).

    Parameters
    ----------
    V : (K, dim) float64
        Ray directions (the same for every grasp).

    Returns
    -------
    (b,) float64
        ``inf`` where no row bounds any ray.
    """
    out = []
    tol = 1e-12 * float(np.linalg.norm(V, axis=1).min())
    for Ab, bb, lb in zip(A, b, live, strict=True):
        top = (Ab @ V.T).max(axis=-1)
        top = np.where(lb & (top > tol), top, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            # 1 / exit; every b is >= 0 in exact arithmetic (a round-off negative is a 0),
            # and 0 / 0 = NaN, which fmax skips
            rate = np.fmax.reduce(top / np.maximum(bb, 0.0), axis=1)
            out.append(1.0 / np.nan_to_num(rate, nan=0.0))
    return np.concatenate(out) if out else np.zeros(0)


def local_rows(Wc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """One contact's set ``conv({0} U columns of Wc)`` as rows in its own coordinates.

    Parameters
    ----------
    Wc : (dim, g) float64
        The contact's generators.

    Returns
    -------
    basis : (dim, k) float64
        Orthonormal basis of the generators' span (``k`` its dimension).
    C : (J, k) float64
        Unit rows ``C y <= d`` of the set in that basis (qhull's facets, duplicates of
        a triangulated facet merged).
    d : (J,) float64
    None
        When the set is too thin to triangulate (:func:`meshgrasp.statics.hull.facets`).
    """
    U, s, _ = np.linalg.svd(Wc, full_matrices=False)
    k = int((s > _RANK_TOL * max(float(s[0]), float(np.finfo(float).tiny))).sum())
    basis = U[:, :k]
    if k == 0:
        return basis, np.zeros((0, 0)), np.zeros(0)
    Y = np.vstack([np.zeros((1, k)), Wc.T @ basis])
    if k == 1:
        return basis, np.array([[1.0], [-1.0]]), np.array([Y.max(), -Y.min()])
    found = facets(Y, every=True)  # every row is read
    if found is None:
        return None
    eq = np.unique(np.round(np.hstack([found.normals, -found.offsets[:, None]]), 12), axis=0)
    return basis, eq[:, :k], np.maximum(-eq[:, k], 0.0)


def product_rows(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``G``, ``C``, ``d`` of the product of contact sets given by :func:`local_rows`."""
    G = np.hstack([p[0] for p in parts])
    D = G.shape[1]
    J = sum(len(p[2]) for p in parts)
    C = np.zeros((J, D))
    d = np.concatenate([p[2] for p in parts])
    r = c = 0
    for basis, rows, _ in parts:
        C[r:r + len(rows), c:c + basis.shape[1]] = rows
        r += len(rows)
        c += basis.shape[1]
    return G, C, d


def _standard_patterns(dim: int, g: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Generator patterns of :func:`meshgrasp.wrench_matrix` with ``g`` columns a contact.

    Each is ``(Y, C, d)``: the generators of a standard contact set in its coordinates
    (``Y``, ``(k, g)``; unit friction and torsion, the real ones go into the map) and that
    set's unit rows ``C y <= d``. A contact's columns ``Wc`` follow a pattern when
    ``Wc = M Y`` for some ``M`` (``M = Wc Y^+``, checked by the residual).
    """
    out = []
    if g == 1:
        out.append((np.ones((1, 1)), np.array([[1.0], [-1.0]]), np.array([1.0, 0.0])))
    if g == 2:  # frictionless with torsion (f, tau), or planar n +- mu t (f, t)
        C, d = pyramid_rows(np.array(0.0), 3, 1.0)
        keep = [3, 4, 5, 6]  # f <= 1, f >= 0, +-tau <= f
        out.append((np.array([[1.0, 1.0], [1.0, -1.0]]), C[keep][:, [0, 3]], d[keep]))
    if dim == 6:
        for m, soft in ((g, False), (g // 2, True)):
            if m < 3 or (soft and g % 2):
                continue
            phi = 2.0 * np.pi * np.arange(m) / m
            Y = np.stack([np.ones(m), np.cos(phi), np.sin(phi)])
            C, d = pyramid_rows(np.array(1.0), m, 1.0 if soft else 0.0)
            if soft:
                Y = np.hstack([np.vstack([Y, np.ones(m)]), np.vstack([Y, -np.ones(m)])])
                out.append((Y, C, d))
            else:
                out.append((Y, C[:m + 2, :3], d[:m + 2]))
    return out


def fit_standard(W: np.ndarray, contacts: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Recognise wrench matrices built by :func:`meshgrasp.wrench_matrix`, exactly.

    Parameters
    ----------
    W : (b, dim, K) float64
        Contact-major wrench matrices, ``g = K / contacts`` columns a contact.

    Returns
    -------
    G : (b, dim, contacts * k) float64
        The map from the product of standard sets to wrenches.
    C : (b, J, contacts * k) float64
    d : (b, J) float64
        Rows of the product of standard sets (:func:`block_rows`).
    fits : (b,) bool
        Grasps whose every contact's columns are ``M Y`` to round-off.
    None
        When no pattern of ``g`` columns fits any grasp.
    """
    b, dim, K = W.shape
    g = K // contacts
    Wc = W.reshape(b, dim, contacts, g).transpose(0, 2, 1, 3)  # (b, n, dim, g)
    scale = np.abs(W).max(axis=(1, 2)) + np.finfo(float).tiny
    for Y, C0, d0 in _standard_patterns(dim, g):
        M = Wc @ np.linalg.pinv(Y)  # (b, n, dim, k)
        resid = np.abs(M @ Y - Wc).max(axis=(1, 2, 3))
        fits = resid <= 1e-12 * scale
        if not fits.any():
            continue
        k = Y.shape[0]
        G = M.transpose(0, 2, 1, 3).reshape(b, dim, contacts * k)
        C, d = block_rows(np.broadcast_to(C0, (b, contacts) + C0.shape),
                          np.broadcast_to(d0, (b, contacts) + d0.shape))
        return G, C, d, fits
    return None
